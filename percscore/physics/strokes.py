"""The stroke model: every planned stroke's phases and control windows, computed once.

:func:`stroke_model` reads a compiled plan (the Timeline and the TipTrajectory the
simulator plays) and returns a :class:`percscore.types.StrokeModel`: per stroke its hand,
grip, mode, the arrival speed and strike point it must deliver, the hand's free time
(previous impact to this one), its phases (approach, contact, rebound, recovery) and the
windows around its impact in which the controllers change what they do (no Cartesian
feedback and its ramp back, loose fingers, no inertial feed-forward, the impact dip, the
command's rebound shift).
The controllers (:mod:`percscore.physics.control`) and the first pass's lag prediction
(:mod:`percscore.physics.lag`) read it, made once per run, instead of recomputing those
windows; the numbers come from :mod:`percscore.physics.control_constants`.
"""

from __future__ import annotations

import math

import numpy as np

from percscore.physics import control_constants as K
from percscore.types import StrokeModel, StrokePhases, Timeline, TipTrajectory


def arrival_speeds(traj: TipTrajectory, row: int, impacts: np.ndarray) -> np.ndarray:
    """(N,) m/s: the target's downward speed ARRIVAL_PROBE_S before each impact of hand ``row``."""
    k0 = np.clip(np.round((impacts - K.ARRIVAL_PROBE_S) * traj.rate_hz).astype(int), 0, len(traj.t) - 1)
    return np.maximum(0.0, -traj.vel[row, k0, 2])


def rebound_policies(impacts: np.ndarray, grip: str, arrival_mps: np.ndarray) -> np.ndarray:
    """(N,) bool per impact of one hand (``impacts`` sorted, s): does the hand wait for the
    rebound (True) rather than lead it?  A French hand waits where it has a whole
    preparation to wait in (REBOUND_FAST_INTERVAL_S to its neighbouring impacts) and the
    stroke arrives fast enough to rebound on its own (REBOUND_MIN_SPEED_MPS)."""
    if grip not in K.WAITING_GRIPS or not len(impacts):
        return np.zeros(len(impacts), dtype=bool)
    gaps = np.diff(impacts)
    prev = np.r_[np.inf, gaps]
    nxt = np.r_[gaps, np.inf]
    return (np.minimum(prev, nxt) >= K.REBOUND_FAST_INTERVAL_S) & (arrival_mps >= K.REBOUND_MIN_SPEED_MPS)


def stroke_model(timeline: Timeline, traj: TipTrajectory) -> StrokeModel:
    """The :class:`StrokeModel` of ``traj``'s scheduled impacts (on ``traj``'s clock)."""
    grip = timeline.grip
    by_index = {st.index: st for st in timeline.strokes}
    rate = float(traj.rate_hz)
    T = len(traj.t)
    out: list[StrokePhases] = []
    for h in ("R", "L"):
        if h not in traj.hands:
            continue
        row = traj.hands.index(h)
        sel = traj.impact_hand == row
        order = np.argsort(traj.impact_t[sel])
        imps = traj.impact_t[sel][order]
        ks = traj.impact_stroke[sel][order]
        points = traj.impact_point[sel][order]
        arrival = arrival_speeds(traj, row, imps)
        waits = rebound_policies(imps, grip, arrival)
        z = traj.tip[row, :, 2]
        n = len(imps)
        # contact and rebound end where the felt leaves / the fingers close again, never
        # past the hand's next impact
        nexts = np.r_[imps[1:], np.inf]
        contact_end = [min(float(ti) + K.FELT_CONTACT_S, float(nx)) for ti, nx in zip(imps, nexts)]
        rebound_end = [max(ce, min(float(ti) + K.GRIP_RELAX_AFTER_S, float(nx)))
                       for ti, ce, nx in zip(imps, contact_end, nexts)]
        # the approach starts at the top of the arc: the target's highest tick between
        # the previous rebound's end and the impact
        approach0 = []
        for j, ti in enumerate(imps):
            lo_t = rebound_end[j - 1] if j else 0.0
            ki = min(max(int(round(float(ti) * rate)), 0), T - 1)
            lo = min(max(int(math.ceil(lo_t * rate - 1e-9)), 0), ki)
            t0 = float(traj.t[lo + int(np.argmax(z[lo:ki + 1]))])
            approach0.append(min(max(t0, lo_t), float(ti)))
        for j in range(n):
            ti = imps[j]
            k = int(ks[j])
            st = by_index.get(k)
            mode = st.mode if st is not None else None
            prev_t = float(imps[j - 1]) if j else -math.inf
            next_t = float(nexts[j])
            wait = bool(waits[j])
            # the command's rebound shift (control._rebound_advance), by rebound policy: a
            # waiting hand's command keeps to the target (no shift, so no rise either)
            policy = "wait" if wait else "lead"
            A = 0.0 if wait else K.REBOUND_ADVANCE_S
            rise = 0.0 if wait else K.REBOUND_RISE_S
            early = 0.0 if wait else K.REBOUND_EARLY_S[grip]
            decay = float(min(K.REBOUND_DECAY_S, 0.5 * (next_t - ti)))
            decay = max(decay, 2.0 * abs(A))   # keeps t + a(t) increasing
            # the slow stroke's dip: up to SLOW_DIP_M at rest, none from SLOW_SPEED_MPS on,
            # at most SLOW_DIP_SPEED_FRACTION of the target's own arrival speed
            slow = K.SLOW_DIP_M[grip] * min(max(1.0 - float(arrival[j]) / K.SLOW_SPEED_MPS, 0.0), 1.0)
            ki = min(max(round(ti * traj.rate_hz), 0), T - 1)
            v_impact = max(0.0, -float(traj.vel[row, ki, 2]))
            # a dip d over the half-width w adds up to d pi / (2 w) to the arrival speed
            per_speed = 2.0 * K.IMPACT_DIP_HALF_WIDTH_S / math.pi
            slow = min(slow, K.SLOW_DIP_SPEED_FRACTION[grip] * v_impact * per_speed)
            # neither dip adds more than DIP_SPEED_FRACTION of the arrival: the marking is heard
            most = K.DIP_SPEED_FRACTION * v_impact * per_speed
            slow, dip = min(slow, most), min(float(K.IMPACT_DIP_M[grip]), most)
            rec0 = rebound_end[j]
            rec1 = approach0[j + 1] if j + 1 < n else rec0 + (rebound_end[j] - contact_end[j])
            out.append(StrokePhases(
                stroke=k, hand=h, grip=grip, mode=mode, drum=st.drum if st is not None else None,
                impact_s=float(ti), point=tuple(float(c) for c in points[j]),
                arrival_mps=float(arrival[j]), impact_mps=v_impact,
                previous_s=prev_t, next_s=next_t, free_s=float(ti) - prev_t,
                rebound=policy,
                approach=(approach0[j], float(ti)), contact=(float(ti), contact_end[j]),
                rebound_phase=(contact_end[j], rebound_end[j]), recovery=(rec0, max(rec0, rec1)),
                rebound_shift_s=float(A), rebound_rise_s=float(rise), rebound_early_s=float(early),
                rebound_decay_s=float(decay),
                dip_m=float(dip), slow_dip_m=float(slow),
                dip_window_s=(K.IMPACT_DIP_HALF_WIDTH_S, K.IMPACT_DIP_RELEASE_S),
                feedback_off_s=(K.FEEDBACK_OFF_BEFORE_S, K.FEEDBACK_OFF_AFTER_S),
                feedback_ramp_s=K.FEEDBACK_RAMP_S,
                grip_relax_s=(K.GRIP_RELAX_BEFORE_S, K.GRIP_RELAX_AFTER_S),
                ff_off_s=(K.FF_OFF_BEFORE_S, K.FF_OFF_AFTER_S) if wait else None,
            ))
    return StrokeModel(strokes=tuple(out), rate_hz=rate)
