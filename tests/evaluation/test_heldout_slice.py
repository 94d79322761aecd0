"""The CI slice of the held-out generator: ``percscore evaluate --generated 6 --seed 5150``
(seed 5150 is this slice's alone: nothing is tuned on it), and on every one of its scores
each physics target, read from the report it writes (heldout.json, the hybrid and ID-only
rows): precision = recall = 1, no off-membrane impact, |timing error| median <= 1 ms and
p99 <= 3 ms, hybrid tip RMS <= 5 mm in every mode played and below the ID-only baseline's
in every mode.

One test case per score and target.  A target a score does not meet today is in
``NOT_MET_TODAY`` with its measured figure and runs as a strict xfail: CI passes, the
figure shows in the test report, and a change that makes the score meet the target turns
the case into a failure until its line is removed from the table.  Never loosen a bound
here to pass; fix the performance or keep the line.  After a physics change that moves the
slice, ``python tools/heldout_not_met.py heldout.json`` prints the table from a fresh
report (read its diff: a line gone is a target met, a line come a target lost).
"""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from percscore.cli.main import main
from tests import targets

pytestmark = pytest.mark.slow   # about 20 s of simulation (decision 0165)

SEED = 5150
N = 6

# score index -> {target: what is measured today}; remove a line when its case passes.
NOT_MET_TODAY: dict[int, dict[str, str]] = {
    1: {"tip_rms": "tip RMS accent 6.37 mm on s5150-001"},
    3: {"precision": "precision 0.946 on s5150-003 (2 stray in 37 impacts)",
        "tip_rms": "tip RMS staccato 18.72, legato 12.40, vertical-accent 12.30 mm on s5150-003"},
    4: {"tip_rms": "tip RMS piston 6.90 mm on s5150-004"},
    5: {"tip_rms": "tip RMS piston 5.79 mm on s5150-005"},
}
TARGET_NAMES = ("precision", "recall", "off_membrane", "timing_median", "timing_p99", "tip_rms",
                "hybrid_below_id")


def scores(target: str) -> list:
    """The slice's score indices for ``target``, each xfail (strict) where the table says
    the score does not meet it today."""
    assert target in TARGET_NAMES
    out = []
    for k in range(N):
        reason = NOT_MET_TODAY.get(k, {}).get(target)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        out.append(pytest.param(k, marks=marks, id=f"s{SEED}-{k:03d}"))
    return out


def _evaluate(out) -> None:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
        rc = main(["evaluate", "--generated", str(N), "--seed", str(SEED), "-o", str(out), "-q"])
    assert rc == 0, err.getvalue()


@pytest.fixture(scope="session")
def heldout(tmp_path_factory, request) -> dict:
    """The slice's report, evaluated once per test run: under xdist the first worker to get
    here evaluates into the run's shared temporary folder while the others wait for it."""
    if not hasattr(request.config, "workerinput"):   # not an xdist worker
        out = tmp_path_factory.mktemp(f"heldout-{SEED}")
        _evaluate(out)
    else:
        import fcntl

        root = tmp_path_factory.getbasetemp().parent   # one per run, shared by its workers
        out = root / f"heldout-{SEED}"
        with open(root / f"heldout-{SEED}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            done = out / "heldout.json"
            if not done.exists() or not json.loads(done.read_text())["complete"]:
                _evaluate(out)
    return json.loads((out / "heldout.json").read_text(encoding="utf-8"))


def _row(heldout: dict, k: int, control: str = "hybrid") -> dict:
    r = heldout["scores"][k]
    assert r["status"] == "ok", f"{r['score']} failed: {r['failure']}"
    return r[control]


def test_the_slice_is_six_scores_simulated_by_both_controllers(heldout):
    assert heldout["seed"] == SEED and heldout["n"] == N and heldout["complete"]
    assert len(heldout["scores"]) == N
    for k, r in enumerate(heldout["scores"]):
        assert r["score"].startswith(f"s{SEED}-{k:03d}-")
        assert r["status"] == "ok" and "hybrid" in r and "id" in r, r["failure"]


def test_the_table_names_known_targets_and_scores():
    assert set(NOT_MET_TODAY) <= set(range(N))
    assert all(set(t) <= set(TARGET_NAMES) and all(t.values()) for t in NOT_MET_TODAY.values())


@pytest.mark.parametrize("k", scores("precision"))
def test_precision_is_1(heldout, k):
    h = _row(heldout, k)
    assert h["precision"] == targets.PRECISION, f"{h['correct']} of {h['impacts']} impacts on the written drum's membrane"


@pytest.mark.parametrize("k", scores("recall"))
def test_recall_is_1(heldout, k):
    h = _row(heldout, k)
    assert h["recall"] == targets.RECALL, f"{h['correct']} of {h['strokes']} strokes struck right, missing {h['missing']}"


@pytest.mark.parametrize("k", scores("off_membrane"))
def test_no_off_membrane_impact(heldout, k):
    h = _row(heldout, k)
    assert h["off_membrane"] == 0, f"{h['hoop'] - h['hoop_on_rim_strokes']} hoop, {h['bowl']} bowl"


@pytest.mark.parametrize("k", scores("timing_median"))
def test_timing_median_within_1_ms(heldout, k):
    t = _row(heldout, k)["timing_abs_ms"]
    assert t["median"] is not None and t["median"] <= targets.TIMING_MEDIAN_MS


@pytest.mark.parametrize("k", scores("timing_p99"))
def test_timing_p99_within_3_ms(heldout, k):
    t = _row(heldout, k)["timing_abs_ms"]
    assert t["p99"] is not None and t["p99"] <= targets.TIMING_P99_MS


@pytest.mark.parametrize("k", scores("tip_rms"))
def test_hybrid_tip_rms_within_5_mm_in_every_mode(heldout, k):
    rms = _row(heldout, k)["tip_rms_mm"]
    assert rms
    over = {m: round(v, 2) for m, v in rms.items() if not v <= targets.TIP_RMS_MM}
    assert not over, f"tip RMS over {targets.TIP_RMS_MM} mm: {over}"


@pytest.mark.parametrize("k", scores("hybrid_below_id"))
def test_hybrid_tip_rms_below_id_only_in_every_mode(heldout, k):
    h, i = _row(heldout, k)["tip_rms_mm"], _row(heldout, k, "id")["tip_rms_mm"]
    assert h and set(h) <= set(i)
    not_below = {m: (round(h[m], 2), round(i[m], 2)) for m in h if not h[m] < i[m]}
    assert not not_below, f"mode: (hybrid, ID-only) mm: {not_below}"
