"""Damped-least-squares inverse kinematics on the kinematic layer (thesis §5.2.2.2).

The kinematic layer T^K is the body's kinematic chain evaluated by our own forward
kinematics (read from the compiled MjModel, checked against ``mj_kinematics``), apart
from the simulated state T^D: it is driven by the target alone, so it is computed for
every task tick before the simulation (:meth:`KinematicLayer.track`), vectorised over
many poses at once.  One IK problem covers the trunk (3 joints, shared) and both arms
(7 each): 17 joints for two 3-D tasks (the two mallet tips), so 11 redundant degrees of
freedom remain.  The thesis used none of them and its elbows and shoulders moved too much
(§5.2.3.1, §6.2.2); here they serve three things:

* a joint-space metric W (weighted pseudo-inverse): the trunk is "expensive" so the
  player leans and twists only as far as a drum needs, the arm joints share the rest;
* a posture objective projected into the null space of the tip tasks::

      dq = J# e  +  (I - J# J) dq_posture
      J# = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1      (damped least squares, [Wam86])
      dq_posture = k_e Je+ (elbow* - elbow) + k_q P (q_pref - q) + k_m (clip(q, lo + m, hi - m) - q)

  ``elbow*`` keeps each elbow low and close to the body (the percussion teacher's remark),
  ``q_pref`` holds the grip's forearm rotation and a neutral wrist (French: thumbs up;
  German: palm down), so the same tip path yields different wrist/forearm postures;
  the last term keeps each arm joint LIMIT_MARGIN_DEG off its limits where the arm can
  take the tip there instead (zero in the joint's interior).
* a one-sided hoop-clearance term in the same null space, zero except where the shaft's
  axis would pass a drum's counterhoop too low (HOOP_CLEARANCE_SLOPE).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from percscore import instrument
from percscore.physics import anthropometry_constants as A
from percscore.physics import model_constants as C
from percscore.physics import posture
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
# Each arm joint is held LIMIT_MARGIN_DEG inside its range where the null space allows
# (the tracked arm steps, :meth:`KinematicLayer._arm_steps`): within the margin the
# posture step pulls the joint back to its edge, LIMIT_MARGIN_GAIN of the way per
# iteration (1: all of it, as far as the tip task leaves it free), elsewhere the term is
# zero; where the grip's preferred angle (POSTURE_DEG) lies inside a margin, the margin
# ends at that angle.  Without it the tracked wrist deviation sat within 2 deg of its
# 20 deg radial limit on 10-70 % of the ticks of a generated score, at the top of the
# strokes, so the reversal hand-off (REVERSAL_METRIC) could not give the wrist its share
# of the next rebound and put it into the shoulder: a German f staccato's shoulder
# abduction was commanded 1 435 rad/s^2, 5x its capacity, and lagged 10 deg after the
# impact (the felt 0.1 m sideways).  The margin is room for that hand-off, which moves a
# joint off its tracked path by 5-7 deg at the 99.9th percentile and 5-26 deg at most,
# per joint, on the 20 scores of tuning seed 3400; measured on the 78 generated scores
# (seeds 9001, 5150, 3100, 3400): no margin 447 targets, the two wrist joints 10 deg
# 447, 15 deg 451, every arm joint 15 deg 453 (each seed's scores with every tip RMS
# <= 5 mm one more), the same with the margins ending at the preferred angles 453, and
# so at 20 deg 452.
# docs/decisions/0246-joints-kept-off-their-limits.md
LIMIT_MARGIN_DEG = 15.0
LIMIT_MARGIN_GAIN = 1.0
# Joint-space metric: how "expensive" a radian of each joint is in the DLS solution.
TRUNK_METRIC = 6.0
ARM_METRIC = (1.0, 1.0, 1.0, 1.0, 1.0, 1.2, 1.2)
# The arm carries, the wrist strikes (docs/decisions/0007-reversal-handoff.md,
# 0217-reversal-weighted-by-joint-capacity.md, 0224-the-arm-carries-every-tick.md).
# Solved tick by tick for the tip alone, the layer puts much of each stroke's velocity
# reversal (-3 -> +4 m/s at the tip within 4-8 ms) into the shoulder and elbow, whose
# servos then saturate (80 / 60 N m, model_constants.TORQUE_LIMIT_NM) and swing the felt
# 20-60 mm sideways; a timpanist's arm carries the hand over the drums and the wrist and
# fingers make the strokes (measured-references section 3).  So at every tick the
# shoulder's three joints follow their tracked path low-passed over REVERSAL_SMOOTH_S (a
# Gaussian sigma, ARM_JOINTS order: 20 ms for the shoulder, 15 for the elbow, which pass
# motion below about 6.6 and 8.8 Hz (f_-3dB = 0.13 / sigma); forearm and wrist as
# tracked).  The longest smoothing that keeps the arm in the loud strokes: over 25 / 20 ms
# the rebound's rise, spread back into the downstroke, left the wrist to make an ff
# alone at its torque limit, and the same ff played dead arrived 9.9-16.6 % faster than
# free (0224).  Then a weighted least-norm correction puts the tip back on its target
# (KinematicLayer.hand_reversals_to_wrist): it minimises sum((dq_j / a_j)^2), a_j each
# joint's acceleration capacity tau_max / I (model_constants.TORQUE_LIMIT_NM; I the
# joint-space inertia at the playing posture the servo gains are set from, I = k_s /
# omega^2): a = 218, 263, 976, 678, 2250, 1676, 1315 rad/s^2 for the default performer,
# so the inverse weights REVERSAL_METRIC are (a_j / a_max)^2.  The steps repeat until both
# tips are within REVERSAL_TOL_M of their targets (a tenth of the 0.5 mm the layer is
# held to); a joint at a limit is held.  Each step is a Gauss-Newton step on the
# linearised tip, scaled so that no joint moves more than REVERSAL_MAX_STEP_RAD: over
# the arm's ~0.6 m lever the linearisation's own error is then at most 0.6 * 0.05^2 / 2
# = 0.75 mm a step, which the next step removes (unbounded, the steps where two joints
# were held turned a joint up to 100 deg in one tick, and a felt struck a hoop in a rest).
# An ordinary tick is on target within 1-2 steps; one that REVERSAL_DIRECT_STEPS do not
# bring back is one where the smoothed arm lies far from any pose on target (the wrist
# at its limits): it is solved again from the tracked pose, which is on target, moved to
# the smoothed arm in REVERSAL_STAGES equal parts, each followed by up to
# REVERSAL_ITERATIONS steps (from the smoothed arm alone the tip stayed up to 140 mm off
# on a German score where the tracked layer was on target; staged, 0.02 mm).  Measured
# (0224): held-out seed 9001 208 -> 220 of 280 targets met, its hoop contacts 18 -> 13;
# the thesis's velocity reference J#_t X'_t then has no tick left in the hybrid controller.
REVERSAL_SMOOTH_S = (0.020, 0.020, 0.020, 0.015, 0.0, 0.0, 0.0)
REVERSAL_METRIC = (0.009, 0.014, 0.188, 0.091, 1.0, 0.555, 0.342)
REVERSAL_DAMPING = 0.01
REVERSAL_TOL_M = 2e-5
REVERSAL_MAX_STEP_RAD = 0.05
REVERSAL_ITERATIONS = 8
REVERSAL_DIRECT_STEPS = 3
REVERSAL_STAGES = 4
REVERSAL_CHUNK = 1024   # ticks per block of the reversal solve (see hand_reversals_to_wrist)


# The shaft must clear the counterhoop.  The felt lands up to ~14 cm inside the hoop (a
# one-third stroke on a 32" head, r/R 0.67); the hoop's top is 12 mm above the head
# (instrument.HOOP_HEIGHT_ABOVE_HEAD_M) and the felt's centre 19 mm (MALLET_HEAD_RADIUS_M),
# so a shaft (radius 5.5 mm) held flat passes the hoop with ~1.5 mm to spare, and the
# simulated shaft at the impact lies flatter than the kinematic one (the felt stops, the
# hand goes on).  Measured on the bench's four-drum exercise (30 s, one pass): the left
# hand reaching out to the 32" drum held the shaft at 0.8 deg (-1.1..2.2) at the impacts
# (the kinematic layer: down to -10 deg) and struck that drum's hoop with the shaft 26
# times (300-600 N), where the other hand/drum pairs held 8-14 deg.  So a one-sided
# null-space term, active only where a hoop is in the way (:meth:`KinematicLayer.hoop_clearance_step`):
# while the felt is over a head, the shaft's axis is followed from the felt's centre (no
# lower than resting on the head) towards the hand to that drum's hoop ring, t metres
# along the shaft; where it passes there lower than the hoop's top plus the shaft's radius
# plus t * HOOP_CLEARANCE_SLOPE, the posture step raises the shaft's direction by
# PITCH_GAIN of the missing height / t (a Gauss-Newton step on its sine).  Elsewhere the
# step is exactly zero.  The slope is a sine: 0.2 = 11.5 deg of extra rise.  0.08 (the
# largest that left every bundled example bit-identical) cut the bench exercise's hoop
# contacts 26 -> 5, but the left hand's first reach to the 32" drum still struck the hoop
# in every pass: the term only acts once the felt is low, and on a first reach no earlier
# stroke has raised the posture (its kinematic shaft at the impact: 3.6 deg the wrong
# way).  0.2 lands it on the head (0.18 still left a stray hoop contact on a 2 s score,
# 0.25 moved the outer drums' first-pass timing ~0.1 ms more); the examples keep their
# passes and move <= 0.01 ms in median timing (tools/bench/timing_check.py); see
# docs/decisions/0004-hoop-clearance.md.
HOOP_CLEARANCE_SLOPE = 0.20
PITCH_GAIN = 1.0
# The step is added after the null-space projection, scaled so that the projected step
# still raises the shaft by PITCH_GAIN * need / t (:meth:`KinematicLayer._hoop_in_null_space`):
# projected as it was, it kept only 1.8-19 % of its rise on a right hand crossed onto the
# 26" drum (raising the shaft about a fixed tip is the shoulder's and elbow's work, not the
# wrist's), the posture term held the shaft flat and it struck the hoop.  The scale needed
# there was up to 55; the cap only guards the division where the null space cannot raise
# the shaft (a stretched arm).  docs/decisions/0086-hoop-clearance-in-the-null-space.md.
HOOP_NULL_SPACE_GAIN_MAX = 100.0
# The reversal hand-off (REVERSAL_METRIC) moves the shoulder off its tracked path, and the
# wrist that puts the felt back on its target turns the shaft: it may pass lower over a
# hoop than the tracked arm held it.  Where it takes more than HANDOFF_HOOP_RISE_MAX (a
# sine, a quarter of HOOP_CLEARANCE_SLOPE: 2.9 deg) of the clearance away, the hand-off
# keeps the tracked shaft's pitch there (KinematicLayer.hand_reversals_to_wrist).
# Measured with the hand-off as it was: on a one-drum score (s3100-008) it took at most
# 0.033 away; where the simulated shaft then struck a hoop (a drum change onto the 23",
# 1 250-2 809 N), 0.07-0.23 (docs/decisions/0248-the-hand-off-keeps-the-shaft-over-a-hoop.md).
HANDOFF_HOOP_RISE_MAX = HOOP_CLEARANCE_SLOPE / 4
# Elbow target relative to the shoulder, fraction of upper-arm length: a little out to
# the side and forward, well below the shoulder (elbows "hang" in percussion playing).
ELBOW_OFFSET = (0.30, 0.35, -0.89)
# ...and a bound the tracked arm keeps with priority over the tip: the elbow no higher than
# the shoulder (m, elbow minus shoulder joint height).  Above it the upper arm is lifted
# past horizontal, which a real arm does by turning the shoulder blade (Kapandji vol. 1:
# abduction beyond 90 deg is scapular), a motion this 3-hinge shoulder does not have; and
# a timpanist's elbows hang (ELBOW_OFFSET; the seated French target stays 0.2 upper-arm
# lengths below the shoulder, posture.SEATED_ELBOW_BELOW_SHOULDER_MIN).  Without it a
# seated French left arm, swept from the far-right drum to the far-left one, lifted its
# elbow 0.22 m above the shoulder to reach its rebound's top and stayed in that posture,
# 20-237 mm off its target, until it was flung off it (docs/decisions/0233).  Where the
# target needs the elbow higher, the tip falls short of it.  None: no bound.
ELBOW_ABOVE_SHOULDER_MAX_M = 0.0


# The kinematic layer is tracked tick by tick (each solve warm-started from the previous
# tick's solution), a recursion whose null-space part forgets where it started: a
# 0.02 rad perturbation is down to 1e-11 rad 280 ticks later on validation-legato, and
# slowest near joint limits.  So the whole target is tracked in independent blocks run
# side by side (vectorised over blocks): each block but the first starts TRACK_WARMUP
# ticks before the TRACK_BLOCK ticks it keeps, from a nearby pose, and has forgotten that
# start by then.  Measured against the tick-after-tick recursion on the bench's 60 s
# exercise (15 191 ticks) when this was chosen: largest difference 2e-5 rad with a 256-tick
# warm-up, 1.6e-8 rad with 384, 2e-11 with 512; 1.3 s instead of 21 s.  Re-measured on the
# exercise as planned with the lag-predicted first pass: 384 ticks 3.8e-6 rad
# (1 897 of its 15 191 ticks beyond 1e-10), 256 ticks 8.3e-3, 320 ticks 4.5e-4, 448 ticks
# 1.6e-7 — the bound depends on where the block starts fall; a block starting at a seed's
# own tick (an impact) forgets faster (docs/decisions/0002-precomputed-kinematic-layer.md).
TRACK_WARMUP = 384
TRACK_BLOCK = 128
# Where a block's warm-up has not forgotten its start — it settled on another posture of
# the redundant arm, which no warm-up length rules out (held out, seed 9001: 2 of 40 scores,
# 13 deg over 141 ticks and 122 deg over 326 ticks against the recursion, and the seated
# player's left arm flung 1 m off its target) — the block is solved again from where the
# block before ends, as the recursion would: a block is kept only where its warm-up's last
# step lies within TRACK_AGREE_RAD of the block before at that tick (they agree to ~1e-8
# rad where it forgot, as measured above).
TRACK_AGREE_RAD = 1e-6
# The per-problem constants (``_per_problem``: ~70 numbers per problem) are cached for the
# problem counts the solvers meet again and again (the blocks side by side, the impacts of
# the trunk plan), not for a one-off layout over every tick of a piece (the trunk's frame
# in ``_track_arms``: 2 problems per tick): cached, that one kept ~165 MiB for a 10-minute
# piece in every controller, two of them alive during a correction pass, and pushed a
# 10-minute render's physics stage over 1 GiB.
CONST_CACHE_MAX_PROBLEMS = 8192
# Bytes of tracked steps buffered before they are written to their ticks (_track_arms).
TRACK_FLUSH_BYTES = 2 ** 22


class _Consts(dict):
    """KinematicLayer._per_problem's constants: an entry is formed when first read."""

    def __init__(self, entry, M: int) -> None:
        super().__init__()
        self._entry, self._M = entry, M

    def __missing__(self, key: str):
        v = self[key] = self._entry(key, self._M, self)
        return v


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
    # a held-trunk track's blocks (KinematicLayer.track): each block's arm joints (B, 14)
    # at the last step of its warm-up, and whether it was solved again from the block before
    warm_end: np.ndarray | None = None
    resolved: np.ndarray | None = None


def full_pinv(arms: np.ndarray) -> np.ndarray:
    """(..., 17, 6) J# from its arm blocks (..., 2, 7, 3): R arm (joints 3-9) on the R
    tip (rows 0-2), L arm (10-16) on the L tip (3-5), exact zeros elsewhere."""
    P = np.zeros(arms.shape[:-3] + (17, 6))
    P[..., 3:10, 0:3] = arms[..., 0, :, :]
    P[..., 10:17, 3:6] = arms[..., 1, :, :]
    return P


# Cyclic index pairs: (a x b)_c = a_{c+1} b_{c+2} - a_{c+2} b_{c+1}.
_C1 = np.array([1, 2, 0])
_C2 = np.array([2, 0, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis, (..., 3): four gathers and three products, each over the
    whole array (np.cross's axis bookkeeping dominates for the small arrays here)."""
    return a[..., _C1] * b[..., _C2] - a[..., _C2] * b[..., _C1]


_C12 = np.r_[_C1, _C2]


def _cross0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the FIRST axis (components first: (3, ...)); one gather per operand (a
    gather costs ~2 us whatever its size here, a slice of it ~0.2)."""
    ga, gb = a[_C12], b[_C12]
    return ga[:3] * gb[3:] - ga[3:] * gb[:3]


# A symmetric 3x3 matrix stored as its 6 upper entries (00, 01, 02, 11, 12, 22) along the
# first axis: the products whose sums are its entries, its diagonal, the full 3x3 from the
# six, and its cofactors C_rc = A_{r+1,c+1} A_{r+2,c+2} - A_{r+1,c+2} A_{r+2,c+1}.
_I6 = np.array([0, 0, 0, 1, 1, 2])
_J6 = np.array([0, 1, 2, 1, 2, 2])
_DIAG = np.array([0, 3, 5])
_FULL9 = np.array([0, 1, 2, 1, 3, 4, 2, 4, 5])
_CF = (np.array([3, 2, 1, 0, 1, 0]), np.array([5, 4, 4, 5, 2, 3]),
       np.array([4, 1, 2, 2, 0, 1]), np.array([4, 5, 3, 2, 4, 1]))
_CF24 = np.concatenate(_CF)   # the four gathers as one


_sum = np.add.reduce   # x.sum(axis) without the method's Python wrapper
_any = np.logical_or.reduce


def _c(v: float) -> np.ndarray:
    """A 0-d array: as a ufunc's scalar operand it skips the conversion of a Python or
    NumPy scalar (~0.8 us on top of a ~1.2 us call on these small arrays); the same
    numbers."""
    return np.array(float(v))


_ZERO, _ONE = _c(0.0), _c(1.0)
_HEAD_R, _SHAFT_L = _c(C.MALLET_HEAD_RADIUS_M), _c(C.MALLET_SHAFT_LENGTH_M)


def _inv3_6(A: np.ndarray) -> np.ndarray:
    """Inverses (6, ...) of symmetric 3x3 matrices given by their 6 upper entries (6, ...),
    by the adjugate (the cofactor matrix of a symmetric matrix is symmetric)."""
    G = A[_CF24]
    Cf = G[0:6] * G[6:12] - G[12:18] * G[18:24]
    r = _ONE / _sum(A[0:3] * Cf[0:3], 0)
    return Cf * r


def _sym9(A: np.ndarray) -> np.ndarray:
    """The full (3, 3, ...) matrices of symmetric ones given by their 6 upper entries."""
    return A[_FULL9].reshape((3, 3) + A.shape[1:])


def _soa_joints(q: np.ndarray) -> np.ndarray:
    """The arm joints of N poses q (N, 17) as (7, 2N), arms interleaved (R, L per pose)."""
    return np.ascontiguousarray(q[:, 3:].reshape(2 * len(q), 7).T)


def _turn_cols(cols: list, i: int, s: np.ndarray, c: np.ndarray) -> list:
    """The columns of R Rot_i(angle), R given by its columns, for a rotation about the
    local coordinate axis i with sine s and cosine c: column i stays, the next two mix."""
    j, k = (i + 1) % 3, (i + 2) % 3
    out = list(cols)
    out[j] = c * cols[j] + s * cols[k]
    out[k] = c * cols[k] - s * cols[j]
    return out


def _ramped(mask: np.ndarray, n: int) -> np.ndarray:
    """``mask`` (T, k) bool as weights in [0, 1]: 1 where it holds, falling linearly to 0
    over the n ticks either side."""
    out = mask.astype(np.float64)
    for j in range(1, n + 1):
        w = 1.0 - j / (n + 1)
        np.maximum(out[j:], w * mask[:-j], out=out[j:])
        np.maximum(out[:-j], w * mask[j:], out=out[:-j])
    return out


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
    operations.  tests/physics/test_kinematics_vs_mujoco.py checks it against
    ``mj_kinematics``/``mj_jac`` (1e-9); it is kept because on the IK's workload it is
    faster than MuJoCo's one-pose-a-call functions
    (docs/decisions/0111-ik-kinematics-own-or-mujoco.md, tools/ik_kinematics_bench.py).

    The hoop geometry the clearance term (:meth:`hoop_clearance_step`) works with:
    ``hoops`` (D, 5), one row per drum of ``scene.placements``, lab frame, metres: head
    centre x, y; the lowest height the shaft's axis may pass the hoop ring at (hoop top +
    shaft radius); the ring's radius (the hoop capsules' axis); the felt centre's height
    resting on the head.  ``shaft_reach`` (m): a ring nearer the felt's centre along the
    shaft than this (felt radius + half the hoop's width) meets the felt, not the shaft.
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
        # the grip's preference; a seated French player's raised with its elbows (posture.py)
        pref = np.radians(posture.preferred_deg(scene, self.lua, ELBOW_OFFSET[2], POSTURE_DEG[scene.grip]))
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
        # standing (or seated German): ELBOW_OFFSET; a seated French player's is raised (posture.py)
        self._elbow_offset = posture.elbow_offsets(scene, self.lua, ELBOW_OFFSET)
        self._consts: dict[int, dict[str, np.ndarray]] = {}   # per-problem constants by M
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
        th_R = _quat_mat(m.body_quat[thorax])
        tj = [int(m.dof_jntid[k]) for k in scene.trunk_dof]
        assert all(int(m.jnt_bodyid[j]) == thorax for j in tj), "trunk joints must all be the thorax's"
        t_axis = m.jnt_axis[tj].copy()          # (3, 3) local axes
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
        b_R = np.array([[_quat_mat(m.body_quat[b]) for b in ch] for ch in chains])        # (2, 4, 3, 3)
        # joints per arm body (the mallet's fulcrum is held at 0: no rotation)
        self._body_joints = [int(m.body_jntnum[chains[0][bi]]) for bi in range(3)]
        arm_j = np.array([[int(m.dof_jntid[k]) for k in scene.hands[h].dof] for h in ("R", "L")])   # (2, 7)
        for h, ch in zip(range(2), chains):
            adr = [int(m.body_jntadr[b]) for b in ch[:3]]
            flat = [adr[bi] + i for bi in range(3) for i in range(self._body_joints[bi])]
            assert flat == list(arm_j[h]), "arm joints must be the arm bodies' joints in order"
        a_axis = m.jnt_axis[arm_j].copy()       # (2, 7, 3)
        # the body (0 upper arm, 1 forearm, 2 hand) whose origin anchors each arm joint
        self._a_body = np.repeat(np.arange(3), self._body_joints)
        head = (hr.head_geom, scene.hands["L"].head_geom)
        for h, g in zip(("R", "L"), head):
            assert int(m.geom_bodyid[g]) == scene.hands[h].mallet_body
        self._head_pos = np.array([m.geom_pos[g] for g in head])   # (2, 3) in the mallet frame
        # the shaft's direction from the felt towards the hand (the mallet frame's origin is
        # the grip point on the shaft's axis), unit, in the mallet frame
        self._shaft_dir = -self._head_pos / np.linalg.norm(self._head_pos, axis=1, keepdims=True)
        # The forward kinematics below relies on what model.py builds: every hinge turns
        # about a coordinate axis of its body (±x, ±y, ±z), anchored at the body's origin,
        # the bodies are not rotated against their parents, and both arms have the same
        # axes (up to sign).  Rotating a frame about a coordinate axis then mixes two of
        # its columns (a few multiply-adds per pose, no general 3x3 products).
        def coord(ax: np.ndarray):
            nz = np.flatnonzero(ax)
            return (int(nz[0]), float(ax[nz[0]])) if len(nz) == 1 and abs(abs(ax[nz[0]]) - 1.0) < 1e-12 else None
        t_c = [coord(a) for a in t_axis]
        a_c = [[coord(a_axis[h, j]) for j in range(7)] for h in range(2)]
        eye = np.eye(3)
        ok = (all(c is not None for c in t_c)
              and all(a_c[0][j] is not None and a_c[1][j] is not None and a_c[0][j][0] == a_c[1][j][0] for j in range(7))
              and not np.any(m.jnt_pos[tj]) and not np.any(m.jnt_pos[arm_j])
              and all(np.array_equal(b_R[h, bi], eye) for h in range(2) for bi in range(4)) and np.array_equal(th_R, eye))
        if not ok:
            raise ValueError("the kinematic layer needs hinges about their bodies' coordinate axes, anchored at the "
                             "body origins, in unrotated bodies (as physics.model builds the percussionist)")
        # the forearm, hand and mallet offsets are the same for both arms (only the
        # shoulders are mirrored), so the chain uses them as plain numbers
        assert np.array_equal(self._b_pos[0, 1:], self._b_pos[1, 1:])
        self._b_nz = [tuple(int(c) for c in range(3) if np.any(self._b_pos[:, bi, c])) for bi in range(4)]
        self._b_off = [[_c(x) for x in self._b_pos[0, bi]] for bi in range(4)]   # 0-d, see _c
        self._head_nz = tuple(int(c) for c in range(3) if np.any(self._head_pos[:, c]))
        # (the chain builds each origin as a new array from its parent's: every body, and
        # the felt, sits away from its parent's origin)
        assert all(self._b_nz) and self._head_nz
        self._t_ax = [c[0] for c in t_c]
        self._t_sign = np.array([c[1] for c in t_c])
        self._a_ax = [a_c[0][j][0] for j in range(7)]
        self._a_sign = np.array([[a_c[h][j][1] for j in range(7)] for h in range(2)])   # (2, 7)
        # Each arm hinge as it acts on a frame kept as its columns (rows of a (3, 3) array,
        # ``Fc``): new column b = sum_r rot[b, r] old column r, rot = I + cos C + sin S, with
        # for a turn about axis i (j, k the next two): the i column kept, j' = c j + s k,
        # k' = c k - s j.  Products with these 0/±1 patterns are exact, so the mixed columns
        # are the same numbers as mixing them one by one.
        self._rot_i, self._rot_c, self._rot_s = np.zeros((3, 7, 3, 3))
        for j, i in enumerate(self._a_ax):
            jj, kk = (i + 1) % 3, (i + 2) % 3
            self._rot_i[j, i, i] = 1.0
            self._rot_c[j, jj, jj] = self._rot_c[j, kk, kk] = 1.0
            self._rot_s[j, jj, kk], self._rot_s[j, kk, jj] = 1.0, -1.0
        # the arm joints' metric, posture weights and preferred angles (the same per hand)
        self._w_arm = self.winv[3:10].copy()
        assert np.array_equal(self.winv[3:10], self.winv[10:17])
        self._pw_arm = np.stack([self.p_w[3:10], self.p_w[10:17]])
        self._kpw_arm = POSTURE_GAIN * self._pw_arm
        self._kpw17 = POSTURE_GAIN * self.p_w
        self._t_sign0 = [_c(x) for x in self._t_sign]
        self._qpref_arm = np.stack([self.q_pref[3:10], self.q_pref[10:17]])
        self._lo_arm = np.stack([self.lower[3:10], self.lower[10:17]])
        self._hi_arm = np.stack([self.upper[3:10], self.upper[10:17]])
        margin = np.full((2, 7), np.radians(LIMIT_MARGIN_DEG))
        # (a preferred angle inside a margin, the German pronation of 80 deg against its
        # 90 deg limit, ends that margin there: the margin does not undo the grip)
        self._lo_margin_arm = np.minimum(self._lo_arm + margin, self._qpref_arm)
        self._hi_margin_arm = np.maximum(self._hi_arm - margin, self._qpref_arm)
        self._k_margin_gain = _c(LIMIT_MARGIN_GAIN)
        self._lam2 = C.IK_DAMPING ** 2
        # the damping added to the diagonal of a symmetric 3x3 stored as 6 entries (6, 1)
        self._lam2_6 = np.zeros((6, 1))
        self._lam2_6[_DIAG] = self._lam2
        self._elbow_damp_6 = np.zeros((6, 1))
        self._elbow_damp_6[_DIAG] = 0.01
        # per drum (D, 5): head centre x, y, the lowest height the shaft's axis may pass
        # the hoop ring at (hoop top + shaft radius), that ring's radius (the hoop
        # capsules' axis, model._add_drum) and the felt centre's height resting on the head
        hoop_r = instrument.HOOP_WIDTH_M / 2
        self.hoops = np.array([[p.center[0], p.center[1],
                                 p.center[2] + instrument.HOOP_HEIGHT_ABOVE_HEAD_M + C.MALLET_SHAFT_RADIUS_M,
                                 p.radius_m + hoop_r, p.center[2] + C.MALLET_HEAD_RADIUS_M]
                                for p in scene.placements]).reshape(-1, 5)
        self.shaft_reach = C.MALLET_HEAD_RADIUS_M + hoop_r   # m: nearer, the felt meets the hoop
        assert np.all(self.hoops[:, 2] < self.hoops[:, 4]), "the hoop_clearance_step prefilter needs it"
        # the same per drum as (D, 1) columns, for hoop_clearance_step's drums side by side, and
        # the prefilter's bound
        self._hoop_cols = [np.ascontiguousarray(self.hoops[:, c:c + 1]) for c in range(5)]
        self._hoop_ring2 = self._hoop_cols[3] * self._hoop_cols[3]
        band = self._hoop_cols[3] + (hoop_r + C.MALLET_SHAFT_RADIUS_M)
        self._hoop_band2 = band * band
        self._hoop_zmax = _c(self.hoops[:, 2].max(initial=-np.inf))
        self._k_slope, self._k_eps12, self._k_reach = _c(HOOP_CLEARANCE_SLOPE), _c(1e-12), _c(self.shaft_reach)
        self._k_handoff_rise = _c(HANDOFF_HOOP_RISE_MAX)
        self._k_elbow_gain = _c(ELBOW_GAIN)
        self._elbow_cap = None if ELBOW_ABOVE_SHOULDER_MAX_M is None else _c(ELBOW_ABOVE_SHOULDER_MAX_M)
        self._k_eps3, self._k_eps9, self._k_pitch_gain = _c(1e-3), _c(1e-9), _c(PITCH_GAIN)
        self._k_null_min = _c(1.0 / HOOP_NULL_SPACE_GAIN_MAX)

    # --- forward kinematics and the DLS steps, component-major ------------------------
    # The solvers work on M problems side by side (M = 2 N: the two arms of N poses,
    # interleaved R, L) with the problem index LAST: a vector is (3, M), a joint vector
    # (7, M), the arm's Jacobian columns (3, 7, M).  Every NumPy call then runs one
    # contiguous inner loop over the problems instead of thousands of 3-element ones, and
    # the scalar formulas (3x3 adjugates, cross products) are a few calls over stacked
    # entries: for the ~40 blocks of a tracked piece the calls' fixed cost, not their
    # arithmetic, is what the kinematic layer spends its time on.
    def _per_problem(self, M: int) -> dict[str, np.ndarray]:
        """Per-hand constants laid out for M interleaved problems (cached per M up to
        CONST_CACHE_MAX_PROBLEMS), each formed when first read: the trunk's layout over a
        whole piece reads three of them, the solvers all."""
        c = self._consts.get(M)
        if c is None:
            c = _Consts(self._const_entry, M)
            if M <= CONST_CACHE_MAX_PROBLEMS:
                self._consts[M] = c
        return c

    def _const_entry(self, key: str, M: int, c: dict) -> np.ndarray | list:
        """Entry ``key`` of :meth:`_per_problem`'s constants for M problems (``c``: the
        entries formed so far)."""
        n = M // 2

        def lay(v: np.ndarray) -> np.ndarray:   # (2, k) per hand -> (k, M)
            return np.ascontiguousarray(np.tile(np.asarray(v, dtype=np.float64).T, (1, n)))

        per_hand = dict(sign=self._a_sign, lo=self._lo_arm, hi=self._hi_arm, kpw=self._kpw_arm,
                        lo_m=self._lo_margin_arm, hi_m=self._hi_margin_arm,
                        qpref=self._qpref_arm, sh=self._b_pos[:, 0], head=self._head_pos,
                        elbow=self._elbow_offset, shaft=self._shaft_dir)
        if key in per_hand:
            return lay(per_hand[key])
        if key == "nsign":
            return -c["sign"]
        if key == "sign10":
            return lay(self._a_sign[:, [0, 1, 2, 3, 4, 5, 6, 0, 1, 2]])[None]
        if key == "lo_b":
            return c["lo"] + 1e-6
        if key == "hi_b":
            return c["hi"] - 1e-6
        # the pelvis frame's columns and the thorax origin for the N poses
        R0 = self._root_R
        if key == "root_cols":
            return [np.ascontiguousarray(np.broadcast_to(R0[:, j, None], (3, n))) for j in range(3)]
        if key == "root_p":
            return np.ascontiguousarray(np.broadcast_to((self._root_p + R0 @ self._th_pos)[:, None], (3, n)))
        raise KeyError(key)

    def _trunk(self, qt: np.ndarray) -> tuple[list, np.ndarray, np.ndarray, np.ndarray]:
        """The trunk for N trunk poses ``qt`` (N, 3) rad, for the 2 N arm problems: the
        thorax frame's columns (3 arrays (3, 2N), lab frame), the shoulder bodies' origins
        (3, 2N) m, the trunk hinges' lab axes (3 joints, 3, N) and their common anchor, the
        thorax origin (3, N) m."""
        N = len(qt)
        k = self._per_problem(2 * N)
        cols, p = k["root_cols"], k["root_p"]
        t_axis = np.empty((3, 3, N))
        qT = np.ascontiguousarray(qt.T)
        st = np.sin(qT * self._t_sign[:, None])
        ct = np.cos(qT)
        for j in range(3):
            i = self._t_ax[j]
            t_axis[j] = cols[i] * self._t_sign0[j]
            cols = _turn_cols(cols, i, st[j], ct[j])
        cols2 = [c.repeat(2, 1) for c in cols]     # (the method: np.repeat's wrapper costs 1.4 us)
        p_sh = p.repeat(2, 1)
        for c in self._b_nz[0]:
            p_sh = p_sh + cols2[c] * k["sh"][c]
        return cols2, p_sh, t_axis, np.ascontiguousarray(p)

    def _arms(self, cols: list, p_sh: np.ndarray, qa: np.ndarray, shaft: bool = True) -> tuple[np.ndarray, ...]:
        """Both arms of M problems from their shoulder bodies: ``cols`` the shoulder body's
        frame (3 columns (3, M), lab frame), p_sh (3, M) m its origin, qa (7, M) rad.

        Returns tip (3, M) (the felt's lowest point), the elbow and wrist body origins
        (3, M), the arm hinges' lab axes (3, 10, M): the 7 joints, then the 3 shoulder
        joints again (for the elbow Jacobian, see :meth:`_columns`); a hinge's anchor is
        its body's origin (shoulder, elbow, wrist: ``_a_body``) — and the shaft's unit
        direction from the felt towards the hand (3, M) (None with ``shaft`` False: a
        pure task step does not use it)."""
        M = qa.shape[1]
        k = self._per_problem(M)
        # A turn about axis i mixes the next two columns (j, k) as one complex product:
        # (C_j + i C_k)(cos - i sin) = (cos C_j + sin C_k) + i (cos C_k - sin C_j), one
        # call where the real form takes six.  phase (7, 3, M): cos - i sin per joint.
        phase = np.empty((7, 3, M), dtype=np.complex128)
        phase.real = np.cos(qa)[:, None]
        phase.imag = np.sin(qa * k["nsign"])[:, None]   # -sin(q s): sin is odd, the same numbers
        pair = np.empty((3, M), dtype=np.complex128)
        axis = np.empty((3, 10, M))
        cols = list(cols)
        p = p_sh
        origins = []
        j = 0
        for bi in range(3):
            for _ in range(self._body_joints[bi]):
                i = self._a_ax[j]
                axis[:, j] = cols[i]
                jj, kk = (i + 1) % 3, (i + 2) % 3
                pair.real = cols[jj]
                pair.imag = cols[kk]
                z = pair * phase[j]
                cols[jj], cols[kk] = z.real, z.imag
                j += 1
            v = self._b_off[bi + 1]
            for c in self._b_nz[bi + 1]:
                p = p + cols[c] * v[c]
            origins.append(p)
        tip = p
        for c in self._head_nz:
            tip = tip + cols[c] * k["head"][c]
        tip[2] -= _HEAD_R
        if shaft:
            shaft = cols[0] * k["shaft"][0] + cols[1] * k["shaft"][1] + cols[2] * k["shaft"][2]
        else:
            shaft = None
        axis[:, 7:] = axis[:, :3]
        axis *= k["sign10"]
        return tip, origins[0], origins[1], axis, shaft

    def hoop_clearance_step(self, axis: np.ndarray, shaft: np.ndarray, tip: np.ndarray) -> np.ndarray:
        """(7, M) rad: the arm joints' step raising each shaft that would pass a drum's hoop
        too low, zero elsewhere (see HOOP_CLEARANCE_SLOPE); ``axis``, ``shaft``, ``tip``
        from :meth:`_arms`.

        For the drum under the felt (the tip horizontally inside its hoop ring), t (m) is
        the distance along the shaft from the felt's centre to the ring, and for any other
        drum whose ring the shaft runs over before its butt, to where it crosses that ring
        last, and for a drum whose ring it passes beside without crossing it (within the
        hoop's and the shaft's radii of the ring, horizontally), to where it leaves that
        band; ``need`` (m) is how much higher the axis must pass there (the largest rise
        over the drums counts); the shaft's direction is raised by
        PITCH_GAIN * need / t, with d(shaft_z)/dq_j = (axis_j x shaft)_z for a hinge
        turning the shaft."""
        M = shaft.shape[1]
        step = np.zeros((7, M))
        rise = self.hoop_rise(shaft, tip)
        j = rise.nonzero()[0]
        if len(j):
            g = axis[0, :7][:, j] * shaft[1, j] - axis[1, :7][:, j] * shaft[0, j]   # (7, m)
            step[:, j] = g * (self._k_pitch_gain * rise[j] / (_sum(g * g, 0) + self._k_eps9))
        return step

    def hoop_rise(self, shaft: np.ndarray, tip: np.ndarray) -> np.ndarray:
        """(M,): how much each shaft's direction (a sine) must rise to clear the hoops by
        HOOP_CLEARANCE_SLOPE (:meth:`hoop_clearance_step`), zero where none is in the way;
        ``shaft`` and ``tip`` (3, M) from :meth:`_arms`."""
        M = shaft.shape[1]
        out = np.zeros(M)
        # Bounds that stop most problems here, exact: the felt resting on the head has its
        # centre above the hoop's top + the shaft's radius (checked in __init__), so need > 0
        # implies shaft_z < HOOP_CLEARANCE_SLOPE, and with t < the shaft's length L, a felt
        # centre below zmin + L (HOOP_CLEARANCE_SLOPE - shaft_z).
        lack = self._k_slope - shaft[2]
        low = ((lack > _ZERO) & (tip[2] + _HEAD_R < self._hoop_zmax + _SHAFT_L * lack)).nonzero()[0]
        if not len(low):
            return out
        s, p = shaft[:, low], tip[:, low]
        h2 = s[0] ** 2 + s[1] ** 2 + self._k_eps12                 # (m,)
        # every drum at once, (D, m): the same operations per drum and problem as one drum
        # at a time; where several drums' hoops are in the way, the largest rise counts
        cx, cy, zmin, _, rest = self._hoop_cols
        ring2 = self._hoop_ring2
        dx, dy = p[0] - cx, p[1] - cy
        d2 = dx * dx + dy * dy
        inside = d2 < ring2
        b = dx * s[0] + dy * s[1]
        disc = b * b + h2 * (ring2 - d2)
        root = np.sqrt(np.maximum(disc, _ZERO))
        # The drum under the felt: where the shaft's line leaves its ring (|d + t s_xy| = ring).
        # Any other drum whose ring the shaft's line runs into (the hand and the butt over
        # a neighbour's hoop, as a soft stroke's low hand does beside a drum change): where
        # it leaves that ring again if the butt gets that far, else where it enters it
        # (the butt over that head), measured the same way.
        t_out = (root - b) / h2
        t_in = (-b - root) / h2
        t = np.where(inside, t_out, np.where(t_out < _SHAFT_L, t_out, t_in))
        crosses = inside | ((disc > _ZERO) & (b < _ZERO))
        # A shaft that passes beside the ring without crossing its axis (the felt outside
        # the hoop, the hand low beside it: the shaft runs along the hoop) still meets the
        # hoop where it is within the two capsules' radii of the ring horizontally.  Where
        # the term acts, need grows along the shaft (the clearance slope rises faster than
        # the shaft: lack > 0), so the point that counts is where the shaft's line leaves
        # that band, the ring widened by those radii (the same quadratic, a wider circle)
        disc_w = b * b + h2 * (self._hoop_band2 - d2)
        beside = ~crosses & (disc_w > _ZERO) & ((b < _ZERO) | (d2 < self._hoop_band2))
        if beside.any():
            t = np.where(beside, (np.sqrt(np.maximum(disc_w, _ZERO)) - b) / h2, t)
            crosses = crosses | beside
        # the felt's centre, no lower than where it rests on the head: a stroke's
        # target lies below the head (the felt is stopped there, not the target)
        fz = np.maximum(p[2] + _HEAD_R, rest)
        need = zmin + t * self._k_slope - (fz + t * s[2])
        # a ring closer to the felt's centre than the felt's and the hoop's radii is
        # where the hoop would meet the felt, not the shaft (a stroke at the rim); one
        # beyond the butt is not met at all
        hit = crosses & (need > _ZERO) & (t > self._k_reach) & (t < _SHAFT_L)
        if hit.any():
            out[low] = np.where(hit, np.maximum(need, _ZERO) / np.maximum(t, self._k_eps3), _ZERO).max(axis=0)
        return out

    def _hoop_in_null_space(self, h: np.ndarray, hN: np.ndarray) -> np.ndarray:
        """The hoop-clearance steps ``h`` (n, m) (:meth:`hoop_clearance_step`, one column per
        problem), given their null-space projections ``hN`` = (I - J# J) h: hN scaled so that
        it raises the shaft by as much as h alone would (h is a multiple of the shaft pitch's
        gradient g, so g . hN k = g . h for k = |h|^2 / (h . hN)), at most
        HOOP_NULL_SPACE_GAIN_MAX times."""
        hh = _sum(h * h, 0)
        return hN * (hh / np.maximum(_sum(h * hN, 0), hh * self._k_null_min))

    def kinematics(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Forward kinematics of N poses q (N, 17).

        Returns tip (N, 2, 3) (the felt's lowest point, lab frame, m), shoulder / elbow /
        wrist (N, 2, 3) body origins, and the hinge axes and anchors in the lab frame:
        trunk_axis, trunk_anchor (N, 3, 3); arm_axis, arm_anchor (N, 2, 7, 3).
        """
        q = np.asarray(q, dtype=np.float64)
        N = q.shape[0]
        cols, p_sh, t_axis, p_th = self._trunk(q[:, :3])
        tip, el, wr, axis, _ = self._arms(cols, p_sh, _soa_joints(q), shaft=False)
        axis = axis[:, :7]

        def aos(v):   # (3, 2N) -> (N, 2, 3)
            return v.T.reshape(N, 2, 3).copy()

        origins = np.stack([aos(p_sh), aos(el), aos(wr)], axis=2)
        return dict(tip=aos(tip), shoulder=origins[:, :, 0], elbow=origins[:, :, 1], wrist=origins[:, :, 2],
                    trunk_axis=t_axis.transpose(2, 0, 1).copy(),
                    trunk_anchor=np.broadcast_to(p_th.T[:, None, :], (N, 3, 3)),
                    arm_axis=axis.transpose(2, 1, 0).reshape(N, 2, 7, 3).copy(),
                    arm_anchor=origins[:, :, self._a_body])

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

    def hand_reversals_to_wrist(self, q: np.ndarray, x: np.ndarray, dt: float, keep: np.ndarray | None = None,
                                reuse: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """The tracked layer q (T, 17) with the strokes handed to the forearm and wrist (see
        REVERSAL_METRIC): the arm joints' path low-passed over REVERSAL_SMOOTH_S, then
        corrected back onto the tip targets ``x`` (T, 2, 3) by weighted least-norm steps
        until both tips are within REVERSAL_TOL_M (at most REVERSAL_ITERATIONS; a joint at
        a limit is held).  ``keep`` (T, 2) in [0, 1]: how much of an arm (R, L) keeps its
        tracked path instead of the low-passed one (a dead stroke's hold; None: none).
        Where the hand-off would pass a shaft lower over a hoop than the tracked arm did, by
        more than HANDOFF_HOOP_RISE_MAX, that arm keeps the tracked shaft's pitch there
        (:meth:`_keep_pitch`; reached and left linearly over the shoulder's
        REVERSAL_SMOOTH_S), its tip on the target.
        Returns a new (T, 17) array; the trunk is left as it is.

        ``reuse`` = (changed (T,) bool, previous result (T, 17)): a correction pass's
        ticks whose inputs (q, x) did not change within the smoothing's and the hoop
        hold's reach keep the previous result, the same numbers (every tick is solved on
        its own)."""
        from scipy.ndimage import gaussian_filter1d

        q = np.asarray(q, dtype=np.float64)
        T = len(q)
        out = q.copy()
        sigma = np.broadcast_to(np.asarray(REVERSAL_SMOOTH_S, dtype=np.float64), (7,)) / dt
        ramp = max(1, int(round(float(np.max(REVERSAL_SMOOTH_S)) / dt)))   # the hoop hold's ramp, ticks
        todo = np.ones(T, dtype=bool)
        if reuse is not None:
            changed, previous = reuse
            # gaussian_filter1d's reach (truncate 4): a changed tick moves the smoothed path
            # there, and so whether the hand-off lowers a shaft there, which holds the arm
            # up to a ramp away
            r = int(4.0 * sigma.max() + 0.5) + 1 + ramp
            near = np.convolve(changed.astype(np.int8), np.ones(2 * r + 1, dtype=np.int8), mode="same") > 0
            out[~near] = previous[~near]
            todo = near
        rows = np.flatnonzero(todo)
        if not len(rows):
            return out
        smooth = q[:, 3:].copy()
        both = np.tile(sigma, 2)   # the 14 arm columns, R then L
        for s in np.unique(sigma[sigma > 0.0]):
            cols = np.flatnonzero(both == s)
            smooth[:, cols] = gaussian_filter1d(q[:, 3 + cols], s, axis=0, mode="nearest")
        if keep is not None:
            smooth += np.repeat(keep, 7, axis=1) * (q[:, 3:] - smooth)
        res = self._hand_off(q, smooth, x, rows)
        # where the hand-off lowers a shaft over a hoop, from the hand-off as it would be:
        # the ticks computed and those a ramp beyond them (solved as well, so that the
        # ramp is that of a whole-piece solve)
        ext = np.flatnonzero(np.convolve(todo.astype(np.int8), np.ones(2 * ramp + 1, dtype=np.int8), mode="same") > 0)
        extra = np.setdiff1d(ext, rows, assume_unique=True)
        lowered = np.zeros((T, 2), dtype=bool)
        for ticks, poses in ((rows, res), (extra, self._hand_off(q, smooth, x, extra))):
            for c in range(0, len(ticks), REVERSAL_CHUNK):
                rise = self._hoop_rises(poses[c:c + REVERSAL_CHUNK])
                # (a rise no larger than the threshold cannot exceed the tracked one's by
                # more: the tracked poses' rise is formed only where it can)
                cand = np.flatnonzero((rise > self._k_handoff_rise).any(axis=1))
                if len(cand):
                    tc = ticks[c + cand]
                    lowered[tc] = rise[cand] > self._hoop_rises(q[tc]) + self._k_handoff_rise
        if lowered.any():
            # those arms keep the shaft's direction the tracked arm had (its sine's vertical
            # part), reached and left linearly over the shoulder's REVERSAL_SMOOTH_S
            w = _ramped(lowered, ramp)[rows]                                     # (n, 2)
            b = np.flatnonzero(w.any(axis=1))
            if len(b):
                res[b] = self._keep_pitch(res[b], q[rows[b]], x[rows[b]], w[b])
        out[rows] = res
        return out

    def _shafts(self, q: np.ndarray, columns: bool = True):
        """The arms of poses q (n, 17) as 2n problems (R, L per pose): tip, shaft direction
        (3, 2n), the hinge axes (:meth:`_arms`) and, with ``columns``, the tip's Jacobian
        columns (3, 7, 2n)."""
        cols, p_sh = self._trunk(q[:, :3])[:2]
        tip, el, wr, axis, shaft = self._arms(cols, p_sh, _soa_joints(q), True)
        return tip, shaft, axis, self._columns(tip, p_sh, el, wr, axis, elbow=False) if columns else None

    def _keep_pitch(self, qh: np.ndarray, tracked: np.ndarray, x: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The hand-off's poses qh (n, 17) moved so that each arm with weight w (n, 2) > 0
        points its shaft as high as qh's plus w of the way to the tracked pose's (the
        shaft direction's vertical component), its tip kept on x (n, 2, 3): weighted
        least-norm steps on the tip's 3 rows and that 1 (REVERSAL_METRIC, a joint at a
        limit held; no joint moved more than REVERSAL_MAX_STEP_RAD a step), each arm until
        it is within REVERSAL_TOL_M and 1e-5 of both, at most REVERSAL_ITERATIONS."""
        qh = qh.copy()
        n = len(qh)
        winv = np.asarray(REVERSAL_METRIC, dtype=np.float64)
        lam = REVERSAL_DAMPING ** 2 * np.eye(4)
        s_t = self._shafts(tracked, columns=False)[1][2].reshape(n, 2)
        s_0 = self._shafts(qh, columns=False)[1][2].reshape(n, 2)
        goal = (s_0 + w * (s_t - s_0)).ravel()
        xs = x.reshape(2 * n, 3).T
        act = np.flatnonzero(w.ravel() > 0.0)          # the problems (pose, arm) still moving
        for _ in range(REVERSAL_ITERATIONS):
            poses = np.unique(act // 2)
            tip, shaft, axis, X = self._shafts(qh[poses])
            col = 2 * np.searchsorted(poses, act // 2) + act % 2   # each problem's column there
            e_tip = xs[:, act] - tip[:, col]                                     # (3, m)
            e_s = goal[act] - shaft[2, col]                                      # (m,)
            go = (np.abs(e_tip).max(axis=0) > REVERSAL_TOL_M) | (np.abs(e_s) > 1e-5)
            if not go.any():
                break
            act, col, e_tip, e_s = act[go], col[go], e_tip[:, go], e_s[go]
            g = axis[0, :7][:, col] * shaft[1, col] - axis[1, :7][:, col] * shaft[0, col]   # d shaft_z / dq (7, m)
            J = np.concatenate([X[:, :, col], g[None]], axis=0).transpose(2, 0, 1)      # (m, 4, 7)
            i_p, c0 = act // 2, 3 + 7 * (act % 2)
            idx = c0[:, None] + np.arange(7)                                         # (m, 7) joint columns
            qa = qh[i_p[:, None], idx]
            held = (qa <= self.lower[idx] + 1e-4) | (qa >= self.upper[idx] - 1e-4)
            JW = J * np.where(held, 0.0, winv)[:, None, :]
            A = JW @ J.transpose(0, 2, 1) + lam
            err = np.concatenate([e_tip, e_s[None]], axis=0).T                         # (m, 4)
            step = (JW.transpose(0, 2, 1) @ np.linalg.solve(A, err[..., None]))[..., 0]
            big = np.abs(step).max(axis=1, keepdims=True)
            step *= np.minimum(1.0, REVERSAL_MAX_STEP_RAD / np.maximum(big, 1e-12))
            qh[i_p[:, None], idx] = np.clip(qa + step, self.lower[idx], self.upper[idx])
        return qh

    def _hand_off(self, q: np.ndarray, arm: np.ndarray, x: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """:meth:`hand_reversals_to_wrist`'s solve for the ticks ``rows``: from the tracked
        poses q[rows] with their arm joints on ``arm`` (T, 14), back onto the targets;
        returns the poses (len(rows), 17)."""
        lo, hi = self.lower, self.upper
        res = np.empty((len(rows), 17))
        # REVERSAL_CHUNK ticks at a time: every tick is solved on its own, so the numbers
        # are those of one whole-piece solve, and the kinematics' temporaries (~3 kB a
        # tick) stay a few MB however long the piece
        for c in range(0, len(rows), REVERSAL_CHUNK):
            rc = rows[c:c + REVERSAL_CHUNK]
            tracked = q[rc]
            qr = tracked.copy()
            qr[:, 3:] = arm[rc]
            far = self._onto_targets(qr, x[rc], REVERSAL_DIRECT_STEPS)
            if far.any():
                # the ticks the steps from the smoothed arm do not bring back: from the
                # tracked pose (on target) to the smoothed arm in REVERSAL_STAGES equal
                # moves, each followed by the steps back onto the target
                hard = np.flatnonzero(far)
                qh = tracked[hard]
                toward = (arm[rc[hard]] - qh[:, 3:]) / REVERSAL_STAGES
                for _ in range(REVERSAL_STAGES):
                    qh[:, 3:] = np.clip(qh[:, 3:] + toward, lo[3:], hi[3:])
                    self._onto_targets(qh, x[rc[hard]], REVERSAL_ITERATIONS)
                qr[hard] = qh
            res[c:c + len(rc)] = qr
        return res

    def _hoop_rises(self, q: np.ndarray) -> np.ndarray:
        """(n, 2): :meth:`hoop_rise` of each arm of the poses q (n, 17)."""
        tip, shaft = self._shafts(q, columns=False)[:2]
        return self.hoop_rise(shaft, tip).reshape(len(q), 2)

    def _onto_targets(self, q: np.ndarray, x: np.ndarray, iterations: int) -> np.ndarray:
        """:meth:`hand_reversals_to_wrist`'s steps back onto the tip targets, in place on
        the poses q (n, 17) for the targets x (n, 2, 3): weighted least-norm steps
        (REVERSAL_METRIC, REVERSAL_DAMPING; a joint at a limit held; no joint moved more
        than REVERSAL_MAX_STEP_RAD a step) until both tips are within REVERSAL_TOL_M, at
        most ``iterations``.  Returns which poses (n,) are still further off."""
        lo, hi = self.lower, self.upper
        winv = np.asarray(REVERSAL_METRIC, dtype=np.float64)
        lam = REVERSAL_DAMPING ** 2 * np.eye(3)
        act = np.arange(len(q))   # the poses not yet on target
        for _ in range(iterations):
            qa = q[act]
            k = self.kinematics(qa)
            err = x[act] - k["tip"]                                            # (n, 2, 3)
            far = np.linalg.norm(err, axis=2).max(axis=1) > REVERSAL_TOL_M
            if not far.any():
                return np.zeros(len(q), dtype=bool)
            act, qa, err = act[far], qa[far], err[far]
            J = self.tip_jacobian({n: v[far] for n, v in k.items()})
            for h, arm in enumerate((slice(3, 10), slice(10, 17))):
                Ja = J[:, 3 * h:3 * h + 3, arm]                                # (n, 3, 7)
                qh = qa[:, arm]
                held = (qh <= lo[arm] + 1e-4) | (qh >= hi[arm] - 1e-4)
                JW = Ja * np.where(held, 0.0, winv)[:, None, :]
                A = JW @ Ja.transpose(0, 2, 1) + lam
                step = (JW.transpose(0, 2, 1) @ np.linalg.solve(A, err[:, h, :, None]))[..., 0]
                big = np.abs(step).max(axis=1, keepdims=True)
                step *= np.minimum(1.0, REVERSAL_MAX_STEP_RAD / np.maximum(big, 1e-12))
                qa[:, arm] = np.clip(qh + step, lo[arm], hi[arm])
            q[act] = qa
        err = x[act] - self.kinematics(q[act])["tip"]
        out = np.zeros(len(q), dtype=bool)
        out[act] = np.linalg.norm(err, axis=2).max(axis=1) > REVERSAL_TOL_M
        return out

    def joints(self, name: str) -> np.ndarray:
        """Centres (2, 3) of 'wrist' or 'elbow' in the pose of the last :meth:`forward`."""
        return self.kinematics(self._q[None])[name][0].copy()

    def _pinv(self, J: np.ndarray, winv: np.ndarray) -> np.ndarray:
        JW = J * winv[..., None, :]                  # J W^-1, (N, 6, 17)
        return JW.transpose(0, 2, 1) @ np.linalg.inv(JW @ J.transpose(0, 2, 1) + self._lam6)

    @staticmethod
    def _columns(tip: np.ndarray, p_sh: np.ndarray, el: np.ndarray, wr: np.ndarray,
                 axis: np.ndarray, elbow: bool = True) -> np.ndarray:
        """(3, 10, M): the arm hinges' tip-Jacobian columns axis x (tip - anchor) (7), then
        the shoulder joints' elbow-Jacobian columns axis x (elbow - shoulder) (3), in one
        cross product; ``axis`` from :meth:`_arms`.  ``elbow`` False: the tip's 7 only
        (3, 7, M), for a pure task step."""
        n = 10 if elbow else 7
        lever = np.empty((3, n, axis.shape[2]))
        lever[:, 0:3] = (tip - p_sh)[:, None]
        lever[:, 3:5] = (tip - el)[:, None]
        lever[:, 5:7] = (tip - wr)[:, None]
        if elbow:
            lever[:, 7:10] = (el - p_sh)[:, None]
            return _cross0(axis, lever)
        return _cross0(axis[:, :7], lever)

    def _gram(self, X: np.ndarray, w: np.ndarray) -> np.ndarray:
        """J W^-1 J^T + lambda^2 I (6 upper entries, (6, M)) from J's columns X (3, 7, M)
        and the inverse metric w (7, 1) or (7, M); and X W^-1 (3, 7, M)."""
        XW = X * w
        A = _sum(XW[_I6] * X[_J6], 1)
        A += self._lam2_6     # lambda^2 on the diagonal entries (+0.0 on the others: exact)
        return A, XW

    def _elbow_terms(self, JeT: np.ndarray, p_sh: np.ndarray, el: np.ndarray,
                     elbow_off: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Je^T Je + 0.01 I (6 upper entries, (6, M)) and Je^T (elbow* - elbow) (3, M) for
        the shoulder joints' step towards each elbow's target, the damped least-squares
        solution (Je^T Je + 0.01 I)^-1 Je^T (elbow* - elbow) (scaled by ELBOW_GAIN in the
        posture term); JeT (3, 3 joints, M) from :meth:`_columns`."""
        A = _sum(JeT[:, _I6] * JeT[:, _J6], 0)
        A += self._elbow_damp_6
        return A, _sum(JeT * (p_sh + elbow_off - el)[:, None], 0)

    def solve_batch(self, q0: np.ndarray, targets: np.ndarray, iterations: int = C.IK_ITERATIONS,
                    posture: bool = True, trunk: np.ndarray | None = None) -> BatchIK:
        """Move N poses ``q0`` (N, 17) towards tips on ``targets`` (N, 2, 3); one DLS step
        per iteration, each (but the last, a pure task step) with the null-space posture
        objective.  ``trunk`` (N, 3) rad: hold the trunk at these angles, move the arms."""
        if trunk is not None:
            return self._solve_arms(q0, targets, trunk, iterations, posture)
        q = np.array(q0, dtype=np.float64)
        N = q.shape[0]
        k = self._per_problem(2 * N)
        winv = np.broadcast_to(self.winv, (N, 17))
        P = np.zeros((N, 17, 6))
        e = np.zeros((N, 2, 3))
        lo, hi = self.lower + 1e-6, self.upper - 1e-6
        J = np.zeros((N, 6, 17))
        # The posture step is projected with the first-order null space, so a large one
        # leaves a second-order tip error: the last iteration is a pure task step.
        for it in range(iterations + 1 if posture else iterations):
            cols, p_sh, t_axis, p_th = self._trunk(q[:, :3])
            post = posture and it < iterations
            tip, el, wr, axis, shaft = self._arms(cols, p_sh, _soa_joints(q), shaft=post)
            e = targets - tip.T.reshape(N, 2, 3)
            # the tip Jacobian (N, 6, 17): hinge columns axis x (tip - anchor)
            tip2 = tip.reshape(3, N, 2)
            jt = _cross0(t_axis.transpose(1, 0, 2)[:, :, :, None], (tip2 - p_th[:, :, None])[:, None])   # (3, 3, N, 2)
            XE = self._columns(tip, p_sh, el, wr, axis, post)
            X = XE[:, :7].reshape(3, 7, N, 2)
            J[:, 0:3, 0:3] = jt[..., 0].transpose(2, 0, 1)
            J[:, 3:6, 0:3] = jt[..., 1].transpose(2, 0, 1)
            J[:, 0:3, 3:10] = X[..., 0].transpose(2, 0, 1)
            J[:, 3:6, 10:17] = X[..., 1].transpose(2, 0, 1)
            P = self._pinv(J, winv)
            dq = (P @ e.reshape(N, 6, 1))[..., 0]
            # A joint at its limit that the step would push further is frozen (its column
            # removed) and the step recomputed, so the other joints take over the task.
            blocked = ((q <= lo) & (dq < _ZERO)) | ((q >= hi) & (dq > _ZERO))
            rows = _any(blocked, 1).nonzero()[0]
            if len(rows):
                P[rows] = self._pinv(J[rows], np.where(blocked[rows], 0.0, winv[rows]))
                dq[rows] = (P[rows] @ e[rows].reshape(len(rows), 6, 1))[..., 0]
            if post:
                dpost = self._kpw17 * (self.q_pref - q)
                Ae, rhs = self._elbow_terms(XE[:, 7:], p_sh, el, k["elbow"])
                de = (self._k_elbow_gain * _sum(_sym9(_inv3_6(Ae)) * rhs, 1)).reshape(3, N, 2)
                dpost[:, 3:6] += de[..., 0].T
                dpost[:, 10:13] += de[..., 1].T
                if len(rows):
                    dpost[blocked] = 0.0   # a joint held at its limit, by the posture step too (see _arm_steps)
                dq += dpost - (P @ (J @ dpost[..., None]))[..., 0]   # (I - J# J) dq_posture
                dp = self.hoop_clearance_step(axis, shaft, tip).reshape(7, N, 2)
                for arm, c0 in ((0, 3), (1, 10)):
                    on = _any(dp[..., arm] != _ZERO, 0).nonzero()[0]
                    if len(on):
                        h = np.zeros((len(on), 17))
                        h[:, c0:c0 + 7] = dp[:, on, arm].T
                        hN = h - (P[on] @ (J[on] @ h[..., None]))[..., 0]
                        dq[on] += self._hoop_in_null_space(h.T, hN.T).T
            q = np.minimum(np.maximum(q + dq, self.lower), self.upper)
        # err_m is the error before the last (pure task) step: an upper bound, and one
        # forward pass cheaper than measuring it again.
        return BatchIK(q=q, err_m=np.sqrt((e * e).sum(axis=2)), pinv=P)

    def _solve_arms(self, q0: np.ndarray, targets: np.ndarray, trunk: np.ndarray, iterations: int,
                    posture: bool) -> BatchIK:
        """:meth:`solve_batch` with the trunk held (see :meth:`_arm_steps`)."""
        q = np.array(q0, dtype=np.float64)
        N = q.shape[0]
        q[:, :3] = trunk
        cols, p_sh = self._trunk(q[:, :3])[:2]
        qa, P, e = self._arm_steps(_soa_joints(q), cols, p_sh, np.ascontiguousarray(targets.reshape(2 * N, 3).T),
                                   iterations, posture)
        q[:, 3:] = qa.T.reshape(N, 14)
        Pa = P.transpose(2, 1, 0).reshape(N, 2, 7, 3)
        return BatchIK(q=q, err_m=np.sqrt((e * e).sum(axis=0)).reshape(N, 2), pinv=full_pinv(Pa), pinv_arms=Pa)

    def _arm_steps(self, qa: np.ndarray, cols: list, p_sh: np.ndarray, x: np.ndarray, iterations: int,
                   posture: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The DLS steps with the trunk held, for M arm problems: the two arms are then
        independent 3x7 problems (the trunk's metric is 0, so J W^-1 J^T is block
        diagonal), solved with closed-form 3x3 inverses — the same steps, limits and
        posture term as the full solve.  qa (7, M) rad, the shoulder frame ``cols`` and
        origin p_sh (:meth:`_trunk`), tip targets x (3, M) m.  Returns qa (7, M), J# at the
        last step (3, 7, M) and the tip error before it (3, M)."""
        k = self._per_problem(qa.shape[1])
        w = self._w_arm[:, None]
        lo, hi, lo_b, hi_b = k["lo"], k["hi"], k["lo_b"], k["hi_b"]
        P = e = None
        M = qa.shape[1]
        for it in range(iterations + 1 if posture else iterations):
            post = posture and it < iterations
            tip, el, wr, axis, shaft = self._arms(cols, p_sh, qa, post)
            e = x - tip
            XE = self._columns(tip, p_sh, el, wr, axis, post)
            X = XE[:, :7]                                            # J's columns (3, 7, M)
            A, XW = self._gram(X, w)
            if post:
                # the elbow step's 3x3 system inverted with the task's, in one stack
                Ae, rhs = self._elbow_terms(XE[:, 7:], p_sh, el, k["elbow"])
                Ai = _sym9(_inv3_6(np.concatenate([A, Ae], axis=1)))
            else:
                Ai = _sym9(_inv3_6(A))
            # J# = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1, (3, 7, M): J#[j, c] at [c, j]
            P = _sum(XW[:, None] * Ai[:, :, None, :M], 0)
            dq = _sum(P * e[:, None], 0)
            # A joint at its limit that the step would push further is frozen (its column
            # removed) and the step recomputed, so the other joints take over the task.
            blocked = ((qa <= lo_b) & (dq < _ZERO)) | ((qa >= hi_b) & (dq > _ZERO))
            cb = _any(blocked, 0).nonzero()[0]
            if len(cb):
                # recomputed for the problems with a blocked joint only (in ~85 % of the
                # steps a few of the ~230 problems): the others' J# and step are the same
                # numbers as recomputing them with their unchanged metric
                Xb = X[:, :, cb]
                Ab, XWb = self._gram(Xb, np.where(blocked[:, cb], _ZERO, w))
                Pb = _sum(XWb[:, None] * _sym9(_inv3_6(Ab))[:, :, None], 0)
                P[:, :, cb] = Pb
                dq[:, cb] = _sum(Pb * e[:, cb][:, None], 0)
            if post:
                dpost = k["kpw"] * (k["qpref"] - qa)
                # off the limits by LIMIT_MARGIN_DEG (zero inside the margins)
                dpost += self._k_margin_gain * (np.minimum(np.maximum(qa, k["lo_m"]), k["hi_m"]) - qa)
                dpost[0:3] += self._k_elbow_gain * _sum(Ai[..., M:] * rhs, 1)
                if len(cb):
                    # A joint held at its limit is held by the posture step too: moved off
                    # by it, the next step's task part pushed it back onto the limit, and
                    # it chattered there, a tick on and a tick off (0238).
                    dpost[blocked] = _ZERO
                # (I - J# J) dq_posture
                dq += dpost - _sum(P * _sum(X * dpost, 1)[:, None], 0)
                dh = self.hoop_clearance_step(axis, shaft, tip)
                on = _any(dh != _ZERO, 0).nonzero()[0]
                if len(on):
                    h, Ph, Xh = dh[:, on], P[:, :, on], X[:, :, on]
                    dq[:, on] += self._hoop_in_null_space(h, h - _sum(Ph * _sum(Xh * h, 1)[:, None], 0))
            if self._elbow_cap is not None:
                # the elbow no higher than the shoulder (ELBOW_ABOVE_SHOULDER_MAX_M): where the
                # step would lift it above, its shoulder joints' part is moved back by the
                # least-norm change of the elbow's height, linearised (the elbow turns with
                # the shoulder's three joints only)
                d = el - p_sh
                gz = axis[0, 0:3] * d[1] - axis[1, 0:3] * d[0]            # d(elbow z)/dq, (3, M)
                over = d[2] + _sum(gz * dq[0:3], 0) - self._elbow_cap
                on = (over > _ZERO).nonzero()[0]
                if len(on):
                    g = gz[:, on]
                    dq[0:3, on] -= g * (over[on] / np.maximum(_sum(g * g, 0), self._k_eps12))
            qa = np.minimum(np.maximum(qa + dq, lo), hi)
        return qa, P, e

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
        warm_end = np.zeros((nb, 14))
        all_starts, all_keep = starts, keep_from
        if reuse is not None:
            old_x, old = reuse
            same = np.all(targets == old_x, axis=tuple(range(1, targets.ndim)))
            for b in range(nb):
                lo, hi = starts[b], min(T, starts[b] + steps)
                # (a block solved again from the block before is solved afresh: whether it
                # must be again depends on the blocks before it)
                if same[lo:hi].all() and not (compact and old.resolved[b]):
                    todo[b] = False
                    keep = slice(keep_from[b], hi)
                    Q[keep], E[keep] = old.q[keep], old.err_m[keep]
                    P[keep] = old.pinv_arms[keep] if compact else old.pinv[keep]
                    if compact:
                        warm_end[b] = old.warm_end[b]
        if todo.any():
            run = np.flatnonzero(todo)
            starts, keep_from, q = starts[run], keep_from[run], q[run]
            if compact:
                warm_end[run] = self._track_arms(q, targets, trunk, starts, keep_from, steps, iterations, Q, E, P)
            else:
                for s in range(steps):
                    ks = starts + s
                    live = ks < T
                    kk = np.minimum(ks, T - 1)
                    r = self.solve_batch(q, targets[kk], iterations=iterations)
                    q = r.q
                    keep = live & (ks >= keep_from)
                    Q[ks[keep]] = r.q[keep]
                    E[ks[keep]] = r.err_m[keep]
                    P[ks[keep]] = r.pinv[keep]
        if compact:
            resolved = np.zeros(nb, dtype=bool)
            for b in range(1, nb):
                kf = int(all_keep[b])
                if np.abs(warm_end[b] - Q[kf - 1, 3:]).max() <= TRACK_AGREE_RAD:
                    continue
                # its warm-up settled elsewhere: the recursion continued from tick kf - 1
                end = min(T, int(all_starts[b]) + steps)
                self._track_arms(Q[kf - 1][None], targets, trunk, np.array([kf]), np.array([kf]),
                                 end - kf, iterations, Q, E, P)
                resolved[b] = True
            return BatchIK(q=Q, err_m=E, pinv=None, pinv_arms=P, warm_end=warm_end, resolved=resolved)
        return BatchIK(q=Q, err_m=E, pinv=P)

    def _track_arms(self, q: np.ndarray, targets: np.ndarray, trunk: np.ndarray, starts: np.ndarray,
                    keep_from: np.ndarray, steps: int, iterations: int, Q: np.ndarray, E: np.ndarray,
                    P: np.ndarray) -> np.ndarray:
        """:meth:`track`'s blocks with the trunk on its plan, side by side: block b solves
        ticks starts[b] + s for s < steps, warm-started from the step before (q (B, 17) its
        start poses), and writes ticks >= keep_from[b] into Q (T, 17), E (T, 2) and the
        arm blocks of J# P (T, 2, 7, 3).  The trunk's frame and the targets depend on the
        tick alone, so they are laid out for every tick once; the arm state stays in the
        solver's component-major layout from step to step.  Returns each block's arm
        joints (B, 14) (R then L) at the step before its first kept tick (its start pose
        where it keeps from its start)."""
        T = len(targets)
        cols_t, psh_t = self._trunk(trunk)[:2]
        # per tick and arm (columns 2T): the shoulder frame's columns, its origin, the target
        per_tick = np.concatenate(cols_t + [psh_t, targets.reshape(2 * T, 3).T])   # (15, 2T)
        qa = _soa_joints(q)
        hand = np.arange(2)
        M = qa.shape[1]
        # Each step's solution, J# and error are copied into step buffers (three calls) and
        # written out to the ticks each block keeps TRACK_FLUSH_BYTES at a time (a few
        # gathers for many steps instead of ~10 small calls per step).
        n_buf = int(max(1, min(steps, TRACK_FLUSH_BYTES // (8 * 31 * M))))
        qa_h, P_h, e_h = np.empty((n_buf, 7, M)), np.empty((n_buf, 3, 7, M)), np.empty((n_buf, 3, M))
        s0 = 0
        # the step before each block's first kept tick -> the blocks whose warm-up ends there
        capture: dict[int, list[int]] = {}
        for b, w in enumerate((keep_from - starts - 1).tolist()):
            if w >= 0:
                capture.setdefault(w, []).append(b)
        warm_end = np.concatenate([q[:, 3:10], q[:, 10:17]], axis=1)
        for s in range(steps):
            ks = starts + s
            kk = np.minimum(ks, T - 1)
            g = per_tick[:, (2 * kk[:, None] + hand).ravel()]          # the 2B problems' columns
            qa, Pm, e = self._arm_steps(qa, [g[0:3], g[3:6], g[6:9]], g[9:12], g[12:15], iterations, True)
            at = capture.get(s)
            if at is not None:
                at = np.array(at)
                warm_end[at, :7] = qa[:, 2 * at].T
                warm_end[at, 7:] = qa[:, 2 * at + 1].T
            i = s - s0
            qa_h[i], P_h[i], e_h[i] = qa, Pm, e
            if i + 1 == n_buf or s + 1 == steps:
                self._track_flush(s0, s + 1, starts, keep_from, trunk, qa_h, P_h, e_h, Q, E, P)
                s0 = s + 1
        return warm_end

    @staticmethod
    def _track_flush(s0: int, s1: int, starts: np.ndarray, keep_from: np.ndarray, trunk: np.ndarray,
                     qa_h: np.ndarray, P_h: np.ndarray, e_h: np.ndarray, Q: np.ndarray, E: np.ndarray,
                     P: np.ndarray) -> None:
        """:meth:`_track_arms`'s buffered steps s0 <= s < s1 (buffer row s - s0) written to
        the ticks their blocks keep."""
        T = len(Q)
        ks = starts[None, :] + np.arange(s0, s1)[:, None]               # (steps, blocks)
        i_s, b_s = np.nonzero((ks < T) & (ks >= keep_from[None, :]))
        if not len(i_s):
            return
        kt = ks[i_s, b_s]
        Q[kt, :3] = trunk[kt]
        for h in range(2):
            col = 2 * b_s + h
            Q[kt, 3 + 7 * h:10 + 7 * h] = qa_h[i_s, :, col]
            E[kt, h] = np.sqrt((e_h[i_s, :, col] ** 2).sum(axis=1))
            P[kt, h] = P_h[i_s, :, :, col].transpose(0, 2, 1)
