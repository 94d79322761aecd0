"""tools/error_budget.py: a mode's tip RMS split by time from the impact adds up to the
held-out target's own figure, its height profile reads the simulated tip against its
target after each impact, and the command writes what it prints."""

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


def test_the_height_profile_is_the_tips_height_above_its_target_after_each_impact():
    tl = pipeline.compile_file(DATA / "short.pscore")
    plan, traj = pipeline.plan(tl)
    perf = pipeline.simulate(tl, traj)
    prof = error_budget.height_profile(perf, plan)
    assert set(prof) == {s.mode for s in tl.strokes}
    modes = {s.index: s.mode for s in tl.strokes}
    for mode, row in prof.items():
        assert list(row) == ["+8 ms", "+16 ms", "+24 ms", "+32 ms", "+48 ms", "+64 ms"]
        units = [u for u in plan.units if modes[u.stroke] == mode]
        for label, dt in zip(row, error_budget.PROFILE_S):
            # the same figure read another way: each stroke's frame at that instant
            got = []
            for u in units:
                h = perf.hands.index(u.hand)
                f = int(np.argmin(np.abs(perf.t - (u.t_impact + dt))))
                if u.t_start <= perf.t[f] <= u.t_end:
                    got.append(1000.0 * (perf.tip[h, f, 2] - perf.tip_target[h, f, 2]))
            assert row[label] == pytest.approx(float(np.median(got)), abs=1e-9)
            # a height error is part of the whole distance the RMS is made of
            dist = np.linalg.norm(perf.tip - perf.tip_target, axis=2)   # (hands, frames)
            assert abs(row[label]) <= 1000.0 * float(dist.max())


def test_the_command_writes_its_figures_and_refuses_a_bad_score(tmp_path, capsys):
    out = tmp_path / "budget.json"
    assert error_budget.main([str(DATA / "short.pscore"), "--profile", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    (row,) = doc.values()
    printed = capsys.readouterr().out
    assert "legato" in row and "legato" in printed
    assert "+24 ms" in printed and set(row["legato"]["height_profile_mm"]) >= {"+8 ms", "+64 ms"}
    bad = tmp_path / "bad.pscore"
    bad.write_text("tempo 120\nR4 Q4 |\n")
    assert error_budget.main([str(bad)]) == 1
    err = capsys.readouterr().err
    assert "bad.pscore:2:" in err and "Traceback" not in err
