"""tools/joint_trace.py: the joints' share of a stroke's felt error adds up to the exact
displacement their lag makes, and the command prints its table and refuses a stroke the
score does not have."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tools import joint_trace

DATA = Path(__file__).parent / "data"


def test_the_joints_shares_add_up_to_what_their_lag_moves_the_felt():
    doc = joint_trace.trace(DATA / "short.pscore", 2, before_s=0.02, after_s=0.04)
    rows = doc["rows"]
    assert doc["hand"] == "R" and len(doc["joints"]) == 7
    assert rows[0]["t_ms"] == -20.0 and rows[-1]["t_ms"] == 40.0 and len(rows) == 16
    exact = np.array([r["felt_exact_mm"] for r in rows])
    linear = np.array([r["felt_sum_mm"] for r in rows])
    # first order in the lag: within a tenth of the displacement (plus 0.1 mm)
    err = np.linalg.norm(linear - exact, axis=1)
    assert np.all(err <= 0.1 * np.linalg.norm(exact, axis=1) + 0.1)
    # the lag after this stroke's reversal moves the felt by several mm
    assert np.linalg.norm(exact, axis=1).max() > 5.0


def test_the_command_prints_and_writes_its_rows_and_refuses_a_missing_stroke(tmp_path, capsys):
    out = tmp_path / "trace.json"
    assert joint_trace.main([str(DATA / "short.pscore"), "2", "--after", "0.01", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "stroke 2 (hand R, hybrid)" in text and "sh_abd" in text
    doc = json.loads(out.read_text())
    assert len(doc["rows"]) == len(text.strip().splitlines()) - 2
    assert joint_trace.main([str(DATA / "short.pscore"), "99"]) == 1
    assert "error: no stroke 99 (the score has 8)" in capsys.readouterr().err
