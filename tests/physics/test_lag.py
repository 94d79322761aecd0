"""The predicted first-pass lag (percscore.physics.lag): one pass of work, strokes on time."""

from __future__ import annotations

import numpy as np
import pytest

from percscore import dsl, pipeline
from percscore.physics import lag
from percscore.physics.control_constants import CORRECT_IF_ABOVE_S
from percscore.physics.simulation import SimSettings, run_simulation
from tests.targets import TIMING_MEDIAN_MS, TIMING_P99_MS

from .conftest import DATA



def _timing_ms(perf) -> np.ndarray:
    return np.array([abs(im.time_s - im.score_time_s) for im in perf.impacts if im.stroke is not None]) * 1e3


def test_schedule_offsets_are_the_tick_alignment_of_each_impact():
    """Eighths at 120 bpm fall every 62.5 ticks of 4 ms: the planned impacts sit
    alternately 2 ms early / late (never more than half a tick off), quarters on ticks."""
    text = 'tempo 120\nmeter 4/4\ndrum A 29in F2\nR8 L R L R L R L | R4 L R L |\n'
    tl = dsl.compile_text(text, "offsets.pscore")
    _, traj = pipeline.plan(tl)
    off = lag.schedule_offsets(tl, traj)
    assert sorted(off) == [s.index for s in tl.strokes]
    half_tick = 0.5 / traj.rate_hz
    assert max(abs(v) for v in off.values()) <= half_tick + 1e-9
    eighths = [off[s.index] for s in tl.strokes if s.bar == 1]
    assert sum(abs(abs(v) - half_tick) < 1e-9 for v in eighths) == 4   # the off-beat eighths
    assert all(abs(off[s.index]) < 1e-9 for s in tl.strokes if s.bar == 2)


def test_the_prediction_reads_the_runs_stroke_model_on_either_clock():
    """The first pass's prediction is the same from the stroke model the simulator plays
    (its pre-roll prepended: a downbeat stroke) as from the plan's own: the lag model reads
    each stroke's arrival speed and rebound policy there, not its times."""
    from percscore.physics.preroll import with_preroll
    from percscore.physics.strokes import stroke_model

    text = 'grip french\ntempo 96\nmeter 4/4\ndrum A 29in F2\nf R8 L R L mf R4 L | p R8 L R L R L R L |\n'
    tl = dsl.compile_text(text, "clock.pscore")
    _, traj = pipeline.plan(tl)
    run, n_pre = with_preroll(traj)
    assert n_pre > 0   # the first stroke is on the downbeat: the run's clock is shifted
    played = stroke_model(tl, run)
    assert played.strokes[0].impact_s > traj.impact_t.min()
    mine = lag.first_pass(tl, traj, "hybrid")
    theirs = lag.first_pass(tl, traj, "hybrid", played)
    assert mine == theirs
    assert len(mine[0]) == len(tl.strokes) and any(abs(v) > 1e-4 for v in mine[0].values())


def test_validation_exercise_lands_on_time_in_one_pass():
    """validation-legato: a stroke every 1.33 s (333.3 ticks), so two of every three are
    planned 1.3 ms off the beat; the tick alignment and the fitted lag, fed to the first
    pass, land every stroke within CORRECT_IF_ABOVE_S: one pass, no correction pass (the
    first pass of the plan alone lands them 1.0-1.8 ms off)."""
    tl = pipeline.compile_file(DATA.parents[2] / "examples" / "validation-legato.pscore")
    _, traj = pipeline.plan(tl)
    perf, stats = run_simulation(tl, traj)
    assert stats.passes == 1 and stats.resimulated_ticks <= 1.1 * (stats.ticks + 1)
    assert perf.missing == () and len(perf.impacts) == len(tl.strokes)
    a = _timing_ms(perf)
    assert np.median(a) <= TIMING_MEDIAN_MS and a.max() <= CORRECT_IF_ABOVE_S * 1e3


def test_first_pass_prediction_on_a_generated_score():
    """A generated French score with a 14-16/s roll (data/lag-roll.pscore: what
    tools/lag_training.py's generate_score(1011) drew while the planner's reach rule refused its first
    draw; not an example): the first pass's predicted lag, and the late-acceleration dips with the
    lag they give (lag.late_dip_m: 4-6 mm for each of its 58 roll strokes), land more strokes within
    CORRECT_IF_ABOVE_S than the plain plan, and the default simulate lands every stroke once, on
    time."""
    tl = pipeline.compile_file(DATA / "lag-roll.pscore")
    _, traj = pipeline.plan(tl)
    assert tl.grip == "french" and any(s.roll for s in tl.strokes)
    corr, dips = lag.first_pass(tl, traj, "hybrid")
    plain, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False))
    pred, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False,
                                                            corrections=tuple(sorted(corr.items())),
                                                            extra_dip=tuple(sorted(dips.items()))))
    ok = CORRECT_IF_ABOVE_S * 1e3
    assert (_timing_ms(pred) <= ok).sum() > (_timing_ms(plain) <= ok).sum()
    perf, _ = run_simulation(tl, traj)
    assert perf.missing == () and len(perf.impacts) == len(tl.strokes)
    a = _timing_ms(perf)
    assert np.median(a) <= TIMING_MEDIAN_MS and np.percentile(a, 99) <= TIMING_P99_MS


def _drum_changes(tl) -> dict[int, str]:
    """stroke index -> "<hand><previous drum><drum>" for each stroke whose hand's
    previous stroke was on another drum."""
    prev, out = {}, {}
    for s in sorted(tl.strokes, key=lambda s: s.time_s):
        p = prev.get(s.hand)
        prev[s.hand] = s
        if p is not None and p.drum != s.drum:
            out[s.index] = f"{s.hand}{p.drum}{s.drum}"
    return out


@pytest.fixture(scope="module")
def travel_runs():
    """The bench exercise's first pass with LAG_MODEL_MS["fast"]'s travel terms and without."""
    from percscore.bench import scenarios

    tl = dsl.compile_text(scenarios.exercise(16), "exercise.pscore")
    _, traj = pipeline.plan(tl)
    full = lag.LAG_MODEL_MS["fast"]

    def first_pass_errors() -> tuple[dict[int, float], dict[int, float]]:
        corr, dips = lag.first_pass(tl, traj, "hybrid")
        perf, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False,
                                                                corrections=tuple(sorted(corr.items())),
                                                                extra_dip=tuple(sorted(dips.items()))))
        assert len(perf.impacts) + len(perf.missing) >= len(tl.strokes)
        return (lag.predicted_lag(tl, traj), {im.stroke: (im.time_s - im.score_time_s) * 1e3 for im in perf.impacts},
                perf.missing)

    with_terms = first_pass_errors()
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(lag.LAG_MODEL_MS, "fast", full[:5])
        without = first_pass_errors()
    return tl, full, with_terms, without


@pytest.mark.xfail(strict=True, reason="measured with the strokes refitted to the real capture and the refitted "
                   "lag model: the travel terms, near zero, predict one drum change 0.05 ms later than the "
                   "reach/speed terms alone, not earlier (the first pass lands all of the exercise's 64 strokes "
                   "since the late-acceleration dips)")
def test_travel_terms_land_drum_changes_later_in_the_first_pass(travel_runs):
    """A 16 s four-drum exercise (bench.scenarios.exercise: each hand walks between its
    two drums every two bars, eighths at 120 bpm): LAG_MODEL_MS["fast"]'s travel terms
    (the sideways travel's speed since the hand's previous impact, fitted on generated
    scores) predict the first stroke after each drum change earlier, so the first pass
    lands it later than the reach/speed terms alone do; same-drum strokes keep their
    prediction.  The right hand's and the left hand's outward drum changes land within
    CORRECT_IF_ABOVE_S (no correction pass asked for); the left's inward ones, 32" -> 29",
    are not predicted by the generated scores."""
    tl, full, (pred, err, missing), (pred0, err0, missing0) = travel_runs
    assert missing == () and missing0 == ()
    changes = _drum_changes(tl)
    assert len(changes) == 6 and set(changes.values()) == {"RDC", "RCD", "LAB", "LBA"}
    assert len(full) == len(lag.LAG_TERMS) == 7
    for k in pred:
        if k in changes:
            assert pred[k] < pred0[k] - 1e-4   # at least 0.1 ms earlier
        else:
            assert pred[k] == pytest.approx(pred0[k], abs=1e-12)
    assert all(err[k] > err0[k] + 0.1 for k in changes)
    assert np.mean([err[k] for k in changes]) - np.mean([err0[k] for k in changes]) > 0.2
    on_time = [k for k, c in changes.items() if c != "LAB"]
    assert max(abs(err[k]) for k in on_time) < CORRECT_IF_ABOVE_S * 1e3


@pytest.mark.xfail(strict=True, reason="measured with the lag model refitted on the current plans (travel terms "
                   "+0.078 / -0.220 ms per m/s, near zero): the first pass lands the exercise's on-time drum "
                   "changes 0.52 ms off at worst with the terms, 0.35 without them")
def test_travel_terms_land_on_time_drum_changes_closer_than_without(travel_runs):
    tl, _, (_, err, _), (_, err0, _) = travel_runs
    on_time = [k for k, c in _drum_changes(tl).items() if c != "LAB"]
    assert max(abs(err[k]) for k in on_time) <= max(abs(err0[k]) for k in on_time)
