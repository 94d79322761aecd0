"""A timing correction the percussionist cannot play does not lose the pass it played.

Generated score 4 of seed 3400 (a seated German player, one drum, staccato and rolls at
♩ = 106): its first pass plays every bar; the correction pass that moves its late and
missing strokes sank a mallet 16 mm into the membrane at 2.93 s, and ``percscore simulate``
stopped there ("error: ... became unstable", exit 1).  It returns the first pass: 59 of
70 strokes struck, in the impacts JSON a user reads.  The instability of a first pass stays an error
(tests/physics/test_simulate.py)."""

from __future__ import annotations

from .conftest import simulate_generated


def test_an_unstable_correction_pass_leaves_the_first_pass(tmp_path, capsys):
    rc, doc = simulate_generated(tmp_path, 3400, 4)
    assert rc == 0
    err = capsys.readouterr().err
    assert "became unstable" not in err and "error:" not in err
    struck = [i for i in doc["impacts"] if i["stroke"] is not None and i["surface"] == "membrane"]
    assert len(struck) >= 50 and {i["drum"] for i in struck} == {"d32"}
