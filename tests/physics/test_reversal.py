"""The arm carries, the wrist strikes (ik.REVERSAL_METRIC): the kinematic layer's shoulder
and elbow follow their path low-passed and the forearm and wrist put the tip back on its
target; the tip stays on target, no joint is asked for more than its share of what its
servo can do, a correction pass's reuse gives the numbers of a fresh solve, and the
simulated tip follows its target closer than with the tracked layer as it is."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from percscore import pipeline
from percscore.evaluation import metrics
from percscore.physics import ik
from percscore.physics.control import make_controller, prepare_targets
from percscore.physics.model import build_scene
from percscore.physics.preroll import with_preroll
from percscore.physics.simulation import SimSettings, run_simulation
from tests.targets import TIMING_P99_MS, TIP_RMS_MM

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parents[2]


def _controller(name: str, settings: SimSettings = SimSettings(), previous=None, scene=None):
    tl = pipeline.compile_file(DATA / name)
    _, traj = pipeline.plan(tl)
    scene = scene or build_scene(tl)
    run, _ = with_preroll(traj)
    ctl = make_controller("hybrid", scene, prepare_targets(scene, tl, run, "hybrid", settings), previous)
    ctl.initial_posture()
    return tl, scene, ctl


@pytest.fixture(scope="module", params=["short.pscore", "short-german.pscore"])
def layer(request):
    return _controller(request.param)


# Each arm joint's acceleration capacity tau_max / I at the playing posture (rad/s^2,
# ARM_JOINTS order; docs/decisions/0217-reversal-weighted-by-joint-capacity.md)
CAPACITY = np.array([218.0, 263.0, 976.0, 678.0, 2250.0, 1676.0, 1315.0])


def test_the_tip_stays_on_target_and_no_joint_is_loaded_beyond_its_share(layer):
    _, _, ctl = layer
    tg = ctl.targets
    # the tracked layer without the hand-over, for comparison
    plain = ctl.track.q
    err = np.linalg.norm(ctl.layer.kinematics(ctl.q_t)["tip"] - tg.x, axis=2)
    err_plain = np.linalg.norm(ctl.layer.kinematics(plain)["tip"] - tg.x, axis=2)
    assert err.max() <= max(0.5e-3, err_plain.max() + 1e-5), (err.max(), err_plain.max())
    assert np.abs(ctl.q_t - plain).max() > np.radians(2.0)   # it did change the joints
    dt = tg.dt
    for arm in (slice(3, 10), slice(10, 17)):
        # each joint's RMS angular acceleration over its capacity: no joint of the arm
        # beyond 0.7 of it, and the shoulder's flexion (the heaviest joint) lighter than in
        # the tracked layer.  Measured, worst joint: 0.28 (French L arm), 0.58 (German L
        # arm); shoulder flexion 0.24 against 0.36 (French R), 0.22 against 0.32 (German R).
        # (Before a joint held at its limit was held by the posture step too, 0238, the
        # tracked layer chattered at limits: worst joint 0.58 against 1.81 (French R arm),
        # 0.93 against 2.82 (German R arm); this test asked for 0.7 of the tracked layer's.)
        load_new, load_old = (np.sqrt(np.mean((np.diff(q[:, arm], 2, axis=0) / dt**2) ** 2, axis=0)) / CAPACITY
                              for q in (ctl.q_t, plain))
        assert load_new.max() < 0.7, load_new
        assert load_new[0] < load_old[0], (load_new[0], load_old[0])
    # the trunk is left on its plan
    assert np.array_equal(ctl.q_t[:, :3], plain[:, :3])


def test_a_correction_pass_reuses_exactly_what_a_fresh_solve_gives():
    tl, scene, first = _controller("short.pscore")
    k = tl.strokes[len(tl.strokes) // 2].index
    corrected = SimSettings(corrections=((k, 0.002),))
    _, _, reused = _controller("short.pscore", corrected, previous=first, scene=scene)
    tg = reused.targets
    fresh = reused.layer.hand_reversals_to_wrist(reused.track.q, tg.x, tg.dt)
    assert not np.array_equal(reused.q_t, first.q_t)
    assert np.array_equal(reused.q_t, fresh)


def test_the_simulated_tip_follows_its_target_closer_with_the_wrist_reversal(monkeypatch):
    """validation-staccato, one pass each (hybrid): the staccato strokes' mean tip RMS meets
    the documented target with the hand-over, and is lower than with the tracked layer as
    it is (the arm's velocity reference is the rate of its position reference in both); every
    stroke still lands once, within the documented p99 timing target even without the
    timing correction."""
    tl = pipeline.compile_file(ROOT / "examples" / "validation-staccato.pscore")
    plan, traj = pipeline.plan(tl)
    one = replace(SimSettings(), correct_timing=False)

    def staccato_rms():
        perf, _ = run_simulation(tl, traj, control="hybrid", settings=one)
        good, n_imp, n = metrics.counts(perf)
        assert good == n_imp == n
        assert np.abs(metrics.timing_errors_ms(perf)).max() <= TIMING_P99_MS
        return np.mean([v for _, mode, v in metrics.stroke_rms_mm(perf, plan) if mode == "staccato"])

    with_wrist = staccato_rms()
    monkeypatch.setattr(ik, "REVERSAL_ITERATIONS", 0)
    monkeypatch.setattr(ik, "REVERSAL_DIRECT_STEPS", 0)
    monkeypatch.setattr(ik, "REVERSAL_SMOOTH_S", 1e-9)
    whole_arm = staccato_rms()
    assert with_wrist <= TIP_RMS_MM, with_wrist
    assert with_wrist < whole_arm, (with_wrist, whole_arm)
