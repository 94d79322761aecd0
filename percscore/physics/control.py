"""Controllers: hybrid IK + inverse dynamics + PD (default) and joint-PD-only (baseline).

Both drive the same MuJoCo servo actuators, one per joint, whose force is

    τ = k_s (q_t − q) + k_d (q̇_t − q̇) + τ_ff           (per joint, clipped to human limits)

written as ``ctrl = q_t + (k_d q̇_t + τ_ff) / k_s`` so MuJoCo evaluates it at every
simulation step while Python only updates ``ctrl`` at the task rate.  The gains are the
same for both controllers (as in the thesis's comparison, §5.2.3).

Gravity compensation: every arm and trunk body carries MuJoCo ``gravcomp="1"``, i.e. the
controller is assumed to know the gravity torques G(q) exactly and cancel them — the
feed-forward any PD-driven humanoid needs, otherwise the PD error would have to hold the
arm up (a stiff arm sagging by k_s^-1 G) and the strokes would land low.  It is applied
identically to both controllers.

* ``hybrid``: a damped-least-squares IK on the kinematic layer, warm-started from the
  previous tick's solution, tracks the target (with the null-space posture objective of
  :mod:`percscore.physics.ik`); q_t is that path with the shoulder and elbow low-passed
  and the forearm and wrist putting the tip back on target (the arm carries, the wrist
  strikes: ``KinematicLayer.hand_reversals_to_wrist``); q̇_t is the rate of q_t; an
  inverse-dynamics feed-forward
  τ_ff = M(q_t) q̈_t + c(q_t, q̇_t) from ``mj_inverse`` on the kinematic layer removes the
  inertial lag the PD alone would have; and the Cartesian feedback J#_t (X_t − X_sim)
  corrects what the dynamics did.  The kinematic layer follows the target alone (the
  thesis's T^K), so all of it but the feedback is computed for every tick before the
  simulation (:meth:`Controller.initial_posture`).
* ``id``: the thesis's "ID only" baseline: the whole target is converted to joint
  trajectories by the same kinematic layer offline (the analogue of tracking captured
  joint angles), then tracked by the joint PD with the thesis's velocity term
  q̇_t = J# Ẋ_t, without τ_ff.

Landing on time and rebounding (the thesis's weak spots, §6.3.1.2):

* time advance — the command at t is the target at t + ``TIME_ADVANCE_S`` (measured);
* rebound — a French hand "waits": it adds no inertial push to the reversal and lets the
  felt leave the head at the membrane's speed (its command keeps to the target); German and
  fast strokes lead: after each impact the command jumps ``REBOUND_ADVANCE_S`` ahead of the
  target and makes the time up before the next approach (:func:`_rebound_advance`);
* no inertial feed-forward from a waiting stroke's impact to ``FF_OFF_AFTER_S`` after it:
  the target's velocity reversal is the membrane's, not a torque the arm should add to it;
* grip relaxation — around each impact the finger fulcrum softens so the felt bounces off
  the head instead of being pressed on by a hand still coming down (no double strokes);
* no (vertical) Cartesian feedback around impacts — there the membrane reverses the mallet;
* impact dips (German strokes, slow strokes) — the target dips a few mm below the head;
* the trunk follows a slow planned lean and the tracked IK moves only the arms
  (:meth:`Controller._plan_trunk`);
* per-stroke corrections from a previous pass (``settings.corrections``, ``extra_dip``,
  ``shifts``; see ``simulation.run_simulation``).

Every number lives in :mod:`percscore.physics.control_constants` with its source; each
stroke's windows come from the stroke model (:mod:`percscore.physics.strokes`), made once
per score (docs/decisions/0180-stroke-model-and-control-constants.md).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from percscore.physics import control_constants as K, model_constants as C
from percscore.physics import ik
from percscore.physics.ik import KinematicLayer, full_pinv
from percscore.physics.model import Scene
from percscore.physics.strokes import stroke_model
from percscore.types import StrokeModel, Timeline, TipTrajectory



@dataclass(frozen=True)
class Targets:
    """Commanded tip targets per task tick. x, v : (T, 2, 3) for hands (R, L) (advanced,
    with the impact dips); x_now : (T, 2, 3) where the tip should be at the tick itself,
    with the dips (what the Cartesian feedback compares the simulated tip with)."""

    x: np.ndarray
    v: np.ndarray
    x_now: np.ndarray
    dt: float
    feedback: np.ndarray   # (T, 2) weight of the Cartesian feedback, 0 around impacts (above 1 in a dead stroke's hold)
    relax: np.ndarray      # (T, 2) bool: the fingers loosen the grip (around impacts)
    ff: np.ndarray | None = None  # (T, 2) weight of the inertial feed-forward (0 around impacts); None = 1
    impact_ticks: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))   # (N,) ticks of the scheduled impacts, sorted
    contact: "MalletContacts | None" = None   # the felt's contact per tick (mallet kinds, dead strokes); None: as built
    strokes: StrokeModel | None = None   # the stroke model the windows above were made from


def _hermite(t: np.ndarray, p: np.ndarray, v: np.ndarray, tq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite interpolation of samples (t, p, v) at tq; p, v : (T, 3).

    Evaluated PINV_CHUNK queries at a time: every step is per query, so the numbers are
    those of one whole-piece evaluation, without its ~15 (T, 3) temporaries at once."""
    n = len(tq)
    if n <= PINV_CHUNK:
        return _hermite_part(t, p, v, tq)
    x, xd = np.empty((n, 3)), np.empty((n, 3))
    for c in range(0, n, PINV_CHUNK):
        sl = slice(c, min(n, c + PINV_CHUNK))
        x[sl], xd[sl] = _hermite_part(t, p, v, tq[sl])
    return x, xd


def _hermite_part(t: np.ndarray, p: np.ndarray, v: np.ndarray, tq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    tq = np.clip(tq, t[0], t[-1])
    i = np.clip(((tq - t[0]) / dt).astype(int), 0, max(0, len(t) - 2))
    if len(t) < 2:
        return p[i].copy(), v[i].copy()
    s = ((tq - t[i]) / dt)[:, None]
    p0, p1, v0, v1 = p[i], p[i + 1], v[i] * dt, v[i + 1] * dt
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    x = h00 * p0 + h10 * v0 + h01 * p1 + h11 * v1
    dh00, dh10, dh01, dh11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    xd = (dh00 * p0 + dh10 * v0 + dh01 * p1 + dh11 * v1) / dt
    return x, xd


def _rebound_advance(t: np.ndarray, strokes) -> tuple[np.ndarray, np.ndarray]:
    """Extra time advance a(t) (s) and its derivative around each impact of one hand
    (``strokes``: its StrokePhases, in impact order).

    At each impact the command moves the stroke's ``rebound_shift_s`` along the target
    (a leading stroke's REBOUND_ADVANCE_S ahead; a waiting stroke's is 0, so it keeps to
    the target) over its ``rebound_rise_s``, centred ``rebound_early_s`` before the
    impact, and then makes the difference up linearly over ``rebound_decay_s``, before the
    next stroke's approach, so the approaches, which set the timing, are commanded with the
    plain advance.
    |shift| < rise / 1.5 keeps t + a(t) increasing through the change (the command slows
    down, never goes back); the decay is at least 2 |shift| for the same reason.
    """
    a = np.zeros_like(t)
    da = np.zeros_like(t)
    for st in strokes:
        A = st.rebound_shift_s
        if A == 0.0:
            continue
        ti, rise, early, decay = st.impact_s, st.rebound_rise_s, st.rebound_early_s, st.rebound_decay_s
        tc = ti - early
        t0, t1, t2 = tc - rise / 2, tc + rise / 2, tc + rise / 2 + decay
        # only the ticks in [t0, t2) change (t rises): found by bisection
        sl = slice(int(np.searchsorted(t, t0)), int(np.searchsorted(t, t2)))
        tw, aw, daw = t[sl], a[sl], da[sl]
        up = (tw >= t0) & (tw < t1)
        s = (tw[up] - t0) / rise
        aw[up] += A * (3 * s**2 - 2 * s**3)
        daw[up] += A * (6 * s - 6 * s**2) / rise
        down = (tw >= t1) & (tw < t2)
        aw[down] += A * (1 - (tw[down] - t1) / decay)
        daw[down] += -A / decay
    return a, da


def _learned_advance(t: np.ndarray, impacts: np.ndarray, strokes: np.ndarray,
                     corrections: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """Per-stroke advance L(t) (s) and its derivative from a first pass's timing errors.

    L is the stroke's measured lateness at its own impact, interpolated linearly between
    one hand's consecutive impacts and held before the first and after the last, so each
    approach is commanded that much earlier (or later) and the warped time stays monotonic.
    """
    if not corrections or not len(impacts):
        return np.zeros_like(t), np.zeros_like(t)
    order = np.argsort(impacts)
    ti = impacts[order]
    c = np.array([corrections.get(int(k), 0.0) for k in strokes[order]])
    L = np.interp(t, ti, c)
    return L, np.gradient(L, t) if len(t) > 1 else np.zeros_like(t)


def prepare_targets(scene: Scene, timeline: Timeline, traj: TipTrajectory, control: str, settings,
                    strokes: StrokeModel | None = None) -> Targets:
    """The commanded targets: advanced in time, with the impact dips, at the task rate.

    ``strokes``: the stroke model of ``traj`` (percscore.physics.strokes; made here when
    None), whose per-stroke windows every impact-relative term below reads.
    ``settings.corrections`` (stroke -> s) and ``settings.extra_dip`` (stroke -> m) come
    from a first pass (simulation.py's timing correction): how late each stroke landed,
    and a deeper dip for strokes that did not reach the head.
    """
    if strokes is None:
        strokes = stroke_model(timeline, traj)
    T = len(traj.t)
    dt = 1.0 / traj.rate_hz
    corrections = dict(settings.corrections)
    extra_dip = dict(settings.extra_dip)
    shifts = {k: (dx, dy) for k, dx, dy in settings.shifts}
    adv = K.TIME_ADVANCE_S[timeline.grip] if settings.time_advance_s is None else settings.time_advance_s
    dip_override = settings.impact_dip_m
    # ctrl is held for a whole tick: aim at the middle of it.
    out = []
    for warp in (True, False):
        x = np.zeros((T, 2, 3))
        v = np.zeros((T, 2, 3))
        for col, h in enumerate(("R", "L")):
            if h not in traj.hands:
                s = 1.0 if h == "R" else -1.0
                x[:, col] = (s * K.REST_TIP[0], K.REST_TIP[1], K.REST_TIP[2])
                continue
            row = traj.hands.index(h)
            hand = strokes.of_hand(h)
            imps = strokes.impacts(h)
            imp_strokes = np.array([st.stroke for st in hand], dtype=np.int64)
            if warp:
                lrn, dl = _learned_advance(traj.t, imps, imp_strokes, corrections)
                # the rebound's lead on the corrected clock: a correction reschedules its
                # stroke, and the lead keeps its place at the commanded impact (on the
                # plan's clock a stroke commanded 5 ms later had its lead start before its
                # dip's bottom, which the command then crossed 3x as fast: the felt stopped
                # short of the head; German first passes 68 -> 212 strokes missing)
                a, da = _rebound_advance(traj.t + lrn, hand)
                tq, rate = traj.t + adv + dt / 2 + a + lrn, (1.0 + da) * (1.0 + dl)
            else:
                # where the tip should be at the tick itself: the plan, moved by the same
                # per-stroke correction as the command (a correction reschedules its stroke;
                # against the unmoved plan the feedback pulled the approach back towards the
                # first pass's timing, and the arrival speed fell with the correction's size:
                # -2.4 / -7 / -16 % for a stroke moved 2 / 3 / 8 ms later, a mf legato at
                # 2.6 m/s; now -0 / -2 / -4 %), up to FEEDBACK_OFF_BEFORE_S: a larger one is a
                # stroke the first pass did not land near its time (a late or another
                # contact), and followed in full (a training score's 43 ms) it drove the felt
                # 15 mm into the head; beyond it the feedback keeps to the plan.  Both grips:
                # with the plan's reference, German correction passes left strokes 2-5 ms
                # off that the moved one lands (held-out timing p99 5.1 -> 1.3 ms, 0239)
                lrn, dl = _learned_advance(traj.t, imps, imp_strokes, {
                    k: min(max(c, -K.FEEDBACK_OFF_BEFORE_S), K.FEEDBACK_OFF_BEFORE_S) for k, c in corrections.items()})
                tq, rate = traj.t + lrn, 1.0 + dl
            p, pv = _hermite(traj.t, traj.tip[row], traj.vel[row], tq)
            pv = pv * rate[:, None]
            if shifts and len(imps):
                # a first pass's landing error on the head, removed stroke by stroke
                for c in range(2):
                    sh = np.array([-shifts.get(int(k), (0.0, 0.0))[c] for k in imp_strokes])
                    p[:, c] += np.interp(tq if warp else traj.t, imps, sh)
            # tq rises (the advances change slower than time): each dip's ticks are found by
            # bisection and only they are computed, the same numbers as over all T ticks
            rising = bool(np.all(np.diff(tq) > 0))
            for st in hand:
                # the grip's dip, or a slow, small stroke's (soft tuplets, German rests),
                # whichever is deeper: their servo lag would leave them grazing the head
                ti = st.impact_s
                dip_k = max(st.dip_m if dip_override is None else dip_override, st.slow_dip_m)
                dip_k += extra_dip.get(st.stroke, 0.0)
                # cos² bump, slow in and quick out (the stroke's dip_window_s):
                # once the felt has hit, the arm must not press on and strike twice.
                dip_in, dip_out = st.dip_window_s
                if rising:
                    sl = slice(max(0, int(np.searchsorted(tq, ti - dip_in)) - 1),
                               min(T, int(np.searchsorted(tq, ti + dip_out)) + 1))
                else:
                    sl = slice(0, T)
                tw = tq[sl]
                w = np.where(tw < ti, dip_in, dip_out)
                u = (tw - ti) / w
                on = np.abs(u) < 1
                ps, pvs = p[sl], pv[sl]
                ps[on, 2] -= dip_k * np.cos(0.5 * math.pi * u[on]) ** 2
                pvs[on, 2] += rate[sl][on] * dip_k * 0.5 * math.pi / w[on] * np.sin(math.pi * u[on])
            x[:, col], v[:, col] = p, pv
        out.append((x, v))
    # No Cartesian feedback around an impact: there the membrane, not the controller,
    # reverses the mallet, and feedback on the "missing" dip depth would press the felt
    # into the head and strike twice.
    fb = np.ones((T, 2))
    relax = np.zeros((T, 2), dtype=bool)
    ffw = np.ones((T, 2))
    for col, h in enumerate(("R", "L")):
        if h not in traj.hands:
            continue
        t = traj.t
        # each impact's windows by bisection (t rises); outside them the terms leave the
        # arrays as they are (the feedback's ramp is 1 there), so the same numbers as
        # computing over all T ticks
        for st in strokes.of_hand(h):
            ti = st.impact_s
            (fb0, fb1), (gr0, gr1) = st.feedback_off_s, st.grip_relax_s
            ramp = st.feedback_ramp_s
            reach = max(max(fb0, fb1) + ramp, gr0, gr1, *(st.ff_off_s or ())) + 2 * dt
            sl = slice(int(np.searchsorted(t, ti - reach)), int(np.searchsorted(t, ti + reach)))
            tw = t[sl]
            lo, hi = ti - fb0, ti + fb1
            dist = np.maximum(lo - tw, tw - hi)   # < 0 inside the window
            fb[sl, col] = np.minimum(fb[sl, col], np.clip(dist / ramp, 0.0, 1.0))
            relax[sl, col] |= (tw >= ti - gr0) & (tw <= ti + gr1)
            if st.ff_off_s is not None:
                f0, f1 = st.ff_off_s
                ffw[sl, col][(tw >= ti - f0) & (tw <= ti + f1)] = 0.0
    contact = mallet_contacts(scene, timeline, traj)
    if contact is not None:
        # A dead stroke's hold: the fingers close on the mallet (no grip relaxation) and
        # the Cartesian feedback keeps pressing the felt towards its target in the head
        # (off around other impacts lest it strike twice: here the felt must stay down).
        relax &= contact.firm == 0.0
        fb[contact.firm > 0] = K.DEAD_HOLD_FEEDBACK_GAIN / K.CARTESIAN_GAIN
        for x in (out[0][0], out[1][0]):   # the arm presses the felt into the head
            x[:, :, 2] -= C.DEAD_PRESS_M * contact.press
    # the impacts' ticks on the command's clock
    ticks = np.unique([min(max(int(np.round((st.impact_s - adv) * traj.rate_hz)), 0), T - 1)
                       for st in strokes.strokes]).astype(int)
    return Targets(x=out[0][0], v=out[0][1], x_now=out[1][0], dt=dt, feedback=fb, relax=relax,
                   impact_ticks=ticks, ff=ffw, contact=contact, strokes=strokes)


# Ticks per chunk where a per-tick (17, 6) J# is formed from its blocks for many ticks
# (a chunk of J# is 1.7 MB; two are formed side by side at a correction pass).
PINV_CHUNK = 2048
# Ticks whose feedback terms (gain J#, targets, weights) HybridController.apply forms at
# once: 0.2 MB, and a few hundred forming calls per 1 s of music instead of ~10 per tick.
APPLY_CHUNK = 256


class _PerTick:
    """A command array (per tick along the first axis) left unformed: :meth:`chunk`
    forms ticks ``sl`` with ``form(sl)``, the same numbers as forming it whole (every
    step is per tick).  What simulation._changed_ticks compares, a chunk at a time."""

    def __init__(self, n: int, form) -> None:
        self.n, self.form = n, form

    def __len__(self) -> int:
        return self.n

    def chunk(self, sl: slice) -> np.ndarray:
        return self.form(sl)


class Controller(abc.ABC):
    """Shared parts: the kinematic layer, the servo gains, writing ``ctrl``.

    The kinematic layer is driven by the target alone (it never reads the simulated
    state), so :meth:`initial_posture` computes it for every task tick before the loop:
    the trunk plan, q_t and J#_t (kept as its arm blocks); q̇_t (and, for the hybrid
    controller, q̈_t and τ_ff) are formed a chunk of ticks at a time and kept only as the
    ctrl offset they give (memory: docs/decisions/0015-physics-memory-layout.md).  Per tick
    the loop then only writes ``ctrl`` (:meth:`apply`) and, when it changes, the fulcrum
    stiffness (:meth:`grip`).
    """

    # The velocity reference q̇_t: the rate of q_t (True; docs/decisions/0005-velocity-reference.md) or the
    # thesis's J#_t Ẋ_t with the trunk's planned rates (False: the ID-only baseline).
    PATH_RATE = True

    def __init__(self, scene: Scene, targets: Targets, previous: "Controller | None" = None) -> None:
        self.scene = scene
        self.targets = targets
        self.layer = KinematicLayer(scene)
        m = scene.model
        hr, hl = scene.hands["R"], scene.hands["L"]
        self.act = np.concatenate([scene.trunk_act, hr.act, hl.act])
        # where apply writes d.ctrl: a slice when the servos are consecutive (a basic
        # assignment, not a scatter, at every tick)
        a0 = int(self.act[0])
        self._ctrl_at = (slice(a0, a0 + len(self.act)) if np.array_equal(self.act, np.arange(a0, a0 + len(self.act)))
                         else self.act)
        self.kp = m.actuator_gainprm[self.act, 0].copy()
        self.kd = -m.actuator_biasprm[self.act, 2].copy()
        self.q = self.layer.seed()
        self.fulcrum_jnt = [int(m.dof_jntid[scene.hands[h].fulcrum_dof]) for h in ("R", "L")]
        self.k_grip = m.jnt_stiffness[self.fulcrum_jnt].copy()
        # fulcrum stiffness per tick, and the ticks where it changes (written only there)
        self.grip_k = np.where(targets.relax, K.GRIP_RELAX_STIFFNESS, 1.0) * self.k_grip   # (T, 2)
        self.grip_change = np.r_[True, np.any(self.grip_k[1:] != self.grip_k[:-1], axis=1)]
        # the felt's contact (mallet kinds, dead strokes), None when as built; a dead
        # stroke's closed fingers damp the fulcrum (its damping per tick, grip_c)
        self.contacts = None if targets.contact is None else ContactWriter(scene, targets.contact)
        self.fulcrum_dof = [scene.hands[h].fulcrum_dof for h in ("R", "L")]
        self.c_grip = m.dof_damping[self.fulcrum_dof].copy()
        self.fulcrum_qpos = [scene.hands[h].fulcrum_qpos for h in ("R", "L")]
        self.ref_grip = m.qpos_spring[self.fulcrum_qpos].copy()
        self.grip_c = self.grip_ref = None
        if targets.contact is not None and targets.contact.firm.any():
            firm = targets.contact.firm
            self.grip_c = np.where(firm > 0, C.DEAD_FULCRUM_DAMPING_RATIO / C.FULCRUM_DAMPING_RATIO, 1.0) * self.c_grip
            self.grip_ref = self.ref_grip + firm * math.radians(C.DEAD_FULCRUM_TURN_DEG)
            self.grip_change |= np.r_[True, np.any(self.grip_c[1:] != self.grip_c[:-1], axis=1)
                                      | np.any(self.grip_ref[1:] != self.grip_ref[:-1], axis=1)]
        # A correction pass (previous: the controller of the pass it corrects) keeps that
        # pass's initial pose and trunk plan: the slow lean does not depend on a few ms of
        # timing correction, and so the commands differ only around corrected strokes.
        self.previous = previous

    def grip(self, k: int, force: bool = False) -> None:
        """Set the finger-fulcrum stiffness of both hands for task tick ``k`` (where it
        changes, or always with ``force``)."""
        if force or self.grip_change[k]:
            self.scene.model.jnt_stiffness[self.fulcrum_jnt] = self.grip_k[k]
            if self.grip_c is not None:
                self.scene.model.dof_damping[self.fulcrum_dof] = self.grip_c[k]
                self.scene.model.qpos_spring[self.fulcrum_qpos] = self.grip_ref[k]
        if self.contacts is not None:
            self.contacts.write(k, force)

    def initial_posture(self) -> np.ndarray:
        """The pose at tick 0 (17,); also computes the kinematic layer for every tick."""
        tg = self.targets
        if self.previous is None:
            r = self.layer.settle(self.layer.seed(), tg.x[0])
            self.trunk_plan = self._plan_trunk(r.q)
            self.trunk_ref, self.trunk_vel, poses, pose_ticks = self.trunk_plan
            q = r.q.copy()
            q[:3] = self.trunk_ref[0]
            q0 = self.layer.settle(q, tg.x[0], trunk=self.trunk_ref[0]).q
        else:
            self.trunk_plan = self.previous.trunk_plan
            self.trunk_ref, self.trunk_vel, poses, pose_ticks = self.trunk_plan
            q0 = self.previous.q0.copy()
        # q_k = solve(q_{k-1}, x_k) with the trunk on its plan, warm-started tick after tick
        prev = self.previous
        track = self.layer.track(q0, tg.x, self.trunk_ref, poses, pose_ticks,
                                 reuse=None if prev is None else (prev.targets.x, prev.track))
        lean = self._reach_lean(track) if prev is None else None
        if lean is not None:
            # where the arms alone, the trunk on its plan, do not reach the target, the
            # trunk leans there as the full IK does, within its own bandwidth; a correction
            # pass keeps this plan (self.trunk_plan)
            self.trunk_ref = self.trunk_ref + lean
            self.trunk_vel = np.gradient(self.trunk_ref, tg.dt, axis=0)
            self.trunk_plan = (self.trunk_ref, self.trunk_vel, poses, pose_ticks)
            track = self.layer.track(q0, tg.x, self.trunk_ref, poses, pose_ticks)
        self.track = track
        # the arm carries, the wrist strikes (ik.REVERSAL_METRIC)
        # (a correction pass re-solves only the ticks whose inputs changed)
        # (a correction pass re-solves only the ticks whose inputs changed); a dead
        # stroke's arm keeps its tracked path through the hold, where it presses the felt
        # into the head (0087)
        keep = None if tg.contact is None or not tg.contact.firm.any() else _holds_kept(tg.contact.firm, tg.dt)
        reuse = None
        if prev is not None:
            changed = np.any(track.q != prev.track.q, axis=1) | np.any(tg.x != prev.targets.x, axis=(1, 2))
            reuse = (changed, prev.q_t)
        self.q_t = self.layer.hand_reversals_to_wrist(track.q, tg.x, tg.dt, keep=keep, reuse=reuse)   # (T, 17)
        # J#_t as its two arm blocks (T, 2, 7, 3) (the trunk is held: ik.BatchIK);
        # pinv(k) rebuilds one tick's (17, 6) matrix
        self.pinv_arms = track.pinv_arms
        self.q0 = q0
        self.q = q0.copy()
        return q0.copy()

    def _qd(self, sl: slice) -> np.ndarray:
        """q̇_t (n, 17) rad/s for the ticks ``sl``: the rate of q_t (central differences),
        or with PATH_RATE False the thesis's J#_t Ẋ_t; the trunk's: its plan's rates.
        Every tick's value reads q_t at its neighbours only, so a chunk gives the numbers
        of the whole piece.  Formed where needed, a chunk at a time, not kept: (T, 17)
        per controller."""
        q, dt = self.q_t, self.targets.dt
        T, n = len(q), sl.stop - sl.start
        if self.PATH_RATE:
            a, b = max(0, sl.start - 1), min(T, sl.stop + 1)
            qd = np.gradient(q[a:b], dt, axis=0)[sl.start - a:sl.start - a + n] if b - a > 1 else np.zeros((n, 17))
        else:
            ks = np.arange(sl.start, sl.stop)
            qd = np.einsum("tij,tj->ti", full_pinv(self.pinv_arms[ks]), self.targets.v[ks].reshape(n, 6))
        qd[:, :3] = self.trunk_vel[sl]
        return qd

    def pinv(self, k: int) -> np.ndarray:
        """J#_t (17, 6) at task tick ``k`` (see ik.full_pinv)."""
        return full_pinv(self.pinv_arms[k])

    def _reach_lean(self, track) -> np.ndarray | None:
        """(T, 3) rad to add to the trunk plan, or None where the arms reach every target.

        Out of reach: a target farther from its shoulder than the tracked arm got, by more
        than REACH_TOLERANCE_M.  At the worst tick of each run of such ticks, the trunk of
        the full IK (trunk free, TRUNK_PLAN_ITERATIONS from the tracked pose) minus the
        plan's, spread as a cos² bump of half-width REACH_LEAN_HALF_WIDTH_S (where bumps
        overlap, their weighted mean), kept within the trunk's joint limits."""
        tg = self.targets
        T = len(tg.x)
        kin = self.layer.kinematics(track.q)
        # out of reach: the target farther from the shoulder than the arm got
        miss = (np.linalg.norm(tg.x - kin["shoulder"], axis=2)
                - np.linalg.norm(kin["tip"] - kin["shoulder"], axis=2)).max(axis=1)
        bad = np.flatnonzero(miss > K.REACH_TOLERANCE_M)
        if not len(bad):
            return None
        runs = np.split(bad, np.flatnonzero(np.diff(bad) > 1) + 1)
        half = K.REACH_LEAN_HALF_WIDTH_S / tg.dt
        num, den = np.zeros((T, 3)), np.zeros(T)
        for r in runs:
            k = int(r[np.argmax(miss[r])])
            q = self.layer.settle(track.q[k], tg.x[k], iterations=K.TRUNK_PLAN_ITERATIONS).q
            d = q[:3] - self.trunk_ref[k]
            lo, hi = max(0, int(k - half)), min(T, int(k + half) + 1)
            u = (np.arange(lo, hi) - k) / half
            w = np.cos(0.5 * math.pi * u) ** 2
            num[lo:hi] += w[:, None] * d
            den[lo:hi] += w
        lean = num / np.maximum(den, 1.0)[:, None]
        lo_t, hi_t = self.layer.lower[:3], self.layer.upper[:3]
        return np.clip(self.trunk_ref + lean, lo_t, hi_t) - self.trunk_ref

    def _plan_trunk(self, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Trunk angles (T, 3) rad and their rates (T, 3) rad/s: the full IK's trunk at
        the impacts, interpolated and smoothed (see TRUNK_SMOOTH_S); and those full poses
        (S, 17) with their ticks (S,)."""
        from scipy.interpolate import PchipInterpolator

        tg = self.targets
        T = len(tg.x)
        ks = np.unique(np.r_[0, tg.impact_ticks, T - 1])
        # q_j = solve(q_{j-1}, x at impact j, 8 iterations, trunk free), in blocks side by side
        samples = self.layer.track(q0, tg.x[ks], None, q0[None], np.zeros(1, dtype=int),
                                   iterations=K.TRUNK_PLAN_ITERATIONS, warmup=K.TRUNK_PLAN_WARMUP,
                                   block=K.TRUNK_PLAN_BLOCK).q
        t = np.arange(T)
        trunk = samples[:, :3]
        raw = PchipInterpolator(ks, trunk, axis=0)(t) if len(ks) > 1 else np.repeat(trunk, T, axis=0)
        w = max(1, int(round(K.TRUNK_SMOOTH_S / tg.dt)) | 1)
        pad = np.pad(raw, ((w // 2, w // 2), (0, 0)), mode="edge")
        ker = np.ones(w) / w
        ref = np.stack([np.convolve(pad[:, c], ker, mode="valid") for c in range(3)], axis=1)
        return ref, np.gradient(ref, tg.dt, axis=0), samples, ks

    def _ctrl_offset(self, qd: np.ndarray, tau: np.ndarray | None) -> np.ndarray:
        """(k_d q̇_t + τ_ff) / k_s per tick: ctrl = q_cmd + this (see the module docstring)."""
        u = self.kd * qd / self.kp
        if tau is not None:
            u = u + tau / self.kp
        return u

    @abc.abstractmethod
    def apply(self, d: mujoco.MjData, k: int, x_sim: np.ndarray) -> None:
        """Write the servo commands for task tick ``k`` into ``d.ctrl``; ``x_sim`` (6,) m:
        the simulated felt centres (R, L) at the tick."""

    @abc.abstractmethod
    def commands(self) -> dict[str, np.ndarray]:
        """Everything ``apply`` and ``grip`` use, per tick (first axis): two passes whose
        commands agree on a tick command the same there."""


class HybridController(Controller):
    """The kinematic layer (q_t, J#_t, q̇_t) + inverse-dynamics feed-forward + PD, with
    the Cartesian feedback J#_t (X_t − X_sim), the one term that reads the simulation."""

    def __init__(self, scene: Scene, targets: Targets, previous: Controller | None = None) -> None:
        super().__init__(scene, targets, previous)
        self.heads = [scene.hands["R"].head_geom, scene.hands["L"].head_geom]
        # joints of each arm in the 17-vector (trunk first, then R, then L)
        nt, na = len(scene.trunk_act), len(scene.hands["R"].act)
        self.arm_slices = (slice(nt, nt + na), slice(nt + na, nt + 2 * na))
        self.contact_flag = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)

    def initial_posture(self) -> np.ndarray:
        q0 = super().initial_posture()
        tg = self.targets
        T = len(tg.x)
        # τ_ff = M(q_t) q̈_t + c(q_t, q̇_t): mj_inverse on the kinematic layer, contacts
        # off, folded into the ctrl offset; a chunk of ticks at a time, so neither q̇_t,
        # q̈_t nor τ_ff is kept for every tick (3 x 136 bytes per tick per controller)
        m = self.scene.model
        di = mujoco.MjData(m)
        dadr, qadr = self.layer.dadr, self.layer.qadr
        self.offset = offset = np.empty((T, 17))
        prev = self.previous
        # a correction pass: where q_t, q̇_t and q̈_t are those of the corrected pass, so
        # are τ_ff and the offset (recomputed here for that pass, the same numbers)
        old = None if prev is None else prev._dynamics()
        # (MjData's arrays bound once: views valid for di's life).  Per tick the whole
        # qpos/qvel/qacc rows are copied in and qfrc_inverse out (slice copies, ~3x cheaper
        # than scattering the 17 joints into them; mj_inverse itself is ~11 us a tick): the
        # rows are laid out per chunk, the joints outside the kinematic layer (the mallet
        # fulcrums) at what di holds for them, qpos0 and zero rates, as before.
        qpos_i, qvel_i, qacc_i, qfrc_i = di.qpos, di.qvel, di.qacc, di.qfrc_inverse
        inverse, q_t = mujoco.mj_inverse, self.q_t
        qpos_rest = qpos_i.copy()
        saved = m.opt.disableflags
        m.opt.disableflags = saved | self.contact_flag
        try:
            for sl, qd, qdd in self._dynamics():
                if old is None:
                    rows = np.arange(sl.stop - sl.start)
                else:
                    _, pqd, pqdd = next(old)
                    offset[sl] = prev.offset[sl]
                    rows = np.flatnonzero(np.any(self.q_t[sl] != prev.q_t[sl], axis=1) | np.any(qd != pqd, axis=1)
                                          | np.any(qdd != pqdd, axis=1))
                if not len(rows):
                    continue
                n = len(rows)
                pos = np.tile(qpos_rest, (n, 1))
                pos[:, qadr] = q_t[sl.start + rows]
                vel, acc = np.zeros((n, m.nv)), np.zeros((n, m.nv))
                vel[:, dadr], acc[:, dadr] = qd[rows], qdd[rows]
                frc = np.empty((n, m.nv))
                for qp, qv, qa, f in zip(pos, vel, acc, frc):
                    qpos_i[:] = qp
                    qvel_i[:] = qv
                    qacc_i[:] = qa
                    inverse(m, di)
                    f[:] = qfrc_i
                offset[sl.start + rows] = self._ctrl_offset(qd[rows], frc[:, dadr])
        finally:
            m.opt.disableflags = saved
        # Cartesian feedback: the gain times J#_t, the target where the tip should be now
        # and the weight per axis are formed per tick in apply (kept for every tick they
        # were 1 kB per tick per controller, two controllers alive at a correction pass)
        self.keep_xy = K.FEEDBACK_KEEP_XY[self.scene.grip]
        self._chunk0, self._chunk_w = 0, np.zeros((0, 6))   # apply's chunk of per-tick terms: none yet
        self.lower, self.upper = self.layer.lower, self.layer.upper
        self.previous = None   # no chain of passes kept alive
        return q0

    def _dynamics(self):
        """Yield (ticks slice, q̇_t (n, 17), q̈_t (n, 17)) chunk after chunk, in order.

        q̈_t by finite difference, low-passed: the target's velocity reversal at an impact
        is the membrane's job, not a torque spike the arm should fight it with; and none
        around the impacts where the hand waits for the rebound (Targets.ff).  The
        difference and the low-pass carry over from chunk to chunk, so the numbers are
        those of the whole-piece recursion."""
        tg = self.targets
        T = len(tg.x)
        last = None
        prev = [0.0] * 17
        for c in range(0, T, PINV_CHUNK):
            sl = slice(c, min(T, c + PINV_CHUNK))
            qd = self._qd(sl)
            raw = np.zeros_like(qd)
            raw[1:] = (qd[1:] - qd[:-1]) / tg.dt
            if last is not None:
                raw[0] = (qd[0] - last) / tg.dt
            if tg.ff is not None:
                for col, arm in enumerate(self.arm_slices):
                    raw[:, arm] *= tg.ff[sl, col][:, None]
            # the low-pass y_i = y_(i-1) + FF_SMOOTHING (raw_i - y_(i-1)), column by column in
            # Python floats: the same IEEE operations as on (17,) rows tick by tick, so the
            # same numbers, at 2x less cost than three NumPy calls per tick
            a = K.FF_SMOOTHING
            cols = raw.T.tolist()
            for col, y in zip(cols, prev):
                for i, r in enumerate(col):
                    y = y + a * (r - y)
                    col[i] = y
            qdd = np.ascontiguousarray(np.array(cols).T)
            prev = qdd[-1].tolist()
            last = qd[-1].copy()
            yield sl, qd, qdd

    def _gain_pinv(self, sl: slice) -> np.ndarray:
        """CARTESIAN_GAIN J#_t (n, 17, 6) for ticks ``sl``."""
        return K.CARTESIAN_GAIN * full_pinv(self.pinv_arms[sl])

    def _x_now(self, sl: slice) -> np.ndarray:
        """(n, 6) m: the felt centres (R, L) where the tips should be at ticks ``sl``."""
        x = self.targets.x_now[sl].copy()
        x[:, :, 2] += C.MALLET_HEAD_RADIUS_M
        return x.reshape(len(x), 6)

    def _fb_w(self, sl: slice) -> np.ndarray:
        """(n, 6): the feedback's weight per axis at ticks ``sl`` (0 around impacts)."""
        w = np.repeat(self.targets.feedback[sl][:, :, None], 3, axis=2)
        if self.keep_xy:
            np.maximum(w[:, :, :2], 1.0, out=w[:, :, :2])
        return w.reshape(len(w), 6)

    def commands(self) -> dict[str, np.ndarray]:
        T = len(self.q_t)
        return dict(q=self.q_t, gain_pinv=_PerTick(T, self._gain_pinv), offset=self.offset,
                    x_now=_PerTick(T, self._x_now), fb_w=_PerTick(T, self._fb_w), grip=self.grip_k)

    def apply(self, d: mujoco.MjData, k: int, x_sim: np.ndarray) -> None:
        # Cartesian feedback (thesis EQU 5.2: q_t = q + J^-1 (X_t - X)): the simulated tip's
        # error with respect to the target (trunk sway, the other arm's reactions, contact
        # rebounds) is mapped into joint space and added to the target posture.
        # The gain times J#_t, the felt centre's target and the per-axis weight are formed
        # for APPLY_CHUNK ticks at a time (_gain_pinv, _x_now, _fb_w: the numbers the
        # per-tick expressions give), so a tick costs a handful of NumPy calls.
        i = k - self._chunk0
        if not 0 <= i < len(self._chunk_w):
            self._form_chunk(k)
            i = 0
        e = (self._chunk_x[i] - x_sim) * self._chunk_w[i]
        q_cmd = self.q_t[k] + self._chunk_gp[i] @ e
        np.maximum(q_cmd, self.lower, out=q_cmd)
        np.minimum(q_cmd, self.upper, out=q_cmd)
        q_cmd += self.offset[k]
        d.ctrl[self._ctrl_at] = q_cmd

    def _form_chunk(self, k: int) -> None:
        sl = slice(k, min(len(self.q_t), k + APPLY_CHUNK))
        self._chunk0 = k
        self._chunk_gp, self._chunk_x, self._chunk_w = self._gain_pinv(sl), self._x_now(sl), self._fb_w(sl)


class JointPDController(Controller):
    """Offline IK of the whole target, then joint PD tracking (no feed-forward torque)."""

    # Not yet for the baseline: with the rate of q_t as its velocity reference it lands
    # 1-3 ms early throughout (examples' first pass: mean -1.7 ms, rolls -2.9 ms with
    # contacts up to 7.7 ms) and its lag compensation would need retuning (not done).
    PATH_RATE = False

    def initial_posture(self) -> np.ndarray:
        q0 = super().initial_posture()
        T = len(self.q_t)
        self.u = u = np.empty((T, 17))
        for c in range(0, T, PINV_CHUNK):
            sl = slice(c, min(T, c + PINV_CHUNK))
            u[sl] = self.q_t[sl] + self._ctrl_offset(self._qd(sl), None)
        self.previous = None   # no chain of passes kept alive
        return q0

    def commands(self) -> dict[str, np.ndarray]:
        return dict(u=self.u, grip=self.grip_k)

    def apply(self, d: mujoco.MjData, k: int, x_sim: np.ndarray) -> None:
        d.ctrl[self._ctrl_at] = self.u[k]


def make_controller(control: str, scene: Scene, targets: Targets, previous: Controller | None = None) -> Controller:
    """The controller of ``control``; ``previous``: that of the pass this one corrects."""
    cls = HybridController if control == "hybrid" else JointPDController
    return cls(scene, targets, previous)


# ===== mallet kinds and dead strokes: the felt's contact ---------------------------------
# The felt-membrane contact of the mallets in hand (``mallets KIND``: model.membrane_solref,
# the mallet body's mass and inertia model.mallet_inertial) and, through a dead stroke's
# hold, a contact that does not spring back on that drum (model_constants.DEAD_DAMPRATIO)
# with the fingers closed (no grip relaxation).  Written into the model at the ticks
# where they change (Controller.grip); a score with neither keeps the model as built.


def _holds_kept(firm: np.ndarray, dt: float) -> np.ndarray:
    """(T, 2) in [0, 1]: how much of each arm keeps its tracked path (see
    KinematicLayer.hand_reversals_to_wrist) given MalletContacts.firm: all of it through a
    dead stroke's hold, reached linearly over the shoulder's REVERSAL_SMOOTH_S from the
    impact (the approach stays the free stroke's, so it arrives as fast) and left as
    linearly after the let-go."""
    n = max(1, int(round(float(np.max(ik.REVERSAL_SMOOTH_S)) / dt)))
    ramp = np.arange(1, n + 1) / n
    keep = np.zeros(firm.shape)
    for col in range(firm.shape[1]):
        on = np.r_[False, firm[:, col] > 0, False]
        starts, ends = np.flatnonzero(on[1:] & ~on[:-1]), np.flatnonzero(~on[1:] & on[:-1])
        for k0, k1 in zip(starts, ends):
            w = np.ones(k1 - k0)
            w[:min(n, k1 - k0)] = ramp[:min(n, k1 - k0)]
            keep[k0:k1, col] = np.maximum(keep[k0:k1, col], w)
            tail = ramp[::-1][1:] * w[-1]
            m = min(len(tail), len(keep) - k1)
            keep[k1:k1 + m, col] = np.maximum(keep[k1:k1 + m, col], tail[:m])
    return keep


@dataclass(frozen=True)
class MalletContacts:
    """The felt's contact per task tick: ``rows`` (T,) index into ``states``, each a
    (mallet kind, drums held by a dead stroke) pair (row 0: general, none: the model as
    built); ``firm`` (T, 2) in [0, 1]: how firmly a hand (R, L) holds a dead stroke's
    mallet on the head (1 from the impact to the let-go, easing to 0 on the way back);
    ``press`` (T, 2) in [0, 1]: the share of DEAD_PRESS_M its command lies under the head
    (rising over the felt's contact, then as ``firm``)."""

    rows: np.ndarray
    states: tuple[tuple[str, tuple[str, ...]], ...]
    firm: np.ndarray
    press: np.ndarray


def mallet_contacts(scene: Scene, timeline: Timeline, traj: TipTrajectory) -> MalletContacts | None:
    """The :class:`MalletContacts` of ``traj`` (the trajectory the simulator plays, a
    pre-roll included), or None when the score changes neither mallets nor holds a dead
    stroke.  Times of the score are placed on ``traj``'s clock by its impacts' offset from
    their strokes (the pre-roll)."""
    from percscore.gestures.muffle import dead_holds

    holds = dead_holds(timeline)
    changes = sorted(timeline.mallets, key=lambda c: c.time_s)
    if not holds and all(c.kind == "general" for c in changes):
        return None
    T, rate = len(traj.t), float(traj.rate_hz)
    times = {st.index: st.time_s for st in timeline.strokes}
    pre = [traj.impact_t[i] - times[int(k)] for i, k in enumerate(traj.impact_stroke) if int(k) in times]
    pre_s = round(float(np.median(pre)) * rate) / rate if pre else 0.0
    kind = np.zeros(T, dtype=np.int64)   # index into MALLET_KINDS order of appearance
    kinds = ["general"]
    for c in changes:
        if c.kind not in kinds:
            kinds.append(c.kind)
        # (a change at the start holds from the first tick: the pre-roll's mallets too)
        k0 = int(np.searchsorted(traj.t, c.time_s + pre_s - 1e-9)) if c.time_s > 0 else 0
        kind[k0:] = kinds.index(c.kind)
    dead = np.zeros((T, len(scene.placements)), dtype=bool)
    drum_ids = [p.drum.id for p in scene.placements]
    firm = np.zeros((T, 2))
    press = np.zeros((T, 2))
    for m, (a, b, c, d) in holds:
        s = timeline.strokes[m.stroke]
        lo, hi = a - K.DEAD_CONTACT_BEFORE_S, d
        for o in timeline.strokes:   # the other hand's strokes on that drum rebound as usual
            if o.drum == s.drum and o.hand != s.hand and lo - K.DEAD_OTHER_S < o.time_s < hi + K.DEAD_OTHER_S:
                hi = min(hi, o.time_s - K.DEAD_OTHER_S)
        k0, k1 = np.searchsorted(traj.t, [lo + pre_s, hi + pre_s])
        dead[k0:k1, drum_ids.index(s.drum)] = True
        # the fingers close over the felt's contact (impact to pressed, as the arm's press
        # comes in), hold to the let-go, and let go over the way back (their turn eased out
        # with a quintic smoothstep, no torque step).  Closed in one step at the impact's
        # tick, the turn drove the head down before a felt landing within that tick touched:
        # a dead stroke arrived faster than the same stroke free (on generated scores 1.26x
        # at the 95th percentile, 1.12x now; 0218).
        f0, f1, f2 = np.searchsorted(traj.t, [a + pre_s, c + pre_s, d + pre_s])
        col = HANDS_ORDER.index(s.hand)
        u = np.clip((traj.t[f1:f2] - (c + pre_s)) / (d - c), 0.0, 1.0)
        ramp = np.clip((traj.t[f0:f1] - (a + pre_s)) / (b - a), 0.0, 1.0)
        firm[f0:f1, col] = np.maximum(firm[f0:f1, col], ramp)
        firm[f1:f2, col] = np.maximum(firm[f1:f2, col], 1.0 - u ** 3 * (10 - 15 * u + 6 * u * u))
        press[f0:f1, col] = np.maximum(press[f0:f1, col], ramp)
        press[f1:f2, col] = np.maximum(press[f1:f2, col], firm[f1:f2, col])
    states: dict[tuple[str, tuple[str, ...]], int] = {("general", ()): 0}
    rows = np.empty(T, dtype=np.int64)
    codes = kind * (1 << len(drum_ids)) + (dead * (1 << np.arange(len(drum_ids)))).sum(axis=1)
    for code in np.unique(codes):
        k, bits = divmod(int(code), 1 << len(drum_ids))
        key = (kinds[k], tuple(i for j, i in enumerate(drum_ids) if bits >> j & 1))
        rows[codes == code] = states.setdefault(key, len(states))
    return MalletContacts(rows=rows, states=tuple(states), firm=firm, press=press)


HANDS_ORDER = ("R", "L")


class ContactWriter:
    """Writes a :class:`MalletContacts`' states into the model: each state's membrane
    solref and mallet body inertial prepared once, written at the ticks where the state
    changes (:meth:`write`, called by Controller.grip), the built values put back by
    :meth:`restore`."""

    def __init__(self, scene: Scene, contact: MalletContacts) -> None:
        from percscore.physics.model import mallet_inertial, membrane_solref

        self.m = m = scene.model
        self.rows = contact.rows
        self.change = np.r_[True, contact.rows[1:] != contact.rows[:-1]]
        membranes = {did: g for g, (did, surface) in scene.geom_drum.items() if surface == "membrane"}
        self.bodies = [scene.hands[h].mallet_body for h in HANDS_ORDER]
        inertial = {k: mallet_inertial(k) for k in {k for k, _ in contact.states}}
        self.values = [({g: membrane_solref(kind, did in held) for did, g in membranes.items()}, inertial[kind])
                       for kind, held in contact.states]
        b = self.bodies[0]
        self.built = ({g: m.geom_solref[g].copy() for g in membranes.values()},
                      (float(m.body_mass[b]), m.body_ipos[b].copy(), m.body_iquat[b].copy(), m.body_inertia[b].copy()))

    def write(self, k: int, force: bool = False) -> None:
        """The contact state of task tick ``k`` (where it changes, or always with ``force``)."""
        if force or self.change[k]:
            self._put(self.values[int(self.rows[k])])

    def restore(self) -> None:
        self._put(self.built)

    def _put(self, values) -> None:
        m = self.m
        solref, (mass, ipos, iquat, inertia) = values
        for g, v in solref.items():
            m.geom_solref[g] = v
        for b in self.bodies:
            m.body_mass[b] = mass
            m.body_ipos[b] = ipos
            m.body_iquat[b] = iquat
            m.body_inertia[b] = inertia
