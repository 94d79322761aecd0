"""``percscore bench``: fixed scenarios, each stage measured as a ratio, and peak memory.

Entry point: :func:`run_benchmarks` (``quick=True`` shrinks every scenario, for tests and
a fast look).  It returns the flat JSON document that ``percscore bench --json`` prints;
the keys the issue asks for are always present at the top level:

``check_best_s``, ``preview_edit_to_diagnostics_s``, ``compile_strokes_per_s``,
``physics_realtime_factor``, ``physics_vs_bare_ratio``, ``sound_realtime_factor``,
``video_fps``, ``video_vs_bare_ratio``, ``end_to_end_realtime_factor``,
``peak_memory_mb`` — plus the raw times behind them, the
scenario sizes, and the machine (``machine``: cores, CPU model, library versions, load).
A scenario that a stage rejects (a PercscoreError, e.g. an unstable simulation) does not
stop the bench: its figures are null and ``errors`` maps the scenario to the message.
"""

from __future__ import annotations

import os
import subprocess
import time
from dataclasses import dataclass
from typing import Callable

from percscore.bench import scenarios, stages
from percscore.bench.live import bench_live
from percscore.bench.measure import current_rss_mb, machine_info, peak_rss_mb
from percscore.errors import PercscoreError

SCHEMA = "percscore.bench/1"

KEY_FIGURES = ("check_best_s", "preview_edit_to_diagnostics_s", "compile_strokes_per_s", "physics_realtime_factor", "physics_vs_bare_ratio",
               "sound_realtime_factor", "video_fps", "video_vs_bare_ratio", "end_to_end_realtime_factor",
               "peak_memory_mb")

# The targets on the reference 2-core machine (reported beside the figures).  The notation
# stage is judged by what a user waits for — the preview's problems list after an edit of
# a 2 000-stroke score — not by raw compile throughput, which is still reported.
TARGETS = {
    "preview_edit_to_diagnostics_s": ("<=", 0.150),
    # the default simulation (timing correction included) at least 20x real time and at
    # least half as fast as bare mj_step on the same model
    "physics_realtime_factor": (">=", 20.0),
    "physics_vs_bare_ratio": (">=", 0.5),
    "sound_realtime_factor": (">=", 200.0),
    "video_fps": (">=", 45.0),
    "end_to_end_realtime_factor": (">=", 1.0),
    # a 10-minute piece rendered whole, in a fresh process (the estimate from two short
    # renders is reported beside it: docs/decisions/0244-the-ten-minute-piece-measured.md)
    "memory_piece_mb": ("<=", 1024.0),
}


@dataclass(frozen=True)
class Sizes:
    """Scenario sizes: strokes to compile, seconds of music to simulate, seconds of it to
    synthesize (the bare scipy bank is slow: a slice keeps the bench short) and to draw, seconds of music end to end, the two lengths whose peak memory is
    extrapolated to a 10-minute piece, and the video frame size."""

    compile_strokes: int
    check_strokes: int
    preview_edits: int
    physics_s: float
    video_s: float
    sound_s: float
    end_to_end_s: float
    # 30 s and 90 s: both long enough for the physics stage to run in segments, as a
    # 10-minute piece does (a 20 s render runs tick after tick, so 20 s / 60 s mixed the
    # two and extrapolated the physics stage to 1 188 MiB where a real 600 s render peaked
    # at 757; all stages together: 30 s / 90 s 868 MiB against the real 843, 30 s / 60 s
    # 1 029: the video stage's slope over short spans is mostly the allocator's noise, as
    # 10 s / 30 s gave 1 098 against 818; docs/decisions/0019-ten-minute-memory-estimate.md)
    memory_short_s: float = 30.0
    memory_long_s: float = 90.0
    # the piece the memory target names, rendered whole (about 3 minutes on two cores)
    memory_piece_s: float = 600.0
    live_s: float = 8.0  # real-time OSC playback: 32 impacts of the exercise (4 strokes/s)
    width: int = 1280
    height: int = 720
    fps: int = 30


FULL = Sizes(compile_strokes=10_000, check_strokes=2_000, preview_edits=5, physics_s=60.0, video_s=10.0, sound_s=16.0,
             end_to_end_s=60.0)
QUICK = Sizes(compile_strokes=400, check_strokes=400, preview_edits=2, physics_s=2.0, video_s=0.5, sound_s=2.0,
              end_to_end_s=2.0, memory_short_s=2.0, memory_long_s=4.0, memory_piece_s=4.0, live_s=1.0,
              width=320, height=180)


def memory_10min_estimate(short_s: float, long_s: float, *, width: int = 1280, height: int = 720) -> dict:
    """Peak memory of a 10-minute piece, extrapolated from two measured renders.

    Renders the exercise at ``short_s`` and ``long_s`` seconds, each in a fresh process
    (score -> MP4 with sound at ``width`` x ``height``, the render's default frame size:
    the frame size does not grow with the piece, but the video stage's fixed part — frame
    buffers, the encoder's look-ahead — does grow with it, and at 320x180 it hid ~140 MiB
    that a real 10-minute render at 1280x720 needed), and measures the peak of each stage of the render separately (compile + plan, physics,
    sound, video: see memory_probe).  Each stage's peak is extended along the straight
    line through its two measurements to 600 s, and the estimate is the largest of them.

    Per stage, because the stage that holds the peak can change with length: at 10-30 s
    the video stage's fixed ~100 MiB (the software renderer, the encoder) puts the peak
    there, while what grows fastest may be another stage's working set — one line through
    the two overall peaks measured only the video stage's slope and missed a physics
    stage that reached 1.4 GiB at 600 s.  Where the per-stage figures are unavailable
    (no /proc/self/clear_refs) the overall peaks are extrapolated as before.
    """
    from percscore.bench.memory_probe import probe

    a, b = probe(short_s, width=width, height=height), probe(long_s, width=width, height=height)
    span = long_s - short_s

    def extend(pa: float, pb: float) -> tuple[float, float]:
        slope = max(0.0, (pb - pa) / span)
        return slope, pb + slope * (600.0 - long_s)

    slope, estimate = extend(a["peak_rss_mb"], b["peak_rss_mb"])
    out = {"memory_probe_short_s": short_s, "memory_probe_short_mb": a["peak_rss_mb"], "memory_probe_long_s": long_s,
           "memory_probe_long_mb": b["peak_rss_mb"], "memory_mb_per_music_s": slope}
    stages_a, stages_b = a.get("stage_peak_mb") or {}, b.get("stage_peak_mb") or {}
    if stages_a and stages_a.keys() == stages_b.keys():
        per = {k: extend(stages_a[k], stages_b[k]) for k in stages_a}
        out["memory_stage_peak_short_mb"] = stages_a
        out["memory_stage_peak_long_mb"] = stages_b
        out["memory_stage_mb_per_music_s"] = {k: v[0] for k, v in per.items()}
        out["memory_stage_10min_estimate_mb"] = {k: v[1] for k, v in per.items()}
        top = max(per, key=lambda k: per[k][1])
        out["memory_10min_peak_stage"] = top
        out["memory_mb_per_music_s"], estimate = per[top]
        estimate = max(estimate, b["peak_rss_mb"])
    out["memory_10min_estimate_mb"] = estimate
    return out


def memory_piece(seconds: float, *, width: int = 1280, height: int = 720) -> dict:
    """Peak memory of the exercise rendered whole at ``seconds`` (score -> MP4 with sound at
    ``width`` x ``height``) in a fresh process, its physics workers included (see
    memory_probe): ``memory_piece_s``, ``memory_piece_mb`` and each stage's own peak."""
    from percscore.bench.memory_probe import probe

    r = probe(seconds, width=width, height=height)
    return {"memory_piece_s": seconds, "memory_piece_mb": r["peak_rss_mb"],
            "memory_piece_stage_peak_mb": r.get("stage_peak_mb")}


def run_benchmarks(*, quick: bool = False, log: Callable[[str], None] | None = None) -> dict:
    """Run every scenario; the flat result document (see the module docstring)."""
    log = log or (lambda msg: None)
    sz = QUICK if quick else FULL
    doc: dict = {"schema": SCHEMA, "quick": quick, "machine": machine_info(),
                 "scenarios": {"compile_strokes": sz.compile_strokes, "check_strokes": sz.check_strokes,
                               "preview_edits": sz.preview_edits, "physics_s": sz.physics_s,
                               "video_s": sz.video_s, "sound_s": sz.sound_s, "end_to_end_s": sz.end_to_end_s,
                               "video_size": f"{sz.width}x{sz.height}", "video_fps_setting": sz.fps,
                               "memory_probe_s": [sz.memory_short_s, sz.memory_long_s],
                               "memory_piece_s": sz.memory_piece_s, "live_s": sz.live_s,
                               "drums": len(scenarios.DRUM_IDS)}}
    rss: dict[str, float] = {"start_mb": current_rss_mb()}
    errors: dict[str, str] = {}
    t_all = time.perf_counter()

    def stage(name: str, fn: Callable[[], dict]) -> bool:
        """Run one scenario; a stage that rejects it (PercscoreError: e.g. the simulation
        became unstable) or whose probe process fails is recorded in ``errors`` and the
        bench goes on with the scenarios that do not depend on it."""
        try:
            doc.update(fn())
            return True
        except PercscoreError as e:
            errors[name] = e.format()
        except subprocess.CalledProcessError as e:
            errors[name] = f"probe process failed (exit {e.returncode}): {(e.stderr or '').strip()[-600:]}"
        log(f"{name}: FAILED\n{errors[name]}")
        return False

    log(f"check: {sz.check_strokes} strokes")
    stage("check", lambda: stages.bench_check(scenarios.compile_score(sz.check_strokes)))
    log(f"preview: {sz.preview_edits} edits of a {sz.check_strokes}-stroke score")
    stage("preview", lambda: stages.bench_preview(scenarios.compile_score(sz.check_strokes), edits=sz.preview_edits))
    log(f"compile: {sz.compile_strokes} strokes")
    stage("compile", lambda: stages.bench_compile(scenarios.compile_score(sz.compile_strokes)))
    rss["after_compile_mb"] = current_rss_mb()

    log(f"physics: {sz.physics_s:g} s two-arm exercise on four drums")
    held: dict = {}

    def physics() -> dict:
        perf, out = stages.simulate_exercise(scenarios.exercise(sz.physics_s))
        held["perf"] = perf
        out.update(stages.bench_bare_physics(perf))
        out["physics_vs_bare_ratio"] = out["physics_realtime_factor"] / out["bare_mj_step_realtime_factor"]
        out.update(stages.bench_bare_schedule(perf, out))
        return out

    if stage("physics", physics):
        rss["after_physics_mb"] = current_rss_mb()
        perf = held.pop("perf")
        log(f"sound: the first {sz.sound_s:g} s of the exercise, four drums")
        stage("sound", lambda: stages.bench_sound(stages.slice_performance(perf, sz.sound_s)))
        rss["after_sound_mb"] = current_rss_mb()
        log(f"video: {sz.video_s:g} s at {sz.width}x{sz.height}")
        stage("video", lambda: stages.bench_video(stages.slice_performance(perf, sz.video_s), width=sz.width,
                                                  height=sz.height, fps=sz.fps))
        rss["after_video_mb"] = current_rss_mb()
        log(f"live: the first {sz.live_s:g} s of the exercise played as OSC over loopback, in real time")
        stage("live", lambda: bench_live(stages.slice_performance(perf, sz.live_s)))
        del perf
    else:
        errors["sound"] = errors["video"] = errors["live"] = "not measured: they play the physics scenario's performance"

    log(f"end to end: {sz.end_to_end_s:g} s exercise to MP4 with sound")
    stage("end_to_end", lambda: stages.bench_end_to_end(scenarios.exercise(sz.end_to_end_s), width=sz.width,
                                                        height=sz.height, fps=sz.fps))
    rss["after_end_to_end_mb"] = current_rss_mb()

    log(f"memory: fresh renders of {sz.memory_short_s:g} s and {sz.memory_long_s:g} s, extrapolated to 10 min")
    stage("memory", lambda: memory_10min_estimate(sz.memory_short_s, sz.memory_long_s, width=sz.width,
                                                  height=sz.height))
    log(f"memory: a fresh render of the whole {sz.memory_piece_s:g} s piece")
    stage("memory_piece", lambda: memory_piece(sz.memory_piece_s, width=sz.width, height=sz.height))

    # The same rates per CPU second (this process, all threads): less sensitive to other
    # work on the machine than wall time; a stage using several threads can exceed its wall rate
    def per_cpu(work_key: str, cpu_key: str) -> float | None:
        return doc[work_key] / doc[cpu_key] if doc.get(cpu_key) and work_key in doc else None

    doc["compile_cpu_strokes_per_s"] = per_cpu("compile_strokes", "compile_cpu_s")
    doc["physics_cpu_realtime_factor"] = per_cpu("physics_simulated_s", "physics_cpu_s")
    doc["sound_cpu_realtime_factor"] = per_cpu("sound_audio_s", "sound_cpu_s")
    doc["video_cpu_fps"] = per_cpu("video_frames", "video_cpu_s")
    doc["end_to_end_cpu_realtime_factor"] = per_cpu("end_to_end_music_s", "end_to_end_cpu_s")
    doc["rss_mb"] = rss
    doc["peak_memory_mb"] = peak_rss_mb()
    doc["bench_wall_s"] = time.perf_counter() - t_all
    if hasattr(os, "getloadavg"):
        doc["machine"]["load_average_1min_end"] = os.getloadavg()[0]
    for key in KEY_FIGURES + ("memory_10min_estimate_mb", "memory_piece_mb"):
        doc.setdefault(key, None)  # always present; null where its scenario failed (see "errors")
    doc["errors"] = errors
    doc["targets"] = {k: {"op": op, "value": v, "met": (doc[k] >= v) if op == ">=" else (doc[k] <= v)}
                      for k, (op, v) in TARGETS.items() if doc.get(k) is not None}
    return doc


__all__ = ["FULL", "KEY_FIGURES", "QUICK", "SCHEMA", "Sizes", "TARGETS", "run_benchmarks"]
