"""Synthetic stroke trajectories: simple analytic mallet-tip paths for a Timeline.

Used to calibrate and test the physics independently of the gesture library (and by the
benchmark): each hand's tip moves from one strike point to the next along a parabolic
lift whose height sets the downstroke speed, with the velocity reversal at the impact
rounded over ~2 ms so the path is C1 (as the TipTrajectory contract requires).
"""

from __future__ import annotations

import numpy as np

from percscore import instrument
from percscore.types import Timeline, TipTrajectory

# Downstroke speed (m/s) from pp to ff (DESIGN.md §3: 1.5-6.5 m/s) and per-mode factors.
SPEED_PP, SPEED_FF = 1.5, 5.0
MODE_SPEED = {"legato": 1.0, "tenuto": 1.0, "accent": 1.25, "vertical-accent": 1.35, "staccato": 0.9, "piston": 1.0}
LIFT_MIN_M, LIFT_MAX_M = 0.03, 0.40
ROUNDING_S = 0.002
LEAD_IN_LIFT_M = 0.15


def _smoothstep(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return 3 * s**2 - 2 * s**3, 6 * s - 6 * s**2


def synthetic_trajectory(timeline: Timeline, rate_hz: float = 250.0, tail_s: float = 0.5) -> TipTrajectory:
    """A TipTrajectory with one analytic stroke per scored stroke (both hands)."""
    placements = {p.drum.id: p for p in instrument.place_drums(timeline.drums, timeline.setup)}
    dur = max(timeline.duration_s, max((s.time_s for s in timeline.strokes), default=0.0) + tail_s)
    T = int(np.ceil(dur * rate_hz)) + 1
    t = np.arange(T) / rate_hz
    hands = ("R", "L")
    tip = np.zeros((2, T, 3))
    vel = np.zeros((2, T, 3))
    imp_t, imp_h, imp_s, imp_p = [], [], [], []
    for row, h in enumerate(hands):
        strokes = sorted((s for s in timeline.strokes if s.hand == h), key=lambda s: s.time_s)
        if not strokes:
            sx = 1.0 if h == "R" else -1.0
            tip[row] = (sx * 0.30, 0.30, 1.00)
            continue
        pts = [instrument.strike_point(placements[s.drum], s.location, h) for s in strokes]
        times = [round(s.time_s * rate_hz) / rate_hz for s in strokes]
        speeds = [(SPEED_PP + (SPEED_FF - SPEED_PP) * s.intensity) * MODE_SPEED[s.mode] for s in strokes]
        # knots: a lead-in point above the first stroke, the strokes, a rest point after
        z = np.zeros(T)
        zd = np.zeros(T)
        xy = np.zeros((T, 2))
        xyd = np.zeros((T, 2))
        for k in range(-1, len(strokes)):
            if k == -1:
                t0, t1 = 0.0, times[0]
                p0, p1 = pts[0], pts[0]
            elif k == len(strokes) - 1:
                t0, t1 = times[k], t[-1] + 1.0 / rate_hz
                p0, p1 = pts[k], pts[k]
            else:
                t0, t1, p0, p1 = times[k], times[k + 1], pts[k], pts[k + 1]
            sel = (t >= t0) & (t < t1) if k >= 0 else (t < t1)
            D = max(t1 - t0, 1e-6)
            s = (t[sel] - t0) / D
            # lift height from the next stroke's speed: z = 4 A s (1-s) -> |z'| = 4A/D at ends
            v = speeds[k + 1] if k + 1 < len(strokes) else speeds[k]
            A = float(np.clip(v * D / 4, LIFT_MIN_M, LIFT_MAX_M))
            if k == -1:
                # descend from a lead-in height: z = A (1 - s^2) ... ends with speed 2A/D
                A = LEAD_IN_LIFT_M
                zz, dz = A * (1 - s**2), -2 * A * s / D
            elif k == len(strokes) - 1:
                # rise after the last stroke and stay: z = A (1 - (1-s)^4)
                A = LEAD_IN_LIFT_M
                q = np.clip(s * D / 0.4, 0, 1)
                zz, dz = A * (1 - (1 - q) ** 4), np.where(s * D < 0.4, 4 * A * (1 - q) ** 3 / 0.4, 0.0)
            else:
                zz, dz = 4 * A * s * (1 - s), 4 * A * (1 - 2 * s) / D
            z[sel], zd[sel] = zz, dz
            ss, dss = _smoothstep(s)
            xy[sel] = p0[:2] + (p1[:2] - p0[:2]) * ss[:, None]
            xyd[sel] = (p1[:2] - p0[:2]) * (dss / D)[:, None]
        # round the reversal at each impact (smooth |z|): C1 everywhere
        delta = np.array([speeds[0] * ROUNDING_S])
        zr = np.sqrt(z**2 + delta**2) - delta
        zrd = z * zd / np.sqrt(z**2 + delta**2)
        tip[row, :, :2], tip[row, :, 2] = xy, instrument.HEAD_HEIGHT_M + zr
        vel[row, :, :2], vel[row, :, 2] = xyd, zrd
        for s, ti, p in zip(strokes, times, pts):
            imp_t.append(ti)
            imp_h.append(row)
            imp_s.append(s.index)
            imp_p.append(p)
    order = np.argsort(np.array(imp_t), kind="stable") if imp_t else np.zeros(0, dtype=int)
    return TipTrajectory(
        t=t, hands=hands, tip=tip, vel=vel,
        impact_t=np.array(imp_t, dtype=np.float64)[order], impact_hand=np.array(imp_h, dtype=np.int64)[order],
        impact_stroke=np.array(imp_s, dtype=np.int64)[order],
        impact_point=np.array(imp_p, dtype=np.float64).reshape(-1, 3)[order], rate_hz=rate_hz,
    )
