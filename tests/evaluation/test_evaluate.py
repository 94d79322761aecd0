"""``percscore evaluate``: the metrics document and figures from real simulations."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from percscore.cli.main import main

SCORE = Path(__file__).parent.parent / "physics" / "data" / "short.pscore"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["evaluate", str(SCORE), "-o", str(out), "-q"]) == 0
    return out, json.loads((out / "metrics.json").read_text())


def test_metrics_document_has_the_thesis_measurements(report):
    _, doc = report
    assert doc["schema"] == "percscore.evaluation/1"
    assert doc["precision"] == 1.0 and doc["recall"] == 1.0
    t = doc["timing_error_ms"]
    assert t["n"] == 8 and 0 <= t["median_abs"] <= 1.5 and t["median_abs"] <= t["p99_abs"] <= 6.0
    assert doc["location_in_zone"] == 1.0
    assert 0 < doc["location_error_mm"]["median"] < 30
    legato = doc["tip_rms_mm"]["legato"]
    assert legato["n"] == 8 and 0 < legato["hybrid"] < legato["id"]
    assert set(doc["by_control"]) == {"hybrid", "id"}
    assert doc["by_control"]["id"]["recall"] == 1.0
    acc = doc["simulated_mode_accuracy"]
    assert acc is None or 0.0 <= acc <= 1.0
    assert doc["simulated_mode_features"] == "robust"
    tempo = doc["simulated_mode_accuracy_tempo"]
    assert tempo is None or 0.0 <= tempo <= 1.0
    thesis = doc["simulated_mode_accuracy_thesis_features"]
    assert thesis is None or 0.0 <= thesis <= 1.0
    assert doc["per_score"][0]["score"] == "short.pscore"
    # the per-score counts add up to the overall figure
    for c in ("hybrid", "id"):
        ok, n = doc["per_score"][0][c]["simulated_modes_recognised"]["library_svm"]
        assert n == doc["by_control"][c]["simulated_mode_n"]
        if n:
            assert abs(ok / n - doc["by_control"][c]["simulated_mode_accuracy"]) < 1e-6


def test_figures_are_written(report):
    out, _ = report
    for name in ("fig5_4_heights.png", "fig5_5_rms.png", "fig6_7_locations.png"):
        with Image.open(out / name) as im:
            assert im.size[0] > 300 and im.size[1] > 300
    assert not [p for p in out.iterdir() if ".part" in p.name]
