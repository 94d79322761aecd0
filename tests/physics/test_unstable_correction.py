"""A timing correction the percussionist cannot play does not lose the pass it played.

Generated score 4 of seed 3400 (a seated German player, one drum, staccato and rolls at
♩ = 106): its first pass plays every bar; the correction pass that moves its late and
missing strokes sank a mallet 16 mm into the membrane at 2.93 s, and ``percscore simulate``
stopped there ("error: ... became unstable", exit 1).  It returns the first pass: 59 of
70 strokes struck, in the impacts JSON a user reads.  The instability of a first pass stays an error
(tests/physics/test_simulate.py)."""

from __future__ import annotations

import json

from percscore.cli.main import main
from percscore.evaluation.generate import generate_scores


def test_an_unstable_correction_pass_leaves_the_first_pass(tmp_path, capsys):
    name, text = generate_scores(5, 3400)[4]
    score = tmp_path / f"{name}.pscore"
    score.write_text(text)
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    err = capsys.readouterr().err
    assert "became unstable" not in err and "error:" not in err
    doc = json.loads(js.read_text())
    struck = [i for i in doc["impacts"] if i["stroke"] is not None and i["surface"] == "membrane"]
    assert len(struck) >= 50 and {i["drum"] for i in struck} == {"d32"}
