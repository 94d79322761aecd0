"""The precomputed kinematic layer, and the contacts of spliced correction passes, on the real model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from percscore import instrument, pipeline
from percscore.physics import model_constants as C
from percscore.physics.ik import KinematicLayer
from percscore.physics.model import build_scene

from .conftest import DATA, kinematic_layer


@pytest.mark.parametrize("score", ["short.pscore", "short-german.pscore"])
def test_forward_kinematics_and_jacobian_match_mujoco(score):
    """Our batched FK (tips, shoulder/elbow/wrist) and tip Jacobian against
    mj_kinematics / mj_jac on random poses inside the joint limits, both grips."""
    tl = pipeline.compile_file(DATA / score)
    scene = build_scene(tl)
    m = scene.model
    d = mujoco.MjData(m)
    layer = KinematicLayer(scene)
    rng = np.random.default_rng(7)
    Q = layer.lower + (layer.upper - layer.lower) * rng.random((25, 17))
    k = layer.kinematics(Q)
    J = layer.tip_jacobian(k)
    jp = np.zeros((3, m.nv))
    for i in range(len(Q)):
        d.qpos[:] = 0.0
        d.qpos[layer.qadr] = Q[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for h, hand in enumerate("RL"):
            hi = scene.hands[hand]
            tip = d.geom_xpos[hi.head_geom].copy()
            tip[2] -= C.MALLET_HEAD_RADIUS_M
            assert np.abs(k["tip"][i, h] - tip).max() < 1e-9
            assert np.abs(k["shoulder"][i, h] - d.xpos[hi.shoulder_body]).max() < 1e-9
            assert np.abs(k["elbow"][i, h] - d.xpos[hi.elbow_body]).max() < 1e-9
            assert np.abs(k["wrist"][i, h] - d.xpos[hi.wrist_body]).max() < 1e-9
            mujoco.mj_jac(m, d, jp, None, tip, hi.mallet_body)
            assert np.abs(J[i, 3 * h:3 * h + 3] - jp[:, layer.dadr]).max() < 1e-9


def test_blocked_tracking_is_the_tick_after_tick_recursion():
    """track() (blocks side by side) gives the same q_t and J#_t as solving every tick
    warm-started from the one before, reaches the targets and never flips branch."""
    _, _, tg, ctl = kinematic_layer("short.pscore")
    T = len(tg.x)
    assert T > 2 * 512   # several blocks
    layer, ref = ctl.layer, ctl.trunk_ref
    q = ctl.q0.copy()
    seq_q = np.zeros((T, 17))
    seq_p = np.zeros((T, 17, 6))
    for k in range(T):
        r = layer.solve(q, tg.x[k], trunk=ref[k])
        q = seq_q[k] = r.q
        seq_p[k] = r.pinv
    # the tracked layer (before each impact's reversal is handed to the wrist,
    # ik.hand_reversals_to_wrist; test_reversal.py checks that step)
    assert np.abs(ctl.track.q - seq_q).max() < 1e-7
    assert np.abs(np.stack([ctl.pinv(k) for k in range(T)]) - seq_p).max() < 1e-5
    for q in (ctl.track.q, ctl.q_t):
        tips = layer.kinematics(q)["tip"]
        assert np.linalg.norm(tips - tg.x, axis=2).max() < 1e-3   # < 0.4 mm measured
    # smooth: no tick-to-tick jump beyond what the fastest target motion needs
    assert np.abs(np.diff(ctl.q_t, axis=0)).max() < 0.15


def test_a_block_that_settled_elsewhere_is_solved_again_from_the_block_before():
    """Where a block's warm-up settles on another posture of the redundant arm (a
    generated German score, two blocks), that block is solved on from the block before:
    the tracked layer is the tick-after-tick recursion again."""
    _, _, tg, ctl = kinematic_layer("block-settles-elsewhere.pscore")
    T = len(tg.x)
    assert T > 512 + 3 * 128   # several blocks
    q = ctl.q0.copy()
    seq_q = np.zeros((T, 17))
    for k in range(T):
        q = seq_q[k] = ctl.layer.solve(q, tg.x[k], trunk=ctl.trunk_ref[k]).q
    assert np.abs(ctl.track.q - seq_q).max() < 1e-6
    assert ctl.track.resolved.any()   # (the case it is about)


def test_the_tracked_arm_keeps_its_joints_off_their_limits():
    """A generated German score whose tracked wrist deviation sat within 2 deg of its
    radial limit on 62 % of the ticks, at the tops of the strokes, where the reversal
    hand-off then had no room to give the wrist the rebound (0246): every arm joint now
    stays more than 2 deg inside its range on 99 % of the ticks, the tips still on target."""
    _, _, tg, ctl = kinematic_layer("correction-loses-a-stroke-late.pscore")
    lo, hi = ctl.layer.lower[3:10], ctl.layer.upper[3:10]
    q = ctl.track.q[:, 3:].reshape(-1, 2, 7)
    inside = np.minimum(q - lo, hi - q)                      # (T, 2, 7) rad
    near = (inside < np.radians(2.0)).mean(axis=(0, 1))      # per joint, share of ticks
    assert near.max() <= 0.01, near                           # 0.0014 at most, measured
    tips = ctl.layer.kinematics(ctl.q_t)["tip"]
    assert np.linalg.norm(tips - tg.x, axis=2).max() < 1e-3


def test_spliced_passes_keep_every_contact_once():
    """patterns-tuplets, ID: the correction passes re-simulate windows that may restart on
    ticks where a contact begins (its onset back-dated into the tick before); each contact
    must come out once — every stroke one impact on its drum, no stray (a duplicated episode
    would be a stray impact)."""
    from pathlib import Path

    from percscore.physics.simulation import run_simulation

    tl = pipeline.compile_file(Path(__file__).parents[2] / "examples" / "patterns-tuplets.pscore")
    _, traj = pipeline.plan(tl)
    perf, stats = run_simulation(tl, traj, control="id")
    assert stats.passes >= 2 and stats.resimulated_ticks < 2.6 * (stats.ticks + 1)
    drums = {s.index: s.drum for s in tl.strokes}
    assert perf.missing == ()
    assert [i for i in perf.impacts if i.stroke is None] == []
    assert sorted(i.stroke for i in perf.impacts) == sorted(drums)
    assert all(i.drum == drums[i.stroke] and i.surface == "membrane" for i in perf.impacts)


def _step_drum_by_drum(layer: KinematicLayer, axis: np.ndarray, shaft: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """The hoop-clearance step one drum at a time: for the drum under the felt, where the
    shaft's line leaves its ring; for any other drum whose ring that line runs into, where
    it leaves it again if the butt gets that far, else where it enters it; for a drum whose
    ring it passes beside, within the hoop's and the shaft's radii, where it leaves that
    band; the largest
    rise over the drums (see ik.KinematicLayer.hoop_clearance_step)."""
    from percscore.physics import ik

    M = shaft.shape[1]
    step = np.zeros((7, M))
    lack = ik.HOOP_CLEARANCE_SLOPE - shaft[2]
    low = np.flatnonzero((lack > 0.0) & (tip[2] + C.MALLET_HEAD_RADIUS_M
                                         < layer.hoops[:, 2].max() + C.MALLET_SHAFT_LENGTH_M * lack))
    if not len(low):
        return step
    s, p = shaft[:, low], tip[:, low]
    h2 = s[0] ** 2 + s[1] ** 2 + 1e-12
    rise = np.zeros(len(low))
    L = C.MALLET_SHAFT_LENGTH_M
    for cx, cy, zmin, ring, rest in layer.hoops:
        dx, dy = p[0] - cx, p[1] - cy
        d2 = dx * dx + dy * dy
        inside = d2 < ring * ring
        fz = np.maximum(p[2] + C.MALLET_HEAD_RADIUS_M, rest)
        b = dx * s[0] + dy * s[1]
        disc = b * b + h2 * (ring * ring - d2)
        root = np.sqrt(np.maximum(disc, 0.0))
        t_out, t_in = (root - b) / h2, (-b - root) / h2
        t = np.where(inside, t_out, np.where(t_out < L, t_out, t_in))
        crosses = inside | ((disc > 0.0) & (b < 0.0))
        # beside the ring, within the hoop's and the shaft's radii: where it leaves that band
        band = ring + (instrument.HOOP_WIDTH_M / 2 + C.MALLET_SHAFT_RADIUS_M)
        band2 = band * band
        disc_w = b * b + h2 * (band2 - d2)
        beside = ~crosses & (disc_w > 0.0) & ((b < 0.0) | (d2 < band2))
        t = np.where(beside, (np.sqrt(np.maximum(disc_w, 0.0)) - b) / h2, t)
        crosses = crosses | beside
        need = zmin + t * ik.HOOP_CLEARANCE_SLOPE - (fz + t * s[2])
        hit = crosses & (need > 0.0) & (t > layer.shaft_reach) & (t < L)
        rise = np.maximum(rise, np.where(hit, np.maximum(need, 0.0) / np.maximum(t, 1e-3), 0.0))
    on = np.flatnonzero(rise)
    if len(on):
        j = low[on]
        g = axis[0, :7][:, j] * shaft[1, j] - axis[1, :7][:, j] * shaft[0, j]
        step[:, j] = g * (ik.PITCH_GAIN * rise[on] / ((g * g).sum(axis=0) + 1e-9))
    return step


def test_hoop_clearance_step_is_the_drum_by_drum_formula():
    """hoop_clearance_step evaluates all drums side by side: the same numbers, bit for bit, as the
    drum-by-drum formula, on felts scattered over and around both drums' hoops with shafts
    from raised to steeply lowered (many of them raised by the term, some not)."""
    tl = pipeline.compile_file(DATA / "short.pscore")
    scene = build_scene(tl)
    layer = KinematicLayer(scene)
    rng = np.random.default_rng(3)
    M = 4000
    tips, shafts = [], []
    for pl in scene.placements:
        n = M // len(scene.placements)
        r = pl.radius_m * rng.uniform(0.0, 1.15, n)
        a = rng.uniform(0.0, 2 * np.pi, n)
        z = pl.center[2] + rng.uniform(-0.03, 0.06, n)
        tips.append(np.stack([pl.center[0] + r * np.cos(a), pl.center[1] + r * np.sin(a), z]))
        h = rng.uniform(0.0, 2 * np.pi, n)
        d = np.stack([np.cos(h), np.sin(h), rng.uniform(-0.35, 0.25, n)])
        shafts.append(d / np.linalg.norm(d, axis=0))
    tip, shaft = np.concatenate(tips, axis=1), np.concatenate(shafts, axis=1)
    axis = rng.normal(size=(3, 10, tip.shape[1]))
    axis /= np.linalg.norm(axis, axis=0)
    got = layer.hoop_clearance_step(axis, shaft, tip)
    want = _step_drum_by_drum(layer, axis, shaft, tip)
    assert np.array_equal(got, want)
    raised = np.any(want != 0.0, axis=0)
    assert 0.05 * tip.shape[1] < raised.sum() < 0.95 * tip.shape[1]   # both branches exercised
