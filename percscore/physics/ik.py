"""Damped-least-squares inverse kinematics on the kinematic layer (thesis §5.2.2.2).

The kinematic layer T^K is a second ``MjData`` on the same model: joint angles are set
there and only ``mj_kinematics``/``mj_comPos`` run, so the IK never disturbs the
simulated state T^D.  One IK problem covers the trunk (3 joints, shared) and both arms
(7 each): 17 joints for two 3-D tasks (the two mallet tips), so 11 redundant degrees of
freedom remain.  The thesis used none of them and its elbows and shoulders moved too much
(§5.2.3.1, §6.2.2); here they serve two things:

* a joint-space metric W (weighted pseudo-inverse): the trunk is "expensive" so the
  player leans and twists only as far as a drum needs, the arm joints share the rest;
* a posture objective projected into the null space of the tip tasks::

      dq = J# e  +  (I - J# J) dq_posture
      J# = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1      (damped least squares, [Wam86])
      dq_posture = k_e Je+ (elbow* - elbow) + k_q P (q_pref - q)

  ``elbow*`` keeps each elbow low and close to the body (the percussion teacher's remark),
  ``q_pref`` holds the grip's forearm rotation and a neutral wrist (French: thumbs up;
  German: palm down), so the same tip path yields different wrist/forearm postures.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from percscore.physics import anthropometry_constants as A
from percscore.physics import model_constants as C
from percscore.physics.model import Scene

# Preferred joint angles per grip (deg, ARM_JOINTS order).  French: forearm neutral
# (thumb up); German: forearm pronated ~80 deg (palm down) — the wrist then does the
# lifting, as the thesis describes for that grip (§6.3.1.2).
POSTURE_DEG = {
    "french": (25.0, 15.0, 10.0, 80.0, 0.0, 0.0, 0.0),
    "german": (25.0, 15.0, 10.0, 80.0, 80.0, 0.0, 0.0),
}
# Null-space weights of the posture term (ARM_JOINTS order) and of the upright trunk.
POSTURE_WEIGHT = (0.3, 0.6, 0.6, 0.1, 1.0, 0.6, 0.6)
TRUNK_POSTURE_WEIGHT = 1.0
POSTURE_GAIN = 0.15      # fraction of the posture error removed per IK iteration
ELBOW_GAIN = 0.3         # fraction of the elbow-position error removed per iteration
# Joint-space metric: how "expensive" a radian of each joint is in the DLS solution.
TRUNK_METRIC = 6.0
ARM_METRIC = (1.0, 1.0, 1.0, 1.0, 1.0, 1.2, 1.2)
# Elbow target relative to the shoulder, fraction of upper-arm length: a little out to
# the side and forward, well below the shoulder (elbows "hang" in percussion playing).
ELBOW_OFFSET = (0.30, 0.35, -0.89)


@dataclass
class IKResult:
    q: np.ndarray          # (17,) rad: trunk (3), R arm (7), L arm (7)
    err_m: np.ndarray      # (2,) remaining tip error per hand (R, L), m
    pinv: np.ndarray       # (17, 6) J# at the solution


class KinematicLayer:
    """The kinematic twin T^K of the simulated body, with DLS IK for trunk + both arms.

    Joint vectors are (17,): ``scene.trunk_qpos`` then the R and L arm joints.
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.m = scene.model
        self.d = mujoco.MjData(self.m)
        m = self.m
        hr, hl = scene.hands["R"], scene.hands["L"]
        self.qadr = np.concatenate([scene.trunk_qpos, hr.qpos, hl.qpos])
        self.dadr = np.concatenate([scene.trunk_dof, hr.dof, hl.dof])
        self.lower = np.concatenate([scene.trunk_lower, hr.lower, hl.lower])
        self.upper = np.concatenate([scene.trunk_upper, hr.upper, hl.upper])
        self.head_geom = (hr.head_geom, hl.head_geom)
        self.head_body = (hr.mallet_body, hl.mallet_body)
        self.elbow_body = (hr.elbow_body, hl.elbow_body)
        self.shoulder_body = (hr.shoulder_body, hl.shoulder_body)
        self.fulcrum = np.array([hr.fulcrum_qpos, hl.fulcrum_qpos])
        self.lua = A.UPPER_ARM_LENGTH * scene.height_m
        pref = np.radians(POSTURE_DEG[scene.grip])
        self.q_pref = np.concatenate([np.zeros(3), pref, pref])
        self.p_w = np.concatenate([[TRUNK_POSTURE_WEIGHT] * 3, POSTURE_WEIGHT, POSTURE_WEIGHT])
        self.winv = 1.0 / np.concatenate([[TRUNK_METRIC] * 3, ARM_METRIC, ARM_METRIC])
        # The same with the trunk frozen (its angles given): for the online solves, where
        # the trunk follows a slow planned lean (see control.py) and only the arms strike.
        self.winv_arms = self.winv.copy()
        self.winv_arms[:3] = 0.0
        self.p_w_arms = self.p_w.copy()
        self.p_w_arms[:3] = 0.0
        self._jp = np.zeros((3, m.nv))
        self._J = np.zeros((6, 17))
        self._Je = np.zeros((6, 17))
        # columns of each task: trunk + own arm
        self._cols = (np.r_[0:3, 3:10], np.r_[0:3, 10:17])
        self._elbow_cols = (np.r_[3:6], np.r_[10:13])
        self._side = (1.0, -1.0)
        self._eye6 = np.eye(6)
        self._lam6 = C.IK_DAMPING ** 2 * np.eye(6)
        self._eps3 = 0.01 * np.eye(3)
        self._elbow_idx = np.array(self.elbow_body)
        self._shoulder_idx = np.array(self.shoulder_body)
        self._head_idx = np.array(self.head_geom)
        self._elbow_offset = self.lua * np.array([[s * ELBOW_OFFSET[0], ELBOW_OFFSET[1], ELBOW_OFFSET[2]]
                                                  for s in self._side])

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Set the layer to ``q`` (17,); returns the two tips (2, 3) (felt's lowest point)."""
        self.d.qpos[self.qadr] = q
        self.d.qpos[self.fulcrum] = 0.0
        mujoco.mj_kinematics(self.m, self.d)
        mujoco.mj_comPos(self.m, self.d)
        x = self.d.geom_xpos[self._head_idx]
        x[:, 2] -= C.MALLET_HEAD_RADIUS_M
        return x

    def joints(self, name: str) -> np.ndarray:
        """Centres (2, 3) of 'wrist' or 'elbow' in the current layer state."""
        hands = self.scene.hands
        b = [hands[h].wrist_body if name == "wrist" else hands[h].elbow_body for h in ("R", "L")]
        return self.d.xpos[b].copy()

    def _point_jac(self, body: int, point: np.ndarray, cols: np.ndarray) -> np.ndarray:
        mujoco.mj_jac(self.m, self.d, self._jp, None, point, body)
        return self._jp[:, self.dadr[cols]]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Tip Jacobian (6, 17) at the current layer state (``forward`` first)."""
        J = self._J
        J[:] = 0.0
        for k in range(2):
            J[3 * k:3 * k + 3, self._cols[k]] = self._point_jac(self.head_body[k], x[k], self._cols[k])
        return J

    def pinv(self, J: np.ndarray, winv: np.ndarray | None = None) -> np.ndarray:
        JW = J * (self.winv if winv is None else winv)  # J W^-1
        return JW.T @ np.linalg.inv(JW @ J.T + self._lam6)

    def solve(self, q0: np.ndarray, targets: np.ndarray, iterations: int = C.IK_ITERATIONS,
              posture: bool = True, trunk: np.ndarray | None = None) -> IKResult:
        """Move ``q0`` (17,) towards tips on ``targets`` (2, 3).

        ``trunk`` (3,) rad: hold the trunk at these angles and move only the arms.
        """
        q = q0.copy()
        winv, p_w = self.winv, self.p_w
        if trunk is not None:
            q[:3] = trunk
            winv, p_w = self.winv_arms, self.p_w_arms
        P = np.zeros((17, 6))
        e = np.zeros((2, 3))
        # The posture step is projected with the first-order null space, so a large one
        # leaves a second-order tip error: the last iteration is a pure task step.
        for it in range(iterations + 1 if posture else iterations):
            x = self.forward(q)
            e = targets - x
            J = self.jacobian(x)
            P = self.pinv(J, winv)
            dq = P @ e.reshape(6)
            # A joint at its limit that the step would push further is frozen (its column
            # removed) and the step recomputed, so the other joints take over the task.
            blocked = ((q <= self.lower + 1e-6) & (dq < 0)) | ((q >= self.upper - 1e-6) & (dq > 0))
            if blocked.any():
                P = self.pinv(J, np.where(blocked, 0.0, winv))
                dq = P @ e.reshape(6)
            if posture and it < iterations:
                dpost = POSTURE_GAIN * p_w * (self.q_pref - q)
                el = self.d.xpos[self._elbow_idx]                       # (2, 3)
                star = self.d.xpos[self._shoulder_idx] + self._elbow_offset
                Je = np.stack([self._point_jac(self.elbow_body[k], el[k], self._elbow_cols[k]) for k in range(2)])
                JeT = Je.transpose(0, 2, 1)
                de = np.linalg.solve(JeT @ Je + self._eps3, (JeT @ (star - el)[:, :, None]))[:, :, 0]
                dpost[3:6] += ELBOW_GAIN * de[0]
                dpost[10:13] += ELBOW_GAIN * de[1]
                dq += dpost - P @ (J @ dpost)   # (I - J# J) dq_posture
            q = np.minimum(np.maximum(q + dq, self.lower), self.upper)
        # err_m is the error before the last (pure task) step: an upper bound, and one
        # forward pass cheaper than measuring it again.
        return IKResult(q=q, err_m=np.sqrt((e * e).sum(axis=1)), pinv=P)

    def settle(self, q0: np.ndarray, targets: np.ndarray, iterations: int = 100,
               trunk: np.ndarray | None = None) -> IKResult:
        """Many iterations from a cold start (the initial posture); err_m measured."""
        r = self.solve(q0, targets, iterations=iterations, trunk=trunk)
        r.err_m = np.linalg.norm(targets - self.forward(r.q), axis=1)
        return r

    def seed(self) -> np.ndarray:
        return self.q_pref.copy()
