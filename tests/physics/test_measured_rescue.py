"""A missed stroke is rescued by what its felt was measured short, in one correction.

Generated score 27 of seed 9001 (a standing German player, four drums, ♩ = 164): the first
pass leaves strokes of the far drums well above the head, by more than the 6 mm a rescue
used to add.  With the measured shortfall added to the rescue's dip every stroke is
struck on its written drum's membrane, in the impacts JSON a user reads; with 6 mm alone
one stayed missing after both corrections."""

from __future__ import annotations

import json

from percscore.cli.main import main
from percscore.evaluation.generate import generate_scores


def test_far_short_strokes_land_after_a_measured_rescue(tmp_path, capsys):
    name, text = generate_scores(28, 9001)[27]
    score = tmp_path / f"{name}.pscore"
    score.write_text(text)
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["missing"] == []
    struck = {i["stroke"] for i in doc["impacts"] if i["stroke"] is not None and i["surface"] == "membrane"}
    assert len(struck) == 33
