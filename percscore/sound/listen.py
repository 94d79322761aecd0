"""A file to listen to: one loudness gain per file (EBU R128), true peak kept below −1 dBTP.

``normalize(audio, target_lufs)`` measures the integrated loudness (ITU-R BS.1770 /
EBU R128, pyloudnorm's measurement, streamed) and applies ONE gain to the whole file so that it reads
``target_lufs``; nothing else changes — no compression, no limiting — so the levels of
the strokes relative to each other (pp against ff inside one file) are kept.  If that
gain would put the true peak (BS.1770 Annex 2: the signal oversampled 4×) above
TRUE_PEAK_DBTP, the gain is lowered until it does not, and the result says so.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from percscore.types import Audio

DEFAULT_LUFS = -23.0       # EBU R128's programme target
TRUE_PEAK_DBTP = -1.0      # EBU R128's maximum true-peak level
OVERSAMPLE = 4             # BS.1770-4 Annex 2: 4× oversampling at 48 kHz
MIN_LUFS, MAX_LUFS = -70.0, 0.0
# A listening file starts with at least this much silence before the first contact (a
# player's file that begins on the first stroke cuts its attack on many players).
PRE_ROLL_S = 0.5


@dataclass(frozen=True)
class Loudness:
    """What ``normalize`` did: measured and resulting integrated loudness (LUFS), the gain
    (dB), the resulting true peak (dBTP), and whether the peak, not the target, set it."""

    measured_lufs: float
    lufs: float
    gain_db: float
    true_peak_dbtp: float
    peak_limited: bool


# BS.1770-4's gating (pyloudnorm.Meter's defaults): 400 ms blocks, 75 % overlap, an
# absolute gate at -70 LUFS and a relative one 10 LU below the gated mean; channel gains.
GATE_BLOCK_S = 0.400
GATE_OVERLAP = 0.75
ABSOLUTE_GATE_LUFS = -70.0
CHANNEL_GAINS = (1.0, 1.0, 1.0, 1.41, 1.41)
LOUDNESS_CHUNK = 1 << 18   # samples filtered at a time (2 MB of float64 per channel)


def integrated_lufs(audio: Audio, *, chunk: int = LOUDNESS_CHUNK) -> float:
    """Integrated loudness (LUFS) of ``audio`` (−inf for silence or < 0.4 s): the number
    ``pyloudnorm.Meter(rate).integrated_loudness`` gives, bit for bit, with its K-weighting
    filters (pyloudnorm's ``IIRfilter``) run ``chunk`` samples at a time with their state
    carried over, and each 400 ms block's mean square summed as pyloudnorm sums it.
    pyloudnorm holds two float64 copies of the whole signal (a 10-minute stereo file:
    0.9 GB); this holds a chunk and one block."""
    from pyloudnorm.iirfilter import IIRfilter
    from scipy.signal import lfilter

    x = audio.samples
    rate = audio.sample_rate
    n = len(x)
    if n < int(GATE_BLOCK_S * rate) + 1:
        return -math.inf
    x = x.reshape(n, -1)
    nch = x.shape[1]
    stages = [IIRfilter(4.0, 1 / np.sqrt(2), 1500.0, rate, "high_shelf"), IIRfilter(0.0, 0.5, 38.0, rate, "high_pass")]
    coeffs = [(f.b, f.a, f.passband_gain) for f in stages]
    step = 1.0 - GATE_OVERLAP
    blocks = int(np.round(((n / rate - GATE_BLOCK_S) / (GATE_BLOCK_S * step)))) + 1
    lo = [int(GATE_BLOCK_S * (j * step) * rate) for j in range(blocks)]
    hi = [int(GATE_BLOCK_S * (j * step + 1) * rate) for j in range(blocks)]
    z = np.zeros((nch, blocks))
    for ch in range(nch):
        state = [np.zeros(max(len(a), len(b)) - 1) for b, a, _ in coeffs]
        held = np.zeros(0)   # filtered samples from ``start`` on, still needed by a block
        start, j = 0, 0
        for a0 in range(0, n, chunk):
            y = np.asarray(x[a0:a0 + chunk, ch], dtype=np.float64)
            for k, (b, a, g) in enumerate(coeffs):
                y, state[k] = lfilter(b, a, y, zi=state[k])
                y = g * y
            held = np.concatenate([held, y])
            end = a0 + len(y)
            while j < blocks and (hi[j] <= end or end == n):
                z[ch, j] = (1.0 / (GATE_BLOCK_S * rate)) * np.sum(np.square(held[lo[j] - start:hi[j] - start]))
                j += 1
            keep = lo[j] if j < blocks else end
            held, start = held[keep - start:], keep
    gains = CHANNEL_GAINS[:nch]
    # silence: log10(0) and the mean of no gated block, as in pyloudnorm (-inf)
    with warnings.catch_warnings(), np.errstate(divide="ignore", invalid="ignore"):
        warnings.simplefilter("ignore", category=RuntimeWarning)
        lj = [-0.691 + 10.0 * np.log10(np.sum([gains[i] * z[i, j] for i in range(nch)])) for j in range(blocks)]
        gated = [j for j, v in enumerate(lj) if v >= ABSOLUTE_GATE_LUFS]
        mean = [np.mean([z[i, j] for j in gated]) for i in range(nch)]
        rel = -0.691 + 10.0 * np.log10(np.sum([gains[i] * mean[i] for i in range(nch)])) - 10.0
        gated = [j for j, v in enumerate(lj) if v > rel and v > ABSOLUTE_GATE_LUFS]
        mean = np.nan_to_num(np.array([np.mean([z[i, j] for j in gated]) for i in range(nch)]))
        return float(-0.691 + 10.0 * np.log10(np.sum([gains[i] * mean[i] for i in range(nch)])))


def true_peak_dbtp(audio: Audio) -> float:
    """True peak (dBTP): the largest |sample| of the signal interpolated 4× (windowed-sinc,
    as scipy.signal.resample_poly does), in chunks."""
    from scipy.signal import resample_poly

    x = audio.samples   # float64 a chunk at a time: the same numbers as converting it whole
    peak = float(np.abs(x).max()) if x.size else 0.0
    chunk, pad = 1 << 16, 64
    for a in range(0, len(x), chunk):
        seg = np.asarray(x[max(0, a - pad): a + chunk + pad], dtype=np.float64)
        y = resample_poly(seg, OVERSAMPLE, 1, axis=0)
        peak = max(peak, float(np.abs(y).max()))
    return 20 * math.log10(peak) if peak > 0 else -math.inf


def normalize(audio: Audio, target_lufs: float = DEFAULT_LUFS) -> tuple[Audio, Loudness]:
    """``audio`` times one gain: integrated loudness ``target_lufs``, or lower where the true
    peak would pass TRUE_PEAK_DBTP (then ``peak_limited``)."""
    measured = integrated_lufs(audio)
    tp = true_peak_dbtp(audio)
    if not math.isfinite(measured) or not math.isfinite(tp):
        return audio, Loudness(measured, measured, 0.0, tp, False)
    gain_db = target_lufs - measured
    limited = tp + gain_db > TRUE_PEAK_DBTP
    if limited:
        gain_db = TRUE_PEAK_DBTP - tp - 0.05  # a little margin for the 24-bit rounding
    g = np.float32(10 ** (gain_db / 20.0))
    out = Audio(samples=audio.samples * g, sample_rate=audio.sample_rate)
    return out, Loudness(measured, measured + gain_db, gain_db, tp + gain_db, limited)


def pre_roll_s(performance, sample_rate: int) -> float:
    """Silence (s, whole samples) put before a listening file of ``performance`` so that
    its first contact comes at least PRE_ROLL_S in: max(0, PRE_ROLL_S − first contact).
    Sample n of that file is at the performance's time n / rate − pre_roll_s."""
    first = min((i.time_s for i in performance.impacts), default=PRE_ROLL_S)
    return int(round(max(0.0, PRE_ROLL_S - first) * sample_rate)) / sample_rate


def with_pre_roll(audio: Audio, seconds: float) -> Audio:
    """``audio`` after ``seconds`` (whole samples) of silence."""
    n = int(round(seconds * audio.sample_rate))
    if n <= 0:
        return audio
    x = np.zeros((len(audio.samples) + n, 2), dtype=np.float32)
    x[n:] = audio.samples
    return Audio(samples=x, sample_rate=audio.sample_rate)


def parse_loudness(text: str) -> float | None:
    """``--loudness`` value: a target in LUFS (MIN_LUFS … MAX_LUFS) or "off" (None)."""
    if text.strip().lower() == "off":
        return None
    v = float(text)
    if not (MIN_LUFS <= v <= MAX_LUFS):
        raise ValueError(f"loudness must be between {MIN_LUFS:g} and {MAX_LUFS:g} LUFS, or 'off'")
    return v
