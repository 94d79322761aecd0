"""Damped-least-squares inverse kinematics on the kinematic layer (thesis §5.2.2.2).

The kinematic layer T^K is the body's kinematic chain evaluated by our own forward
kinematics (read from the compiled MjModel, checked against ``mj_kinematics``), apart
from the simulated state T^D: it is driven by the target alone, so it is computed for
every task tick before the simulation (:meth:`KinematicLayer.track`), vectorised over
many poses at once.  One IK problem covers the trunk (3 joints, shared) and both arms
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


# The kinematic layer is tracked tick by tick (each solve warm-started from the previous
# tick's solution), a recursion whose null-space part forgets where it started: a
# 0.02 rad perturbation is down to 1e-11 rad 280 ticks later on validation-legato, and
# slowest near joint limits.  So the whole target is tracked in independent blocks run
# side by side (vectorised over blocks): each block but the first starts TRACK_WARMUP
# ticks before the TRACK_BLOCK ticks it keeps, from a nearby pose, and has forgotten that
# start by then.  Measured against the tick-after-tick recursion on the bench's 60 s
# exercise (15 191 ticks): largest difference 2e-5 rad with a 256-tick warm-up, 1.6e-8 rad
# with 384 (a hundredth of a micrometre at the tip), 2e-11 with 512; 1.3 s instead of 21 s.
TRACK_WARMUP = 384
TRACK_BLOCK = 128


@dataclass
class IKResult:
    q: np.ndarray          # (17,) rad: trunk (3), R arm (7), L arm (7)
    err_m: np.ndarray      # (2,) remaining tip error per hand (R, L), m
    pinv: np.ndarray       # (17, 6) J# at the solution


@dataclass
class BatchIK:
    """Many IK solutions at once: q (N, 17) rad, err_m (N, 2) m, pinv (N, 17, 6).

    A track with the trunk held stores J# compactly instead (``pinv`` None): with the
    trunk's metric 0 its rows are zero and each tip moves only its own arm, so J# is the
    two 7x3 blocks ``pinv_arms`` (N, 2, 7, 3) — 42 of its 102 numbers, which matters for
    a 10-minute piece (816 -> 336 bytes per tick); :func:`full_pinv` rebuilds the
    (N, 17, 6) matrix bit for bit (the other entries are exact zeros)."""

    q: np.ndarray
    err_m: np.ndarray
    pinv: np.ndarray | None
    pinv_arms: np.ndarray | None = None


def full_pinv(arms: np.ndarray) -> np.ndarray:
    """(..., 17, 6) J# from its arm blocks (..., 2, 7, 3): R arm (joints 3-9) on the R
    tip (rows 0-2), L arm (10-16) on the L tip (3-5), exact zeros elsewhere."""
    P = np.zeros(arms.shape[:-3] + (17, 6))
    P[..., 3:10, 0:3] = arms[..., 0, :, :]
    P[..., 10:17, 3:6] = arms[..., 1, :, :]
    return P


def _skew(a: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices."""
    K = np.zeros(a.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -a[..., 2], a[..., 1]
    K[..., 1, 0], K[..., 1, 2] = a[..., 2], -a[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -a[..., 1], a[..., 0]
    return K


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (np.cross without its axis bookkeeping, which dominates
    for the small arrays here)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _turn(R: np.ndarray, i: int, s: np.ndarray, c: np.ndarray) -> None:
    """R <- R Rot_i(angle) in place, for frames R (..., 3, 3) and a rotation about the
    local coordinate axis i with sine s and cosine c (..., 1): column i stays, the next
    two mix."""
    j, k = (i + 1) % 3, (i + 2) % 3
    Rj = R[..., :, j].copy()
    Rk = R[..., :, k]
    R[..., :, j] = c * Rj + s * Rk
    R[..., :, k] = c * Rk - s * Rj


def _turn_cols(cols: list, i: int, s: np.ndarray, c: np.ndarray) -> list:
    """The columns of R Rot_i(angle), R given by its columns, for a rotation about the
    local coordinate axis i with sine s and cosine c: column i stays, the next two mix."""
    j, k = (i + 1) % 3, (i + 2) % 3
    out = list(cols)
    out[j] = c * cols[j] + s * cols[k]
    out[k] = c * cols[k] - s * cols[j]
    return out


def _offset(p: np.ndarray, cols: list, v: np.ndarray, nonzero: tuple[int, ...]) -> np.ndarray:
    """p + R v for R given by its columns (each (N, 2, 3)) and v (2, 3) per hand, whose
    components ``nonzero`` are the only ones not 0."""
    out = p
    for c in nonzero:
        out = out + cols[c] * v[:, c, None]
    return out


def _inv3_sym(a00, a01, a02, a11, a12, a22):
    """Inverse of symmetric 3x3 matrices given by their upper entries (each (...)):
    (..., 3, 3), by the adjugate."""
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    out = np.empty(a00.shape + (3, 3))
    r = 1.0 / det
    out[..., 0, 0] = c00 * r
    out[..., 0, 1] = out[..., 1, 0] = c01 * r
    out[..., 0, 2] = out[..., 2, 0] = c02 * r
    out[..., 1, 1] = c11 * r
    out[..., 1, 2] = out[..., 2, 1] = c12 * r
    out[..., 2, 2] = c22 * r
    return out


def _gram(G: np.ndarray, W: np.ndarray | None, eps: float) -> np.ndarray:
    """(G W G^T + eps I)^-1 for G (..., 3, n) (rows: 3 task directions), W (..., n) or None."""
    GW = G if W is None else G * W[..., None, :]
    a00 = (GW[..., 0, :] * G[..., 0, :]).sum(-1) + eps
    a01 = (GW[..., 0, :] * G[..., 1, :]).sum(-1)
    a02 = (GW[..., 0, :] * G[..., 2, :]).sum(-1)
    a11 = (GW[..., 1, :] * G[..., 1, :]).sum(-1) + eps
    a12 = (GW[..., 1, :] * G[..., 2, :]).sum(-1)
    a22 = (GW[..., 2, :] * G[..., 2, :]).sum(-1) + eps
    return _inv3_sym(a00, a01, a02, a11, a12, a22)


def _quat_mat(qt: np.ndarray) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(qt, dtype=np.float64))
    return m.reshape(3, 3)


class KinematicLayer:
    """The kinematic twin T^K of the simulated body, with DLS IK for trunk + both arms.

    Joint vectors are (17,): ``scene.trunk_qpos`` then the R and L arm joints.  The
    forward kinematics is our own, vectorised over any number of poses (N, 17): the
    chain pelvis -> thorax (3 trunk hinges) -> upper arm (3) -> forearm (2) -> hand (2) ->
    mallet (the fulcrum held at 0) -> felt centre, read from the compiled MjModel (body
    offsets, joint axes and anchors), so many IK problems are solved in one set of NumPy
    operations.  tests/physics/test_kinematic_layer.py checks it against ``mj_kinematics``/``mj_jac``.
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.m = scene.model
        hr, hl = scene.hands["R"], scene.hands["L"]
        self.qadr = np.concatenate([scene.trunk_qpos, hr.qpos, hl.qpos])
        self.dadr = np.concatenate([scene.trunk_dof, hr.dof, hl.dof])
        self.lower = np.concatenate([scene.trunk_lower, hr.lower, hl.lower])
        self.upper = np.concatenate([scene.trunk_upper, hr.upper, hl.upper])
        self.lua = A.UPPER_ARM_LENGTH * scene.height_m
        pref = np.radians(POSTURE_DEG[scene.grip])
        self.q_pref = np.concatenate([np.zeros(3), pref, pref])
        self.p_w = np.concatenate([[TRUNK_POSTURE_WEIGHT] * 3, POSTURE_WEIGHT, POSTURE_WEIGHT])
        self.winv = 1.0 / np.concatenate([[TRUNK_METRIC] * 3, ARM_METRIC, ARM_METRIC])
        # The same with the trunk frozen (its angles given): for the tracked solves, where
        # the trunk follows a slow planned lean (see control.py) and only the arms strike.
        self.winv_arms = self.winv.copy()
        self.winv_arms[:3] = 0.0
        self.p_w_arms = self.p_w.copy()
        self.p_w_arms[:3] = 0.0
        self._lam6 = C.IK_DAMPING ** 2 * np.eye(6)
        self._eps3 = 0.01 * np.eye(3)
        side = (1.0, -1.0)
        self._elbow_offset = self.lua * np.array([[s * ELBOW_OFFSET[0], ELBOW_OFFSET[1], ELBOW_OFFSET[2]]
                                                  for s in side])
        self._build_chain(scene)
        self._q = self.seed()   # the pose of the last forward(), for joints()

    # --- the kinematic chain, read from the model ------------------------------------
    def _build_chain(self, scene: Scene) -> None:
        m = self.m
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        hr = scene.hands["R"]
        thorax = int(m.jnt_bodyid[m.dof_jntid[scene.trunk_dof[0]]])
        root = int(m.body_parentid[thorax])
        # the thorax's parent (the pelvis) is welded to the world: its pose is fixed
        self._root_R = d.xmat[root].reshape(3, 3).copy()
        self._root_p = d.xpos[root].copy()
        self._th_pos = m.body_pos[thorax].copy()
        self._th_R = _quat_mat(m.body_quat[thorax])
        tj = [int(m.dof_jntid[k]) for k in scene.trunk_dof]
        assert all(int(m.jnt_bodyid[j]) == thorax for j in tj), "trunk joints must all be the thorax's"
        self._t_axis = m.jnt_axis[tj].copy()          # (3, 3) local axes
        self._t_jpos = m.jnt_pos[tj].copy()
        self._t_K = _skew(self._t_axis)
        self._t_KK = self._t_K @ self._t_K
        # arm bodies, upper arm .. mallet, per hand; their joints in ARM_JOINTS order
        chains = []
        for h in ("R", "L"):
            hi = scene.hands[h]
            bodies = [hi.shoulder_body, hi.elbow_body, hi.wrist_body, hi.mallet_body]
            assert int(m.body_parentid[bodies[0]]) == thorax
            for a, b in zip(bodies, bodies[1:]):
                assert int(m.body_parentid[b]) == a
            chains.append(bodies)
        self._b_pos = np.array([[m.body_pos[b] for b in ch] for ch in chains])            # (2, 4, 3)
        self._b_R = np.array([[_quat_mat(m.body_quat[b]) for b in ch] for ch in chains])  # (2, 4, 3, 3)
        # joints per arm body (the mallet's fulcrum is held at 0: no rotation)
        self._body_joints = []
        for bi in range(3):
            nj = int(m.body_jntnum[chains[0][bi]])
            self._body_joints.append(nj)
        arm_j = np.array([[int(m.dof_jntid[k]) for k in scene.hands[h].dof] for h in ("R", "L")])   # (2, 7)
        for h, ch in zip(range(2), chains):
            adr = [int(m.body_jntadr[b]) for b in ch[:3]]
            flat = [adr[bi] + i for bi in range(3) for i in range(self._body_joints[bi])]
            assert flat == list(arm_j[h]), "arm joints must be the arm bodies' joints in order"
        self._a_axis = m.jnt_axis[arm_j].copy()       # (2, 7, 3)
        self._a_jpos = m.jnt_pos[arm_j].copy()
        self._a_K = _skew(self._a_axis)
        self._a_KK = self._a_K @ self._a_K
        head = (hr.head_geom, scene.hands["L"].head_geom)
        for h, g in zip(("R", "L"), head):
            assert int(m.geom_bodyid[g]) == scene.hands[h].mallet_body
        self._head_pos = np.array([m.geom_pos[g] for g in head])   # (2, 3) in the mallet frame
        # skip the work of identity body rotations and joints anchored at body origins
        self._eye = np.eye(3)
        self._t_jpos_any = bool(np.any(self._t_jpos))
        self._a_jpos_any = bool(np.any(self._a_jpos))
        self._b_R_any = [not np.array_equal(self._b_R[:, bi], np.broadcast_to(self._eye, (2, 3, 3))) for bi in range(4)]
        # Every hinge of this model turns about a coordinate axis of its body (±x, ±y, ±z):
        # rotating the frame then mixes two of its columns, far cheaper than a 3x3 product
        # per pose.  (index of the axis, its sign) per joint; None if any hinge is oblique.
        def coord(ax: np.ndarray):
            nz = np.flatnonzero(ax)
            return (int(nz[0]), float(ax[nz[0]])) if len(nz) == 1 and abs(abs(ax[nz[0]]) - 1.0) < 1e-12 else None
        t_c = [coord(a) for a in self._t_axis]
        a_c = [[coord(self._a_axis[h, j]) for j in range(7)] for h in range(2)]
        same = all(a_c[0][j] is not None and a_c[1][j] is not None and a_c[0][j][0] == a_c[1][j][0] for j in range(7))
        self._coord = (all(c is not None for c in t_c) and same and not self._t_jpos_any and not self._a_jpos_any
                       and not any(self._b_R_any) and np.array_equal(self._th_R, self._eye))
        if self._coord:
            self._b_nz = [tuple(int(c) for c in range(3) if np.any(self._b_pos[:, bi, c])) for bi in range(4)]
            self._head_nz = tuple(int(c) for c in range(3) if np.any(self._head_pos[:, c]))
            self._t_ax = [c[0] for c in t_c]
            self._t_sign = np.array([c[1] for c in t_c])
            self._a_ax = [a_c[0][j][0] for j in range(7)]
            self._a_sign = np.array([[a_c[h][j][1] for j in range(7)] for h in range(2)])   # (2, 7)
        # the arm joints' metric, posture weights and preferred angles (the same per hand)
        self._w_arm = self.winv[3:10].copy()
        assert np.array_equal(self.winv[3:10], self.winv[10:17])
        self._pw_arm = np.stack([self.p_w[3:10], self.p_w[10:17]])
        self._qpref_arm = np.stack([self.q_pref[3:10], self.q_pref[10:17]])
        self._lo_arm = np.stack([self.lower[3:10], self.lower[10:17]])
        self._hi_arm = np.stack([self.upper[3:10], self.upper[10:17]])
        self._lam2 = C.IK_DAMPING ** 2

    def kinematics(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Forward kinematics of N poses q (N, 17): see :meth:`_kinematics_general`."""
        return self._kinematics_coord(q) if self._coord else self._kinematics_general(q)

    def _kinematics_coord(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`_kinematics_general` for hinges about body coordinate axes, anchored at
        the body origins, bodies not rotated (this model).  A frame is kept as its three
        column vectors (each (N, 2, 3)); a hinge then mixes two of them (no 3x3 products,
        which cost far more per pose in NumPy than a few contiguous multiply-adds)."""
        q = np.asarray(q, dtype=np.float64)
        N = q.shape[0]
        R0 = self._root_R
        cols = [np.broadcast_to(R0[:, c], (N, 3)) for c in range(3)]
        p = np.broadcast_to(self._root_p + R0 @ self._th_pos, (N, 3))
        t_axis = np.empty((N, 3, 3))
        st = np.sin(q[:, :3] * self._t_sign)
        ct = np.cos(q[:, :3])
        for j in range(3):
            i = self._t_ax[j]
            t_axis[:, j] = cols[i] * self._t_sign[j]
            cols = _turn_cols(cols, i, st[:, j, None], ct[:, j, None])
        t_anchor = np.broadcast_to(p[:, None, :], (N, 3, 3))
        cols = [np.repeat(c[:, None], 2, axis=1) for c in cols]   # (N, 2, 3) each
        p = np.repeat(p[:, None], 2, axis=1)
        qa = q[:, 3:].reshape(N, 2, 7)
        sa = np.sin(qa * self._a_sign)[..., None]
        ca = np.cos(qa)[..., None]
        a_axis = np.empty((N, 2, 7, 3))
        a_anchor = np.empty((N, 2, 7, 3))
        origins = []
        j = 0
        for bi in range(4):
            p = _offset(p, cols, self._b_pos[:, bi], self._b_nz[bi])
            for _ in range(self._body_joints[bi] if bi < 3 else 0):
                i = self._a_ax[j]
                a_anchor[:, :, j] = p
                a_axis[:, :, j] = cols[i] * self._a_sign[:, j, None]
                cols = _turn_cols(cols, i, sa[:, :, j], ca[:, :, j])
                j += 1
            origins.append(p)
        tip = _offset(p, cols, self._head_pos, self._head_nz)
        tip[..., 2] -= C.MALLET_HEAD_RADIUS_M
        return dict(tip=tip, shoulder=origins[0], elbow=origins[1], wrist=origins[2],
                    trunk_axis=t_axis, trunk_anchor=t_anchor, arm_axis=a_axis, arm_anchor=a_anchor)

    def _kinematics_general(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Forward kinematics of N poses q (N, 17).

        Returns tip (N, 2, 3) (the felt's lowest point, lab frame, m), shoulder / elbow /
        wrist (N, 2, 3) body origins, and the hinge axes and anchors in the lab frame:
        trunk_axis, trunk_anchor (N, 3, 3); arm_axis, arm_anchor (N, 2, 7, 3).
        """
        q = np.asarray(q, dtype=np.float64)
        N = q.shape[0]
        # every hinge's rotation at once (Rodrigues): I + sin K + (1 - cos) K^2
        st, ct = np.sin(q[:, :3])[..., None, None], np.cos(q[:, :3])[..., None, None]
        Rt = self._eye + st * self._t_K + (1.0 - ct) * self._t_KK                 # (N, 3, 3, 3)
        qa = q[:, 3:].reshape(N, 2, 7)
        sa, ca = np.sin(qa)[..., None, None], np.cos(qa)[..., None, None]
        Ra = self._eye + sa * self._a_K + (1.0 - ca) * self._a_KK                 # (N, 2, 7, 3, 3)
        R = np.broadcast_to(self._root_R @ self._th_R, (N, 3, 3))
        p = np.broadcast_to(self._root_p + self._root_R @ self._th_pos, (N, 3))
        t_axis = np.empty((N, 3, 3))
        t_anchor = np.empty((N, 3, 3))
        for j in range(3):
            t_anchor[:, j] = p + R @ self._t_jpos[j] if self._t_jpos_any else p
            t_axis[:, j] = R @ self._t_axis[j]
            R = R @ Rt[:, j]
            if self._t_jpos_any:
                p = t_anchor[:, j] - R @ self._t_jpos[j]
        R = np.repeat(R[:, None], 2, axis=1)         # (N, 2, 3, 3)
        p = np.repeat(p[:, None], 2, axis=1)         # (N, 2, 3)
        a_axis = np.empty((N, 2, 7, 3))
        a_anchor = np.empty((N, 2, 7, 3))
        origins = []
        j = 0
        for bi in range(4):
            p = p + (R @ self._b_pos[:, bi, :, None])[..., 0]
            if self._b_R_any[bi]:
                R = R @ self._b_R[:, bi]
            for _ in range(self._body_joints[bi] if bi < 3 else 0):
                if self._a_jpos_any:
                    a_anchor[:, :, j] = p + (R @ self._a_jpos[:, j, :, None])[..., 0]
                else:
                    a_anchor[:, :, j] = p
                a_axis[:, :, j] = (R @ self._a_axis[:, j, :, None])[..., 0]
                R = R @ Ra[:, :, j]
                if self._a_jpos_any:
                    p = a_anchor[:, :, j] - (R @ self._a_jpos[:, j, :, None])[..., 0]
                j += 1
            origins.append(p)
        tip = p + (R @ self._head_pos[..., None])[..., 0]
        tip[..., 2] -= C.MALLET_HEAD_RADIUS_M
        return dict(tip=tip, shoulder=origins[0], elbow=origins[1], wrist=origins[2],
                    trunk_axis=t_axis, trunk_anchor=t_anchor, arm_axis=a_axis, arm_anchor=a_anchor)

    @staticmethod
    def tip_jacobian(k: dict[str, np.ndarray]) -> np.ndarray:
        """Tip Jacobian (N, 6, 17) (rows R xyz, L xyz) from :meth:`kinematics`'s output."""
        tip = k["tip"]
        N = tip.shape[0]
        J = np.zeros((N, 6, 17))
        # hinge column: axis x (point - anchor)
        jt = _cross(k["trunk_axis"][:, None, :, :], tip[:, :, None, :] - k["trunk_anchor"][:, None, :, :])  # (N,2,3,3)
        ja = _cross(k["arm_axis"], tip[:, :, None, :] - k["arm_anchor"])                                   # (N,2,7,3)
        J[:, 0:3, 0:3] = jt[:, 0].transpose(0, 2, 1)
        J[:, 3:6, 0:3] = jt[:, 1].transpose(0, 2, 1)
        J[:, 0:3, 3:10] = ja[:, 0].transpose(0, 2, 1)
        J[:, 3:6, 10:17] = ja[:, 1].transpose(0, 2, 1)
        return J

    def forward(self, q: np.ndarray) -> np.ndarray:
        """The two tips (2, 3) (felt's lowest point) of one pose ``q`` (17,)."""
        self._q = np.asarray(q, dtype=np.float64).copy()
        return self.kinematics(self._q[None])["tip"][0]

    def joints(self, name: str) -> np.ndarray:
        """Centres (2, 3) of 'wrist' or 'elbow' in the pose of the last :meth:`forward`."""
        return self.kinematics(self._q[None])[name][0].copy()

    def _pinv(self, J: np.ndarray, winv: np.ndarray) -> np.ndarray:
        JW = J * winv[..., None, :]                  # J W^-1, (N, 6, 17)
        return JW.transpose(0, 2, 1) @ np.linalg.inv(JW @ J.transpose(0, 2, 1) + self._lam6)

    def solve_batch(self, q0: np.ndarray, targets: np.ndarray, iterations: int = C.IK_ITERATIONS,
                    posture: bool = True, trunk: np.ndarray | None = None) -> BatchIK:
        """Move N poses ``q0`` (N, 17) towards tips on ``targets`` (N, 2, 3); one DLS step
        per iteration, each (but the last, a pure task step) with the null-space posture
        objective.  ``trunk`` (N, 3) rad: hold the trunk at these angles, move the arms."""
        if trunk is not None:
            return self._solve_arms(q0, targets, trunk, iterations, posture)
        q = np.array(q0, dtype=np.float64)
        N = q.shape[0]
        winv, p_w = self.winv, self.p_w
        if trunk is not None:
            q[:, :3] = trunk
            winv, p_w = self.winv_arms, self.p_w_arms
        winv = np.broadcast_to(winv, (N, 17))
        P = np.zeros((N, 17, 6))
        e = np.zeros((N, 2, 3))
        lo, hi = self.lower + 1e-6, self.upper - 1e-6
        # The posture step is projected with the first-order null space, so a large one
        # leaves a second-order tip error: the last iteration is a pure task step.
        for it in range(iterations + 1 if posture else iterations):
            k = self.kinematics(q)
            e = targets - k["tip"]
            J = self.tip_jacobian(k)
            P = self._pinv(J, winv)
            dq = (P @ e.reshape(N, 6, 1))[..., 0]
            # A joint at its limit that the step would push further is frozen (its column
            # removed) and the step recomputed, so the other joints take over the task.
            blocked = ((q <= lo) & (dq < 0)) | ((q >= hi) & (dq > 0))
            rows = np.flatnonzero(blocked.any(axis=1))
            if len(rows):
                P[rows] = self._pinv(J[rows], np.where(blocked[rows], 0.0, winv[rows]))
                dq[rows] = (P[rows] @ e[rows].reshape(len(rows), 6, 1))[..., 0]
            if posture and it < iterations:
                dpost = POSTURE_GAIN * p_w * (self.q_pref - q)
                el = k["elbow"]                                        # (N, 2, 3)
                star = k["shoulder"] + self._elbow_offset
                # elbow Jacobian over the three shoulder joints: (N, 2, 3, 3)
                Je = _cross(k["arm_axis"][:, :, :3], el[:, :, None, :] - k["arm_anchor"][:, :, :3]).transpose(0, 1, 3, 2)
                JeT = Je.transpose(0, 1, 3, 2)
                de = np.linalg.solve(JeT @ Je + self._eps3, JeT @ (star - el)[..., None])[..., 0]
                dpost[:, 3:6] += ELBOW_GAIN * de[:, 0]
                dpost[:, 10:13] += ELBOW_GAIN * de[:, 1]
                dq += dpost - (P @ (J @ dpost[..., None]))[..., 0]   # (I - J# J) dq_posture
            q = np.minimum(np.maximum(q + dq, self.lower), self.upper)
        # err_m is the error before the last (pure task) step: an upper bound, and one
        # forward pass cheaper than measuring it again.
        return BatchIK(q=q, err_m=np.sqrt((e * e).sum(axis=2)), pinv=P)

    def _solve_arms(self, q0: np.ndarray, targets: np.ndarray, trunk: np.ndarray, iterations: int,
                    posture: bool) -> BatchIK:
        """:meth:`solve_batch` with the trunk held: the two arms are then independent 3x7
        DLS problems (the trunk's metric is 0, so J W^-1 J^T is block diagonal), solved
        per arm with closed-form 3x3 inverses — the same steps, limits and posture term."""
        q = np.array(q0, dtype=np.float64)
        N = q.shape[0]
        q[:, :3] = trunk
        qa = q[:, 3:].reshape(N, 2, 7).copy()
        w = self._w_arm
        lo, hi = self._lo_arm, self._hi_arm
        P = np.zeros((N, 2, 7, 3))
        e = np.zeros((N, 2, 3))
        for it in range(iterations + 1 if posture else iterations):
            q[:, 3:] = qa.reshape(N, 14)
            k = self.kinematics(q)
            e = targets - k["tip"]
            G = _cross(k["arm_axis"], k["tip"][:, :, None, :] - k["arm_anchor"]).transpose(0, 1, 3, 2)   # J (N,2,3,7)
            GW = G * w
            P = GW.transpose(0, 1, 3, 2) @ _gram(G, w, self._lam2)           # J# (N, 2, 7, 3)
            dq = (P @ e[..., None])[..., 0]
            # A joint at its limit that the step would push further is frozen (its column
            # removed) and the step recomputed, so the other joints take over the task.
            blocked = ((qa <= lo + 1e-6) & (dq < 0)) | ((qa >= hi - 1e-6) & (dq > 0))
            if blocked.any():
                wb = np.where(blocked, 0.0, w)
                P = (G * wb[..., None, :]).transpose(0, 1, 3, 2) @ _gram(G, wb, self._lam2)
                dq = (P @ e[..., None])[..., 0]
            if posture and it < iterations:
                dpost = POSTURE_GAIN * self._pw_arm * (self._qpref_arm - qa)
                el = k["elbow"]
                star = k["shoulder"] + self._elbow_offset
                # elbow Jacobian over the three shoulder joints, transposed: (N, 2, 3 joints, 3)
                JeT = _cross(k["arm_axis"][:, :, :3], el[:, :, None, :] - k["arm_anchor"][:, :, :3])
                rhs = (JeT @ (star - el)[..., None])[..., 0]
                de = (_gram(JeT, None, 0.01) @ rhs[..., None])[..., 0]
                dpost[..., :3] += ELBOW_GAIN * de
                dq += dpost - (P @ (G @ dpost[..., None]))[..., 0]   # (I - J# J) dq_posture
            qa = np.minimum(np.maximum(qa + dq, lo), hi)
        q[:, 3:] = qa.reshape(N, 14)
        return BatchIK(q=q, err_m=np.sqrt((e * e).sum(axis=2)), pinv=full_pinv(P), pinv_arms=P)

    def solve(self, q0: np.ndarray, targets: np.ndarray, iterations: int = C.IK_ITERATIONS,
              posture: bool = True, trunk: np.ndarray | None = None) -> IKResult:
        """One pose: move ``q0`` (17,) towards tips on ``targets`` (2, 3) (see solve_batch)."""
        r = self.solve_batch(np.asarray(q0)[None], np.asarray(targets)[None], iterations=iterations,
                             posture=posture, trunk=None if trunk is None else np.asarray(trunk)[None])
        return IKResult(q=r.q[0], err_m=r.err_m[0], pinv=r.pinv[0])

    def settle(self, q0: np.ndarray, targets: np.ndarray, iterations: int = 100,
               trunk: np.ndarray | None = None) -> IKResult:
        """Many iterations from a cold start (the initial posture); err_m measured."""
        r = self.solve(q0, targets, iterations=iterations, trunk=trunk)
        r.err_m = np.linalg.norm(targets - self.forward(r.q), axis=1)
        return r

    def seed(self) -> np.ndarray:
        return self.q_pref.copy()

    def track(self, q_first: np.ndarray, targets: np.ndarray, trunk: np.ndarray | None,
              seeds: np.ndarray, seed_ticks: np.ndarray, iterations: int = C.IK_ITERATIONS,
              warmup: int = 0, block: int = 0, reuse: tuple | None = None) -> BatchIK:
        """The kinematic layer over a whole target: q_k = solve(q_{k-1}, x_k) for every tick.

        q_first (17,) : the pose before tick 0; targets (T, 2, 3) m; trunk (T, 3) rad (the
        planned lean); seeds (S, 17) poses near the path at ticks seed_ticks (S,) (sorted),
        where blocks after the first start their warm-up.  Returns q (T, 17), err_m (T, 2),
        pinv (T, 17, 6) (with ``trunk``: ``pinv_arms`` (T, 2, 7, 3), see BatchIK) — the
        same, to ~1e-8 rad, as solving tick after tick (see
        TRACK_WARMUP), in about (TRACK_WARMUP + TRACK_BLOCK) vectorised steps.
        ``trunk`` None: the trunk is solved too; ``iterations`` per step; ``warmup`` and
        ``block`` (0: TRACK_WARMUP, TRACK_BLOCK) for recursions that forget faster.
        ``reuse`` = (targets, BatchIK) of an earlier track with the same q_first, trunk and
        seeds: a block whose targets are all the same as there is that track's, bit for bit
        (the same operations on the same numbers), so it is copied, not solved again.
        """
        T = len(targets)
        W, B = warmup or TRACK_WARMUP, block or TRACK_BLOCK
        first_len = W + B
        if T <= first_len:
            starts, keep_from = np.array([0]), np.array([0])
            steps = T
        else:
            n_more = int(np.ceil((T - first_len) / B))
            keep_from = np.r_[0, first_len + B * np.arange(n_more)]
            starts = np.r_[0, keep_from[1:] - W]
            steps = first_len
        nb = len(starts)
        q = np.empty((nb, 17))
        q[0] = q_first
        for b in range(1, nb):
            i = max(0, int(np.searchsorted(seed_ticks, starts[b], side="right")) - 1)
            q[b] = seeds[i] if len(seeds) else q_first
        Q = np.empty((T, 17))
        E = np.empty((T, 2))
        # with the trunk held, J# is kept as its two arm blocks (see BatchIK)
        compact = trunk is not None
        P = np.empty((T, 2, 7, 3)) if compact else np.empty((T, 17, 6))
        todo = np.ones(nb, dtype=bool)
        if reuse is not None:
            old_x, old = reuse
            same = np.all(targets == old_x, axis=tuple(range(1, targets.ndim)))
            for b in range(nb):
                lo, hi = starts[b], min(T, starts[b] + steps)
                if same[lo:hi].all():
                    todo[b] = False
                    keep = slice(keep_from[b], hi)
                    Q[keep], E[keep] = old.q[keep], old.err_m[keep]
                    P[keep] = old.pinv_arms[keep] if compact else old.pinv[keep]
        if todo.any():
            run = np.flatnonzero(todo)
            starts, keep_from, q = starts[run], keep_from[run], q[run]
            for s in range(steps):
                ks = starts + s
                live = ks < T
                kk = np.minimum(ks, T - 1)
                r = self.solve_batch(q, targets[kk], iterations=iterations,
                                     trunk=None if trunk is None else trunk[kk])
                q = r.q
                keep = live & (ks >= keep_from)
                Q[ks[keep]] = r.q[keep]
                E[ks[keep]] = r.err_m[keep]
                P[ks[keep]] = r.pinv_arms[keep] if compact else r.pinv[keep]
        if compact:
            return BatchIK(q=Q, err_m=E, pinv=None, pinv_arms=P)
        return BatchIK(q=Q, err_m=E, pinv=P)
