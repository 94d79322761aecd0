"""Writing audio: WAV or FLAC by the file's extension, 24-bit PCM, atomic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf

from percscore.errors import Diagnostic, PercscoreError
from percscore.io import atomic_path
from percscore.types import Audio

FORMATS: dict[str, str] = {".wav": "WAV", ".flac": "FLAC"}
SUBTYPE = "PCM_24"


def audio_format(path: str | Path) -> str:
    """soundfile format name for ``path``'s extension; PercscoreError for any other."""
    ext = Path(path).suffix.lower()
    if ext not in FORMATS:
        raise PercscoreError(Diagnostic(file=str(path), line=0, col=0,
                                        message=f"unknown audio extension {ext or '(none)'!r}",
                                        hint="write .wav or .flac"))
    return FORMATS[ext]


def write_audio(path: str | Path, audio: Audio) -> None:
    """Write ``audio`` to ``path`` (.wav or .flac), 24-bit PCM, through a temporary file
    renamed into place.  Same samples → same bytes (libsndfile writes no timestamps).

    Samples are clipped to [−1, 1] before quantisation only as a guard: ``synthesize``
    already keeps them below −1 dBFS.
    """
    fmt = audio_format(path)
    data = np.ascontiguousarray(np.clip(np.asarray(audio.samples, dtype=np.float64), -1.0, 1.0))
    with atomic_path(path) as tmp:
        sf.write(str(tmp), data, int(audio.sample_rate), subtype=SUBTYPE, format=fmt)
