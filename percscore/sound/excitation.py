"""Mallet force pulses: the contact as an audio-rate excitation.

A stroke on the head with an arrival speed gets the felt model's pulse (``felt``; see
``uses_felt``), and so does the felt landing on a hoop or on the kettle's lip (the felt is
the soft body there too: ``Impact.part``).  The shaft's hits on the hoop or the bowl (wood
on metal) and impacts without a speed use the simulated contact's force series, as
follows.

The physics samples each contact's normal force at its own rate.  At 10 kHz (the
simulator's contact rate) a 5 ms contact has ~50 samples: that series *is* the
excitation, interpolated to the audio rate with a monotone cubic (PCHIP), so its real
shape — the felt's asymmetric rise and fall, a bounce inside the contact — reaches the
modes.  (An idealised symmetric pulse would have exact spectral zeros; one landing on a
partial silences it.)

A coarse series (a few samples per contact, e.g. a 2 kHz sim) would put kinks — spurious
high frequencies — into a 48 kHz excitation, so it is replaced by a fitted Hertz-like pulse

    F(t) = A · sin(π t / τ)^β,   0 ≤ t ≤ τ

which keeps what the ear hears of the contact: its duration τ (the bandwidth: the
spectrum of such a pulse falls off above ≈ 1/τ, so a shorter, harder stroke is brighter),
its impulse ∫F dt (the loudness of the low modes) and, through β, how peaked it is
(β from impulse / (peak · τ), since ∫₀¹ sin^β(πu) du = Γ((β+1)/2) / (√π Γ(β/2 + 1))).
A Hertzian contact F = K x^p (p ≈ 2.3–3.6 for felt, Russell & Rossing 1998) produces
pulses of this family.

``hertz_pulse`` integrates that contact law for a mallet of given speed, for tests and
examples that need physically shaped force series without running the simulator.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.special import gamma

from percscore.sound import felt
from percscore.types import Impact

# Felt-mallet contact law F = K x^p (DESIGN.md §3; Russell & Rossing 1998: p ≈ 2.3–3.6).
HERTZ_EXPONENT = 2.5
# Effective mallet mass at the head (kg): a 50–70 g mallet (DESIGN.md §3) pivoting in the
# hand presents about half its mass at the felt.
MALLET_EFFECTIVE_MASS_KG = 0.03
# Reference: a 3 m/s mezzo-forte stroke lasts 4 ms (contact lasts 3–6 ms, DESIGN.md §3).
REFERENCE_SPEED_MPS = 3.0
REFERENCE_CONTACT_S = 0.004

BETA_MIN, BETA_MAX = 1.0, 6.0
# A series with at least this many samples in contact is used as it is (interpolated):
# the physics at 10 kHz gives ~50 for a 5 ms contact; a 2 kHz series of a 4 ms contact
# (8 samples) is replaced by the fitted pulse.
MIN_SERIES_SAMPLES = 16
# Rise-time bound of a felt contact (s), applied to resolved series (see pulse_samples).
FELT_SMOOTHING_S = 0.0005
# Fallbacks when an impact carries no usable contact data.
DEFAULT_CONTACT_S = 0.004
MIN_CONTACT_S = 0.0005
MAX_CONTACT_S = 0.03


def sine_power_area(beta: float) -> float:
    """∫₀¹ sin(πu)^β du."""
    return float(gamma((beta + 1) / 2) / (math.sqrt(math.pi) * gamma(beta / 2 + 1)))


@functools.lru_cache(maxsize=1)
def _fill_table() -> tuple[np.ndarray, np.ndarray]:
    betas = np.linspace(BETA_MIN, BETA_MAX, 2001)
    fills = np.array([sine_power_area(b) for b in betas])
    return fills[::-1].copy(), betas[::-1].copy()  # fill increasing


def beta_from_fill(fill: float) -> float:
    """Invert ``sine_power_area``: the β whose pulse fills ``fill`` = impulse / (peak τ),
    clipped to [BETA_MIN, BETA_MAX] (interpolated in a 2001-point table)."""
    fills, betas = _fill_table()
    return float(np.interp(fill, fills, betas))


def contact_parameters(impact: Impact) -> tuple[float, float, float]:
    """(τ s, impulse N·s, β) of an impact's contact.

    Uses the impact's own summary (``contact_ms``, ``impulse_ns``, ``peak_force_n``); where
    one is missing or zero it is measured from the force series ``force_n``.
    """
    rate = impact.force_rate_hz
    f = np.asarray(impact.force_n, dtype=np.float64)
    has_series = rate > 0 and f.size > 0 and float(f.max()) > 0
    tau = impact.contact_ms / 1000.0 if impact.contact_ms and math.isfinite(impact.contact_ms) else 0.0
    if tau <= 0 and has_series:
        tau = np.count_nonzero(f > 0) / rate
    tau = float(np.clip(tau or DEFAULT_CONTACT_S, MIN_CONTACT_S, MAX_CONTACT_S))
    impulse = impact.impulse_ns if impact.impulse_ns and math.isfinite(impact.impulse_ns) else 0.0
    if impulse <= 0 and has_series:
        impulse = float(np.clip(f, 0, None).sum() / rate)
    peak = impact.peak_force_n if impact.peak_force_n and math.isfinite(impact.peak_force_n) else 0.0
    if peak <= 0 and has_series:
        peak = float(f.max())
    if impulse <= 0 and peak > 0:
        impulse = peak * tau * sine_power_area(1.5)
    if impulse <= 0:
        return tau, 0.0, 1.5
    beta = beta_from_fill(impulse / (peak * tau)) if peak > 0 else 1.5
    return tau, float(impulse), beta


def series_is_resolved(impact: Impact) -> bool:
    """Whether the force series samples the contact finely enough to be used as it is
    (at least MIN_SERIES_SAMPLES samples in contact)."""
    f = np.asarray(impact.force_n)
    return impact.force_rate_hz > 0 and int(np.count_nonzero(f > 0)) >= MIN_SERIES_SAMPLES


def _pchip_edges(h0: np.ndarray, h1: np.ndarray, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """End-point derivatives: the one-sided three-point estimate, kept shape-preserving
    (Moler, *Numerical Computing with MATLAB*, §3.6, pchiptx.m)."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    overshoot = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    return np.where(np.sign(d) != np.sign(m0), 0.0, np.where(overshoot, 3.0 * m0, d))


def pchip(x: np.ndarray, y: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Monotone piecewise-cubic Hermite interpolation (PCHIP, Fritsch–Carlson derivatives:
    weighted harmonic mean of the neighbouring slopes, zero at a local extremum) of the
    knots (x (K,) increasing, K ≥ 2, y (K,)) at xi (M,) inside [x[0], x[-1]] → (M,).

    The same operations, in the same order, as ``scipy.interpolate.PchipInterpolator``
    evaluated through its piecewise polynomial (tests compare the two bit for bit); written
    out because building scipy's object costs ~1 ms per call — more than rendering a
    stroke — and a render interpolates one series per impact and band.
    """
    return _pchip_many([x], [y], [xi])[0]


def _pchip_many(xs: list[np.ndarray], ys: list[np.ndarray], xis: list[np.ndarray]) -> list[np.ndarray]:
    """``pchip`` of several series at once: the slopes, derivatives and cubics of all of
    them in one pass over their concatenation (element by element the same operations as
    one series alone), the end points of each series by the edge rule."""
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    sizes = np.array([len(v) for v in xs])
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])  # index of each series' first knot
    last = first + sizes - 1
    h = x[1:] - x[:-1]  # across two series these are meaningless, and never used
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (y[1:] - y[:-1]) / h
        sm = np.sign(m)
        flat = (sm[1:] != sm[:-1]) | (m[1:] == 0) | (m[:-1] == 0)  # extremum or flat: d = 0
        w1 = 2 * h[1:] + h[:-1]
        w2 = h[1:] + 2 * h[:-1]
        inner = 1.0 / ((w1 / m[:-1] + w2 / m[1:]) / (w1 + w2))  # the weighted harmonic mean
    d = np.empty_like(y)
    d[1:-1] = np.where(flat, 0.0, inner)
    two = sizes == 2  # a two-knot series is a straight line
    if two.any():
        d[first[two]] = m[first[two]]
        d[last[two]] = m[first[two]]
    many = ~two
    if many.any():
        f, l = first[many], last[many]
        d[f] = _pchip_edges(h[f], h[f + 1], m[f], m[f + 1])
        d[l] = _pchip_edges(h[l - 1], h[l - 2], m[l - 1], m[l - 2])
    # Coefficients of each interval's cubic in s = xi − x[k], highest power first.
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (d[:-1] + d[1:] - 2 * m) / h
        c0 = t / h
        c1 = (m - d[:-1]) / h - t
    # Interval of each point within its own series (x[k] ≤ xi < x[k+1], the last closed).
    k = np.concatenate([f0 + np.minimum(np.maximum(np.searchsorted(xv, xiv, side="right") - 1, 0), len(xv) - 2)
                        for f0, xv, xiv in zip(first.tolist(), xs, xis)])
    s = np.concatenate(xis) - x[k]
    ss = s * s
    v = ((y[k] + d[k] * s) + c1[k] * ss) + c0[k] * (ss * s)
    return np.split(v, np.cumsum([len(xiv) for xiv in xis])[:-1])


@functools.lru_cache(maxsize=16)
def _felt_kernel(sample_rate: float) -> np.ndarray:
    """The onset-smoothing kernel of ``pulse_samples`` at ``sample_rate``: a Hann window
    of FELT_SMOOTHING_S (at least one sample), summing to 1."""
    w = np.hanning(max(3, int(round(FELT_SMOOTHING_S * sample_rate)) + 2))[1:-1]
    return w / w.sum()


def pulse_samples(impact: Impact, sample_rate: float) -> tuple[int, np.ndarray]:
    """The impact's force pulse at ``sample_rate``: (first sample index, values in N).

    A membrane stroke with an arrival speed: the felt model's pulse (``uses_felt``).
    Otherwise (the shaft's hoop and bowl hits, no speed) the simulated series:
    A finely sampled series (``series_is_resolved``) is interpolated with a monotone
    cubic (PCHIP: C1, never overshoots, so never negative) from a zero at the onset
    through each sample (taken at the middle of its interval) to a zero half a sample
    after the last one — the contact's own shape, asymmetry and any bounce inside it
    kept, its switch-on smoothed over FELT_SMOOTHING_S.  A coarse series is replaced by the fitted pulse A sin(π t/τ)^β.  Either way,
    sample n holds F(n / rate − t0), so the pulse keeps its sub-sample onset t0 =
    ``impact.time_s``, and the samples sum to impulse · rate.
    """
    return pulse_samples_many([impact], sample_rate)[0]


def uses_felt(impact: Impact) -> bool:
    """Whether the impact's force comes from the felt model (``felt``): a contact with a
    usable arrival speed that is a stroke on the head or the felt's on a hoop or the
    bowl (``Impact.part``: the felt, not the metal, sets how long a felt's contact lasts).
    The shaft's hits on the hoop or the bowl (wood on metal: the simulator's 1–2 ms
    contact) and impacts without a speed keep the simulated force series."""
    v = impact.normal_velocity_mps
    return (impact.surface == "membrane" or impact.part == "felt") and math.isfinite(v) and v > 0


def felt_contact(impact: Impact, mallet: felt.Mallet = felt.DEFAULT_MALLET) -> felt.Contact | None:
    """The felt contact of an impact the felt model drives (``uses_felt``), else None."""
    return felt.contact(impact.normal_velocity_mps, mallet) if uses_felt(impact) else None


def pulse_samples_many(impacts: list[Impact], sample_rate: float,
                       mallet: felt.Mallet = felt.DEFAULT_MALLET) -> list[tuple[int, np.ndarray]]:
    """``pulse_samples`` of every impact, the same values; the interpolation of all the
    resolved series runs as one pass (a render has a few hundred impacts, and the numpy
    calls of one small series cost more than their arithmetic).  Membrane strokes with an
    arrival speed get the felt model's pulse (``felt.pulse_samples``) instead."""
    out: list[tuple[int, np.ndarray] | None] = [None] * len(impacts)
    pending = []  # resolved series: (index, first, t0, force, knots_t, knots_f, xi)
    for idx, impact in enumerate(impacts):
        t0 = impact.time_s * sample_rate
        first = int(math.ceil(t0))
        if uses_felt(impact):
            first, f, _ = felt.pulse_samples(impact.time_s, impact.normal_velocity_mps, sample_rate, mallet)
            out[idx] = (first, f)
        elif series_is_resolved(impact):
            f = np.maximum(np.asarray(impact.force_n, dtype=np.float64), 0.0)
            step = sample_rate / impact.force_rate_hz  # audio samples per series sample
            knots_t = np.concatenate([[0.0], (np.arange(len(f)) + 0.5) * step, [(len(f) + 0.5) * step]])
            knots_f = np.concatenate([[0.0], f, [0.0]])
            n = np.arange(first, int(math.floor(t0 + knots_t[-1])) + 1, dtype=np.float64)
            # (np.maximum / np.minimum rather than np.clip: the same values, without np.clip's
            # per-call overhead)
            pending.append((idx, first, f, knots_t, knots_f, np.minimum(np.maximum(n - t0, 0.0), knots_t[-1])))
        else:
            tau, impulse, beta = contact_parameters(impact)
            n = np.arange(first, int(math.floor(t0 + tau * sample_rate)) + 1, dtype=np.float64)
            u = np.clip((n - t0) / (tau * sample_rate), 0.0, 1.0)
            out[idx] = _scaled(first, np.sin(np.pi * u) ** beta, impulse, sample_rate)
    if pending:
        shapes = _pchip_many([p[3] for p in pending], [p[4] for p in pending], [p[5] for p in pending])
        w = _felt_kernel(float(sample_rate))
        for (idx, first, f, _, _, _), shape in zip(pending, shapes):
            impact = impacts[idx]
            # The simulated contact switches on within one physics step (its first sample
            # already carries a good part of the peak), faster than felt can compress: smooth
            # with a causal Hann kernel of FELT_SMOOTHING_S, which bounds the onset's rise time.
            shape = np.convolve(np.maximum(shape, 0.0), w)
            impulse = impact.impulse_ns if impact.impulse_ns and math.isfinite(impact.impulse_ns) and impact.impulse_ns > 0 \
                else float(f.sum() / impact.force_rate_hz)
            out[idx] = _scaled(first, shape, impulse, sample_rate)
    return out  # type: ignore[return-value]


def _scaled(first: int, shape: np.ndarray, impulse: float, sample_rate: float) -> tuple[int, np.ndarray]:
    """(first, shape scaled so that its samples sum to impulse · rate); zeros for none."""
    s = shape.sum()
    if impulse <= 0 or s <= 0:
        return first, np.zeros(max(1, len(shape)))
    return first, shape * (impulse * sample_rate / s)


def hertz_stiffness(*, exponent: float = HERTZ_EXPONENT, mass_kg: float = MALLET_EFFECTIVE_MASS_KG,
                    ref_speed: float = REFERENCE_SPEED_MPS, ref_contact_s: float = REFERENCE_CONTACT_S) -> float:
    """K (N/m^p) giving a contact of ``ref_contact_s`` at ``ref_speed``.

    Energy: ½ m v² = K x_max^(p+1) / (p+1); time: τ = 2 (x_max / v) ∫₀¹ du / sqrt(1 − u^(p+1))
    = 2 (x_max / v) √π Γ(1 + 1/(p+1)) / Γ(1/2 + 1/(p+1)).
    """
    p = exponent
    integral = math.sqrt(math.pi) * gamma(1 + 1 / (p + 1)) / gamma(0.5 + 1 / (p + 1))
    x_max = ref_contact_s * ref_speed / (2 * integral)
    return (p + 1) * mass_kg * ref_speed ** 2 / (2 * x_max ** (p + 1))


def hertz_pulse(speed_mps: float, *, rate_hz: float = 2000.0, exponent: float = HERTZ_EXPONENT,
                mass_kg: float = MALLET_EFFECTIVE_MASS_KG, stiffness: float | None = None) -> np.ndarray:
    """Force series (N) of a mallet hitting a rigid-backed felt contact F = K x^p at
    ``speed_mps``, sampled at ``rate_hz``: sample j at (j + ½) / rate_hz after the onset.

    Integrated with RK4 at 1 µs; a faster stroke gives a larger, shorter pulse
    (τ ∝ v^(−(p−1)/(p+1)), F_peak ∝ v^(2p/(p+1))).
    """
    k = hertz_stiffness(exponent=exponent, mass_kg=mass_kg) if stiffness is None else stiffness
    return _hertz_pulse(float(speed_mps), float(rate_hz), float(exponent), float(mass_kg), float(k)).copy()


@functools.lru_cache(maxsize=256)
def _hertz_pulse(speed_mps: float, rate_hz: float, exponent: float, mass_kg: float, k: float) -> np.ndarray:
    dt = 1e-6

    def acc(x: float) -> float:
        return -k * max(x, 0.0) ** exponent / mass_kg

    x, v, t = 0.0, float(speed_mps), 0.0
    ts, fs = [0.0], [0.0]
    while True:
        k1x, k1v = v, acc(x)
        k2x, k2v = v + 0.5 * dt * k1v, acc(x + 0.5 * dt * k1x)
        k3x, k3v = v + 0.5 * dt * k2v, acc(x + 0.5 * dt * k2x)
        k4x, k4v = v + dt * k3v, acc(x + dt * k3x)
        x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        t += dt
        ts.append(t)
        fs.append(k * max(x, 0.0) ** exponent)
        if x <= 0.0 or t > 0.05:
            break
    ts_a, fs_a = np.array(ts), np.array(fs)
    # Sample j at (j + ½)/rate: like the simulator's series, whose first sample is the
    # first step in contact, on average half a step after the onset.
    grid = np.arange(0.5 / rate_hz, ts_a[-1], 1.0 / rate_hz)
    return np.interp(grid, ts_a, fs_a)


def hertz_impact(*, drum: str, time_s: float, speed_mps: float, r_over_R: float = 2 / 3, theta_rad: float = -math.pi / 2,
                 surface: str = "membrane", hand: str = "R", rate_hz: float = 2000.0, stroke: int | None = None,
                 location: str | None = None) -> Impact:
    """An :class:`Impact` whose force series is a Hertz pulse (see ``hertz_pulse``), with
    its summary fields (peak, impulse, contact duration) computed from the exact contact."""
    f = hertz_pulse(speed_mps, rate_hz=rate_hz)
    fine = hertz_pulse(speed_mps, rate_hz=1e6)
    contact_ms = 1000.0 * len(fine) / 1e6
    return Impact(
        stroke=stroke, hand=hand, drum=drum, surface=surface, time_s=float(time_s), score_time_s=float(time_s),
        location=location, r_over_R=float(r_over_R), theta_rad=float(theta_rad),
        normal_velocity_mps=float(speed_mps), peak_force_n=float(fine.max()), impulse_ns=float(fine.sum() / 1e6),
        contact_ms=contact_ms, force_n=f, force_rate_hz=rate_hz,
    )
