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

* ``hybrid``: the target X_t is read at the task rate; a damped-least-squares IK on the
  kinematic layer, warm-started from the previous solution, gives q_t (with the
  null-space posture objective of :mod:`percscore.physics.ik`); q̇_t = J# Ẋ_t; and an
  inverse-dynamics feed-forward τ_ff = M(q_t) q̈_t + c(q_t, q̇_t) from ``mj_inverse`` on the
  kinematic layer removes the inertial lag the PD alone would have.
* ``id``: the thesis's "ID only" baseline: the whole target is converted to joint
  trajectories by the same IK offline (the analogue of tracking captured joint angles),
  then tracked by the joint PD with the velocity term, without τ_ff.

Lag compensation (strokes must land on time): the command at t is the target at
t + ``time_advance`` (the measured servo lag of each controller), and around each
scheduled impact the target dips ``impact_dip`` below the head (a smooth cos² bump), so
the mallet reaches the membrane with its downstroke speed at the scheduled instant
instead of decelerating just above it.  The values were tuned on the bundled examples;
docs/physics.md has the measured timing errors.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from percscore.physics import model_constants as C
from percscore.physics.ik import KinematicLayer
from percscore.physics.model import Scene
from percscore.types import Timeline, TipTrajectory

# Lag compensation per controller (s), and the impact dip (m) and its half-width (s).
TIME_ADVANCE_S = {"hybrid": -0.002, "id": 0.006}
IMPACT_DIP_M = 0.006
IMPACT_DIP_HALF_WIDTH_S = 0.015
IMPACT_DIP_RELEASE_S = 0.004
# Where a hand without any stroke rests its mallet tip (lab frame, m; x mirrored for L).
REST_TIP = (0.30, 0.30, 1.00)
# Hybrid only: gain of the Cartesian feedback term, and the smoothing of q̈_t (0..1].
CARTESIAN_GAIN = 0.7
FF_SMOOTHING = 0.5


@dataclass(frozen=True)
class Targets:
    """Commanded tip targets per task tick. x, v : (T, 2, 3) for hands (R, L) (advanced,
    with the impact dips); x_now : (T, 2, 3) where the tip should be at the tick itself,
    with the dips (what the Cartesian feedback compares the simulated tip with)."""

    x: np.ndarray
    v: np.ndarray
    x_now: np.ndarray
    dt: float


def _hermite(t: np.ndarray, p: np.ndarray, v: np.ndarray, tq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite interpolation of samples (t, p, v) at tq; p, v : (T, 3)."""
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


def prepare_targets(scene: Scene, timeline: Timeline, traj: TipTrajectory, control: str, settings) -> Targets:
    """The commanded targets: advanced in time, with the impact dips, at the task rate."""
    T = len(traj.t)
    dt = 1.0 / traj.rate_hz
    adv = TIME_ADVANCE_S[control] if settings.time_advance_s is None else settings.time_advance_s
    dip = IMPACT_DIP_M if settings.impact_dip_m is None else settings.impact_dip_m
    # ctrl is held for a whole tick: aim at the middle of it.
    out = []
    for tq in (traj.t + adv + dt / 2, traj.t):
        x = np.zeros((T, 2, 3))
        v = np.zeros((T, 2, 3))
        for col, h in enumerate(("R", "L")):
            if h not in traj.hands:
                s = 1.0 if h == "R" else -1.0
                x[:, col] = (s * REST_TIP[0], REST_TIP[1], REST_TIP[2])
                continue
            row = traj.hands.index(h)
            p, pv = _hermite(traj.t, traj.tip[row], traj.vel[row], tq)
            for ti in traj.impact_t[traj.impact_hand == row]:
                # cos² bump, slow in (IMPACT_DIP_HALF_WIDTH_S) and quick out (..._RELEASE_S):
                # once the felt has hit, the arm must not press on and strike twice.
                w = np.where(tq < ti, IMPACT_DIP_HALF_WIDTH_S, IMPACT_DIP_RELEASE_S)
                u = (tq - ti) / w
                on = np.abs(u) < 1
                p[on, 2] -= dip * np.cos(0.5 * math.pi * u[on]) ** 2
                pv[on, 2] += dip * 0.5 * math.pi / w[on] * np.sin(math.pi * u[on])
            x[:, col], v[:, col] = p, pv
        out.append((x, v))
    return Targets(x=out[0][0], v=out[0][1], x_now=out[1][0], dt=dt)


class Controller(abc.ABC):
    """Shared parts: the kinematic layer, the servo gains, writing ``ctrl``."""

    def __init__(self, scene: Scene, targets: Targets) -> None:
        self.scene = scene
        self.targets = targets
        self.layer = KinematicLayer(scene)
        m = scene.model
        hr, hl = scene.hands["R"], scene.hands["L"]
        self.act = np.concatenate([scene.trunk_act, hr.act, hl.act])
        self.kp = m.actuator_gainprm[self.act, 0].copy()
        self.kd = -m.actuator_biasprm[self.act, 2].copy()
        self.q = self.layer.seed()

    def initial_posture(self) -> np.ndarray:
        r = self.layer.settle(self.layer.seed(), self.targets.x[0])
        self.q = r.q
        return r.q.copy()

    def _write(self, d: mujoco.MjData, q: np.ndarray, qd: np.ndarray, tau: np.ndarray | None) -> None:
        u = q + self.kd * qd / self.kp
        if tau is not None:
            u = u + tau / self.kp
        d.ctrl[self.act] = u

    @abc.abstractmethod
    def apply(self, d: mujoco.MjData, k: int) -> None:
        """Write the servo commands for task tick ``k`` into ``d.ctrl``."""


class HybridController(Controller):
    """Online IK at the task rate + inverse-dynamics feed-forward + PD."""

    def __init__(self, scene: Scene, targets: Targets) -> None:
        super().__init__(scene, targets)
        self.di = mujoco.MjData(scene.model)
        self.qd_prev = np.zeros(17)
        self.qdd_prev = np.zeros(17)
        self.heads = [scene.hands["R"].head_geom, scene.hands["L"].head_geom]
        self.contact_flag = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)

    def initial_posture(self) -> np.ndarray:
        q0 = super().initial_posture()
        self.di.qpos[self.layer.qadr] = q0
        return q0

    def apply(self, d: mujoco.MjData, k: int) -> None:
        tg = self.targets
        r = self.layer.solve(self.q, tg.x[k])
        qd = r.pinv @ tg.v[k].reshape(6)
        # q̈_t by finite difference, low-passed: the target's velocity reversal at an impact
        # is the membrane's job, not a torque spike the arm should fight it with.
        qdd_raw = (qd - self.qd_prev) / tg.dt if k > 0 else np.zeros(17)
        qdd = self.qdd_prev + FF_SMOOTHING * (qdd_raw - self.qdd_prev)
        self.q, self.qd_prev, self.qdd_prev = r.q, qd, qdd
        # Cartesian feedback (thesis EQU 5.2: q_t = q + J^-1 (X_t - X)): the simulated tip's
        # error with respect to the target (trunk sway, the other arm's reactions, contact
        # rebounds) is mapped into joint space and added to the target posture.
        x_sim = d.geom_xpos[self.heads].copy()
        x_sim[:, 2] -= C.MALLET_HEAD_RADIUS_M
        e = (tg.x_now[k] - x_sim).reshape(6)
        q_cmd = np.clip(r.q + CARTESIAN_GAIN * (r.pinv @ e), self.layer.lower, self.layer.upper)
        m, di = self.scene.model, self.di
        di.qpos[self.layer.qadr] = r.q
        di.qvel[:] = 0.0
        di.qvel[self.layer.dadr] = qd
        di.qacc[:] = 0.0
        di.qacc[self.layer.dadr] = qdd
        saved = m.opt.disableflags
        m.opt.disableflags = saved | self.contact_flag
        mujoco.mj_inverse(m, di)
        m.opt.disableflags = saved
        self._write(d, q_cmd, qd, di.qfrc_inverse[self.layer.dadr])


class JointPDController(Controller):
    """Offline IK of the whole target, then joint PD tracking (no feed-forward torque)."""

    def __init__(self, scene: Scene, targets: Targets) -> None:
        super().__init__(scene, targets)
        self.q_ref = np.zeros((len(targets.x), 17))
        self.qd_ref = np.zeros((len(targets.x), 17))

    def initial_posture(self) -> np.ndarray:
        q0 = super().initial_posture()
        q = q0
        for k in range(len(self.targets.x)):
            r = self.layer.solve(q, self.targets.x[k])
            q = r.q
            self.q_ref[k] = q
            self.qd_ref[k] = r.pinv @ self.targets.v[k].reshape(6)
        return q0

    def apply(self, d: mujoco.MjData, k: int) -> None:
        self._write(d, self.q_ref[k], self.qd_ref[k], None)


def make_controller(control: str, scene: Scene, targets: Targets) -> Controller:
    return HybridController(scene, targets) if control == "hybrid" else JointPDController(scene, targets)
