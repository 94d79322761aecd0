"""Segmented runs (SimSettings.segment_s, jobs): a long piece is simulated in segments
side by side, each after the first starting on the kinematic layer, and joined where the
states agree within the splice tolerances.  On real simulations the joined run is the
tick-after-tick one to within those tolerances, the same bytes whatever the number of
threads, and still right when the segments do not agree within their overlap."""

from __future__ import annotations

import numpy as np
import pytest

from percscore import dsl, pipeline
from percscore.bench import scenarios
from percscore.physics import simulation as S


@pytest.fixture(scope="module")
def exercise():
    """12 s of the bench's four-drum exercise (both hands, all four drums)."""
    tl = dsl.compile_text(scenarios.exercise(12.0), "exercise.pscore")
    _, traj = pipeline.plan(tl)
    return tl, traj


def _one_pass(tl, traj, **kw):
    return S.run_simulation(tl, traj, settings=S.SimSettings(correct_timing=False, **kw))


@pytest.fixture(scope="module")
def sequential(exercise):
    return _one_pass(*exercise, segment_s=0)


def _assert_same_performance(a, b, tol_s=1e-7, tol_m=1e-6):
    assert [(i.stroke, i.hand, i.drum, i.surface) for i in a.impacts] == \
        [(i.stroke, i.hand, i.drum, i.surface) for i in b.impacts]
    assert max(abs(x.time_s - y.time_s) for x, y in zip(a.impacts, b.impacts)) < tol_s
    assert max(abs(x.peak_force_n - y.peak_force_n) / x.peak_force_n for x, y in zip(a.impacts, b.impacts)) < 1e-5
    assert a.missing == b.missing
    assert np.abs(a.tip - b.tip).max() < tol_m
    assert np.abs(a.geom_pos - b.geom_pos).max() < tol_m


def test_segment_bounds_depend_on_the_duration_only():
    assert S.segment_bounds(7000, 250.0, 15.0) == [0, 7000]            # 28 s: one segment
    assert S.segment_bounds(7500, 250.0, 15.0) == [0, 3750, 7500]      # 30 s: two
    b = S.segment_bounds(15191, 250.0, 15.0)                           # the bench's 60.8 s
    assert len(b) == 5 and b[0] == 0 and b[-1] == 15191
    assert max(np.diff(b)) - min(np.diff(b)) <= 1
    assert S.segment_bounds(15191, 250.0, 0.0) == [0, 15191]


def test_segmented_run_is_the_tick_after_tick_run(exercise, sequential):
    tl, traj = exercise
    perf, stats = _one_pass(tl, traj, segment_s=4.0)
    seq, seq_stats = sequential
    assert len(S.segment_bounds(seq_stats.ticks, traj.rate_hz, 4.0)) == 4   # three segments
    # every segment after the first simulated its warm-up too: two overlaps at most
    overlap = int(S.SEGMENT_OVERLAP_S * traj.rate_hz)
    assert seq_stats.resimulated_ticks < stats.resimulated_ticks <= seq_stats.resimulated_ticks + 2 * overlap
    _assert_same_performance(seq, perf)


def _assert_same_bytes(one, two):
    for name in ("tip", "wrist", "elbow", "geom_pos", "geom_mat", "rest_pos", "rest_mat"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert [i.time_s for i in one.impacts] == [i.time_s for i in two.impacts]
    assert all(np.array_equal(x.force_n, y.force_n) for x, y in zip(one.impacts, two.impacts))


def test_workers_do_not_change_a_byte(exercise, monkeypatch):
    """One worker (in process), three forked worker processes, two threads: the same."""
    tl, traj = exercise
    one, _ = _one_pass(tl, traj, segment_s=4.0, jobs=1)
    _assert_same_bytes(one, _one_pass(tl, traj, segment_s=4.0, jobs=3)[0])
    monkeypatch.setattr(S, "SEGMENT_WORKERS", "threads")
    _assert_same_bytes(one, _one_pass(tl, traj, segment_s=4.0, jobs=2)[0])


def test_segments_that_do_not_agree_within_the_overlap_are_followed_further(exercise, sequential, monkeypatch):
    """With a 0.3 s overlap (the states rejoin after ~1 s) no join finds agreement within
    the overlap, so the earlier segments are simulated on beyond it (more ticks than two
    overlaps' worth of warm-up), and the joined run is still the tick-after-tick one."""
    tl, traj = exercise
    monkeypatch.setattr(S, "SEGMENT_OVERLAP_S", 0.3)
    perf, stats = _one_pass(tl, traj, segment_s=4.0)
    seq, seq_stats = sequential
    assert stats.resimulated_ticks > seq_stats.resimulated_ticks + 2 * int(0.3 * traj.rate_hz)
    _assert_same_performance(seq, perf)


def test_progress_of_a_segmented_run_rises_to_one(exercise):
    tl, traj = exercise
    seen = []
    S.run_simulation(tl, traj, settings=S.SimSettings(correct_timing=False, segment_s=4.0), progress=seen.append)
    assert seen and all(0.0 <= f <= 1.0 for f in seen) and seen[-1] == 1.0
    assert max(seen[:-1]) > 0.8


def test_timing_correction_after_a_segmented_first_pass(exercise):
    """The default simulate (correction passes re-simulate around failing strokes of the
    joined first pass) lands the same strokes the same way."""
    tl, traj = exercise
    a, sa = S.run_simulation(tl, traj, settings=S.SimSettings(segment_s=0))
    b, sb = S.run_simulation(tl, traj, settings=S.SimSettings(segment_s=4.0))
    assert sa.passes == sb.passes
    _assert_same_performance(a, b, tol_s=1e-6, tol_m=1e-5)


def test_correction_windows_side_by_side_are_the_windows_one_after_another():
    """A correction pass re-simulates its windows in worker processes where it can (jobs):
    the same bytes as simulating them one after another (german-grip: its first pass
    lands strokes late or early, a second corrects them)."""
    from pathlib import Path

    tl = pipeline.compile_file(Path(__file__).parents[2] / "examples" / "german-grip.pscore")
    _, traj = pipeline.plan(tl)
    one, s1 = S.run_simulation(tl, traj, settings=S.SimSettings(segment_s=0, jobs=1))
    two, s2 = S.run_simulation(tl, traj, settings=S.SimSettings(segment_s=0, jobs=2))
    assert s1.passes == s2.passes >= 2
    assert s1.resimulated_ticks == s2.resimulated_ticks
    _assert_same_bytes(one, two)


def test_segmented_run_of_the_id_baseline(exercise):
    tl, traj = exercise
    seq, _ = S.run_simulation(tl, traj, control="id", settings=S.SimSettings(correct_timing=False, segment_s=0))
    seg, _ = S.run_simulation(tl, traj, control="id", settings=S.SimSettings(correct_timing=False, segment_s=4.0))
    _assert_same_performance(seq, seg)


def _segmented_in_a_worker(seconds: float):
    """Run in a daemonic pool worker (which may not fork): the segmented simulation."""
    tl = dsl.compile_text(scenarios.exercise(seconds), "exercise.pscore")
    _, traj = pipeline.plan(tl)
    return _one_pass(tl, traj, segment_s=4.0)[0]


def test_a_caller_s_own_pool_worker_can_simulate_in_segments(sequential):
    """A worker of the caller's multiprocessing pool is daemonic and may not have children:
    there the segments run on threads, with the same figures as tick after tick."""
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(1) as pool:
        perf = pool.apply(_segmented_in_a_worker, (12.0,))
    _assert_same_performance(sequential[0], perf)
