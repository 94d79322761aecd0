"""``synthesize``: a Performance's impacts → stereo timpani audio.

Per drum: the modes of ``modes.drum_modes`` (tuned from the drum's pitch), excited by
every impact on that drum — its fitted force pulse (``excitation``) projected on each
mode by the mode's shape at the contact point (``modes.excitation_gains``) — and rendered
as one modal filter bank (``bank``).  Each drum is panned by its place in the set
(constant-power law), the drums are summed, a room is applied, and the level is set.

Level (peak safety, the thesis's complaint of saturated attacks, §6.2.2): the gain is a
*fixed calibration* per drum, not a per-file normalisation, so the same stroke is equally
loud in every render and dynamics compare across files: a reference fortissimo stroke
(6 m/s Hertz pulse at one-third) on each drum peaks at REFERENCE_PEAK_DBFS = −12 dBFS
(a player balances the drums of a set to speak alike; left to the bare model, the 32"
would sound ~15 dB louder than the 23" for the same stroke).  That leaves
11 dB of headroom for rolls and overlapping strokes below the ceiling of
CEILING_DBFS = −1 dBFS; only if a render would still exceed the ceiling is the *whole*
render scaled down uniformly to it (a transparent gain change: no limiter, no
compression, attacks keep their shape).  So no sample ever reaches full scale.

Click-free: the signal starts at silence (pulses rise smoothly from zero), the tail lasts
until the longest-ringing mode is 80 dB down, and the last FADE_S are faded out with a
half-cosine.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.signal import firwin, resample_poly
from threadpoolctl import threadpool_limits

from percscore.errors import PercscoreError
from percscore.instrument import head_radius_m, place_drums
from percscore.progress import ProgressFn
from percscore.sound import bank, excitation, modes, rooms
from percscore.types import Audio, Drum, Impact, Performance

REFERENCE_PEAK_DBFS = -12.0
CEILING_DBFS = -1.0
REFERENCE_SPEED_MPS = 6.0    # an ff stroke: peak downstroke speeds reach ≈ 6.5 m/s (DESIGN.md §3)
TAIL_DB = 80.0               # ring-out kept until the longest mode is this far down
FADE_S = 0.05
MIN_RATE, MAX_RATE = 8000, 384000


def _theta0(center: tuple[float, float, float]) -> float:
    """Reference azimuth θ0 of a drum's mode shapes: the direction from the performer
    through the drum (toward the audience).  Only phases depend on it (see
    ``modes.excitation_gains``)."""
    return math.atan2(center[1], center[0])


# Multirate: modes below LOW_BAND_HZ (nearly all membrane modes) are rendered at
# rate / D, with D such that the band stays below 0.4 of the reduced rate
# (D = rate // (2.5 · LOW_BAND_HZ): 4 at 48 kHz), then brought up with a polyphase
# interpolator (scipy.signal.resample_poly, linear phase, no delay) — once for the sum of
# all drums, after panning; the few modes above it (the counterhoop's upper modes) are
# rendered at the full rate.  A mode's response is the same at either rate: the pulse
# enters the bank as impulse per sample (F · dt), integrated by the trapezoid rule.
LOW_BAND_HZ = 4000.0


def _impact_gains(ms: modes.ModeSet, impact: Impact, theta0: float) -> np.ndarray:
    return modes.excitation_gains(ms, surface=impact.surface, r_over_r=impact.r_over_R,
                                  theta_rel_rad=impact.theta_rad - theta0)


def _excitation(impact: Impact, gains: np.ndarray, rate: float) -> bank.Excitation:
    start, pulse = excitation.pulse_samples(impact, rate)
    if start < 0:  # a contact back-dated to before t = 0 (by a fraction of a physics step):
        start = 0  # play the whole pulse from the first sample, not a cut (a click)
    return bank.Excitation(start=start, pulse=pulse / rate, gains=gains)


def decimation(sample_rate: int) -> int:
    """The factor D of the low band's reduced rate (see LOW_BAND_HZ)."""
    return max(1, int(sample_rate // (2.5 * LOW_BAND_HZ)))


def _render_drum_bands(drum: Drum, impacts: list[Impact], theta0: float, n_samples: int,
                       sample_rate: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(low band at sample_rate / D, length ceil(n/D) + 1, or None; full-rate band, or None)."""
    ms = modes.drum_modes(drum.frequency_hz, head_radius_m(drum.size_in), sample_rate)
    c = pickup_gains(ms, drum.frequency_hz)
    D = decimation(sample_rate)
    low = ms.freq_hz < LOW_BAND_HZ if D > 1 else np.zeros(len(ms), dtype=bool)
    high = ~low
    gains = [_impact_gains(ms, i, theta0) for i in impacts]
    y_low = y_high = None
    if low.any():
        rate_low = sample_rate / D
        ex = [_excitation(i, g[low], rate_low) for i, g in zip(impacts, gains)]
        y_low = bank.render_bank(ms.freq_hz[low], ms.t60_s[low], c[low], ex, -(-n_samples // D) + 1, rate_low)
    ex = [_excitation(i, g[high], sample_rate) for i, g in zip(impacts, gains) if g[high].any()] if high.any() else []
    if ex:  # only hoop contacts reach the upper band: most renders skip it entirely
        y_high = bank.render_bank(ms.freq_hz[high], ms.t60_s[high], c[high], ex, n_samples, sample_rate)
    return y_low, y_high


# The interpolator: a Kaiser-window low-pass (β = 6, 12 taps per phase, cut-off at the
# reduced rate's Nyquist).  The low band stops at 0.33 of the reduced rate, so its
# transition band (≈ ±0.17) passes the band flat and leaves the images ≥ 60 dB down.
UPSAMPLE_TAPS_PER_PHASE = 12
UPSAMPLE_KAISER_BETA = 6.0


@functools.lru_cache(maxsize=8)
def _upsample_filter(D: int) -> np.ndarray:
    return firwin(UPSAMPLE_TAPS_PER_PHASE * D + 1, 1.0 / D, window=("kaiser", UPSAMPLE_KAISER_BETA))


def _upsample(y_low: np.ndarray, D: int, n_samples: int) -> np.ndarray:
    """Polyphase interpolation by D along the last axis, cut to n_samples."""
    return resample_poly(y_low, D, 1, axis=-1, window=_upsample_filter(D))[..., :n_samples]


def _render_drum(drum: Drum, impacts: list[Impact], theta0: float, n_samples: int, sample_rate: int) -> np.ndarray:
    """One drum's mono signal at the full rate (n_samples,)."""
    y_low, y_high = _render_drum_bands(drum, impacts, theta0, n_samples, sample_rate)
    y = np.zeros(n_samples)
    if y_low is not None:
        y += _upsample(y_low, decimation(sample_rate), n_samples)
    if y_high is not None:
        y += y_high
    return y


def pickup_gains(ms: modes.ModeSet, f11_hz: float) -> np.ndarray:
    """Pickup c_k (K,): far-field pressure of a small source ∝ its volume *acceleration*
    = ω × velocity, and the modal velocity per unit force impulse is the mode shape over
    the modal mass (already in the excitation gains); so c_k = radiation weight × f_k / f11.
    """
    return ms.weight * (ms.freq_hz / f11_hz)


def _ring_out_s(drum: Drum, sample_rate: int) -> float:
    ms = modes.drum_modes(drum.frequency_hz, head_radius_m(drum.size_in), sample_rate)
    return float(ms.t60_s.max()) * TAIL_DB / 60.0


def calibration_gain(drum: Drum, sample_rate: int) -> float:
    """Gain that puts the reference ff stroke's peak on ``drum`` at REFERENCE_PEAK_DBFS
    (mono, dry)."""
    return _calibration_gain(float(drum.frequency_hz), int(drum.size_in), int(sample_rate))


@functools.lru_cache(maxsize=64)
def _calibration_gain(f11: float, size_in: int, sample_rate: int) -> float:
    ref = Drum(id="ref", size_in=size_in, pitch="", frequency_hz=f11)
    imp = _reference_impact()
    n = int(1.0 * sample_rate)  # the peak is within the first few hundred ms
    y = _render_drum(ref, [imp], math.pi / 2, n, sample_rate)
    return 10 ** (REFERENCE_PEAK_DBFS / 20.0) / float(np.abs(y).max())


@functools.lru_cache(maxsize=1)
def _reference_impact() -> Impact:
    return excitation.hertz_impact(drum="ref", time_s=0.01, speed_mps=REFERENCE_SPEED_MPS, theta_rad=-math.pi / 2)


def pan_gains(pan: float) -> tuple[float, float]:
    """Constant-power pan law: pan −1 (left) … 1 (right) → (gain L, gain R)."""
    a = (float(np.clip(pan, -1.0, 1.0)) + 1.0) * math.pi / 4.0
    return math.cos(a), math.sin(a)


def _mix(drums, by_drum: dict[str, list[Impact]], places, n: int, sample_rate: int, report: ProgressFn) -> np.ndarray:
    """All drums rendered, calibrated and panned: (2, n), channels as rows."""
    D = decimation(sample_rate)
    out = np.zeros((2, n))  # channels as rows while mixing (contiguous)
    bus_low = np.zeros((2, -(-n // D) + 1)) if D > 1 else None  # all drums' low bands, panned
    played = [d for d in drums if by_drum[d.id]]
    for k, d in enumerate(played):
        place = places[d.id]
        y_low, y_high = _render_drum_bands(d, by_drum[d.id], _theta0(place.center), n, sample_rate)
        g = calibration_gain(d, sample_rate)
        gl, gr = pan_gains(place.pan)
        for bus, y in ((bus_low, y_low), (out, y_high)):
            if y is not None:
                bus[0] += (g * gl) * y
                bus[1] += (g * gr) * y
        report((k + 1) / (len(played) + 1))
    if bus_low is not None and played:
        out += _upsample(bus_low, D, n)
    return out


def synthesize(performance: Performance, *, sample_rate: int = 48000, room: str = "dry",
               progress: ProgressFn | None = None) -> Audio:
    """Render a Performance's impacts as stereo audio.

    Returns :class:`~percscore.types.Audio` with samples (N, 2) float64, every |sample| ≤
    10^(CEILING_DBFS/20) < 1; N covers the timeline, the last impact's ring-out (−80 dB)
    and the room's tail.  Sample n is at time n / sample_rate, the same clock as
    ``Impact.time_s``.  Deterministic: the same performance, rate and room (and the
    timeline's seed, which seeds the room) give the same samples.

    Raises PercscoreError for an unknown room or an unusable sample rate.
    """
    rooms.check_room(room)
    if not isinstance(sample_rate, (int, np.integer)) or not MIN_RATE <= int(sample_rate) <= MAX_RATE:
        raise PercscoreError(f"sample rate must be an integer between {MIN_RATE} and {MAX_RATE} Hz, got {sample_rate!r}")
    sample_rate = int(sample_rate)
    report = progress or (lambda f: None)
    tl = performance.timeline
    drums = tl.drums
    places = {p.drum.id: p for p in place_drums(drums, tl.setup)} if drums else {}
    by_drum: dict[str, list[Impact]] = {d.id: [] for d in drums}
    for imp in performance.impacts:
        if imp.drum not in by_drum:
            raise ValueError(f"impact on unknown drum {imp.drum!r} (drums: {', '.join(by_drum)})")
        by_drum[imp.drum].append(imp)

    end_s = tl.duration_s
    for d in drums:
        if by_drum[d.id]:
            last = max(i.time_s + i.contact_ms / 1000.0 for i in by_drum[d.id])
            end_s = max(end_s, last + _ring_out_s(d, sample_rate))
    n = max(1, int(math.ceil(end_s * sample_rate)))
    # One BLAS thread: the products are small enough that threads gain little, and on a
    # busy machine (parallel renders) spinning BLAS threads cost several times more.
    with threadpool_limits(limits=1, user_api="blas"):
        out = _mix(drums, by_drum, places, n, sample_rate, report)
    if room != "dry":
        out = np.ascontiguousarray(rooms.apply_room(out.T, room, sample_rate, seed=tl.seed).T)
    # End: half-cosine fade over the last FADE_S (the ring is already 80 dB down there).
    m = min(out.shape[1], int(FADE_S * sample_rate))
    if m > 1:
        out[:, -m:] *= 0.5 + 0.5 * np.cos(np.linspace(0.0, math.pi, m))
    ceiling = 10 ** (CEILING_DBFS / 20.0)
    peak = max(float(out.max()), -float(out.min())) if out.size else 0.0
    if peak > ceiling:
        out *= ceiling / peak
    out = np.ascontiguousarray(out.T)  # (N, 2), C order (what writers and muxers expect)
    report(1.0)
    return Audio(samples=out, sample_rate=sample_rate)
