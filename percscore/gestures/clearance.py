"""The mallet's clearance over the counterhoops and the heads between its strokes (plan step 6).

A stroke's own arc is scaled to the arrival speed its marking asks for
(``dynamics.planned_arrival_speed``), so a soft stroke stays a few millimetres above the head
all the way to the next one: carried to another drum, or to a spot near the rim, its felt
would slide straight through the hoop between them (a pp tenuto carried from a 26" to a
23" drum passed the hoop 5 mm *inside* it in the plan).  Players lift the mallet over the
hoop as they carry it; so does the planner.

For each hand and each stretch of free time between two consecutive impacts (the same
window ``playability.move_window`` gives the carry, and the lead-in and the way back to
rest), the planned felt is compared with every drum's hoop and with the head under it;
where it passes closer than ``HOOP_CLEARANCE_M`` to a hoop or ``MEMBRANE_CLEARANCE_M``
above a head, the whole stretch is lifted by the largest shortfall, with quintic
ramps from and back to zero at both ends (C2, so the impacts, their arrival speeds and the
path there are unchanged).  The lift is vertical only: the carry's timing and path over
the floor are the planner's as before.
"""

from __future__ import annotations

import numpy as np

from percscore import instrument
from percscore.gestures import constants as C
from percscore.gestures import playability
from percscore.instrument import DrumPlacement

# The felt ball's radius (m): the model's mallet head (physics.model_constants
# MALLET_HEAD_RADIUS_M, a 38 mm felt ball; DESIGN.md §3: felt heads of 35-40 mm).  The
# planned tip is the bottom of the felt: its centre is this far above it.
FELT_RADIUS_M = 0.019
# The hoop's section: the model's counterhoop is a ring of capsules of radius half its
# width, whose top is HOOP_HEIGHT_ABOVE_HEAD_M above the head (physics/model.py).
HOOP_RADIUS_M = instrument.HOOP_WIDTH_M / 2
# How far (m) the planned felt keeps off a hoop, surface to surface: what the simulated
# felt falls below its target near a hoop, measured on generated scores (tuning seed 3100,
# 12 scores, hybrid, ticks of free time more than 60 ms from the hand's impacts where the
# planned felt passes within 40 mm of a hoop, 3 042 of them): median 0, p99 10.6 mm, p99.9
# 27 mm; 1.05 % of those ticks fell more than 10 mm short, 0.26 % more than 20 mm.  At 10 mm
# (twice the 5 mm tip-RMS target) the felt struck a hoop in 3 of those 12 scores while
# carried to the next drum; at 20 mm (the 99.7th percentile) the same 12 scores' hoop
# contacts went 9 -> 3 (by the felt 5 -> 1, by the shaft 4 -> 2); seed 3400, 20 scores:
# 3 -> 4, in one German score that fails every target
# (docs/decisions/0205-hoop-clearance-from-the-tracking-error.md).  Of the bundled
# examples' plans two change (fermata-a-tempo, flams-drags); the rim strokes' do not.
HOOP_CLEARANCE_M = 0.020
# How far (m) the planned felt keeps above a head between the strokes (away from the
# impacts, where the ramps below bring it down): the same two standard deviations of the
# tracked tip.  A pp stroke's arc, scaled to its 0.4-0.5 m/s arrival, otherwise hovers
# 4-8 mm above the head between 8ths, and the simulated felt touched it there.
MEMBRANE_CLEARANCE_M = 0.010
# The shortest ramp into and out of a lift, as a fraction of its stretch of free time:
# the lift's acceleration is 5.77 H / (f W)^2 at most (quintic), so a 3 cm lift over a
# quarter of a 0.3 s carry asks 30 m/s^2, below the 79 m/s^2 the hand is allowed between
# strokes (constants.MAX_TIP_ACCEL_MPS2).
MIN_RAMP_FRACTION = 0.25
# Shortfalls below this (m) are left alone: the simulated felt does not tell them apart.
MIN_LIFT_M = 1e-4


def _smooth(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quintic smoothstep on [0, 1] and its derivative (zero slope and curvature at both ends)."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) ** 2


def membrane_shortfall(tip: np.ndarray, places) -> np.ndarray:
    """(n,) m: how much higher the felt whose bottom is at ``tip`` (n, 3) must be to keep
    MEMBRANE_CLEARANCE_M above the head of the drum under it (0 where it does, or where no
    head is under it)."""
    out = np.zeros(len(tip))
    for p in places:
        over = np.hypot(tip[:, 0] - p.center[0], tip[:, 1] - p.center[1]) < p.radius_m
        if over.any():
            out[over] = np.maximum(out[over], p.center[2] + MEMBRANE_CLEARANCE_M - tip[over, 2])
    return out


def hoop_shortfall(tip: np.ndarray, places) -> np.ndarray:
    """(n,) m: how much higher the felt whose bottom is at ``tip`` (n, 3) must be to keep
    HOOP_CLEARANCE_M off every drum's hoop (0 where it already does).

    The hoop is a ring of radius R + HOOP_RADIUS_M at the hoop's top minus its radius;
    over a head, the felt's centre keeps FELT_RADIUS_M + HOOP_RADIUS_M + HOOP_CLEARANCE_M
    from it (a torus), and outside every head -- over a hoop or between two drums, where
    the bowls stand 4 cm apart (instrument.BOWL_GAP_M) -- that much above it: a carry from
    one drum to the next goes over the hoops, not between them at head height."""
    c = tip + np.array([0.0, 0.0, FELT_RADIUS_M])
    keep = FELT_RADIUS_M + HOOP_RADIUS_M + HOOP_CLEARANCE_M
    ds, hzs = [], []
    for p in places:
        ds.append(np.hypot(c[:, 0] - p.center[0], c[:, 1] - p.center[1]) - (p.radius_m + HOOP_RADIUS_M))
        hzs.append(p.center[2] + instrument.HOOP_HEIGHT_ABOVE_HEAD_M - HOOP_RADIUS_M)
    out = np.zeros(len(tip))
    if not ds:
        return out
    over_a_head = np.any(np.array(ds) <= -keep, axis=0)
    for d, hz in zip(ds, hzs):
        near = (d > -keep) & ((d < keep) | ~over_a_head)
        if near.any():
            dd = np.minimum(d[near], 0.0)
            z_need = hz + np.sqrt(np.maximum(keep * keep - dd * dd, 0.0))
            out[near] = np.maximum(out[near], z_need - c[near, 2])
    return out


def lift_profile(t: np.ndarray, a: float, b: float, need: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The lift over the stretch [a, b] (``t`` its samples, ``need`` the shortfall there):
    (height H, lift (n,), its rate (n,)).  It holds H between the first and the last sample
    short of clearance, ramping up from a and down to b (each ramp at least
    MIN_RAMP_FRACTION of the stretch); H is the least that covers every shortfall, the
    ramps' included where they carry at least half of H."""
    short = np.nonzero(need > MIN_LIFT_M)[0]
    w_len = b - a
    if not len(short) or w_len <= 0:
        return 0.0, np.zeros_like(t), np.zeros_like(t)
    r = MIN_RAMP_FRACTION * w_len
    ta = min(max(float(t[short[0]]), a + r), a + w_len / 2)
    tb = max(min(float(t[short[-1]]), b - r), a + w_len / 2)
    s_in, ds_in = _smooth((t - a) / (ta - a))
    s_out, ds_out = _smooth((b - t) / (b - tb))
    w = np.where(t < ta, s_in, np.where(t > tb, s_out, 1.0))
    dw = np.where(t < ta, ds_in / (ta - a), np.where(t > tb, -ds_out / (b - tb), 0.0))
    counted = w >= 0.5
    h = float(np.max(need[counted] / w[counted])) if counted.any() else float(need.max())
    # no more than the hand may accelerate between strokes: the quintic ramp's peak
    # acceleration is 10 / sqrt(3) H / T^2 = 5.77 H / T^2 over a ramp of T seconds
    t_ramp = min(ta - a, b - tb)
    h = min(max(h, 0.0), C.MAX_TIP_ACCEL_MPS2 * t_ramp * t_ramp / (10.0 / np.sqrt(3.0)))
    return h, h * w, h * dw


def lift_clear(impact_times: dict[str, list[float]], places: dict[str, DrumPlacement] | list,
                    t: np.ndarray, tip: np.ndarray, vel: np.ndarray, hands: tuple[str, ...]) -> list[tuple]:
    """Lift ``tip``/``vel`` (hands, samples, 3) in place where a hand's felt would pass a hoop
    too low between its impacts (``impact_times[hand]``: the planned impact instants, sorted).
    Returns (hand, start, end, height) of each lift made."""
    pl = list(places.values()) if isinstance(places, dict) else list(places)
    made = []
    end = float(t[-1])
    for i, hand in enumerate(hands):
        times = impact_times.get(hand, [])
        edges = [0.0] + [x for tk in times for x in (tk, tk)] + [end]
        for a, b in zip(edges[0::2], edges[1::2]):
            # the free time between impacts, clear of each impact's own sample
            a0 = a + playability.IMPACT_CLEARANCE_S if a > 0.0 else 0.0
            b0 = b - playability.IMPACT_CLEARANCE_S if b < end else end
            lo, hi = np.searchsorted(t, a0), np.searchsorted(t, b0, side="right")
            if hi - lo < 3:
                continue
            need = np.maximum(hoop_shortfall(tip[i, lo:hi], pl), membrane_shortfall(tip[i, lo:hi], pl))
            h, z, dz = lift_profile(t[lo:hi], a0, b0, need)
            if h <= MIN_LIFT_M:
                continue
            tip[i, lo:hi, 2] += z
            vel[i, lo:hi, 2] += dz
            made.append((hand, a0, b0, h))
    return made
