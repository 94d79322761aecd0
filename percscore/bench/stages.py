"""One benchmark per pipeline stage, each a ratio that means something on a noisy machine.

Every function returns a flat dict of figures (units in the key names) and, where a bare
baseline exists, times it right beside ours on the same input so that machine noise hits
both:

* check — ``percscore check`` of a score file written out stroke by stroke (read, parse,
  schedule, every diagnostic), best of 5, and the compile throughput in strokes/s;
* preview — the preview's edit-to-diagnostics latency: the real app, headless, without
  its debounce pause, each edit timed from the keystroke until its problems are on screen;
* physics — simulated s per wall s, and ÷ bare ``mujoco.mj_step`` on the same model and
  time step (the engine's own limit: no control, no recording);
* sound — audio s per wall s for a four-drum performance, and ÷ the bare filter bank
  (the same modes and excitations through one ``scipy.signal.lfilter`` per mode);
* video — frames per wall second at 1280×720 with encoding, and ÷ a bare loop of
  clear + readback + the same H.264 encoder;
* end to end — a score file to MP4 with sound, the user's path (``percscore render``).
"""

from __future__ import annotations

import dataclasses
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np

from percscore.bench.measure import timed
from percscore.types import Impact, Performance


def bench_compile(text: str, *, repeats: int = 3) -> dict:
    """Compile ``text`` (a .pscore score) ``repeats`` times; strokes per second of the best run."""
    from percscore import dsl

    tm = timed(lambda: dsl.compile_text(text, "bench-compile.pscore"), repeats=repeats)
    n = len(tm.result.strokes)
    return {"compile_strokes": n, "compile_best_s": tm.best_s, "compile_median_s": tm.median_s,
            "compile_strokes_per_s": n / tm.best_s, "compile_cpu_s": tm.cpu_s}


def bench_check(text: str, *, repeats: int = 5) -> dict:
    """``percscore check`` of ``text`` written to a file (what the command runs, without
    the process start): best and median wall seconds."""
    from percscore import dsl

    with tempfile.TemporaryDirectory(prefix="percscore-bench-") as tmp:
        path = Path(tmp) / "bench-check.pscore"
        path.write_text(text, encoding="utf-8")
        tm = timed(lambda: dsl.check_file(path), repeats=repeats)
        n = len(dsl.compile_file(path).strokes)
    if any(d.severity == "error" for d in tm.result):
        from percscore.errors import PercscoreError

        raise PercscoreError([d for d in tm.result if d.severity == "error"])
    return {"check_strokes": n, "check_best_s": tm.best_s, "check_median_s": tm.median_s, "check_cpu_s": tm.cpu_s}


def bench_preview(text: str, *, edits: int = 5, timeout_s: float = 120.0) -> dict:
    """The preview's latency from an edit to its diagnostics (and to its timeline) on screen.

    Runs the real :class:`~percscore.tui.app.PreviewApp` headless on ``text`` with a 1 ms
    debounce pause (a user waits ``CHECK_DEBOUNCE_S`` more), makes ``edits`` edits (a
    letter typed into the title, then taken out again: the score stays clean, so every
    edit is checked, compiled and planned in full) and, after each, waits until the app
    has finished with it — gestures included — before the next, so no two checks overlap.
    Each edit is timed from the keystroke (the bench's own clock, just before the edit) to
    the moment the app has drawn its results (``PreviewApp.latency.shown_at``).
    """
    import asyncio
    import statistics

    from percscore.tui.app import PreviewApp

    with tempfile.TemporaryDirectory(prefix="percscore-bench-") as tmp:
        path = Path(tmp) / "bench-preview.pscore"
        path.write_text(text, encoding="utf-8")
        # a 1 ms pause instead of the debounce (textual's timers need a positive interval)
        app = PreviewApp(path, check_debounce_s=0.001, include_poll_s=3600.0)
        diagnostics: list[float] = []
        timeline: list[float] = []
        cpu: list[float] = []

        async def drive() -> None:
            import time

            async with app.run_test(size=(120, 40)) as pilot:
                async def settled(after: int = -1) -> None:
                    """Until an edit later than generation ``after`` has been fully checked."""
                    deadline = time.monotonic() + timeout_s
                    while app.edit_generation <= after or app.checked_generation != app.edit_generation:
                        if time.monotonic() > deadline:
                            raise TimeoutError(f"the preview did not finish a check in {timeout_s:g} s")
                        await asyncio.sleep(0.05)

                await settled()
                line = app.editor.document.get_line(0)
                col = line.find('"') + 1 if '"' in line else len(line)
                for k in range(edits):
                    before = app.edit_generation
                    keystroke = time.perf_counter()
                    if k % 2 == 0:
                        app.editor.insert("x", (0, col))
                    else:
                        app.editor.delete((0, col), (0, col + 1))
                    await settled(before)
                    shown = app.latency.shown_at
                    diagnostics.append(shown["diagnostics"] - keystroke)
                    cpu.append(app.latency.check_cpu_s[app.edit_generation])
                    if "timeline" in shown:
                        timeline.append(shown["timeline"] - keystroke)
                strokes.append(len(app.timeline.strokes) if app.timeline is not None else 0)

        strokes: list[int] = []
        asyncio.run(drive())
    out = {"preview_strokes": strokes[0], "preview_edits": edits,
           "preview_edit_to_diagnostics_s": statistics.median(diagnostics),
           "preview_edit_to_diagnostics_max_s": max(diagnostics),
           "preview_check_cpu_s": statistics.median(cpu),
           "preview_edit_to_timeline_s": statistics.median(timeline) if timeline else None}
    return out


def simulate_exercise(text: str) -> tuple[Performance, dict]:
    """Compile + plan + simulate ``text``; the Performance and the timing figures."""
    from percscore import pipeline
    from percscore import dsl

    from percscore.physics.simulation import SimSettings, _available_cpus, run_simulation, segment_bounds

    timeline = dsl.compile_text(text, "bench-exercise.pscore")
    tm_plan = timed(lambda: pipeline.plan(timeline))
    _, trajectory = tm_plan.result
    # run_simulation is what pipeline.simulate runs (its first result); the stats say how
    # many task ticks ran fine and how many the timing correction's passes re-simulated
    # best of two: on a shared machine noise only ever slows a run down (the default
    # simulate of the 60 s exercise takes ~6 s; one repeat more keeps the bench short)
    tm = timed(lambda: run_simulation(timeline, trajectory), repeats=2)
    perf, stats = tm.result
    sim_s = float(perf.t[-1] - perf.t[0])
    # The run's CPU split: this process's (the serial part: the kinematic layer of each
    # pass, splicing, matching) and its workers' (the segments and correction windows,
    # side by side).  With the workers evenly loaded on an idle machine the wall time is
    # the serial part plus the workers' share per CPU: what the wall figure would read
    # there (measured beside it in a quiet stretch: within 2 %; on a loaded machine the
    # wall figure falls below it).
    workers = _available_cpus()
    serial_s = tm.cpu_s - tm.children_cpu_s
    idle_s = serial_s + tm.children_cpu_s / workers
    # the same exercise in one pass (no timing correction): what the correction passes cost
    tm_one = timed(lambda: run_simulation(timeline, trajectory, settings=SimSettings(correct_timing=False)))
    return perf, {"physics_simulated_s": sim_s, "physics_wall_s": tm.best_s,
                  "physics_one_pass_wall_s": tm_one.best_s, "physics_one_pass_realtime_factor": sim_s / tm_one.best_s,
                  "physics_realtime_factor": sim_s / tm.best_s, "physics_cpu_s": tm.cpu_s,
                  "physics_parent_cpu_s": serial_s, "physics_workers_cpu_s": tm.children_cpu_s,
                  "physics_idle_estimate_realtime_factor": sim_s / idle_s if idle_s > 0 else None,
                  "plan_wall_s": tm_plan.best_s,
                  "physics_impacts": len(perf.impacts), "physics_strokes": len(timeline.strokes),
                  "physics_timestep_s": perf.sim_timestep_s,
                  "physics_ticks": stats.ticks, "physics_fine_ticks": stats.fine_ticks,
                  "physics_passes": stats.passes, "physics_resimulated_ticks": stats.resimulated_ticks,
                  # segments simulated side by side, by this many worker processes (or threads)
                  "physics_segments": len(segment_bounds(stats.ticks + 1, trajectory.rate_hz, SimSettings().segment_s)) - 1,
                  "physics_workers": workers}


def bench_bare_physics(perf: Performance, *, block_steps: int = 1000) -> dict:
    """Bare ``mj_step`` on the model ``perf`` was simulated with, for as long a simulated time.

    The model is rebuilt from the performance's timeline by the physics stage's own scene
    builder (same arms, drums, contacts, time step); it starts from MuJoCo's reset state with
    zero controls and is stepped in blocks with ``mj_step(m, d, nstep)`` — nothing else
    runs, so this is the ceiling any controller on this model can reach.  The step is the
    model's own (``opt.timestep``); where the simulation switches to a finer step around
    contacts, that extra cost is part of what the ratio shows.
    """
    import mujoco

    from percscore.physics.model import build_scene

    scene = build_scene(perf.timeline)
    m = scene.model
    d = mujoco.MjData(m)
    steps = int(round(float(perf.t[-1] - perf.t[0]) / m.opt.timestep))

    def run() -> None:
        mujoco.mj_resetData(m, d)
        left = steps
        while left > 0:
            n = min(block_steps, left)
            mujoco.mj_step(m, d, nstep=n)
            left -= n

    tm = timed(run)
    sim_s = steps * m.opt.timestep
    return {"bare_mj_step_wall_s": tm.best_s, "bare_mj_step_realtime_factor": sim_s / tm.best_s,
            "bare_timestep_s": float(m.opt.timestep), "bare_simulated_s": sim_s, "bare_mj_step_cpu_s": tm.cpu_s}


def bench_bare_schedule(perf: Performance, physics: dict, *, block_ticks: int = 125) -> dict:
    """Bare ``mj_step`` taking the very steps our simulation took, without the control.

    ``physics`` holds :func:`simulate_exercise`'s figures: of ``physics_resimulated_ticks``
    task ticks simulated in all passes, ``physics_fine_ticks`` (per pass) ran 40 fine
    steps, the others 8 coarse ones.  The bare loop steps the same model for as many ticks
    of each kind (fine ticks spread evenly among the coarse ones, the timestep switched
    between them as ours does; a coarse tick, as ours, steps with MuJoCo's contacts off and
    then detects its end state's contacts once), from MuJoCo's reset state with zero
    controls, so it has our step count and step sizes but no controller, no recording and
    no contacts.  Ours
    ÷ this (``physics_vs_bare_schedule_ratio``) is the control loop's own cost; bare at
    the coarse step ÷ this is what the fine steps and the passes cost.  Not the issue's
    ``physics_vs_bare_ratio`` (bare at the model's own step), which stays the headline.
    """
    import mujoco

    from percscore.physics.model import build_scene
    from percscore.physics.simulation import tick_steps

    scene = build_scene(perf.timeline)
    m = scene.model
    d = mujoco.MjData(m)
    rate = float(perf.frame_rate_hz)
    (n_coarse, dt_c), (n_fine, dt_f) = tick_steps(rate)   # the simulation's own schedule
    ticks = int(physics["physics_resimulated_ticks"])
    frac = physics["physics_fine_ticks"] / max(1, physics["physics_ticks"])
    fine = int(round(frac * ticks))
    saved = m.opt.timestep

    flags = m.opt.disableflags
    no_contacts = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)

    def run() -> None:
        mujoco.mj_resetData(m, d)
        done = fine_done = 0
        opt = m.opt
        while done < ticks:
            n = min(block_ticks, ticks - done)
            nf = int(round(fine * (done + n) / ticks)) - fine_done
            opt.timestep = dt_c
            for _ in range(n - nf):
                opt.disableflags = no_contacts
                mujoco.mj_step(m, d, n_coarse)
                opt.disableflags = flags
                mujoco.mj_kinematics(m, d)
                mujoco.mj_collision(m, d)
            opt.timestep = dt_f
            mujoco.mj_step(m, d, nstep=nf * n_fine)
            done += n
            fine_done += nf

    try:
        tm = timed(run)
    finally:
        m.opt.timestep = saved
        m.opt.disableflags = flags
    steps = (ticks - fine) * n_coarse + fine * n_fine
    return {"bare_schedule_wall_s": tm.best_s, "bare_schedule_steps": steps, "bare_schedule_cpu_s": tm.cpu_s,
            "physics_steps_per_tick": steps / max(1, ticks),   # per tick simulated, all passes
            "physics_vs_bare_schedule_ratio": tm.best_s / physics["physics_wall_s"]}


def bench_sound(perf: Performance, *, sample_rate: int = 48000) -> dict:
    """Synthesize ``perf`` (dry room) and time the bare filter bank on the same excitations."""
    from percscore import pipeline

    import tracemalloc

    # best of 2: the first run also fills the synthesizer's per-drum caches (calibration)
    tm = timed(lambda: pipeline.synthesize(perf, sample_rate=sample_rate), repeats=2)
    audio = tm.result
    # Peak of Python allocations during one more (untimed: tracing slows it) synthesis,
    # the audio itself included.
    tracing = tracemalloc.is_tracing()
    if not tracing:
        tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    pipeline.synthesize(perf, sample_rate=sample_rate)
    alloc_peak_mb = (tracemalloc.get_traced_memory()[1] - base) / 2 ** 20
    if not tracing:
        tracemalloc.stop()
    banks = _bare_bank_inputs(perf, len(audio.samples), sample_rate)
    bare = timed(lambda: _run_bare_banks(banks))
    out = {"sound_audio_s": audio.duration_s, "sound_wall_s": tm.best_s,
           "sound_realtime_factor": audio.duration_s / tm.best_s, "sound_first_run_s": tm.first_s, "sound_drums": len(perf.timeline.drums),
           "bare_filter_bank_wall_s": bare.best_s, "sound_cpu_s": tm.cpu_s, "bare_filter_bank_cpu_s": bare.cpu_s,
           "bare_filter_bank_realtime_factor": audio.duration_s / bare.best_s,
           "sound_alloc_peak_mb": alloc_peak_mb, "sound_audio_mb": audio.samples.nbytes / 2 ** 20}
    out["sound_vs_bare_ratio"] = out["sound_realtime_factor"] / out["bare_filter_bank_realtime_factor"]
    return out


def _bare_bank_inputs(perf: Performance, n_samples: int, sample_rate: int) -> list[tuple]:
    """Per drum: the modes and the excitations the synthesizer builds, prepared in advance.

    Built from the sound stage's own pieces (mode table, force pulse, mode gains at the
    contact point, pickup weights), so the bare bank filters exactly the same signal.
    """
    import math

    from percscore.instrument import head_radius_m, place_drums
    from percscore.sound import bank, excitation, modes
    from percscore.sound.synth import pickup_gains

    tl = perf.timeline
    places = {p.drum.id: p for p in place_drums(tl.drums, tl.setup)}
    out = []
    for drum in tl.drums:
        ms = modes.drum_modes(drum.frequency_hz, head_radius_m(drum.size_in), sample_rate)
        c = places[drum.id].center
        theta0 = math.atan2(c[1], c[0])  # the orientation the synthesizer uses; cost does not depend on it
        ex = []
        for imp in (i for i in perf.impacts if i.drum == drum.id):
            start, pulse = excitation.pulse_samples(imp, sample_rate)
            g = modes.excitation_gains(ms, surface=imp.surface, r_over_r=imp.r_over_R,
                                       theta_rel_rad=imp.theta_rad - theta0)
            ex.append(bank.Excitation(start=start, pulse=pulse, gains=g))
        out.append((ms.freq_hz, ms.t60_s, pickup_gains(ms, drum.frequency_hz), ex, n_samples, sample_rate))
    return out


def _run_bare_banks(banks: list[tuple]) -> None:
    from percscore.sound.bank import render_bank_lfilter

    for args in banks:
        render_bank_lfilter(*args)


def slice_performance(perf: Performance, seconds: float) -> Performance:
    """The first ``seconds`` of ``perf``: its frames, impacts, and the timeline cut to match
    (strokes up to the end, ``duration_s`` = the last frame), for shorter sound and video."""
    F = int(np.searchsorted(perf.t, perf.t[0] + seconds, side="right"))
    F = max(1, min(F, len(perf.t)))
    end = float(perf.t[F - 1])
    impacts: tuple[Impact, ...] = tuple(i for i in perf.impacts if i.time_s <= end)
    tl = perf.timeline
    timeline = dataclasses.replace(tl, duration_s=min(tl.duration_s, end),
                                   strokes=tuple(st for st in tl.strokes if st.time_s <= end))
    return dataclasses.replace(
        perf, timeline=timeline, missing=tuple(k for k in perf.missing if tl.strokes[k].time_s <= end),
        t=perf.t[:F], geom_pos=perf.geom_pos[:F], geom_mat=perf.geom_mat[:F], tip=perf.tip[:, :F],
        tip_target=perf.tip_target[:, :F], wrist=perf.wrist[:, :F], elbow=perf.elbow[:, :F], impacts=impacts,
        pedal=perf.pedal[:, :F])


def bench_video(perf: Performance, *, width: int = 1280, height: int = 720, fps: int = 30) -> dict:
    """``render_video`` of ``perf`` (no sound) vs a bare clear + readback + encode loop."""
    from percscore import video
    from percscore.video.encode import Mp4Writer

    n = video.video_frame_count(perf, fps)
    with tempfile.TemporaryDirectory(prefix="percscore-bench-") as tmp:
        ours = timed(lambda: video.render_video(perf, Path(tmp) / "ours.mp4", width=width, height=height, fps=fps))

        def bare() -> None:
            # the same context kind, framebuffer layout and encoder as render_video; the
            # picture is the renderer's background colour (tools/bench/video_bench.py's bare loop)
            ctx = video.create_context()
            try:
                fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((width, height), components=3)],
                                      depth_attachment=ctx.depth_renderbuffer((width, height)))
                buf = np.empty((height, width, 3), dtype=np.uint8)
                w = Mp4Writer(Path(tmp) / "bare.mp4", width, height, Fraction(fps), n_frames=n)
                for _ in range(n):
                    fbo.use()
                    ctx.clear(0.86, 0.88, 0.91, 1.0, depth=1.0)
                    fbo.read_into(buf, components=3, alignment=1)
                    w.add(buf)
                w.close()
            finally:
                ctx.release()

        base = timed(bare)
    out = {"video_frames": n, "video_width": width, "video_height": height, "video_wall_s": ours.best_s,
           "video_fps": n / ours.best_s, "bare_video_wall_s": base.best_s, "bare_video_fps": n / base.best_s,
           "video_cpu_s": ours.cpu_s, "bare_video_cpu_s": base.cpu_s}
    out["video_vs_bare_ratio"] = out["video_fps"] / out["bare_video_fps"]
    return out


def bench_end_to_end(text: str, *, width: int = 1280, height: int = 720, fps: int = 30) -> dict:
    """Score text -> MP4 with sound through ``percscore render``'s own code path."""
    from percscore.cli.commands.render import Job, render_one
    from percscore import dsl

    with tempfile.TemporaryDirectory(prefix="percscore-bench-") as tmp:
        score = Path(tmp) / "bench-e2e.pscore"
        score.write_text(text, encoding="utf-8")
        music_s = dsl.compile_file(score).duration_s
        out = Path(tmp) / "bench-e2e.mp4"
        job = Job(score=str(score), output=str(out), audio=None, impacts=None, perf=None, midi=None,
                  control="hybrid", rate=48000, room="dry", size=(width, height), fps=fps, camera="front")
        tm = timed(lambda: render_one(job, lambda label: None))
        size = out.stat().st_size
    return {"end_to_end_music_s": music_s, "end_to_end_wall_s": tm.best_s,
            "end_to_end_realtime_factor": music_s / tm.best_s, "end_to_end_mp4_bytes": size,
            "end_to_end_cpu_s": tm.cpu_s}
