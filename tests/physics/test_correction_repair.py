"""A correction does not lose a stroke the pass before struck.

A seated French player's right hand plays a soft staccato roll at the rim whose strokes
only graze the head: the first pass strikes stroke 3 (mp, 0.76 s), and the correction
pass, which moves the strokes that pass left late or early, loses it.  With at most one correction pass, the
strokes a correction lost get back the commands of the pass before, and only the windows
around them are played again: every stroke is struck, 41 on time."""

from __future__ import annotations

from pathlib import Path

from percscore import pipeline
from percscore.physics import control_constants as K
from percscore.physics.simulation import run_simulation

DATA = Path(__file__).parent / "data"


def test_a_stroke_the_correction_lost_is_played_as_before(monkeypatch):
    monkeypatch.setattr(K, "MAX_PASSES", 2)
    timeline = pipeline.compile_file(DATA / "correction-loses-a-soft-stroke.pscore")
    _, trajectory = pipeline.plan(timeline)
    perf, stats = run_simulation(timeline, trajectory)
    assert perf.missing == () and perf.strays() == ()
    struck = {im.stroke: im for im in perf.impacts if im.stroke is not None}
    assert set(struck) == {s.index for s in timeline.strokes}
    assert struck[3].surface == "membrane" and abs(struck[3].time_s - struck[3].score_time_s) < 0.003
    # two passes, then the repair: fewer ticks played again than one whole pass
    assert stats.passes == 3
    assert stats.resimulated_ticks < 2.5 * (stats.ticks + 1)
