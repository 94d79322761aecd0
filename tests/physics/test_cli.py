"""``percscore simulate``: files, contract and errors, through the real console entry."""

from __future__ import annotations

import json
from pathlib import Path

from percscore.cli.main import main
from percscore.types import Performance

DATA = Path(__file__).parent / "data"


def test_simulate_writes_performance_and_impacts(tmp_path, capsys):
    npz, js = tmp_path / "perf.npz", tmp_path / "out" / "impacts.json"
    assert main(["simulate", str(DATA / "short.pscore"), "-o", str(npz), "--impacts", str(js)]) == 0
    err = capsys.readouterr().err
    assert "physics: 100%" in err and "8/8 strokes struck, 0 stray, 0 missing" in err
    doc = json.loads(js.read_text())
    assert doc["schema"] == "percscore.impacts/1"
    assert [i["stroke"] for i in doc["impacts"]] == list(range(8))
    assert doc["unmatched"] == [] and doc["missing"] == []
    keys = {"stroke", "hand", "drum", "time_s", "score_time_s", "location", "r_over_R", "theta_rad",
            "normal_velocity_mps", "peak_force_n", "contact_ms"}
    assert keys <= set(doc["impacts"][0])
    assert [i["drum"] for i in doc["impacts"]] == ["low"] * 4 + ["high"] * 4
    perf = Performance.load(npz)
    assert len(perf.impacts) == 8 and perf.impacts[3].force_n.size > 20
    # no temporary files left beside the outputs
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "perf.npz"]


def test_simulate_bad_score_is_a_positioned_error(tmp_path, capsys):
    bad = tmp_path / "bad.pscore"
    bad.write_text('title "x"\ngrip french\ntempo 90\nmeter 4/4\ndrum low 29in F2\n\nR4 L R Q |\n')
    assert main(["simulate", str(bad), "--impacts", str(tmp_path / "i.json")]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:7:" in err and "error:" in err and "Traceback" not in err
    assert not (tmp_path / "i.json").exists()


def test_simulate_without_outputs_is_a_usage_error(capsys):
    assert main(["simulate", str(DATA / "short.pscore")]) == 2
