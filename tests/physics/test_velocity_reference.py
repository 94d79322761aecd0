"""With the hybrid controller's velocity reference the rate of its position reference
(control.VELOCITY_REFERENCE), a four-drum passage's outer-drum strokes land on time in
the first pass (they landed 2-3.5 ms early when q̇_t = J#_t Ẋ_t counted the planned
trunk's motion a second time), and the first pass's predicted lag grows with the reach."""

from __future__ import annotations

import numpy as np
import pytest

from percscore import dsl, pipeline
from percscore.bench import scenarios
from percscore.physics import lag
from percscore.physics.control_constants import CORRECT_IF_ABOVE_S
from percscore.physics.simulation import SimSettings, run_simulation
from tests.targets import TIMING_MEDIAN_MS


@pytest.fixture(scope="module")
def exercise():
    """The bench's four-drum exercise, 4 bars: two of the outer pair (L on A, R on D),
    two of the inner pair; hands alternating every 0.25 s, each on its own side."""
    tl = dsl.compile_text(scenarios.exercise(8.0), "exercise.pscore")
    _, traj = pipeline.plan(tl)
    return tl, traj


def test_outer_drum_strokes_land_on_time_in_the_first_pass(exercise):
    """The first pass as run_simulation plays it (lag.first_pass) lands the outer pair's
    strokes within CORRECT_IF_ABOVE_S (with the double-counted trunk: 2.5-4.8 ms early, the tip 7-9 mm
    under its target), except the left hand's first reach to its outer drum; that one
    lands on the head too (with ik.HOOP_CLEARANCE_SLOPE 0.08 its shaft met the hoop)."""
    tl, traj = exercise
    corr, dips = lag.first_pass(tl, traj, "hybrid")
    settings = SimSettings(correct_timing=False, corrections=tuple(sorted(corr.items())),
                           extra_dip=tuple(sorted((k, v) for k, v in dips.items() if v)))
    perf, _ = run_simulation(tl, traj, settings=settings)
    first = {min(s.index for s in tl.strokes if s.hand == h) for h in "RL"}
    # no stray contact; every stroke on its membrane, the left hand's first reach to the
    # 32" drum included (docs/decisions/0004-hoop-clearance.md)
    assert perf.missing == () and all(im.stroke is not None for im in perf.impacts)
    assert len(perf.impacts) == len(tl.strokes)
    assert all(im.surface == "membrane" for im in perf.impacts)
    err = {im.stroke: (im.time_s - im.score_time_s) * 1e3 for im in perf.impacts}
    outer = [err[s.index] for s in tl.strokes if s.drum in ("A", "D") and s.index not in first]
    assert len(outer) >= len(tl.strokes) // 4   # the exercise plays the outer pair half the time
    # on time: within what the timing correction accepts without another pass, and no
    # bias beyond the documented median target
    assert abs(np.mean(outer)) <= TIMING_MEDIAN_MS and max(abs(e) for e in outer) <= CORRECT_IF_ABOVE_S * 1e3
    a = np.abs([e for k, e in err.items() if k not in first])
    assert np.median(a) <= TIMING_MEDIAN_MS


def test_predicted_lag_grows_with_the_reach(exercise):
    """LAG_MODEL_MS: the same stroke lands earlier the further forward, or the further
    sideways from the hand's own side (either way), it reaches; predicted_lag is that
    model, clipped."""
    tl, traj = exercise
    feats = lag.stroke_features(tl, traj)
    pred = lag.predicted_lag(tl, traj)
    i = {n: j for j, n in enumerate(lag.FEATURE_NAMES)}
    k = next(k for k, f in feats.items() if not f[i["waits"]] and f[i["log_gap_prev"]] < np.log(0.6))
    f = feats[k]

    def at(x: float, y: float) -> float:
        c = lag.LAG_MODEL_MS["fast"]
        g = f[i["log_gap_prev"]] - np.log(lag.LAG_GAP_REF_S)
        return (c[0] + c[1] / f[i["v_probe"]] + c[2] * (x - lag.LAG_HOME_X_M) ** 2 + c[3] * y + c[4] * g) * 1e-3

    assert pred[k] == pytest.approx(np.clip(at(f[i["reach_x"]], f[i["reach_y"]]), -lag.LAG_CLIP_S, lag.LAG_CLIP_S))
    home, y = lag.LAG_HOME_X_M, f[i["reach_y"]]
    assert at(home, y + 0.2) < at(home, y)
    assert at(home + 0.3, y) < at(home, y) and at(home - 0.3, y) < at(home, y)
