"""A correction does not lose a stroke the pass before struck.

fermata-a-tempo's left hand plays soft staccato strokes at the rim that only graze the
head: the first pass misses three of them and lands stroke 33 (p, 14.67 s) 1.7 ms late
with a 1.6 N touch.  The correction rescues the three and moves 33's command 1.7 ms
earlier, and 33 then misses the head.  With at most one correction pass, the strokes a
correction lost get back the commands of the pass before, and only the windows around them
are played again: every stroke is struck, 33 as before."""

from __future__ import annotations

from pathlib import Path

from percscore import pipeline
from percscore.physics import control_constants as K
from percscore.physics.simulation import run_simulation

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_a_stroke_the_correction_lost_is_played_as_before(monkeypatch):
    monkeypatch.setattr(K, "MAX_PASSES", 2)
    timeline = pipeline.compile_file(EXAMPLES / "fermata-a-tempo.pscore")
    _, trajectory = pipeline.plan(timeline)
    perf, stats = run_simulation(timeline, trajectory)
    assert perf.missing == ()
    struck = {im.stroke: im for im in perf.impacts if im.stroke is not None}
    assert set(struck) == {s.index for s in timeline.strokes}
    assert struck[33].surface == "membrane" and abs(struck[33].time_s - struck[33].score_time_s) < 0.003
    # two passes, then the repair: fewer ticks played again than one whole pass
    assert stats.passes == 3
    assert stats.resimulated_ticks < 2.5 * (stats.ticks + 1)
