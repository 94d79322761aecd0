"""``synthesize``: a Performance's impacts → stereo timpani audio.

Per drum: the modes of ``modes.drum_modes`` (tuned from the drum's pitch), excited by
every impact on that drum — its force pulse (``excitation``: the felt model of ``felt``
for head strokes and the felt's hoop and bowl contacts, driven by the arrival speed; the
simulated series for the shaft's hits) projected on each mode by the mode's shape at the contact point
(``modes.excitation_gains``) — and rendered as one modal filter bank (``bank``), plus the
dense upper modes' broadband layer (``dense``).  Each drum is panned by its place in the
set (constant-power law, mirrored for the audience), the drums are summed, a room is
applied, and the level is set.  Dampings fade the strokes before them (``damping_gain``).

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

import dataclasses
import functools
import math

import numpy as np
from threadpoolctl import ThreadpoolController

from percscore.errors import PercscoreError
from percscore.instrument import head_radius_m, place_drums
from percscore.progress import ProgressFn
from percscore.sound import bank, dense, excitation, felt, modes, rooms
from percscore.types import Audio, Damping, Drum, Impact, Performance, PitchCurve

REFERENCE_PEAK_DBFS = -12.0
CEILING_DBFS = -1.0
REFERENCE_SPEED_MPS = 6.0    # an ff stroke: peak downstroke speeds reach ≈ 6.5 m/s (DESIGN.md §3)
TAIL_DB = 80.0               # ring-out kept until the longest mode is this far down
FADE_S = 0.05
MIN_RATE, MAX_RATE = 8000, 384000
LISTENERS = ("audience", "player")
# Damping (a hand or a mute on the head): the drum's level falls in dB along a line that
# reaches DAMP_DB at the requested time; the fall starts smoothly (its slope ramps up over
# DAMP_ONSET_S, at most a quarter of the time), so no click: a gain that changes within a
# few ms spreads a low drum's energy into a thump, a sudden one into a click.
DAMP_DB = 40.0
DAMP_ONSET_S = 0.02
DAMP_FLOOR_DB = 140.0   # after this much the damped ring is silence (below the 24-bit floor)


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
    return _excitations([impact], [gains], rate)[0]


def _excitations(impacts: list[Impact], gains: list[np.ndarray], rate: float,
                 mallet: felt.Mallet = felt.DEFAULT_MALLET) -> list[bank.Excitation]:
    """The bank's drive of each impact at ``rate``: its force pulse as impulse per sample
    (F · dt) from its first sample, with its mode gains."""
    out = []
    for (start, pulse), g in zip(excitation.pulse_samples_many(impacts, rate, mallet), gains):
        if start < 0:  # a contact back-dated to before t = 0 (by a fraction of a physics step):
            start = 0  # play the whole pulse from the first sample, not a cut (a click)
        out.append(bank.Excitation(start=start, pulse=pulse / rate, gains=g))
    return out


def decimation(sample_rate: int) -> int:
    """The factor D of the low band's reduced rate (see LOW_BAND_HZ)."""
    return max(1, int(sample_rate // (2.5 * LOW_BAND_HZ)))


def _low_length(n_samples: int, D: int) -> int:
    """Samples of the low band at sample_rate / D for n_samples at the full rate: enough
    for the interpolator's last outputs, ceil(n / D) + 1."""
    return -(-n_samples // D) + 1


def _add_drum(out: np.ndarray, bus_low: np.ndarray | None, drum: Drum, impacts: list[Impact], theta0: float,
              n_samples: int, sample_rate: int, channel_gains: tuple[float, ...],
              mallet: felt.Mallet = felt.DEFAULT_MALLET) -> None:
    """Add one drum, times ``channel_gains`` per channel: its low band to ``bus_low``
    (rows at sample_rate / D; None when D = 1) and its full-rate band to ``out``."""
    ms = modes.drum_modes(drum.frequency_hz, head_radius_m(drum.size_in), sample_rate)
    c = pickup_gains(ms, drum.frequency_hz)
    D = decimation(sample_rate)
    low = ms.freq_hz < LOW_BAND_HZ if D > 1 else np.zeros(len(ms), dtype=bool)
    high = ~low
    gains = [_impact_gains(ms, i, theta0) for i in impacts]
    if low.any() and bus_low is not None:
        rate_low = sample_rate / D
        ex = _excitations(impacts, [g[low] for g in gains], rate_low, mallet)
        bank.add_bank(bus_low, channel_gains, ms.freq_hz[low], ms.t60_s[low], c[low], ex,
                      _low_length(n_samples, D), rate_low)
    hit = [(i, g[high]) for i, g in zip(impacts, gains) if g[high].any()] if high.any() else []
    if hit:  # only hoop contacts reach the upper band: most renders skip it entirely
        ex = _excitations([i for i, _ in hit], [g for _, g in hit], sample_rate, mallet)
        bank.add_bank(out, channel_gains, ms.freq_hz[high], ms.t60_s[high], c[high], ex, n_samples, sample_rate)


# The interpolator: a Kaiser-window low-pass (β = 6, 12 taps per phase, cut-off at the
# reduced rate's Nyquist).  The low band stops at 0.33 of the reduced rate, so its
# transition band (≈ ±0.17) passes the band flat and leaves the images ≥ 60 dB down.
UPSAMPLE_TAPS_PER_PHASE = 12
UPSAMPLE_KAISER_BETA = 6.0
UPSAMPLE_CHUNK = 8192  # low-rate samples per product (a few hundred kB of operands: in cache)


@functools.lru_cache(maxsize=8)
def upsample_filter(D: int) -> np.ndarray:
    """The interpolator's prototype low-pass for an integer factor ``D`` ≥ 2: a (12 D + 1,)
    float64 array of taps, unit gain at DC, cut-off at the low rate's Nyquist (1 / D of
    the full rate's).  A windowed sinc, as
    ``scipy.signal.firwin(12 D + 1, 1 / D, window=("kaiser", β))`` designs it (the same
    taps, tested) — written out so that the sound stage does not import
    scipy.signal, 1–3 s of start-up for every render on this machine."""
    N = UPSAMPLE_TAPS_PER_PHASE * D + 1
    m = np.arange(N) - 0.5 * (N - 1)
    h = (1.0 / D) * np.sinc(m / D) * np.kaiser(N, UPSAMPLE_KAISER_BETA)
    return h / h.sum()


@functools.lru_cache(maxsize=8)
def _polyphase(D: int) -> np.ndarray:
    """The interpolator as a (T, D) float32 matrix, T = taps per phase + 1: with
    X[n, k] = x[n − T/2 + 1 + k] (zeros outside), output sample nD + r = (X @ H)[n, r] —
    the linear-phase (centred) interpolation of ``scipy.signal.resample_poly(x, D, 1)``
    with the same window."""
    h = D * upsample_filter(D)  # gain D: the zeros stuffed between samples
    half = UPSAMPLE_TAPS_PER_PHASE // 2
    T = 2 * half + 1
    hp = np.zeros(T * D)
    hp[: len(h)] = h
    return np.ascontiguousarray(hp.reshape(T, D)[::-1], dtype=np.float32)  # row k: taps (T−1−k)·D + r


def upsample_add(out: np.ndarray, low: np.ndarray, D: int) -> None:
    """Interpolate ``low`` (n_low, C), sampled at sample_rate / D, by the integer factor D
    and add it to ``out`` (≥ n_low·D rows, C, float32, at sample_rate), in place: the
    centred interpolation of ``scipy.signal.resample_poly(low, D, 1, window=upsample_filter(D))``.
    This is how the synthesizer brings its low band (the modes below LOW_BAND_HZ,
    rendered at the reduced rate) up to the output rate.

    Polyphase, as one matrix product per chunk and channel (BLAS, float32: the rounding
    lies below the 24-bit floor) writing straight into the output, so no full-length
    temporary is made.
    """
    H = _polyphase(D)
    T = H.shape[0]
    half = T // 2
    n_low, C = low.shape
    out3 = out[: n_low * D].reshape(n_low, D, C)
    XT = np.empty((T, UPSAMPLE_CHUNK), dtype=np.float32)  # XT[k, n − a] = x[n − half + k]
    for ch in range(C):
        x = np.zeros(n_low + 2 * half, dtype=np.float32)
        x[half: half + n_low] = low[:, ch]
        for a in range(0, n_low, UPSAMPLE_CHUNK):
            m = min(n_low, a + UPSAMPLE_CHUNK) - a
            for k in range(T):  # shifted copies, row by row (contiguous: far cheaper than
                XT[k, :m] = x[a + k: a + k + m]  # copying a sliding-window view)
            out3[a: a + m, :, ch] += XT[:, :m].T @ H


def _bus_rows(n_samples: int, sample_rate: int) -> int:
    """Rows of the full-rate bus: whole bank blocks and whole interpolated low-band samples."""
    D = decimation(sample_rate)
    return max(bank.padded_length(n_samples), _low_length(n_samples, D) * D if D > 1 else 0)


def _render_drum(drum: Drum, impacts: list[Impact], theta0: float, n_samples: int, sample_rate: int,
                 mallet: felt.Mallet = felt.DEFAULT_MALLET) -> np.ndarray:
    """One drum's mono signal at the full rate (n_samples,) float32, rendered as in ``_mix``."""
    out = np.zeros((_bus_rows(n_samples, sample_rate), 1), dtype=np.float32)
    D = decimation(sample_rate)
    bus_low = np.zeros((bank.padded_length(_low_length(n_samples, D)), 1), dtype=np.float32) if D > 1 else None
    _add_drum(out, bus_low, drum, impacts, theta0, n_samples, sample_rate, (1.0,), mallet)
    if bus_low is not None:
        upsample_add(out, bus_low[: _low_length(n_samples, D)], D)
    return out[:n_samples, 0]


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


@functools.lru_cache(maxsize=1)
def _blas_controller() -> ThreadpoolController:
    """The process's thread pools, inspected once (``threadpool_limits`` inspects them on
    every call: ~1.5 ms, 2 % of a 20 s render)."""
    return ThreadpoolController()


def pan_gains(pan: float) -> tuple[float, float]:
    """Constant-power pan law: pan −1 (left) … 1 (right) → (gain L, gain R)."""
    a = (float(np.clip(pan, -1.0, 1.0)) + 1.0) * math.pi / 4.0
    return math.cos(a), math.sin(a)


@functools.lru_cache(maxsize=1)
def _principal_at_balance_point() -> float:
    """|J_1(j11 r/R) / norm_11| at the balance point: the (1,1)'s gain per unit impulse
    that the dense layer's level is set against (the same on every drum)."""
    from scipy.special import jn_zeros, jv

    j = jn_zeros(1, 1)[0]
    return abs(float(jv(1, j * modes.BALANCE_R_OVER_R))) / (0.5 * float(jv(2, j) ** 2))


def _add_dense(out: np.ndarray, bus_low: np.ndarray | None, impacts: list[Impact],
               channel_gains: tuple[float, ...], sample_rate: int, seed: int, drum_index: int,
               mallet: felt.Mallet) -> None:
    """The dense layer of one drum's felt strokes: the part below the crossover into
    ``bus_low`` (at sample_rate / D), the part above into ``out``; with D = 1 (no reduced
    rate) all of it into ``out``."""
    D = decimation(sample_rate)
    ref = _principal_at_balance_point()
    for imp in impacts:
        c = excitation.felt_contact(imp, mallet)
        if c is not None and imp.surface == "membrane":
            share = 1.0 - 0.5 * modes.hoop_contact(imp.surface, imp.r_over_R)  # the felt's share on the head
            amp, tau = ref * share * math.sqrt(c.energy), c.tau_s
        elif c is not None and imp.surface == "hoop":
            # the felt on the steel hoop: its own (felt-law) contact drives the broadband noise
            amp, tau = ref * math.sqrt(c.energy), c.tau_s
        elif imp.surface == "hoop" and imp.force_rate_hz > 0 and len(imp.force_n):
            # the shaft's hard hit on the steel hoop: its own short contact drives the broadband noise
            f = np.maximum(np.asarray(imp.force_n, dtype=np.float64), 0.0)
            amp = ref * math.sqrt(float((f * f).sum()) / imp.force_rate_hz)
            tau = max(imp.contact_ms / 1000.0, 1e-4) if imp.contact_ms > 0 else np.count_nonzero(f) / imp.force_rate_hz
        else:
            continue
        v = dense.stroke_variant(seed, drum_index, imp.time_s)
        first = max(0, int(math.ceil(imp.time_s * sample_rate)))
        if D > 1 and bus_low is not None:
            # (UPSAMPLE_TAPS_PER_PHASE / 2 low-rate samples later, ≤ 0.5 ms into the contact:
            # the interpolator's centred taps then never reach ahead of the onset)
            first_low = max(0, int(math.ceil(imp.time_s * sample_rate / D))) + UPSAMPLE_TAPS_PER_PHASE // 2
            dense.add_stroke(bus_low, first_low, amp, tau, channel_gains, sample_rate / D, "low", v)
            dense.add_stroke(out, first, amp, tau, channel_gains, float(sample_rate), "high", v)
        else:
            dense.add_stroke(out, first, amp, tau, channel_gains, float(sample_rate), "all", v)


# ===== retuning (muta) and pedal glissando
# A drum whose pitch moves: the head's tension T changes, and every membrane mode's
# frequency scales with sqrt(T) — the air loading is an added mass, independent of the
# tension, so the air-loaded ratios of ``modes`` stay as they are and every mode follows
# the (1,1) by one factor s(t) = f11(t) / f11(declared).  (The kettle's air spring of the
# (0,n) modes does not scale with T; those modes die within 0.2 s and keep their ratio.)
# One factor for every mode makes the moving bank a time warp of the fixed one: a mode
# at f_k s(t) has the phase 2π f_k τ(t) with τ(t) = ∫ s dt, so the drum is rendered at its
# declared pitch on the warped clock τ (its strokes at τ(t_i)) and read back at τ(t_n)
# (linear interpolation at the full rate: flat within 0.2 dB up to 2 kHz, where the modal
# band is already 40 dB below the principal).
# Decays run on the same clock: a drum raised by s decays s times faster, where a drum
# tuned there would decay s^0.5 times faster (T60 ∝ f^-0.5): within ±13 % for a fourth.


def warp_clock(curve: PitchCurve, f_declared: float, t_s: np.ndarray) -> np.ndarray:
    """τ(t) = ∫0^t f11(x) / f11(declared) dx (s) at the sorted times ``t_s`` (s), exactly:
    between two points of the curve the frequency is exponential in time (linear in cents),
    whose integral has a closed form; before the first and after the last it is constant."""
    pts = np.asarray(curve.times_s, dtype=np.float64)
    sk = np.asarray(curve.frequencies_hz, dtype=np.float64) / f_declared
    t = np.asarray(t_s, dtype=np.float64)
    # τ at each point: the rate s0 from 0 to the first point, then each segment's integral
    dt = np.diff(pts)
    ratio = sk[1:] / sk[:-1]
    glide = (np.abs(ratio - 1.0) > 1e-12) & (dt > 0)
    seg = np.where(glide, dt * (sk[1:] - sk[:-1]) / np.where(glide, np.log(ratio), 1.0), dt * sk[:-1])
    T = np.concatenate([[sk[0] * pts[0]], sk[0] * pts[0] + np.cumsum(seg)])
    out = np.empty_like(t)
    cut = np.searchsorted(t, pts, side="right")  # t[cut[k]-1] <= pts[k] < t[cut[k]]
    out[: cut[0]] = sk[0] * t[: cut[0]]
    for k in range(len(pts) - 1):
        a, b = cut[k], cut[k + 1]
        if a >= b:
            continue
        x = t[a:b] - pts[k]
        if glide[k]:
            out[a:b] = T[k] + dt[k] * sk[k] * np.expm1(np.log(ratio[k]) * x / dt[k]) / np.log(ratio[k])
        else:
            out[a:b] = T[k] + sk[k] * x
    out[cut[-1]:] = T[-1] + sk[-1] * (t[cut[-1]:] - pts[-1])
    return out


def _add_warped_drum(out: np.ndarray, drum: Drum, impacts: list[Impact], theta0: float, n: int,
                     sample_rate: int, channel_gains: tuple[float, ...], mallet: felt.Mallet,
                     curve: PitchCurve) -> None:
    """Add a drum whose pitch follows ``curve`` (see above): rendered on the warped clock
    and read back at every output sample."""
    times = np.array([i.time_s for i in impacts], dtype=np.float64)
    order = np.argsort(times, kind="stable")
    tau_i = np.empty_like(times)
    tau_i[order] = warp_clock(curve, drum.frequency_hz, times[order])
    moved = [dataclasses.replace(i, time_s=float(x)) for i, x in zip(impacts, tau_i)]
    tau = warp_clock(curve, drum.frequency_hz, np.arange(n, dtype=np.float64) / sample_rate)
    n_w = int(math.ceil(float(tau[-1]) * sample_rate)) + 2
    y0 = _render_drum(drum, moved, theta0, n_w, sample_rate, mallet)
    tau *= sample_rate
    y = np.interp(tau, np.arange(n_w, dtype=np.float64), y0).astype(np.float32)
    for ch, g in enumerate(channel_gains):
        out[:n, ch] += np.float32(g) * y


def _mix(drums, by_drum: dict[str, list[Impact]], places, n: int, sample_rate: int, report: ProgressFn,
         *, listener: str = "audience", mallet: felt.Mallet = felt.DEFAULT_MALLET, seed: int = 0,
         warps: dict[str, PitchCurve] | None = None) -> np.ndarray:
    """All drums rendered, calibrated and panned: (rows ≥ n, 2) float32, the rows past n
    to be dropped.  The low bands of all drums share one bus at the reduced rate
    (float32, a quarter of the length) and one interpolation into the output; the dense
    layer's low part shares one drive bus per channel and one convolution."""
    D = decimation(sample_rate)
    out = np.zeros((_bus_rows(n, sample_rate), 2), dtype=np.float32)
    n_low = _low_length(n, D)
    # all drums' low bands, panned; channel-major (Fortran order): each channel's adds are contiguous
    bus_low = np.zeros((bank.padded_length(n_low), 2), dtype=np.float32, order="F") if D > 1 else None
    played = [d for d in drums if by_drum[d.id]]
    for k, d in enumerate(played):
        place = places[d.id]
        g = calibration_gain(d, sample_rate)
        gl, gr = pan_gains(place.pan if listener == "player" else -place.pan)
        if warps and d.id in warps:
            _add_warped_drum(out, d, by_drum[d.id], _theta0(place.center), n, sample_rate, (g * gl, g * gr), mallet,
                             warps[d.id])
        else:
            _add_drum(out, bus_low, d, by_drum[d.id], _theta0(place.center), n, sample_rate, (g * gl, g * gr), mallet)
        _add_dense(out, bus_low, by_drum[d.id], (g * gl, g * gr), sample_rate, seed, drums.index(d), mallet)
        report((k + 1) / (len(played) + 1))
    if bus_low is not None and played:
        upsample_add(out, bus_low[:n_low], D)
    return out


def damping_gain(n: int, sample_rate: int, time_s: float, decay_s: float) -> np.ndarray:
    """(n,) float32 gain of a drum damped at ``time_s``: 1 before it, then a fall in dB
    whose slope ramps up over DAMP_ONSET_S (at most a quarter of ``decay_s``) and which
    reaches −DAMP_DB at ``time_s`` + ``decay_s``; 0 once DAMP_FLOOR_DB down."""
    t = np.arange(n) / sample_rate - time_s
    on = min(DAMP_ONSET_S, 0.25 * decay_s)
    k = DAMP_DB / (decay_s - 0.5 * on)  # dB per second after the ramp
    t = np.maximum(t, 0.0)
    db = np.where(t < on, 0.5 * k * t * t / on, k * (t - 0.5 * on))
    g = np.where(db < DAMP_FLOOR_DB, 10.0 ** (-db / 20.0), 0.0)
    return g.astype(np.float32)


def _check_dampings(dampings, drums) -> list[Damping]:
    ids = {d.id for d in drums}
    out = []
    for dmp in dampings:
        if not isinstance(dmp, Damping):
            raise PercscoreError(f"a damping must be a percscore.types.Damping, got {type(dmp).__name__}")
        if dmp.drum not in ids:
            raise PercscoreError(f"damping of unknown drum {dmp.drum!r} (drums: {', '.join(sorted(ids))})")
        if not (math.isfinite(dmp.time_s) and math.isfinite(dmp.decay_s)) or dmp.decay_s <= 0 or dmp.time_s < 0:
            raise PercscoreError(f"damping of {dmp.drum!r}: time must be >= 0 s and decay > 0 s, "
                                 f"got {dmp.time_s!r} s / {dmp.decay_s!r} s")
        out.append(dmp)
    return sorted(out, key=lambda d: (d.drum, d.time_s))


def _check_pitches(pitches, drums) -> dict[str, PitchCurve]:
    ids = {d.id: d for d in drums}
    out: dict[str, PitchCurve] = {}
    for c in pitches:
        if not isinstance(c, PitchCurve):
            raise PercscoreError(f"a pitch curve must be a percscore.types.PitchCurve, got {type(c).__name__}")
        if c.drum not in ids:
            raise PercscoreError(f"pitch curve of unknown drum {c.drum!r} (drums: {', '.join(sorted(ids))})")
        if c.drum in out:
            raise PercscoreError(f"two pitch curves for drum {c.drum!r}")
        if any(abs(f - ids[c.drum].frequency_hz) > 1e-9 * f for f in c.frequencies_hz):
            out[c.drum] = c  # a constant curve at the declared pitch needs no warp
    return out


# ===== mallet kinds
def _with_other_mallets(out, performance, drums, places, n, sample_rate, mallet, mallets, damps, *,
                        listener, seed, warps=None) -> np.ndarray:
    """``out`` (the mix of every impact with ``mallet``) with the impacts of strokes that
    use other mallets rendered with theirs instead: their ``mallet`` rendering is taken
    out and theirs put in (each a linear sum of impacts, damped the same way)."""
    groups: dict[felt.Mallet, list[Impact]] = {}
    for imp in performance.impacts:
        m = mallets.get(imp.stroke) if imp.stroke is not None else None
        if m is not None and m != mallet:
            groups.setdefault(m, []).append(imp)
    if not groups:
        return out
    moved = [i for g in groups.values() for i in g]
    for m, sign in [(mallet, -1.0)] + [(m, 1.0) for m in groups]:
        imps = moved if sign < 0 else groups[m]
        part = _damped_mix(drums, imps, places, n, sample_rate, damps, listener=listener, mallet=m, seed=seed,
                            warps=warps)
        out += np.float32(sign) * part
    return out


def _damped_mix(drums, impacts, places, n, sample_rate, damps, *, listener, mallet, seed, warps=None) -> np.ndarray:
    by_drum: dict[str, list[Impact]] = {d.id: [i for i in impacts if i.drum == d.id] for d in drums}
    mix = functools.partial(_mix, listener=listener, mallet=mallet, seed=seed, warps=warps)
    out = np.zeros((n, 2), dtype=np.float32)
    for dmp in damps:
        before = [i for i in by_drum[dmp.drum] if i.time_s < dmp.time_s]
        if before:
            by_drum[dmp.drum] = [i for i in by_drum[dmp.drum] if i.time_s >= dmp.time_s]
            group = {d.id: (before if d.id == dmp.drum else []) for d in drums}
            part = mix(drums, group, places, n, sample_rate, lambda f: None)[:n]
            out += part * damping_gain(n, sample_rate, dmp.time_s, dmp.decay_s)[:, None]
    out += mix(drums, by_drum, places, n, sample_rate, lambda f: None)[:n]
    return out


def synthesize(performance: Performance, *, sample_rate: int = 48000, room: str = "dry",
               progress: ProgressFn | None = None, listener: str = "audience",
               dampings: tuple[Damping, ...] | list[Damping] = (),
               mallet: felt.Mallet = felt.DEFAULT_MALLET,
               pitches: tuple[PitchCurve, ...] | list[PitchCurve] | None = None,
               mallets: "dict[int, felt.Mallet] | None" = None) -> Audio:
    """Render a Performance's impacts as stereo audio.

    Returns :class:`~percscore.types.Audio` with samples (N, 2) float32, every |sample| ≤
    10^(CEILING_DBFS/20) < 1; N covers the timeline, the last impact's ring-out (−80 dB)
    and the room's tail.  Sample n is at time n / sample_rate, the same clock as
    ``Impact.time_s`` (the listening file's pre-roll is added by ``listen.prepare``).
    Deterministic: the same performance, rate and room (and the timeline's seed, which
    seeds the room and the dense layer's noise) give the same samples.

    ``listener``: "audience" (default; the set seen from the hall: the player's left is
    on the right) or "player" (the performer's own ears).  ``dampings``: drums damped at
    a time (:class:`~percscore.types.Damping`): every stroke on that drum before the time
    falls to −40 dB within ``decay_s``, without a click; strokes after it ring normally.
    ``mallet``: the felt model (``felt.Mallet``); ``mallets``: a felt model per stroke
    index (``Impact.stroke``) for the strokes that use other mallets (stray impacts and
    strokes not listed use ``mallet``).  ``pitches``: each drum's (1,1) frequency over
    time (:class:`~percscore.types.PitchCurve`: retunings, glissandi); every mode of that
    drum follows it; None (default): the timeline's own (``Timeline.pitch_curves``), ()
    for every drum at its declared pitch.

    Raises PercscoreError for an unknown room or listener, an unusable sample rate, a
    damping of an unknown drum or with a time < 0 / decay ≤ 0, or a pitch curve of an
    unknown drum.
    """
    rooms.check_room(room)
    if listener not in LISTENERS:
        raise PercscoreError(f"unknown listener {listener!r}: choose one of {', '.join(LISTENERS)}")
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
    damps = _check_dampings(dampings, drums)
    curves = _check_pitches(tl.pitch_curves() if pitches is None else pitches, drums)

    end_s = tl.duration_s
    for d in drums:
        if by_drum[d.id]:
            last = max(i.time_s + i.contact_ms / 1000.0 for i in by_drum[d.id])
            ring = _ring_out_s(d, sample_rate)
            if d.id in curves:  # a drum tuned lower rings longer on the warped clock
                ring *= d.frequency_hz / min(curves[d.id].frequencies_hz)
            end_s = max(end_s, last + max(ring, dense.ring_s()))
    n = max(1, int(math.ceil(end_s * sample_rate)))
    warps = {d.id: curves[d.id] for d in drums if d.id in curves and by_drum[d.id]}
    # Damped strokes: each run of a drum's strokes before a damping is rendered on its own
    # and faded by that damping's gain; the rest go into the main mix.
    damped: list[tuple[dict[str, list[Impact]], Damping]] = []
    for dmp in damps:
        before = [i for i in by_drum[dmp.drum] if i.time_s < dmp.time_s]
        if before:
            by_drum[dmp.drum] = [i for i in by_drum[dmp.drum] if i.time_s >= dmp.time_s]
            damped.append(({d.id: (before if d.id == dmp.drum else []) for d in drums}, dmp))
    mix = functools.partial(_mix, listener=listener, mallet=mallet, seed=tl.seed, warps=warps)
    # One BLAS thread: the products are small enough that threads gain little, and on a
    # busy machine (parallel renders) spinning BLAS threads cost several times more.
    with _blas_controller().limit(limits=1, user_api="blas"):
        out = mix(drums, by_drum, places, n, sample_rate, report)[:n]  # (N, 2) float32, C order
        for group, dmp in damped:
            part = mix(drums, group, places, n, sample_rate, lambda f: None)[:n]
            part *= damping_gain(n, sample_rate, dmp.time_s, dmp.decay_s)[:, None]
            out += part
    if mallets:
        out = _with_other_mallets(out, performance, drums, places, n, sample_rate, mallet, mallets, damps,
                                  listener=listener, seed=tl.seed, warps=warps)
    if room != "dry":
        out = rooms.apply_room(out, room, sample_rate, seed=tl.seed)
    # End: half-cosine fade over the last FADE_S (the ring is already 80 dB down there).
    m = min(len(out), int(FADE_S * sample_rate))
    if m > 1:
        out[-m:] *= (0.5 + 0.5 * np.cos(np.linspace(0.0, math.pi, m)))[:, None]
    ceiling = 10 ** (CEILING_DBFS / 20.0)
    peak = max(float(out.max()), -float(out.min())) if out.size else 0.0
    if peak > ceiling:
        # Rounding is monotonic, so the scaled peak is the largest scaled sample: step the
        # float32 factor down until it, too, lies within the ceiling.
        scale = np.float32(ceiling / peak)
        while np.float32(peak) * scale > ceiling:
            scale = np.nextafter(scale, np.float32(0))
        out *= scale
    report(1.0)
    return Audio(samples=out, sample_rate=sample_rate)
