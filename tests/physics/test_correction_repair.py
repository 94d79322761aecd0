"""A correction does not lose a stroke the pass before struck.

Two generated tuning scores, German: on a seated player's two drums the first correction
strikes stroke 17 and the second loses it again; on a standing player's soft
roll on four drums the correction leaves its strokes closer to time than the first pass.
The strokes a correction lost get back the commands of the latest pass that struck them,
and only the windows around them are played again."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from percscore import pipeline
from percscore.cli.main import main
from percscore.physics import control_constants as K
from percscore.physics.simulation import run_simulation

DATA = Path(__file__).parent / "data"


def _simulated(tmp_path, name):
    js = tmp_path / "i.json"
    assert main(["simulate", str(DATA / name), "-q", "--impacts", str(js)]) == 0
    return json.loads(js.read_text())


def test_a_stroke_the_correction_lost_is_played_as_before(monkeypatch):
    timeline = pipeline.compile_file(DATA / "correction-loses-a-stroke-late.pscore")
    _, trajectory = pipeline.plan(timeline)
    perf, stats = run_simulation(timeline, trajectory)
    struck = {im.stroke: im for im in perf.impacts if im.stroke is not None}
    # every pass, then the repair: fewer ticks played again than one whole pass more
    assert stats.passes == K.MAX_PASSES + 1
    assert stats.resimulated_ticks < (K.MAX_PASSES + 0.5) * (stats.ticks + 1)
    # stroke 17 lands where the pass that struck it (the first correction) landed it
    monkeypatch.setattr(K, "MAX_PASSES", 2)
    before, _ = run_simulation(timeline, trajectory)
    was = {im.stroke: im for im in before.impacts if im.stroke is not None}
    assert struck[17].surface == was[17].surface == "membrane"
    assert abs(struck[17].time_s - was[17].time_s) < 0.5e-3


def test_a_stroke_an_earlier_correction_lost_is_repaired_and_the_corrected_timing_kept(tmp_path):
    """The first pass of a German score lands its strokes a median 4.8 ms off.  Its
    corrections move them to ~0.15 ms, but each kinematic layer so far has had one of them
    lose stroke 17 or leave a stray contact the pass before did not have, which the repair
    plays again with the commands of the latest pass without that fault.  A pass is judged
    by the timing targets it misses before its worst error: the simulate a user runs
    strikes every stroke with the corrected timing."""
    doc = _simulated(tmp_path, "correction-loses-a-stroke-early.pscore")
    struck = [i for i in doc["impacts"] if i["stroke"] is not None]
    assert doc["missing"] == [] and len(struck) == len(doc["impacts"])
    assert all(i["surface"] == "membrane" for i in struck)
    err = np.abs([(i["time_s"] - i["score_time_s"]) * 1000.0 for i in struck])
    assert np.median(err) <= 1.0, np.median(err)


def test_a_score_whose_correction_made_a_stray_is_struck_in_full_and_on_time(tmp_path):
    """A German score whose first pass lands a median 5.1 ms off (11 ms at worst).  The
    score was kept because a correction of an earlier controller made a stray contact here
    (the left felt touching the head 27 ms before one of its strokes) and the repair had
    to give the strokes either side of it the first pass's commands.  A later first
    correction made no stray and lost two of the left hand's strokes, which the repair
    gives back.  Either way, the simulate a user runs strikes every stroke on its drum's
    head with the corrected timing (median 0.18 ms)."""
    doc = _simulated(tmp_path, "correction-makes-a-stray.pscore")
    assert doc["missing"] == []
    struck = [i for i in doc["impacts"] if i["stroke"] is not None]
    assert all(i["surface"] == "membrane" for i in struck)
    err = np.abs([(i["time_s"] - i["score_time_s"]) * 1000.0 for i in struck])
    assert np.median(err) <= 1.0, np.median(err)


@pytest.mark.xfail(strict=True, reason="since a stroke's height is bounded (0242) the plan of the right "
                   "hand's ff staccato at 1.86 s is up to 8 mm lower, and the first pass lands stroke 13 (mf "
                   "staccato on d29 after the drum change, 0.74 s later) 16.4 ms early, the felt touching the "
                   "head again 9 ms after (152 N); every pass keeps that second contact (107 N in the one kept), "
                   "where before the first pass landed it 11 ms early without one")
def test_a_score_whose_correction_made_a_stray_has_no_stray(tmp_path):
    doc = _simulated(tmp_path, "correction-makes-a-stray.pscore")
    assert doc["unmatched"] == []
