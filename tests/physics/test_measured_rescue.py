"""A missed stroke is rescued by what its felt was measured short, in one correction.

Generated score 27 of seed 9001 (a standing German player, four drums, ♩ = 164): the first
pass leaves strokes of the far drums well above the head, by more than the 6 mm a rescue
used to add.  With the measured shortfall added to the rescue's dip every stroke is
struck on its written drum's membrane, in the impacts JSON a user reads; with 6 mm alone
one stayed missing after both corrections."""

from __future__ import annotations

from .conftest import simulate_generated


def test_far_short_strokes_land_after_a_measured_rescue(tmp_path):
    rc, doc = simulate_generated(tmp_path, 9001, 27)
    assert rc == 0
    assert doc["missing"] == []
    struck = {i["stroke"] for i in doc["impacts"] if i["stroke"] is not None and i["surface"] == "membrane"}
    assert len(struck) == 33
