"""``percscore evaluate --generated N --seed S --json`` end to end: the report's structure,
and its figures recomputed from the impacts files and compiled scores it wrote.

No physics target is asserted here (test_heldout_slice.py asserts them on the CI slice);
only that the instrument measures what it says it measures.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from percscore import dsl
from percscore.cli.main import main
from percscore.evaluation.generate import generate_scores
from percscore.evaluation.heldout import SCHEMA, TARGETS, table
from percscore.types import MODES

SEED = 31   # two scores: one simulated (1 drum, French), one the gesture planner refuses (a failure row)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("heldout")
    import contextlib
    import io

    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        rc = main(["evaluate", "--generated", "2", "--seed", str(SEED), "-o", str(out), "--json"])
    return rc, json.loads(stdout.getvalue()), stderr.getvalue(), out


def test_exit_status_json_and_progress(report):
    rc, doc, err, out = report
    assert rc == 0
    assert doc["schema"] == SCHEMA and doc["seed"] == SEED and doc["n"] == 2 and doc["complete"]
    assert json.loads((out / "heldout.json").read_text()) == doc
    assert "[1/2]" in err and "[2/2]" in err       # progress on stderr, not stdout
    assert "Traceback" not in err


def test_written_scores_are_the_generated_ones(report):
    _, doc, _, out = report
    gen = generate_scores(2, SEED)
    assert [r["score"] for r in doc["scores"]] == [n for n, _ in gen]
    for r, (name, text) in zip(doc["scores"], gen):
        assert (out / r["file"]).read_text(encoding="utf-8") == text


def _recount(impacts_doc: dict, tl) -> dict:
    strokes = {s.index: s for s in tl.strokes}
    ims = impacts_doc["impacts"]
    good = [i for i in ims if i["stroke"] is not None and i["surface"] == "membrane"
            and i["drum"] == strokes[i["stroke"]].drum]
    off = [i for i in ims if i["surface"] == "bowl" or (i["surface"] == "hoop" and not (
        i["stroke"] is not None and strokes[i["stroke"]].location == "rim"))]
    te = np.abs([(i["time_s"] - i["score_time_s"]) * 1000.0 for i in good])
    return {"correct": len(good), "impacts": len(ims), "missing": len(impacts_doc["missing"]),
            "off_membrane": len(off), "te": te}


def test_rows_agree_with_the_impacts_and_the_compiled_scores(report):
    _, doc, _, out = report
    simulated = 0
    for r in doc["scores"]:
        tl = dsl.compile_file(out / r["file"])
        if r["status"] != "ok":
            f = r["failure"]
            assert f["stage"] in ("compile", "plan", "simulate-hybrid", "simulate-id")
            assert re.match(re.escape(r["file"]) + r":\d+:\d+: error: ", f["message"]) or f["message"].startswith("internal")
            assert not r["met_all"]
        assert r["strokes"] == len(tl.strokes) and r["drums"] == len(tl.drums) and r["grip"] == tl.grip
        for c in ("hybrid", "id"):
            if c not in r:
                continue
            simulated += 1
            row = r[c]
            k = _recount(json.loads((out / row["impacts_file"]).read_text()), tl)
            assert row["strokes"] == len(tl.strokes)
            assert (row["correct"], row["impacts"], row["missing"], row["off_membrane"]) == \
                (k["correct"], k["impacts"], k["missing"], k["off_membrane"])
            assert row["precision"] == pytest.approx(k["correct"] / k["impacts"])
            assert row["recall"] == pytest.approx(k["correct"] / len(tl.strokes))
            assert row["timing_abs_ms"]["n"] == k["correct"]
            assert row["timing_abs_ms"]["median"] == pytest.approx(np.median(k["te"]), abs=2e-3)
            assert row["timing_abs_ms"]["p99"] == pytest.approx(np.percentile(k["te"], 99), abs=2e-3)
            # one tip RMS per scored stroke (its gesture unit), each under its scored mode
            modes = {m for m in MODES if any(s.mode == m for s in tl.strokes)}
            assert set(row["tip_rms_mm"]) == modes
            assert sum(row["tip_rms_strokes"].values()) == len(tl.strokes)
            assert all(v > 0 for v in row["tip_rms_mm"].values())
    assert simulated >= 2


def test_targets_follow_the_figures(report):
    _, doc, _, _ = report
    for r in doc["scores"]:
        f = r["figures"]
        ok = r["status"] == "ok"
        assert r["targets"]["precision"] == (ok and f["precision"] == 1.0)
        assert r["targets"]["timing_p99_ms"] == (ok and f["timing_p99_ms"] is not None and f["timing_p99_ms"] <= 3.0)
        assert r["targets"]["tip_rms_max_mm"] == (ok and f["tip_rms_max_mm"] is not None and f["tip_rms_max_mm"] <= 5.0)
        if "hybrid" in r:
            assert f["tip_rms_max_mm"] == max(r["hybrid"]["tip_rms_mm"].values())
        assert r["met_all"] == all(r["targets"].values())
    assert doc["met_all"] == sum(r["met_all"] for r in doc["scores"])
    assert doc["failed"] == sum(r["status"] != "ok" for r in doc["scores"])


def test_distribution_and_worst_score(report):
    _, doc, _, _ = report
    names = {r["score"] for r in doc["scores"]}
    dist = doc["distribution"]
    assert set(TARGETS) <= set(dist)
    for k, d in dist.items():
        vals = [r["figures"][k] for r in doc["scores"] if r["figures"][k] is not None]
        assert d["n"] == len(vals)
        if vals:
            # the report rounds figures to 6 decimals (the median of two: up to 5e-7 off)
            assert d["median"] == pytest.approx(float(np.median(vals)), abs=1e-6)
            assert d["worst"] == (min(vals) if k in ("precision", "recall") else max(vals))
            assert d["worst_score"] in names
        if k in TARGETS:
            assert d["met"] == (d["scores_met"] == len(doc["scores"]))
    ws = doc["worst_score"]
    assert ws["score"] in names
    worst = next(r for r in doc["scores"] if r["score"] == ws["score"])
    pool = [r for r in doc["scores"] if r["status"] != "ok"] or doc["scores"]   # failures first
    assert worst in pool and worst["targets_met"] == min(r["targets_met"] for r in pool)
    assert ws["targets_not_met"] == sorted(k for k, v in worst["targets"].items() if not v)
    text = table(doc)
    assert f"worst score: {ws['score']}" in text
    for k in TARGETS:
        assert TARGETS[k][0] in text


def test_usage_errors_exit_2(capsys, tmp_path):
    assert main(["evaluate", "--generated", "0", "-o", str(tmp_path)]) == 2
    assert main(["evaluate", "examples/validation-legato.pscore", "--generated", "2"]) == 2
    assert main(["evaluate"]) == 2
    assert main(["evaluate", "examples/validation-legato.pscore"]) == 2   # no -o
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("percscore evaluate:") == 4


def test_same_seed_gives_the_same_report(report, tmp_path):
    # the first score again, alone: the scores of a seed do not depend on N, and the
    # simulation is deterministic, so its row and impacts files are the same bytes
    _, doc, _, out = report
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main(["evaluate", "--generated", "1", "--seed", str(SEED), "-o", str(tmp_path), "-q"]) == 0
    again = json.loads((tmp_path / "heldout.json").read_text())
    assert again["scores"][0] == doc["scores"][0]
    first = doc["scores"][0]
    for c in ("hybrid", "id"):
        if c in first:
            f = first[c]["impacts_file"]
            assert (tmp_path / f).read_bytes() == (out / f).read_bytes()
    assert (tmp_path / first["file"]).read_bytes() == (out / first["file"]).read_bytes()


def test_each_simulated_row_counts_its_passes_and_the_distribution_those_within_one_correction(report):
    from percscore.physics import control_constants as K

    _, doc, _, _ = report
    simulated = [r for r in doc["scores"] if "hybrid" in r]
    assert simulated
    for r in simulated:
        for c in ("hybrid", "id"):
            assert isinstance(r[c]["passes"], int) and 1 <= r[c]["passes"] <= K.MAX_PASSES + 1
        assert r["figures"]["passes"] == r["hybrid"]["passes"]
        assert "passes" not in r["targets"]   # a figure: what meeting every target means is unchanged
    d = doc["distribution"]["passes"]
    assert d["scores_met"] == sum(r["hybrid"]["passes"] <= 2 for r in simulated) and d["scores"] == len(simulated)
    assert "passes of the default simulate (hybrid)" in table(doc)
