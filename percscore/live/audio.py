"""Optional audio playback on the default output device, through ``sounddevice``.

``sounddevice`` (PortAudio bindings) is not a dependency of percscore: a server, a CI
runner or a container usually has no sound card, and the OSC stream is the point of live
playback.  :func:`open_output` therefore never raises for a missing library or device; it
returns ``None`` and a sentence saying why, which the CLI prints.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from percscore.types import Audio


def audio_block(samples: np.ndarray, start: int, frames: int, period: int | None, passes: int) -> np.ndarray:
    """Frames ``start .. start+frames`` of the sound as the listener should hear it.

    samples : (N, 2) the performance's sound, sample 0 at the performance's t = 0
    start : performance sample index of the block's first frame (negative: before t = 0)
    period : samples between the starts of two passes (None: one pass), ``passes`` of them
        (0 = for ever); each pass plays ``samples`` from its start, silence after its end
    Returns (frames, 2) float32; silence before t = 0, between passes and after the last.
    """
    idx = np.arange(start, start + frames)
    out = np.zeros((frames, 2), dtype=np.float32)
    valid = idx >= 0
    if period is not None:
        rep = np.where(valid, idx // period, 0)
        idx = np.where(valid, idx % period, 0)
        if passes:
            valid &= rep < passes
    valid &= idx < len(samples)
    out[valid] = samples[idx[valid]]
    return out


class AudioOutput:
    """An open PortAudio output stream that plays ``audio`` aligned with a wall-clock t0.

    The first callback converts the DAC time of its first frame (PortAudio's stream clock)
    to ``perf_counter`` time and from it picks the sample index the performance is at;
    afterwards the index simply advances by the frames played, so the sound never jumps.
    With ``period_s`` the audio repeats every period (``passes`` times, 0 = for ever).
    """

    def __init__(self, sd: Any, audio: Audio, *, period_s: float | None, passes: int) -> None:
        self._sd = sd
        self._samples = np.ascontiguousarray(audio.samples, dtype=np.float32)  # (N, 2)
        self._rate = int(audio.sample_rate)
        self._t0 = 0.0  # set by start()
        self._period = None if period_s is None else max(1, int(round(period_s * self._rate)))
        self._passes = passes
        self._pos: int | None = None  # performance sample index of the next frame to play
        self._lock = threading.Lock()
        self.underflows = 0
        self.stream = sd.OutputStream(samplerate=self._rate, channels=2, dtype="float32",
                                      latency="low", callback=self._callback)
        self.latency_s = float(self.stream.latency)

    def _callback(self, outdata: np.ndarray, frames: int, t: Any, status: Any) -> None:
        if status and status.output_underflow:
            self.underflows += 1
        with self._lock:
            if self._pos is None:
                # Stream clock -> perf_counter: both read "now" here, a few microseconds apart.
                dac_perf = time.perf_counter() + (t.outputBufferDacTime - t.currentTime)
                self._pos = int(round((dac_perf - self._t0) * self._rate))
            outdata[:] = audio_block(self._samples, self._pos, frames, self._period, self._passes)
            self._pos += frames

    def start(self, t0: float) -> None:
        """Start the stream; ``t0`` is the ``perf_counter`` instant of the performance's t = 0.

        Opening a device can take a while (ALSA: tens to hundreds of ms), so the stream is
        opened first and t0 is fixed only now, just before the first callback.
        """
        with self._lock:
            self._t0 = t0
            self._pos = None
        self.stream.start()

    def close(self) -> None:
        try:
            self.stream.stop()
        finally:
            self.stream.close()


def probe() -> tuple[bool, str]:
    """Is sound output possible here?  (available, sentence) — never raises.

    Lets the CLI skip synthesizing sound nobody can hear, and say why.
    """
    try:
        import sounddevice as sd
    except ImportError:
        return False, ("no audio: the optional 'sounddevice' package is not installed "
                       "(pip install sounddevice); sending events only")
    except OSError as e:
        return False, f"no audio: PortAudio is not available ({e}); sending events only"
    try:
        sd.query_devices(kind="output")
    except Exception as e:  # noqa: BLE001 - sd.PortAudioError: no default output device
        return False, f"no audio: no default output device ({e}); sending events only"
    return True, "audio: default output device found"


def open_output(audio: Audio, *, period_s: float | None = None,
                passes: int = 1) -> tuple[AudioOutput | None, str]:
    """Open (not start) the default output device for ``audio``; (output or None, status sentence)."""
    try:
        import sounddevice as sd  # optional: see the module docstring
    except ImportError:
        return None, ("no audio: the optional 'sounddevice' package is not installed "
                      "(pip install sounddevice); sending events only")
    except OSError as e:  # the package is there but the PortAudio library is not
        return None, f"no audio: PortAudio is not available ({e}); sending events only"
    try:
        device = sd.query_devices(kind="output")
        out = AudioOutput(sd, audio, period_s=period_s, passes=passes)
    except Exception as e:  # noqa: BLE001 - sd.PortAudioError and friends: no usable device
        return None, f"no audio: no usable output device ({e}); sending events only"
    name = device.get("name", "default") if isinstance(device, dict) else "default"
    return out, f"audio: playing on {name!r} (output latency {out.latency_s * 1000:.0f} ms)"
