"""Synthetic room impulse responses: ``dry``, ``studio``, ``hall``.

Each IR is a unit direct path, a handful of discrete early reflections (seeded delays
and gains, alternating sides), and a late tail of exponentially decaying noise,
decorrelated between the two channels and darkened over time (a one-pole low-pass per
channel, the high frequencies of a real room die sooner: air and wall absorption).
Seeded, so the same seed gives the same IR.  Convolved by overlap-add FFTs, block by block.

The RT60 values are typical of the room types (a treated studio ≈ 0.4 s; a concert hall
≈ 2 s at mid frequencies: Beranek, *Concert Halls and Opera Houses*, 2004).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from percscore.errors import PercscoreError


@dataclass(frozen=True)
class RoomSpec:
    """A synthetic room: RT60 (s), early reflections (count, time span s), late level
    relative to the direct sound (energy ratio, dB), pre-delay of the tail (s), low-pass
    pole of the tail (0 = bright, → 1 = dark)."""

    rt60_s: float
    n_early: int
    early_span_s: tuple[float, float]
    early_gain: float
    late_db: float
    predelay_s: float
    lowpass: float


# Overlap-add block: FFTs of this many IR lengths (each block then carries 3 IR lengths
# of input: a few FFTs per second of audio, each a few MB for the hall).
OLA_FFT_FACTOR = 4

ROOMS: dict[str, RoomSpec | None] = {
    "dry": None,
    "studio": RoomSpec(rt60_s=0.45, n_early=6, early_span_s=(0.004, 0.035), early_gain=0.35,
                       late_db=-9.0, predelay_s=0.008, lowpass=0.35),
    "hall": RoomSpec(rt60_s=2.1, n_early=12, early_span_s=(0.012, 0.09), early_gain=0.3,
                     late_db=-3.0, predelay_s=0.025, lowpass=0.55),
}


def check_room(room: str) -> None:
    if room not in ROOMS:
        raise PercscoreError(f"unknown room {room!r}: choose one of {', '.join(ROOMS)}")


def room_ir(room: str, sample_rate: int, seed: int = 0) -> np.ndarray | None:
    """Stereo IR (L, 2) for ``room`` at ``sample_rate``, or None for ``dry``."""
    check_room(room)
    spec = ROOMS[room]
    if spec is None:
        return None
    from scipy.signal import lfilter  # here, not at import: scipy.signal takes seconds to load

    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, list(ROOMS).index(room)])
    n = int(math.ceil(spec.rt60_s * 1.4 * sample_rate))
    ir = np.zeros((n, 2))
    ir[0, :] = 1.0
    # Early reflections.
    delays = np.sort(rng.uniform(spec.early_span_s[0], spec.early_span_s[1], spec.n_early))
    for i, d in enumerate(delays):
        k = int(round(d * sample_rate))
        g = spec.early_gain * (spec.early_span_s[0] / d) ** 0.5 * rng.choice([-1.0, 1.0])
        side = i % 2
        ir[k, side] += g
        ir[k, 1 - side] += 0.5 * g
    # Late tail: noise × exp decay (−60 dB at RT60), low-passed, energy set by late_db.
    t = np.arange(n) / sample_rate
    env = np.exp(-math.log(1000.0) * t / spec.rt60_s) * (t >= spec.predelay_s)
    # Fade the tail in over 10 ms after the pre-delay (no step in the IR).
    ramp = np.clip((t - spec.predelay_s) / 0.01, 0.0, 1.0)
    for ch in range(2):
        noise = rng.standard_normal(n)
        noise = lfilter([1.0 - spec.lowpass], [1.0, -spec.lowpass], noise)
        tail = noise * env * ramp
        energy = float(np.sum(tail ** 2))
        target = 10 ** (spec.late_db / 10.0)
        ir[:, ch] += tail * math.sqrt(target / energy)
    # Let the last 5 % fade to zero so the IR's end is not a cut.
    m = max(1, n // 20)
    ir[-m:, :] *= np.linspace(1.0, 0.0, m)[:, None]
    return ir


def apply_room(samples: np.ndarray, room: str, sample_rate: int, seed: int = 0) -> np.ndarray:
    """Convolve stereo ``samples`` (N, 2) with the room's IR; output (N + L − 1, 2), in the
    samples' dtype.

    The dry signal of each channel goes through that channel's IR (the direct tap is 1,
    so the dry sound is unchanged in level)."""
    ir = room_ir(room, sample_rate, seed)
    if ir is None:
        return samples
    return _overlap_add(samples, ir)


def _overlap_add(x: np.ndarray, ir: np.ndarray) -> np.ndarray:
    """Per-channel linear convolution of x (N, C) with ir (L, C) by overlap-add FFTs of
    OLA_FFT_FACTOR × L (next fast length): float64 transforms, one block at a time, added
    into an output of x's dtype — no whole-signal transforms or float64 copies
    (``fftconvolve`` / ``oaconvolve`` hold the whole signal's spectrum at once)."""
    from scipy.fft import next_fast_len

    N, C = x.shape
    L = len(ir)
    nfft = next_fast_len(OLA_FFT_FACTOR * L, real=True)
    step = nfft - L + 1  # input samples per block
    H = np.fft.rfft(ir, nfft, axis=0)  # (nfft/2 + 1, C)
    out = np.zeros((N + L - 1, C), dtype=x.dtype)
    for a in range(0, N, step):
        blk = np.fft.irfft(np.fft.rfft(x[a: a + step], nfft, axis=0) * H, nfft, axis=0)
        m = min(nfft, len(out) - a)
        out[a: a + m] += blk[:m]
    return out
