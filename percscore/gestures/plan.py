"""From a Timeline to a GesturePlan and a C1 TipTrajectory (thesis §6.1).

For each hand, in time order:

1. **Pick** a unit per stroke from the library (grip × mode × location × hand; a unit of
   the other hand is mirrored, another location of the same mode is used if the library
   lacks this one).  The choice is seeded by ``timeline.seed`` and never repeats the
   previous instance when there is another one.
2. **Beat-center** it: its span runs from the articulation point before its impact to the
   one after — midway between this hand's consecutive impacts, or a hold where the hand
   rests (a gap the unit could fill only by slowing down more than ``MAX_STRETCH``).
3. **Warp** it to those half-gaps (``blend.Side``).  Where the hand has less time than
   the unit lasts, the whole stroke is compressed uniformly by the rate r0 its shorter
   side needs (``compression_rates``), its impact neighbourhood included, so its shape on
   normalised time is kept; beyond that only uneven gaps warp one side further (up to
   ``MAX_SPEEDUP``, then only the part of that side nearest the impact is used).  Slower
   than captured, only the far part of a side is stretched (up to ``MAX_STRETCH``) and the
   ±60 ms around the impact are kept as captured.
4. **Place** it: rotate its forward axis onto the line from the performer to the strike
   point, scale its excursion so that it arrives at the marking's speed
   (``dynamics.planned_arrival_speed``: scale = speed / (unit's approach speed x r0), so a
   compressed stroke is lower but arrives as fast), and translate its impact onto the strike
   point ``instrument.strike_point(place, location, hand)``.  A stroke scaled taller than
   the tallest of its grip in the library bends towards ``HEIGHT_CEILING_FACTOR`` times
   that height, its arrival unchanged (``height_caps``, ``blend.HeightCap``).  A change of strike point
   (drum or spot) moves the hand's placement smoothly over its whole free time, from one
   impact to the next (``playability.move_window``), the same for every piece of the path
   in that gap, as players carry the mallet through the rebound and the preparation.
   Before planning, ``playability.assess`` (the rule ``percscore check`` and the compiler
   apply too) refuses a move or a repeat one hand cannot make: a PercscoreError pointing at
   the stroke.
5. **Join** consecutive pieces with C1 crossfades (``blend.HandPath``).
6. **Clear** the hoops and the heads: between two impacts of a hand, wherever the felt
   would pass within ``clearance.HOOP_CLEARANCE_M`` of a hoop (or below it outside every
   head) or within ``clearance.MEMBRANE_CLEARANCE_M`` of the head under it, that stretch is
   lifted by the largest shortfall, ramping to zero at both impacts (``clearance.lift_clear``).

Impacts land on the 250 Hz grid: each stroke's time is rounded to the nearest sample (the
rounding, at most 2 ms, shows as ``Unit.t_impact`` versus ``Stroke.time_s``); at that
sample the target is exactly on the strike point, at head height, moving down (the
"virtual penetration" of ``constants.VIRTUAL_BEFORE_S``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from percscore.errors import Diagnostic, PercscoreError
from percscore.gestures import constants as C
from percscore.gestures import dynamics as dyn
from percscore.gestures import clearance, muffle, playability
from percscore.gestures.blend import HandPath, HeightCap, HoldSource, Placement, Ramp, Side, UnitSource, Warp, Window
from percscore.gestures.library import GestureLibrary, GestureUnit, bundled
from percscore.instrument import DrumPlacement, place_drums, strike_point
from percscore.types import HANDS, LOCATIONS, GesturePlan, Stroke, Timeline, TipTrajectory, Unit

MIN_BLEND_HALF_S = 0.02
# Below this approach speed (m/s) a unit has no measurable arrival (an imported take that
# stops on the head): it is scaled by the marking's factor alone.
MIN_UNIT_SPEED_MPS = 0.05
# The rest pose is held before a hand's first stroke only if its crossfade into the first
# preparation can take at least this half-width (s); else the hand starts inside the
# preparation, as when there is no time at all.  At 22 ms (a generated score whose first
# preparation began 22 ms after the start) the crossfade dropped the tip 11 cm in 40 ms,
# and the simulated arm, starting at rest, threw the felt 17 mm into the head (an
# instability).  The bundled examples' lead-ins are >= 98 ms, unchanged by it.
MIN_LEAD_IN_HALF_S = 0.06


@dataclass(frozen=True)
class PlannedUnit:
    """The planner's record of one stroke (more than ``types.Unit``, for tests and tools).

    stretch_pre/post: time-stretch factor of the far part of each side (1 = as captured,
    2 = twice as slow, 0.5 = twice as fast; at least 1 / (MAX_SPEEDUP * compression));
    compression: the uniform rate r0 of the whole
    stroke at the impact (1 = as captured); truncated_*: only the part of the unit nearest
    the impact is used on that side; hold_before/after: the hand rests there;
    arrival_speed_mps: the target's downward speed at the impact; asked_speed_mps: what the
    marking asks (``dynamics.arrival_speed``; more than arrival_speed_mps where the hand's
    free time does not allow it).
    """

    stroke: int
    hand: str
    unit_id: str
    mirrored: bool
    t_score: float
    t_impact: float
    t_start: float
    t_end: float
    target: tuple[float, float, float]
    scale: float
    stretch_pre: float
    stretch_post: float
    truncated_pre: bool
    truncated_post: bool
    hold_before: bool
    hold_after: bool
    move_speed_mps: float
    compression: float = 1.0
    arrival_speed_mps: float = 0.0
    asked_speed_mps: float = 0.0


@dataclass(frozen=True)
class PlanResult:
    plan: GesturePlan
    trajectory: TipTrajectory
    paths: dict[str, HandPath]
    details: tuple[PlannedUnit, ...]


# --- helpers ----------------------------------------------------------------------------------

def _source_line(stroke: Stroke) -> str | None:
    try:
        lines = Path(stroke.file).read_text(encoding="utf-8").splitlines()
        return lines[stroke.line - 1] if 0 < stroke.line <= len(lines) else None
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def _error(stroke: Stroke, message: str, hint: str | None = None) -> PercscoreError:
    return PercscoreError(Diagnostic(file=stroke.file, line=stroke.line, col=stroke.col, message=message,
                                     hint=hint, source_line=_source_line(stroke)))


def _rotation(target: np.ndarray) -> np.ndarray:
    """Unit frame (x right, y forward) -> lab, forward = from the performer to the target."""
    fx, fy = float(target[0]), float(target[1])
    n = math.hypot(fx, fy)
    fx, fy = (fx / n, fy / n) if n > 1e-9 else (0.0, 1.0)
    return np.array([[fy, fx, 0.0], [-fx, fy, 0.0], [0.0, 0.0, 1.0]])


def rest_point(place: DrumPlacement, hand: str, grip: str) -> np.ndarray:
    """Where a waiting hand holds its tip: above its one-third spot, drawn back a little."""
    p = strike_point(place, "one-third", hand)
    back = -p[:2] / max(1e-9, float(np.hypot(p[0], p[1])))
    return np.array([p[0] + back[0] * C.REST_PULLBACK_M, p[1] + back[1] * C.REST_PULLBACK_M,
                     C.REST_HEIGHT_M[grip]])


def _hermite(p0: float, m0: float, p1: float, m1: float, h: float, s: np.ndarray, nu: int) -> np.ndarray:
    """Cubic Hermite on [0, h] (value if nu == 0, derivative if nu == 1) at local times s."""
    # as a polynomial in s: p0 + m0 s + c2 s^2 + c3 s^3
    c2 = (3.0 * (p1 - p0) / h - 2.0 * m0 - m1) / h
    c3 = (2.0 * (p0 - p1) / h + m0 + m1) / (h * h)
    if nu == 0:
        return p0 + s * (m0 + s * (c2 + s * c3))
    return m0 + s * (2.0 * c2 + 3.0 * c3 * s)


class UnitCurve:
    """A unit as a C1 function of its own time tau (s, 0 at the impact): displacement (3,)
    from its impact point, with the height made to cross the head downward at the impact
    (``constants.VIRTUAL_BEFORE_S``/``VIRTUAL_AFTER_S``).

    Called like a scipy ``CubicSpline``: ``curve(tau)`` and ``curve(tau, 1)``.
    """

    def __init__(self, unit: GestureUnit, mirrored: bool) -> None:
        d = unit.pos - unit.pos[unit.i_impact]
        if mirrored:
            d = d * np.array([-1.0, 1.0, 1.0])
        i0 = unit.i_impact
        tau = (np.arange(len(d)) - i0) / unit.rate_hz
        self.spline = CubicSpline(tau, d)
        self.tau_range = (float(tau[0]), float(tau[-1]))
        # approach speed: slope of the last captured sample before the impact (m/s, > 0 down)
        self.v_in = unit_arrival_speed(unit)
        self.b = min(C.VIRTUAL_BEFORE_S, 0.5 * -tau[0])
        self.a = min(C.VIRTUAL_AFTER_S, 0.5 * tau[-1])
        zb, za = self.spline(-self.b), self.spline(self.a)
        vb, va = self.spline(-self.b, 1), self.spline(self.a, 1)
        self._pre = (float(zb[2]), float(vb[2]), 0.0, -self.v_in, self.b)
        self._post = (0.0, -self.v_in, float(za[2]), float(va[2]), self.a)

    def __call__(self, tau: np.ndarray, nu: int = 0) -> np.ndarray:
        tau = np.asarray(tau, dtype=float)
        out = np.array(self.spline(tau, nu))
        m = (tau >= -self.b) & (tau < 0)
        if m.any():
            out[m, 2] = _hermite(*self._pre[:4], self._pre[4], tau[m] + self.b, nu)
        m = (tau >= 0) & (tau <= self.a)
        if m.any():
            out[m, 2] = _hermite(*self._post[:4], self._post[4], tau[m], nu)
        return out


def arc_weight(r0: float, roll: bool = False) -> float:
    """How much of a stroke compressed r0 times is the rebound arc (``rebound_blend``), a
    smoothstep: 0 up to ARC_FROM_COMPRESSION, 1 from twice that; a roll stroke's from 0 as
    captured (r0 = 1) to 1 at ROLL_ARC_FROM_COMPRESSION."""
    if roll:
        x = (r0 - 1.0) / (C.ROLL_ARC_FROM_COMPRESSION - 1.0)
    else:
        x = (r0 - C.ARC_FROM_COMPRESSION) / C.ARC_FROM_COMPRESSION
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


def unit_arrival_speed(unit: GestureUnit) -> float:
    """The unit's own arrival speed (m/s, its last sample before the impact)."""
    i0 = unit.i_impact
    return max(0.0, float(unit.pos[i0 - 1, 2] - unit.pos[i0, 2]) * unit.rate_hz) if i0 > 0 else 0.0


def rebound_blend(unit: GestureUnit, w: float, leave_max: float = math.inf,
                  r0: float | None = None) -> GestureUnit:
    """The unit with its height blended (weight w) towards the rebound arc of the same
    stroke: from the impact the tip leaves at the unit's leave speed (at most
    ``leave_max``, m/s in the unit's own frame) and decelerates uniformly to an apex at the
    articulation point after it; before the impact it falls from the apex at the
    articulation point before, accelerating uniformly to the unit's arrival speed.  Uniform
    acceleration is the least a hand needs to leave and arrive at those speeds in that time
    (``dynamics.reachable_speed``); x and y stay the unit's.

    ``r0`` (the stroke's compression; None: no cap): neither apex higher than r0 times
    the unit's own highest point on that side.  Placed, the unit is scaled
    by speed / (v_in r0), so that is the height the captured stroke itself reaches at the
    same arrival speed when it is not compressed (the planner's scaling of a stroke that
    has time).  An arc's height is its speed times half the side's played time, which a
    stroke compressed by a short gap on one side but with a long one on the other makes
    large: the first stroke of an ff roll 0.84 s after the hand's previous one rose 1.33 m
    above the head.  Capped, the arc holds at its apex and brakes (or accelerates) over
    the part of the side next to the impact that the height needs."""
    rate, i0 = unit.rate_hz, unit.i_impact
    z = unit.pos[:, 2] - unit.pos[i0, 2]
    tau = (np.arange(len(z)) - i0) / rate
    v_in = unit_arrival_speed(unit)
    k = max(1, int(round(C.PROFILE_HALF_S * rate)))
    v_out = max(0.0, float(np.diff(z[i0: i0 + k + 1]).max()) * rate) if i0 + 1 < len(z) else 0.0
    v_out = min(v_out, leave_max)
    P, Q = max(unit.post_s, 1e-3), max(unit.pre_s, 1e-3)
    if r0 is not None:
        # each side's apex no higher than r0 times the unit's own highest point there:
        # the uniform braking (rising) or acceleration (falling) then takes only the part
        # of the side next to the impact that this height needs, and the tip holds at the
        # apex before it
        top_post, top_pre = float(z[i0:].max()), float(z[:i0 + 1].max())
        if v_out * P / 2 > r0 * top_post > 0.0:
            P = 2.0 * r0 * top_post / v_out
        if v_in * Q / 2 > r0 * top_pre > 0.0:
            Q = 2.0 * r0 * top_pre / v_in
    up, dn = np.minimum(tau, P), np.minimum(-tau, Q)
    arc = np.where(tau >= 0, v_out * up - v_out * up**2 / (2 * P), v_in * dn - v_in * dn**2 / (2 * Q))
    pos = unit.pos.copy()
    pos[:, 2] = unit.pos[i0, 2] + (1.0 - w) * z + w * arc
    return GestureUnit(id=f"{unit.id}@arc{w:.3f}", grip=unit.grip, mode=unit.mode, location=unit.location,
                       hand=unit.hand, pos=pos, i_impact=i0, rate_hz=rate)


def _choose(candidates: tuple[GestureUnit, ...], rng: np.random.Generator, previous: str | None) -> GestureUnit:
    if len(candidates) == 1:
        return candidates[0]
    i = int(rng.integers(len(candidates)))
    if candidates[i].id == previous:
        i = (i + 1 + int(rng.integers(len(candidates) - 1))) % len(candidates)
    return candidates[i]


def _candidates(library: GestureLibrary, stroke: Stroke) -> tuple[tuple[GestureUnit, ...], bool]:
    """Units for a stroke and whether they must be mirrored (a unit of the other hand)."""
    other = "L" if stroke.hand == "R" else "R"
    for loc in [stroke.location] + [x for x in LOCATIONS if x != stroke.location]:
        for hand, mirrored in ((stroke.hand, False), (other, True)):
            c = library.select(stroke.grip, stroke.mode, loc, hand)
            if c:
                return c, mirrored
    have = sorted({u.mode for u in library.units if u.grip == stroke.grip})
    name = library.name or library.source or "the gesture library"
    raise _error(stroke, f"{name} has no {stroke.grip} {stroke.mode} gesture units",
                 hint=f"it has {stroke.grip} units for: {', '.join(have) or 'nothing'}")


# --- the planner -----------------------------------------------------------------------------

@lru_cache(maxsize=8)
def _load_cached(path: str, mtime: float) -> GestureLibrary:
    return GestureLibrary.load(path)


def resolve_library(timeline: Timeline, library: GestureLibrary | str | Path | None) -> GestureLibrary:
    """The library to use: the argument, else the score's ``library`` header (the compiler
    stores it as a path that opens from the working folder; a path relative to the score's
    folder is accepted too), else the bundled one."""
    if isinstance(library, GestureLibrary):
        return library
    ref = library if library is not None else timeline.library
    if ref is None:
        return bundled()
    p = Path(ref)
    if not p.exists() and not p.is_absolute() and timeline.source:
        p = Path(timeline.source).parent / p
    if not p.exists():
        raise PercscoreError(Diagnostic(file=timeline.source, line=0, col=0,
                                        message=f"gesture library {str(ref)!r} not found"))
    return _load_cached(str(p), p.stat().st_mtime)


def make_plan(timeline: Timeline, library: GestureLibrary | str | Path | None = None) -> PlanResult:
    """Plan and blend every hand; see the module docstring."""
    lib = resolve_library(timeline, library)
    rate = lib.rate_hz
    places = {p.drum.id: p for p in place_drums(timeline.drums, timeline.setup)}
    curves: dict[tuple[str, bool], UnitCurve] = {}

    def curve(unit: GestureUnit, mirrored: bool, arc: float = 0.0, leave_max: float = math.inf,
              r0: float | None = None) -> UnitCurve:
        key = (unit.id, mirrored, round(arc, 3), round(leave_max, 3) if arc > 0 else math.inf,
               round(r0, 3) if arc > 0 and r0 is not None else None)
        if key not in curves:
            curves[key] = UnitCurve(rebound_blend(unit, round(arc, 3), key[3], key[4]) if arc > 0 else unit, mirrored)
        return curves[key]

    errors = [_error(timeline.strokes[f.stroke], f.message, f.hint)
              for f in playability.assess(timeline.strokes, timeline.drums, timeline.setup) if f.severity == "error"]
    if errors:
        raise PercscoreError([d for e in errors for d in e.diagnostics])
    by_hand: dict[str, list[Stroke]] = {h: [] for h in HANDS}
    for s in timeline.strokes:
        by_hand[s.hand].append(s)
    ends = [timeline.duration_s]
    plans: dict[str, list] = {}
    for hi, hand in enumerate(HANDS):
        strokes = sorted(by_hand[hand], key=lambda s: (s.time_s, s.index))
        rng = np.random.default_rng([int(timeline.seed) & 0xFFFFFFFF, hi])
        chosen = []
        prev_id = None
        for k, s in enumerate(strokes):
            if s.drum not in places:
                raise _error(s, f"stroke on undeclared drum {s.drum!r}")
            n = int(round(s.time_s * rate))
            cands, mirrored = _candidates(lib, s)
            u = _choose(cands, rng, prev_id)
            prev_id = u.id
            target = strike_point(places[s.drum], s.location, hand)
            chosen.append((s, u, n, mirrored, target))
        plans[hand] = chosen
        if chosen:
            s, u, n, _, _ = chosen[-1]
            ends.append(n / rate + u.post_s + C.REST_BLEND_S / 2 + 0.05)
    if timeline.muffles:
        ends.append(muffle.end_s(timeline) + C.REST_BLEND_S / 2)  # (a muffling hand's way back)
    n_samples = int(math.ceil(max(ends) * rate)) + 1
    t = np.arange(n_samples) / rate
    end_t = float(t[-1])

    paths: dict[str, HandPath] = {}
    details: list[PlannedUnit] = []
    caps = height_caps(lib)
    for hand in HANDS:
        chosen = plans[hand]
        if not chosen:
            grip = timeline.grip
            pl = sorted(places.values(), key=lambda p: p.center[0])
            place = (pl[-1] if hand == "R" else pl[0]) if pl else None
            point = rest_point(place, hand, grip) if place else np.array([0.3 if hand == "R" else -0.3, 0.5, 1.0])
            paths[hand] = HandPath(hand=hand, sources=(HoldSource(point=point),), windows=())
            continue
        path, det = _plan_hand(hand, chosen, places, curve, rate, end_t, caps)
        paths[hand] = path
        details.extend(det)

    tip = np.zeros((len(HANDS), n_samples, 3))
    vel = np.zeros((len(HANDS), n_samples, 3))
    for i, hand in enumerate(HANDS):
        tip[i], vel[i] = paths[hand].evaluate(t)
    # clear of the hoops and heads between impacts (gestures/clearance.py), before a hand damps
    clearance.lift_clear({h: sorted(d.t_impact for d in details if d.hand == h) for h in HANDS},
                              places, t, tip, vel, HANDS)
    muffle.apply(timeline, places, t, tip, vel, HANDS)  # a free hand damps (gestures/muffle.py)
    details.sort(key=lambda d: d.stroke)
    order = sorted(details, key=lambda d: (d.t_impact, d.stroke))
    traj = TipTrajectory(
        t=t, hands=HANDS, tip=tip, vel=vel,
        impact_t=np.array([d.t_impact for d in order]),
        impact_hand=np.array([HANDS.index(d.hand) for d in order], dtype=np.int64),
        impact_stroke=np.array([d.stroke for d in order], dtype=np.int64),
        impact_point=np.array([d.target for d in order]).reshape(-1, 3),
        rate_hz=rate,
    )
    plan = GesturePlan(units=tuple(Unit(stroke=d.stroke, hand=d.hand, unit_id=d.unit_id, t_start=d.t_start,
                                        t_impact=d.t_impact, t_end=d.t_end) for d in details))
    return PlanResult(plan=plan, trajectory=traj, paths=paths, details=tuple(details))


def _fit_half(side_fn, h: float, limit: float) -> float:
    """Largest half-width <= h with side_fn(h) <= limit (side_fn increasing)."""
    for _ in range(40):
        if side_fn(h) <= limit:
            return h
        h *= 0.8
    return h


def compression_rates(times: list[float], pre_s: list[float], post_s: list[float]) -> list[float]:
    """Uniform time compression r0 >= 1 of each stroke of one hand (plan step 3).

    A unit's preparation or retraction must fit the half-gap to its neighbour: it needs a
    rate natural / (gap / 2).  Each stroke runs at the smallest need of its two sides that
    is at least 1 (a side with more time than it needs is slowed or held, not compressed);
    1 if neither side is short.  times : sorted impact times (s); pre_s / post_s : the
    units' natural half-spans (s)."""
    K = len(times)
    need_pre, need_post = [math.inf] * K, [math.inf] * K
    for k in range(K - 1):
        half = (times[k + 1] - times[k]) / 2.0
        need_post[k] = post_s[k] / half
        need_pre[k + 1] = pre_s[k + 1] / half
    out = []
    for a, b in zip(need_pre, need_post):
        c = [x for x in (a, b) if math.isfinite(x) and x >= 1.0]
        out.append(min(c) if c else 1.0)
    return out


def height_caps(library: GestureLibrary) -> dict[str, HeightCap]:
    """Per grip, the bound on a placed unit's height above its impact point: from the
    tallest unit of that grip in ``library`` (knee) to HEIGHT_CEILING_FACTOR times it."""
    tall: dict[str, float] = {}
    for u in library.units:
        top = float((u.pos[:, 2] - u.pos[u.i_impact, 2]).max())
        tall[u.grip] = max(tall.get(u.grip, 0.0), top)
    return {g: HeightCap(knee=h, ceiling=C.HEIGHT_CEILING_FACTOR * h) for g, h in tall.items() if h > 0.0}


def _plan_hand(hand, chosen, places, curve, rate, end_t, caps):
    K = len(chosen)
    times = [n / rate for (_, _, n, _, _) in chosen]
    r0 = compression_rates(times, [u.pre_s for (_, u, *_) in chosen], [u.post_s for (_, u, *_) in chosen])

    def outer(k: int) -> Side:  # a side with no neighbour: the unit as it runs at the impact
        return Side(u=C.PROFILE_HALF_S / r0[k], L=0.0, q=r0[k], r0=r0[k])

    # Per stroke: pre/post sides, flags, and the window/hold structure after it.
    pre = [outer(k) for k in range(K)]
    post = [outer(k) for k in range(K)]
    trunc_pre = [False] * K
    trunc_post = [False] * K
    hold_after = [False] * K
    gaps = []  # per interior gap: ("blend", c, h) or ("hold", (c1, h1), (c2, h2))
    for k in range(K - 1):
        (_, u0, *_), (_, u1, *_) = chosen[k], chosen[k + 1]
        G = times[k + 1] - times[k]
        u = min(C.PROFILE_HALF_S, 0.45 * G / 2)
        up, uq = min(u, C.PROFILE_HALF_S / r0[k]), min(u, C.PROFILE_HALF_S / r0[k + 1])
        sp = Side.solve(up, G / 2, u0.post_s, C.WARP_RAMP_S, r0[k])
        sq = Side.solve(uq, G / 2, u1.pre_s, C.WARP_RAMP_S, r0[k + 1])
        too_slow = min(sp.q, sq.q) < 1.0 / C.MAX_STRETCH
        if too_slow:
            # play each unit to its articulation point (back to the captured rate), then rest
            hp = Side(u=up, L=C.WARP_RAMP_S if r0[k] != 1.0 else 0.0, q=1.0, r0=r0[k])
            hq = Side(u=uq, L=C.WARP_RAMP_S if r0[k + 1] != 1.0 else 0.0, q=1.0, r0=r0[k + 1])
            c1, c2 = times[k] + hp.span(u0.post_s), times[k + 1] - hq.span(u1.pre_s)
            room = c2 - c1
            if room >= 2 * MIN_BLEND_HALF_S:
                post[k], pre[k + 1] = hp, hq
                hold_after[k] = True
                h1 = min(C.REST_BLEND_S / 2, 0.9 * (c1 - times[k] - up), room / 2)
                h2 = min(C.REST_BLEND_S / 2, 0.9 * (times[k + 1] - c2 - uq), room / 2)
                gaps.append(("hold", (c1, h1), (c2, h2)))
                continue
        if sp.q > r0[k] * C.MAX_SPEEDUP:
            sp, trunc_post[k] = sp.with_rate(r0[k] * C.MAX_SPEEDUP), True
        if sq.q > r0[k + 1] * C.MAX_SPEEDUP:
            sq, trunc_pre[k + 1] = sq.with_rate(r0[k + 1] * C.MAX_SPEEDUP), True
        post[k], pre[k + 1] = sp, sq
        c = times[k] + G / 2
        h = min(C.BLEND_MAX_S / 2, C.BLEND_FRACTION * G / 2, G / 2 - max(up, uq) - 1e-4)
        # keep both units inside their data while they fade
        h = _fit_half(lambda x: sp.reach(G / 2 + x), h, 0.98 * 2 * u0.post_s)
        h = _fit_half(lambda x: sq.reach(G / 2 + x), h, 0.98 * 2 * u1.pre_s)
        gaps.append(("blend", c, h))

    sources: list = []
    windows: list[Window] = []
    details: list[PlannedUnit] = []
    # Lead-in: hold the rest pose over the first drum, or start inside the first preparation.
    s0, u0, n0, _, _ = chosen[0]
    place0 = places[s0.drum]
    pre0 = pre[0].span(u0.pre_s)  # the first preparation's length in score time
    first_hold = times[0] - pre0 >= MIN_LEAD_IN_HALF_S
    if first_hold:
        c = times[0] - pre0
        h = min(C.REST_BLEND_S / 2, 0.9 * (pre0 - pre[0].u), c)
        sources.append(HoldSource(point=rest_point(place0, hand, s0.grip)))
        windows.append(Window(c - h, c + h))
    # The hand's placement: a move onto each strike point over the hand's free time since
    # its previous stroke (playability.move_window on the scored times, the rule that
    # `check` applies); moves[k] ends on stroke k's point, moves[K] is no move.
    moves = [Ramp(start=np.asarray(chosen[0][4], float), end=np.asarray(chosen[0][4], float), t0=0.0, t1=0.0)]
    for k in range(1, K):
        t0, t1 = playability.move_window(chosen[k - 1][0].time_s, chosen[k][0].time_s)
        moves.append(Ramp(start=np.asarray(chosen[k - 1][4], float), end=np.asarray(chosen[k][4], float),
                          t0=t0, t1=t1))
    moves.append(Ramp(start=moves[-1].end, end=moves[-1].end, t0=0.0, t1=0.0))
    unit_sources: list[UnitSource] = []
    for k, (s, u, n, mirrored, target) in enumerate(chosen):
        # Dynamics as arrival speed: the unit, compressed r0 times, is scaled so that it
        # arrives at the speed the marking asks for (or what the hand's free time allows).
        free = times[k] - times[k - 1] if k else math.inf
        asked = dyn.arrival_speed(s.mode, s.intensity)
        speed = dyn.planned_arrival_speed(s.mode, s.intensity, free)
        # A rebound arc leaves the head decelerating uniformly to its apex at the articulation
        # point after the impact; as played (compressed r0 times, scaled to the arrival speed)
        # that braking is at most the hand's MAX_TIP_ACCEL_MPS2, the bound the arrival's
        # reachable speed is made of (dynamics.reachable_speed): its leave speed at most
        # MAX_TIP_ACCEL_MPS2 times the time to that apex.  Unbounded, an ff staccato roll's
        # arc, the captured stroke's leave speed scaled with its arrival, left at 11-17 m/s
        # and rose 0.6-0.9 m above the head between strokes 0.19-0.26 s apart.  The apex is
        # half the way to the hand's next stroke, where the arcs meet.
        arc = arc_weight(r0[k], s.roll)
        v_in = unit_arrival_speed(u)
        to_apex = (times[k + 1] - times[k]) / 2 if k + 1 < K else u.post_s / r0[k]
        leave_max = (C.MAX_TIP_ACCEL_MPS2 * to_apex * v_in / speed
                     if arc > 0 and v_in > MIN_UNIT_SPEED_MPS and speed > 0 else math.inf)
        cv = curve(u, mirrored, arc, leave_max, r0[k])
        scale = (speed / (cv.v_in * r0[k]) if cv.v_in > MIN_UNIT_SPEED_MPS
                 else dyn.dynamic_factor(s.intensity) / r0[k])
        # When this unit becomes active (its incoming window starts).
        t_on = windows[-1].t0 if (windows and len(windows) == len(sources)) else 0.0
        ramp = Placement(incoming=moves[k], outgoing=moves[k + 1], split=times[k])
        src = UnitSource(spline=cv, tau_range=cv.tau_range, rotation=_rotation(target),
                         scale=scale, ramp=ramp, t_impact=times[k],
                         warp=Warp(pre=pre[k], post=post[k]), t_lo=t_on, t_hi=end_t,
                         height_cap=caps.get(s.grip))
        sources.append(src)
        unit_sources.append(src)
        if k < K - 1:
            g = gaps[k]
            if g[0] == "blend":
                _, c, h = g
                windows.append(Window(c - h, c + h))
            else:
                _, (c1, h1), (c2, h2) = g
                windows.append(Window(c1 - h1, c1 + h1))
                sources.append(HoldSource(point=rest_point(places[s.drum], hand, s.grip), ramp=moves[k + 1]))
                windows.append(Window(c2 - h2, c2 + h2))
        post_end = post[k].span(u.post_s) if k == K - 1 else 0.0
        if k == K - 1 and end_t - (times[k] + post_end) >= MIN_BLEND_HALF_S:
            c = times[k] + post_end
            h = min(C.REST_BLEND_S / 2, 0.9 * (post_end - post[k].u), end_t - c)
            windows.append(Window(c - h, c + h))
            sources.append(HoldSource(point=rest_point(places[s.drum], hand, s.grip)))
        # Beat-centered span of this unit on the time axis.
        if k == 0:
            t_start = max(0.0, times[0] - pre0)
        elif gaps[k - 1][0] == "blend":
            t_start = gaps[k - 1][1]
        else:
            t_start = gaps[k - 1][2][0]
        if k == K - 1:
            t_end = min(end_t, times[k] + post_end)
        elif gaps[k][0] == "blend":
            t_end = gaps[k][1]
        else:
            t_end = gaps[k][1][0]
        details.append(PlannedUnit(
            stroke=s.index, hand=hand, unit_id=u.id + ("~mirrored" if mirrored else ""), mirrored=mirrored,
            t_score=s.time_s, t_impact=times[k], t_start=t_start, t_end=t_end,
            target=tuple(float(x) for x in target), scale=src.scale,
            stretch_pre=1.0 / pre[k].q, stretch_post=1.0 / post[k].q,
            truncated_pre=trunc_pre[k], truncated_post=trunc_post[k],
            hold_before=(k == 0 and first_hold) or (k > 0 and hold_after[k - 1]),
            hold_after=hold_after[k] or k == K - 1, move_speed_mps=ramp.peak_speed,
            compression=r0[k], arrival_speed_mps=scale * r0[k] * cv.v_in, asked_speed_mps=asked))
    return HandPath(hand=hand, sources=tuple(sources), windows=tuple(windows)), details
