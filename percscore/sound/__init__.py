"""Sound stage: modal timpani synthesis driven by the simulated contacts.

Entry points: :func:`synthesize` (Performance → Audio) and :func:`write_audio`
(Audio → .wav/.flac).  See docs/sound.md for the model and its sources.

Modules: ``modes`` (mode frequencies, decays, shapes, with their sources), ``excitation``
(fitting contact force series to audio-rate pulses; Hertz-contact pulses), ``bank`` (the
block-wise modal filter bank), ``rooms`` (synthetic impulse responses), ``synth`` (the
stage), ``writer`` (files).
"""

from percscore.sound.synth import synthesize
from percscore.sound.writer import write_audio

__all__ = ["synthesize", "write_audio"]
