"""The pre-roll: how the simulation starts a hand whose first stroke comes right away.

``with_preroll(traj)`` is the trajectory the simulator plays (the planned one with the
pre-roll prepended where a hand needs it) and the pre-roll's length in ticks.  Both the
simulator and the first-pass lag prediction (``percscore.physics.lag``) read it, so it
lives apart from either.
"""

from __future__ import annotations

import numpy as np

from percscore.types import TipTrajectory

# A hand whose first impact comes this early gets a pre-roll: the mallet is lifted
# PREROLL_LIFT_M above where its plan starts and brought down over PREROLL_S before t = 0,
# so a stroke on the downbeat is a real stroke, not a mallet already lying on the head.
# The descent is a cubic from rest to the plan's own position and velocity at t = 0, so
# the two join with C1 continuity: a hand whose plan starts at rest (its first impact
# after t = 0) arrives at rest, not at 2 m/s stopped within a tick a few mm above the head
# (a correction that moved such a hand's first stroke then had its felt touch the head).
# A first impact at t = 0 itself is lifted just enough to arrive at its target's speed
# there (the marking's, gestures.dynamics): lift = v P / 2, where the cubic is the
# parabola z0 + lift (2s - s^2), so a pp downbeat is not a 2 m/s stroke.
PREROLL_IF_IMPACT_BEFORE_S = 0.15
PREROLL_S = 0.25
PREROLL_LIFT_M = 0.25


def with_preroll(traj: TipTrajectory) -> tuple[TipTrajectory, int]:
    """The trajectory with a pre-roll prepended (and its length in ticks), or as is."""
    if not len(traj.impact_t) or float(traj.impact_t.min()) >= PREROLL_IF_IMPACT_BEFORE_S:
        return traj, 0
    rate = float(traj.rate_hz)
    n = int(round(PREROLL_S * rate))
    P = n / rate
    tau = (np.arange(n) - n) / rate           # -P .. -1/rate
    s = -tau / P                              # 1 .. 1/n
    H = len(traj.hands)
    pre_tip = np.repeat(traj.tip[:, :1], n, axis=1).copy()
    pre_vel = np.zeros((H, n, 3))
    for h in range(H):
        first = traj.impact_t[traj.impact_hand == h]
        if len(first) and first.min() < PREROLL_IF_IMPACT_BEFORE_S:
            # z = z0 + A (1 - u)^2 (1 + 2u) + v0 P u^2 (u - 1) (u = 1 - s, 0 at -P, 1 at t
            # = 0): at rest A above z0 at -P, at z0 with the plan's velocity v0 at t = 0
            if first.min() < 0.5 / rate:  # the impact is sample 0: continue into its speed
                # (the cubic with v0 = -2 lift / P: z0 + lift (2s - s^2))
                lift = max(0.0, -float(traj.vel[h, 0, 2])) * P / 2
                pre_tip[h, :, 2] += lift * (2 * s - s**2)
                pre_vel[h, :, 2] = -lift * (2 - 2 * s) / P
                continue
            v0, lift, u = float(traj.vel[h, 0, 2]), PREROLL_LIFT_M, 1.0 - s
            pre_tip[h, :, 2] += lift * (1 - u) ** 2 * (1 + 2 * u) + v0 * P * u**2 * (u - 1)
            pre_vel[h, :, 2] = (-6 * lift * u * (1 - u) + v0 * P * (3 * u**2 - 2 * u)) / P
    T = len(traj.t)
    return TipTrajectory(
        t=np.arange(T + n) / rate, hands=traj.hands,
        tip=np.concatenate([pre_tip, traj.tip], axis=1), vel=np.concatenate([pre_vel, traj.vel], axis=1),
        impact_t=traj.impact_t + P, impact_hand=traj.impact_hand, impact_stroke=traj.impact_stroke,
        impact_point=traj.impact_point, rate_hz=rate,
    ), n
