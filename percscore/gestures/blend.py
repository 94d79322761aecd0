"""Continuous mallet-tip paths: warped, placed units and holds joined by C1 crossfades.

A hand's path is a sequence of *sources* (a placed unit or a held rest point), each valid
on a time interval, and a crossfade window between each consecutive pair.  Outside the
windows exactly one source is active; inside a window the tip is

    x(t) = (1 - s) a(t) + s b(t),      x'(t) = (1 - s) a'(t) + s b'(t) + s' (b(t) - a(t))

with the smoothstep s = 3u² - 2u³ (s' = 0 at both ends), so position and velocity are
continuous wherever both sources are C1 — which a cubic-spline unit under a C1 time warp
is.  Velocities are analytic derivatives, never finite differences.

Time warp of a unit (``Warp``): with d = t - t_impact, the unit's own time tau runs at a
rate r0 within ±u of the impact (r0 = 1: the beat-centered profile as captured; r0 > 1:
the whole stroke compressed uniformly, when the hand has less time than the unit lasts);
beyond, the rate dtau/dt changes smoothly (a smoothstep ramp over L seconds) from r0 to a
constant q on each side (q > 1: the unit runs faster than captured, q < 1: slower).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.interpolate import CubicSpline


def smoothstep(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(s, ds/du) of the cubic smoothstep, u clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


@dataclass(frozen=True)
class Side:
    """One side of the warp: half-width u (s) run at the impact's rate r0, ramp L (s), far
    rate q (tau per t).

    r0 = 1 keeps the beat-centered profile as captured; r0 > 1 compresses the unit uniformly
    near the impact (both sides of an impact share it, so the warp stays C1 there).
    """

    u: float
    L: float
    q: float
    r0: float = 1.0

    def tau(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tau, dtau/dd) for d >= 0."""
        u, L, q, r0 = self.u, self.L, self.q, self.r0
        tau = r0 * np.array(d, dtype=float)
        rate = np.full_like(tau, r0)
        if L > 0:
            m = (d > u) & (d <= u + L)
            s = (d[m] - u) / L
            # integral of r0 + (q - r0) * smoothstep over the ramp
            tau[m] = r0 * d[m] + (q - r0) * L * (s**3 - 0.5 * s**4)
            rate[m] = r0 + (q - r0) * s * s * (3.0 - 2.0 * s)
        m = d > u + L
        tau[m] = r0 * u + L * (r0 + q) / 2.0 + q * (d[m] - u - L)
        rate[m] = q
        return tau, rate

    def reach(self, d: float) -> float:
        """tau at d (scalar, d >= 0)."""
        u, L, q, r0 = self.u, self.L, self.q, self.r0
        if d <= u:
            return r0 * d
        if d <= u + L:
            s = (d - u) / L
            return r0 * d + (q - r0) * L * (s**3 - 0.5 * s**4)
        return r0 * u + L * (r0 + q) / 2.0 + q * (d - u - L)

    def span(self, natural: float) -> float:
        """Score time d >= 0 at which the side has run ``natural`` seconds of unit (the
        inverse of ``reach``; it is strictly increasing)."""
        lo, hi = 0.0, 1.0
        while self.reach(hi) < natural:
            hi *= 2.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.reach(mid) < natural:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    @staticmethod
    def solve(u: float, span: float, natural: float, ramp: float, r0: float = 1.0) -> "Side":
        """The side mapping ``span`` seconds of score time onto ``natural`` seconds of unit."""
        L = max(0.0, min(ramp, 0.5 * (span - u)))
        den = span - u - 0.5 * L
        q = (natural - r0 * u - 0.5 * r0 * L) / den if den > 1e-9 else r0
        return Side(u=u, L=L, q=q, r0=r0)

    def with_rate(self, q: float) -> "Side":
        return Side(u=self.u, L=self.L, q=q, r0=self.r0)


@dataclass(frozen=True)
class Warp:
    pre: Side
    post: Side

    def tau(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.asarray(d, dtype=float)
        tau = np.empty_like(d)
        rate = np.empty_like(d)
        pos = d >= 0
        tau[pos], rate[pos] = self.post.tau(d[pos])
        tn, rn = self.pre.tau(-d[~pos])
        tau[~pos], rate[~pos] = -tn, rn
        return tau, rate

    def inverse(self, tau: float) -> float:
        """d such that tau(d) = tau (scalar; tau is strictly increasing in d)."""
        side, sign = (self.post, 1.0) if tau >= 0 else (self.pre, -1.0)
        return sign * side.span(abs(tau))


class Source(Protocol):
    """Something that gives a tip position and velocity over [t_lo, t_hi]."""

    t_lo: float
    t_hi: float

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class HoldSource:
    """A held rest point; with a ``ramp``, carried along by that move of the hand's
    placement (``point`` is where it is before the move), as the units beside it are."""

    point: np.ndarray
    t_lo: float = -np.inf
    t_hi: float = np.inf
    ramp: "Ramp | None" = None

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = len(t)
        if self.ramp is None or self.ramp.still:
            return np.tile(self.point, (n, 1)), np.zeros((n, 3))
        p, v = self.ramp.evaluate(np.asarray(t, dtype=float))
        return self.point + (p - self.ramp.start), v


@dataclass(frozen=True)
class Ramp:
    """The strike point the unit is placed on, moving from ``start`` to ``end`` between t0 and
    t1 (a smoothstep), so a change of drum happens during the preparatory arc."""

    start: np.ndarray
    end: np.ndarray
    t0: float
    t1: float

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.t1 <= self.t0 or np.allclose(self.start, self.end):
            return np.tile(self.end, (len(t), 1)), np.zeros((len(t), 3))
        s, ds = smoothstep((t - self.t0) / (self.t1 - self.t0))
        delta = self.end - self.start
        return self.start + s[:, None] * delta, (ds / (self.t1 - self.t0))[:, None] * delta

    @property
    def still(self) -> bool:
        return self.t1 <= self.t0 or np.allclose(self.start, self.end)

    @property
    def peak_speed(self) -> float:
        if self.t1 <= self.t0:
            return 0.0 if np.allclose(self.start, self.end) else np.inf
        return 1.5 * float(np.linalg.norm(self.end - self.start)) / (self.t1 - self.t0)


@dataclass(frozen=True)
class Placement:
    """Where a unit is placed over time: the hand's move onto its strike point
    (``incoming``) until ``split`` (its impact), then the move on to the next one
    (``outgoing``).  The neighbouring units and holds share these Ramp objects, so inside
    a crossfade every source has the same placement and the hand's carry is the ramp's."""

    incoming: Ramp
    outgoing: Ramp
    split: float

    @property
    def t0(self) -> float:
        return self.incoming.t0

    @property
    def t1(self) -> float:
        return self.incoming.t1

    @property
    def peak_speed(self) -> float:
        return self.incoming.peak_speed

    def breakpoints(self) -> list[float]:
        return [x for r in (self.incoming, self.outgoing) if not r.still for x in (r.t0, r.t1)]

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.outgoing.still:
            return self.incoming.evaluate(t)
        if self.incoming.still:
            return self.outgoing.evaluate(t)
        p, v = self.incoming.evaluate(t)
        late = t >= self.split
        if late.any():
            p[late], v[late] = self.outgoing.evaluate(t[late])
        return p, v


@dataclass(frozen=True)
class UnitSource:
    """A library unit, time-warped around ``t_impact``, rotated, scaled and placed.

    ``spline`` maps unit time tau (s, 0 at the impact) to the tip displacement (3,) m from
    the unit's impact point in the unit frame; the tip is
    ``ramp(t) + scale * R @ spline(tau(t - t_impact))``.
    """

    spline: CubicSpline = field(repr=False)
    tau_range: tuple[float, float]
    rotation: np.ndarray
    scale: float
    ramp: "Ramp | Placement"
    t_impact: float
    warp: Warp
    t_lo: float
    t_hi: float
    height_cap: "HeightCap | None" = None

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau, rate = self.warp.tau(np.asarray(t, dtype=float) - self.t_impact)
        tau = np.clip(tau, *self.tau_range)
        p = self.spline(tau)
        v = self.spline(tau, 1) * rate[:, None]
        M = self.scale * self.rotation
        base, vbase = self.ramp.evaluate(np.asarray(t, dtype=float))
        d, dv = p @ M.T, v @ M.T
        if self.height_cap is not None:
            d, dv = self.height_cap.apply(d, dv)
        return base + d, vbase + dv


@dataclass(frozen=True)
class HeightCap:
    """A bound on a placed unit's height above its impact point: below ``knee`` (m) the
    displacement is as scaled; above it the height h is mapped to
    ``knee + (ceiling - knee) tanh((h - knee) / (ceiling - knee))``, which never reaches
    ``ceiling`` and is C2 at the knee, and the horizontal displacement shrinks by the same
    ratio.  Near the impact (h -> 0) nothing changes, so the arrival velocity is the
    scaled unit's."""

    knee: float
    ceiling: float

    def apply(self, d: np.ndarray, dv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h, hv = d[:, 2], dv[:, 2]
        over = h > self.knee
        if not over.any():
            return d, dv
        w = self.ceiling - self.knee
        th = np.tanh((h[over] - self.knee) / w)
        hc = self.knee + w * th
        g = hc / h[over]                                   # the ratio the displacement keeps
        dg = ((1.0 - th**2) * h[over] - hc) / h[over]**2   # d g / d h
        d, dv = d.copy(), dv.copy()
        dv[over] = dv[over] * g[:, None] + d[over] * (dg * hv[over])[:, None]
        d[over] = d[over] * g[:, None]
        return d, dv


@dataclass(frozen=True)
class Window:
    """Crossfade from source i-1 to source i over [t0, t1]."""

    t0: float
    t1: float


@dataclass(frozen=True)
class HandPath:
    """One hand's continuous tip path: ``sources[i]`` alone between windows[i-1] and windows[i]."""

    hand: str
    sources: tuple[Source, ...]
    windows: tuple[Window, ...]  # len(sources) - 1

    def __post_init__(self) -> None:
        if len(self.windows) != len(self.sources) - 1:
            raise ValueError("a path needs one window between each pair of sources")
        for a, b in zip(self.windows[:-1], self.windows[1:]):
            if b.t0 < a.t1 - 1e-12:
                raise ValueError("crossfade windows overlap")

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(pos (n, 3) m, vel (n, 3) m/s) at times ``t`` (n,) s, any instants."""
        t = np.asarray(t, dtype=float)
        pos = np.zeros((len(t), 3))
        vel = np.zeros((len(t), 3))
        ordered = bool(np.all(np.diff(t) >= 0))
        last = len(self.sources) - 1
        for i, src in enumerate(self.sources):
            lo = self.windows[i - 1].t0 if i > 0 else -np.inf
            hi = self.windows[i].t1 if i < last else np.inf
            # each source is evaluated only where its weight can be non-zero
            if ordered:
                a, b = np.searchsorted(t, lo, side="left"), np.searchsorted(t, hi, side="right")
                idx = slice(a, b)
                if b <= a:
                    continue
            else:
                idx = np.flatnonzero((t >= lo) & (t <= hi))
                if not len(idx):
                    continue
            ts = t[idx]
            w = np.ones(len(ts))
            dw = np.zeros(len(ts))
            if i > 0:
                win = self.windows[i - 1]
                s, ds = smoothstep((ts - win.t0) / (win.t1 - win.t0))
                w, dw = s, ds / (win.t1 - win.t0)
            if i < last:
                win = self.windows[i]
                s, ds = smoothstep((ts - win.t0) / (win.t1 - win.t0))
                # product rule for w = rise * (1 - fall)
                dw = dw * (1.0 - s) - w * ds / (win.t1 - win.t0)
                w = w * (1.0 - s)
            p, v = src.evaluate(ts)
            pos[idx] += w[:, None] * p
            vel[idx] += w[:, None] * v + dw[:, None] * p
        return pos, vel

    def junctions(self) -> list[float]:
        """Every instant where the path's construction changes (window edges, warp and ramp
        breakpoints): where C1 continuity must be checked."""
        out: list[float] = []
        for w in self.windows:
            out += [w.t0, w.t1]
        for s in self.sources:
            if isinstance(s, UnitSource):
                for side, sign in ((s.warp.pre, -1.0), (s.warp.post, 1.0)):
                    out += [s.t_impact + sign * side.u, s.t_impact + sign * (side.u + side.L)]
                if isinstance(s.ramp, Placement):
                    out += s.ramp.breakpoints()
                elif s.ramp.t1 > s.ramp.t0:
                    out += [s.ramp.t0, s.ramp.t1]
            elif isinstance(s, HoldSource) and s.ramp is not None and not s.ramp.still:
                out += [s.ramp.t0, s.ramp.t1]
        return sorted(set(out))
