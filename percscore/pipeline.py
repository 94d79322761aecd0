"""The one module that knows every stage.

Each function is a pure function of its inputs plus explicit settings; the stages
themselves live in their own packages and never import each other (they share only
``percscore.types``, ``percscore.instrument``, ``percscore.errors``, ``percscore.io``):

=========  =====================================  ==========================================
stage      entry point                            boundary object out
=========  =====================================  ==========================================
dsl        ``percscore.dsl.compile_file``         :class:`~percscore.types.Timeline`
gestures   ``percscore.gestures.build``           :class:`GesturePlan`, :class:`TipTrajectory`
physics    ``percscore.physics.simulate``         :class:`~percscore.types.Performance`
sound      ``percscore.sound.synthesize``         :class:`~percscore.types.Audio`
video      ``percscore.video.render_video``       an MP4 file
sheets     ``percscore.sheets.write_sheet``       MusicXML / SVG / PDF / MIDI files
=========  =====================================  ==========================================

Stage packages are imported lazily so that ``percscore check`` does not pay for MuJoCo or
OpenGL start-up.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from percscore.errors import PercscoreError
from percscore.progress import ProgressFn
from percscore.types import Audio, GesturePlan, Performance, Timeline, TipTrajectory

COMPILED_SCHEMA = "percscore.compiled/2"


def compile_file(path: str | Path) -> Timeline:
    """Parse and schedule a ``.pscore`` file.  Raises PercscoreError on bad input."""
    from percscore import dsl

    return dsl.compile_file(path)


def plan(timeline: Timeline) -> tuple[GesturePlan, TipTrajectory]:
    """Choose gesture units and blend them into C1 mallet-tip targets."""
    from percscore import gestures

    return gestures.build(timeline)


def compiled_document(timeline: Timeline, gesture_plan: GesturePlan | None) -> dict[str, Any]:
    """The ``percscore.compiled/2`` JSON document of DESIGN.md §4."""
    from percscore import dsl

    doc = dsl.timeline_document(timeline)
    doc["schema"] = COMPILED_SCHEMA
    doc["units"] = [
        {"stroke": u.stroke, "hand": u.hand, "unit_id": u.unit_id,
         "t_start": u.t_start, "t_impact": u.t_impact, "t_end": u.t_end}
        for u in (gesture_plan.units if gesture_plan else ())
    ]
    return doc


def simulate(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
             progress: ProgressFn | None = None) -> Performance:
    return simulate_counted(timeline, trajectory, control=control, progress=progress)[0]


def simulate_counted(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
                     progress: ProgressFn | None = None) -> tuple[Performance, int]:
    """:func:`simulate`, and how many passes it ran: the first, the timing correction's
    and its repair's (1: the first pass met the targets)."""
    from percscore import physics

    try:
        perf, stats = physics.run_simulation(timeline, trajectory, control=control, progress=progress)
        return perf, stats.passes
    except PercscoreError as e:
        stroke = getattr(e, "stroke", None)
        if stroke is None or not e.diagnostics:
            raise
        from percscore import gestures

        where = gestures.unit_source(timeline, stroke)
        if where is None:
            raise
        first = e.diagnostics[0]
        raise PercscoreError([replace(first, message=f"{first.message}; this stroke plays {where}")]
                             + e.diagnostics[1:]) from None


def synthesize(performance: Performance, *, sample_rate: int = 48000, room: str = "dry",
               progress: ProgressFn | None = None, listener: str = "audience") -> Audio:
    from percscore import sound

    dampings, mallets = _technique_sound(performance)
    if any(i.muffle for i in performance.impacts):  # a damping hand's touch is not heard as a stroke
        performance = replace(performance, impacts=tuple(i for i in performance.impacts if not i.muffle))
    return sound.synthesize(performance, sample_rate=sample_rate, room=room, progress=progress, listener=listener,
                            dampings=dampings, mallets=mallets)


# ===== muffling and mallets
def _technique_sound(performance: Performance) -> tuple[list, dict | None]:
    """The timeline's muffles as sound dampings, and its mallet kinds as a felt model per
    stroke (None when every stroke uses the default mallets)."""
    from percscore.sound.felt import DEFAULT_MALLET, mallet_of_kind
    from percscore.types import mallet_kinds, performance_dampings

    tl = performance.timeline
    dampings = list(performance_dampings(performance))
    mallets = None
    if tl.mallets:
        felts = {s.index: mallet_of_kind(k) for s, k in zip(sorted(tl.strokes, key=lambda s: s.index),
                                                          mallet_kinds(tl))}
        mallets = {i: f for i, f in felts.items() if f != DEFAULT_MALLET} or None
    return dampings, mallets


@dataclass(frozen=True)
class RenderResult:
    timeline: Timeline
    plan: GesturePlan
    trajectory: TipTrajectory
    performance: Performance
    audio: Audio


def perform(path: str | Path, *, control: str = "hybrid", sample_rate: int = 48000, room: str = "dry",
            bar=None, listener: str = "audience") -> RenderResult:
    """Score file -> timeline -> gestures -> physics -> sound.

    ``bar(label) -> ProgressFn`` opens a progress report per stage (see
    ``percscore.progress.stage_bars``).
    """
    bar = bar or (lambda label: None)
    timeline = compile_file(path)
    gesture_plan, trajectory = plan(timeline)
    performance = simulate(timeline, trajectory, control=control, progress=bar("physics"))
    release_freed_memory()
    audio = synthesize(performance, sample_rate=sample_rate, room=room, progress=bar("sound"), listener=listener)
    release_freed_memory()
    return RenderResult(timeline, gesture_plan, trajectory, performance, audio)


def release_freed_memory() -> bool:
    """Hand the heap that a finished stage freed back to the operating system (glibc's
    ``malloc_trim(0)``); True if it was called (Linux with glibc), False elsewhere.

    Why: a stage frees most of what it allocated when it returns, but glibc keeps freed
    blocks in its heap, and after the first large ``free`` it raises its mmap threshold
    (up to 32 MiB), so the many mid-sized NumPy arrays of the physics and sound stages
    come from that heap and are not returned when freed.  The next stage then starts from
    a resident set inflated by memory nobody uses: a real 10-minute render's peak (in the
    video stage, which holds the Performance and the audio) was ~1 GiB where its live data
    is far less.  Trimming changes no result, only what the process keeps resident.
    """
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        trim = libc.malloc_trim
    except (OSError, AttributeError):   # not glibc (e.g. musl): nothing to trim this way
        return False
    trim.argtypes = [ctypes.c_size_t]
    trim(0)
    return True
