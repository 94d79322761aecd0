"""``percscore bench --quick --json``: every figure present, finite, positive and consistent.

Correctness of the benchmark, never speed: the run is tiny and the machine shared.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from percscore.bench import KEY_FIGURES, QUICK, TARGETS
from percscore.cli.commands.bench import format_table


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    r = subprocess.run([sys.executable, "-m", "percscore", "bench", "--quick", "--json", "-o", str(out)],
                       capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr
    return r, json.loads(out.read_text())


def test_json_on_stdout_is_the_written_document(quick):
    r, doc = quick
    assert json.loads(r.stdout) == doc
    assert doc["schema"] == "percscore.bench/1" and doc["quick"] is True
    assert doc["errors"] == {}


@pytest.mark.parametrize("key", KEY_FIGURES + ("sound_vs_bare_ratio", "memory_10min_estimate_mb", "memory_piece_mb"))
def test_every_figure_is_finite_and_positive(quick, key):
    _, doc = quick
    v = doc[key]
    assert isinstance(v, float) and math.isfinite(v) and v > 0


def test_figures_follow_from_the_raw_times(quick):
    _, doc = quick
    assert doc["compile_strokes"] == QUICK.compile_strokes
    # check and the preview: the generated score, every stroke; problems are on screen
    # before the timeline, and the check's CPU time is part of the wall time it waited
    assert doc["check_strokes"] == doc["preview_strokes"] == QUICK.check_strokes
    assert doc["check_best_s"] <= doc["check_median_s"]
    assert doc["preview_edits"] == QUICK.preview_edits
    assert doc["preview_edit_to_diagnostics_s"] <= doc["preview_edit_to_diagnostics_max_s"]
    assert doc["preview_edit_to_diagnostics_s"] <= doc["preview_edit_to_timeline_s"]
    assert 0 < doc["preview_check_cpu_s"] <= doc["preview_edit_to_diagnostics_max_s"]
    assert doc["compile_strokes_per_s"] == pytest.approx(doc["compile_strokes"] / doc["compile_best_s"], rel=1e-4)
    assert doc["physics_realtime_factor"] == pytest.approx(doc["physics_simulated_s"] / doc["physics_wall_s"], rel=1e-4)
    assert doc["physics_one_pass_realtime_factor"] == pytest.approx(
        doc["physics_simulated_s"] / doc["physics_one_pass_wall_s"], rel=1e-4)
    assert doc["physics_vs_bare_ratio"] == pytest.approx(
        doc["physics_realtime_factor"] / doc["bare_mj_step_realtime_factor"], rel=1e-4)
    assert doc["bare_simulated_s"] == pytest.approx(doc["physics_simulated_s"], abs=doc["bare_timestep_s"])
    assert doc["bare_timestep_s"] >= doc["physics_timestep_s"] > 0  # the model's step; contacts may use a finer one
    assert doc["physics_simulated_s"] >= QUICK.physics_s - 0.01
    # the same-schedule bare loop takes our steps: 8 per coarse tick, 40 per fine one
    assert 8 <= doc["physics_steps_per_tick"] <= 40
    assert doc["physics_resimulated_ticks"] >= doc["physics_ticks"] >= doc["physics_fine_ticks"] > 0
    assert doc["bare_schedule_steps"] >= round(8 * doc["physics_resimulated_ticks"])
    assert doc["physics_vs_bare_schedule_ratio"] == pytest.approx(doc["bare_schedule_wall_s"] / doc["physics_wall_s"], rel=1e-4)
    assert doc["physics_strokes"] == 8 and doc["physics_impacts"] >= 1
    assert doc["sound_drums"] == 4 and doc["sound_audio_s"] > QUICK.physics_s
    assert abs(doc["video_frames"] - QUICK.video_s * QUICK.fps) <= 1
    assert (doc["video_width"], doc["video_height"]) == (QUICK.width, QUICK.height)
    assert doc["video_fps"] == pytest.approx(doc["video_frames"] / doc["video_wall_s"], rel=1e-4)
    assert doc["end_to_end_music_s"] >= QUICK.end_to_end_s and doc["end_to_end_mp4_bytes"] > 1000
    assert doc["memory_probe_long_mb"] > 0 and doc["memory_probe_short_mb"] > 0
    assert doc["memory_10min_estimate_mb"] >= doc["memory_probe_long_mb"]
    # each stage's own peak, measured in both probes; the estimate is the largest extension
    stages = doc["memory_stage_peak_long_mb"]
    assert set(stages) == {"compile+plan", "physics", "sound", "video"}
    # the probe's peak is the largest of the stages' own peaks and of the process tree's
    # (the physics workers' memory, sampled while they run): never below a stage's peak
    assert 0 < max(stages.values()) <= doc["memory_probe_long_mb"] + 1e-6
    assert doc["memory_10min_estimate_mb"] == pytest.approx(
        max(max(doc["memory_stage_10min_estimate_mb"].values()), doc["memory_probe_long_mb"]))
    assert doc["memory_10min_peak_stage"] in stages
    # the piece rendered whole in its own fresh process: its peak is at least each stage's
    assert doc["memory_piece_s"] == QUICK.memory_piece_s == doc["scenarios"]["memory_piece_s"]
    assert set(doc["memory_piece_stage_peak_mb"]) == set(stages)
    assert 0 < max(doc["memory_piece_stage_peak_mb"].values()) <= doc["memory_piece_mb"] + 1e-6
    assert doc["peak_memory_mb"] >= max(doc["rss_mb"].values()) - 1.0
    assert doc["physics_cpu_realtime_factor"] == pytest.approx(doc["physics_simulated_s"] / doc["physics_cpu_s"], rel=1e-4)
    # the CPU split: this process's serial part and its workers' (none for a piece this
    # short, played tick after tick), and the idle-machine estimate made from it
    assert doc["physics_parent_cpu_s"] > 0 and doc["physics_workers_cpu_s"] >= 0
    assert doc["physics_parent_cpu_s"] + doc["physics_workers_cpu_s"] == pytest.approx(doc["physics_cpu_s"], rel=1e-9)
    assert doc["physics_idle_estimate_realtime_factor"] == pytest.approx(
        doc["physics_simulated_s"] / (doc["physics_parent_cpu_s"] + doc["physics_workers_cpu_s"] / doc["physics_workers"]),
        rel=1e-4)
    for key in ("compile_cpu_s", "physics_cpu_s", "bare_mj_step_cpu_s", "sound_cpu_s", "video_cpu_s",
                "bare_video_cpu_s", "end_to_end_cpu_s"):
        assert doc[key] > 0


def test_targets_and_machine(quick):
    _, doc = quick
    for key, (op, value) in TARGETS.items():
        t = doc["targets"][key]
        assert t["value"] == pytest.approx(value, rel=1e-5) and t["met"] == (doc[key] >= value if op == ">=" else doc[key] <= value)
    m = doc["machine"]
    assert m["nproc"] >= 1 and m["cpu_model"] and m["mujoco"]


def test_table_names_every_figure(quick):
    _, doc = quick
    table = format_table(doc)
    for label in ("check", "preview: edit to problems", "compile", "physics / bare mj_step", "idle-machine estimate", "sound / bare filter bank", "video / bare loop",
                  "end to end", "peak memory", "10-min piece (estimate)", "10-min piece (rendered)"):
        assert label in table
    assert "(--quick)" in table


def test_a_rejected_scenario_is_reported_and_the_rest_still_measured(monkeypatch):
    """A stage that rejects its input (here: the exercise text does not compile) leaves its
    figures null with the positioned error; compile and the memory probes still run."""
    from percscore.bench import run_benchmarks, scenarios

    monkeypatch.setattr(scenarios, "exercise", lambda seconds: "tempo 120\nR4 Q4 |\n")
    doc = run_benchmarks(quick=True)
    assert doc["compile_strokes_per_s"] > 0 and doc["preview_edit_to_diagnostics_s"] > 0
    for key in ("physics_realtime_factor", "physics_vs_bare_ratio", "sound_realtime_factor", "video_fps",
                "end_to_end_realtime_factor"):
        assert key in doc and doc[key] is None
    assert "bench-exercise.pscore:2:4: error:" in doc["errors"]["physics"]
    assert "not measured" in doc["errors"]["sound"] and "not measured" in doc["errors"]["video"]
    assert "bench-e2e.pscore:2:4: error:" in doc["errors"]["end_to_end"]
    assert doc["memory_10min_estimate_mb"] > 0  # the probes run the real exercise in fresh processes
    assert "physics_realtime_factor" not in doc["targets"]
    table = format_table(doc)
    assert "not measured" in table and "error in the physics scenario:" in table


def test_memory_probe_command_line_explains_itself_and_rejects_a_bad_size():
    import subprocess
    import sys

    ok = subprocess.run([sys.executable, "-m", "percscore.bench.memory_probe", "--help"],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and "--estimate SHORT LONG" in ok.stdout and "1280x720" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "percscore.bench.memory_probe", "3", "1281x720"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "size must be even numbers" in bad.stderr


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2
                    or not Path("/proc/self/smaps_rollup").exists(),
                    reason="the physics stage forks its segment workers only on Linux with two CPUs or more")
def test_memory_probe_renders_as_percscore_render_does_with_its_physics_workers_forked():
    """A 31 s exercise is two physics segments: ``percscore render`` forks two workers for
    them, and the probe must measure that render, its workers' private memory included (a
    sampling thread inside the probed process kept it from forking: it simulated the
    segments in threads and measured a render no user runs)."""
    r = subprocess.run([sys.executable, "-m", "percscore.bench.memory_probe", "31", "160x90"],
                       capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    assert doc["tree_children_max"] >= 2
    assert doc["tree_peak_mb"] >= max(doc["stage_peak_mb"]["compile+plan"], 50.0)
    assert doc["peak_rss_mb"] >= doc["tree_peak_mb"]
