"""A correction does not lose a stroke the pass before struck.

A seated French player's right hand plays a soft staccato roll at the rim whose strokes
only graze the head: the first pass strikes stroke 3 (mp, 0.76 s), and the correction
pass, which moves the strokes that pass left late or early, loses it.  With at most one correction pass, the
strokes a correction lost get back the commands of the latest pass that struck them, and
only the windows around them are played again: every stroke is struck, 41 on time."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from percscore import pipeline
from percscore.cli.main import main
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


def test_a_stroke_an_earlier_correction_lost_is_repaired_and_the_corrected_timing_kept(tmp_path):
    """The first correction of a German score puts its median timing error from 4.7 to
    0.4 ms but loses a stroke, and the second correction does not get it back.  The
    repair gives that stroke the commands of the pass that struck it (the first), and a
    pass is judged by the timing targets it misses before its worst error: the simulate
    a user runs strikes every stroke with the corrected timing, where the first pass, its
    worst error 0.7 ms smaller, was kept."""
    js = tmp_path / "i.json"
    assert main(["simulate", str(DATA / "correction-loses-a-stroke-early.pscore"), "-q", "--impacts", str(js)]) == 0
    doc = json.loads(js.read_text())
    struck = [i for i in doc["impacts"] if i["stroke"] is not None]
    assert doc["missing"] == [] and len(struck) == len(doc["impacts"])
    assert all(i["surface"] == "membrane" for i in struck)
    err = np.abs([(i["time_s"] - i["score_time_s"]) * 1000.0 for i in struck])
    assert np.median(err) <= 1.0, np.median(err)


def test_a_stray_contact_a_correction_made_is_repaired_and_the_corrected_timing_kept(tmp_path):
    """A German score whose first pass lands a median 4.9 ms off.  The first correction
    loses two strokes and makes a stray contact the first pass did not have: the left felt
    touches the head 27 ms before one of its strokes.  The second strikes every stroke on
    time (median 0.45 ms) but keeps that contact.  The repair gives the left's strokes
    either side of it the commands of the first pass.  So the simulate a user runs
    strikes every stroke, with no stray and the corrected timing, where the first pass
    (the only one without a failed stroke) used to be kept."""
    js = tmp_path / "i.json"
    assert main(["simulate", str(DATA / "correction-makes-a-stray.pscore"), "-q", "--impacts", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["unmatched"] == [] and doc["missing"] == []
    struck = [i for i in doc["impacts"] if i["stroke"] is not None]
    assert all(i["surface"] == "membrane" for i in struck)
    err = np.abs([(i["time_s"] - i["score_time_s"]) * 1000.0 for i in struck])
    assert np.median(err) <= 1.0, np.median(err)
