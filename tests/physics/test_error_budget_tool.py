"""tools/error_budget.py: a mode's tip RMS split by time from the impact adds up to the
held-out target's own figure, and the command writes what it prints."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from percscore import pipeline
from percscore.evaluation import metrics
from tools import error_budget

DATA = Path(__file__).parent / "data"


def test_the_windows_add_up_to_the_strokes_tip_rms():
    tl = pipeline.compile_file(DATA / "short.pscore")
    plan, traj = pipeline.plan(tl)
    perf = pipeline.simulate(tl, traj)
    b = error_budget.budget(perf, plan)
    rms = metrics.stroke_rms_mm(perf, plan)
    assert set(b) == {mode for _, mode, _ in rms}
    for mode, row in b.items():
        mine = [v for _, m, v in rms if m == mode]
        assert row["strokes"] == len(mine)
        assert row["tip_rms_mm"] == pytest.approx(float(np.mean(mine)), rel=1e-12)
        shares = [w["share"] for w in row["windows"].values()]
        assert sum(shares) == pytest.approx(1.0, abs=1e-9)
        # the rebound right after the impact carries more error per frame than the approach
        w = row["windows"]
        assert w["+20 to +50 ms"]["rms_mm"] > w["-50 to +0 ms"]["rms_mm"]


def test_the_command_writes_its_figures_and_refuses_a_bad_score(tmp_path, capsys):
    out = tmp_path / "budget.json"
    assert error_budget.main([str(DATA / "short.pscore"), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    (row,) = doc.values()
    assert "legato" in row and "legato" in capsys.readouterr().out
    bad = tmp_path / "bad.pscore"
    bad.write_text("tempo 120\nR4 Q4 |\n")
    assert error_budget.main([str(bad)]) == 1
    err = capsys.readouterr().err
    assert "bad.pscore:2:" in err and "Traceback" not in err
