"""A seated French player (`grip french` with `performer seat`), as a user runs it: `check`
and `compile` accept it alike, and `percscore simulate` puts every stroke on the membrane
of the drum it is written for, on a low stool and on a tall one
(docs/decisions/0190-seated-french-player.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from percscore import pipeline
from percscore.evaluation import metrics
from percscore.physics import simulate
from tests.targets import PRECISION, RECALL, TIMING_MEDIAN_MS, TIMING_P99_MS

ROOT = Path(__file__).resolve().parents[2]
EXE = [sys.executable, "-m", "percscore"]

# Every playing mode, both hands, two drums, a drum change and center strokes: the
# strokes whose shaft passes the hoop nearest the head.
SCORE = """title "Seated French"
grip french
{performer}
tempo 100
meter 4/4
drum A 29in F2
drum D 26in Bb2
drum A
.R4 .L ~R ~L | >R -L ^R z | drum D R4 L Rc Lc |
"""
# A drum throne's usual height and a tall timpani stool's (the stools timpanists sit on:
# 0.55-0.72 m; the compiler accepts 0.40-0.85 m).
SEATS = (0.55, 0.72)


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ}
    env.pop("PERCSCORE_DEBUG", None)
    return subprocess.run([*EXE, *args], cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


def _write(folder: Path, seat: float | None) -> Path:
    name = "standing-french.pscore" if seat is None else f"seated-french-{seat:.2f}.pscore"
    path = folder / name
    path.write_text(SCORE.format(performer="" if seat is None else f"performer seat {seat}"))
    return path


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("seated-french")


@pytest.mark.parametrize("seat", SEATS)
def test_check_and_compile_accept_a_seated_french_score(folder, seat):
    path = _write(folder, seat)
    r = run("check", "--strict", path.name, cwd=folder)
    assert r.returncode == 0, r.stderr
    assert f"{path.name}: ok" in r.stdout and r.stderr == ""
    r = run("compile", path.name, "-o", "out.json", cwd=folder)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    doc = json.loads((folder / "out.json").read_text())
    assert doc["grip"] == "french" and doc["performer"]["seat_m"] == seat
    assert {s["grip"] for s in doc["strokes"]} == {"french"}


def test_check_and_compile_give_a_seated_french_score_the_same_error(folder):
    # a bar one beat short: both commands refuse it with the same diagnostic, and neither
    # says anything about the seat
    path = folder / "short-bar.pscore"
    path.write_text(SCORE.format(performer="performer seat 0.6").replace("^R z |", "^R |"))
    c, k = run("check", path.name, cwd=folder), run("compile", path.name, "-o", "bad.json", cwd=folder)
    assert c.returncode == k.returncode == 1
    assert "Traceback" not in c.stderr + k.stderr
    first = c.stderr.splitlines()[0]
    assert first.startswith(f"{path.name}:9:") and "error: bar 2 has 3 beats" in first, first
    assert k.stderr.splitlines()[0] == first
    assert "seat" not in c.stderr and "seat" not in k.stderr
    assert not (folder / "bad.json").exists()


@pytest.mark.parametrize("seat", SEATS)
def test_every_seated_french_stroke_lands_on_its_drums_membrane(folder, seat):
    path = _write(folder, seat)
    out = f"impacts-{seat:.2f}.json"
    r = run("simulate", "-q", path.name, "--impacts", out, cwd=folder)
    assert r.returncode == 0, r.stderr
    assert run("compile", path.name, "-o", "strokes.json", cwd=folder).returncode == 0
    written = {s["index"]: s["drum"] for s in json.loads((folder / "strokes.json").read_text())["strokes"]}
    doc = json.loads((folder / out).read_text())
    impacts = doc["impacts"]
    assert doc["missing"] == []
    # no hoop, no bowl, no stray: each impact is a stroke on its written drum's membrane
    assert [(i["surface"], i["drum"]) for i in impacts] == [("membrane", written[i["stroke"]]) for i in impacts]
    strokes = sorted(i["stroke"] for i in impacts)
    assert strokes == sorted(written)          # precision = recall = 1: one impact per stroke
    assert len(impacts) / len(written) == PRECISION == RECALL
    err = np.abs([(i["time_s"] - i["score_time_s"]) * 1000.0 for i in impacts])
    assert np.median(err) <= TIMING_MEDIAN_MS and np.percentile(err, 99) <= TIMING_P99_MS, err


def test_seated_french_tip_error_is_comparable_to_standing(folder):
    """Seated, the tip follows its target about as well as standing: the mean over the
    strokes of each gesture unit's tip RMS within 1.5 times the standing player's (the
    factor by which decision 0190 calls a seated player's figures comparable)."""
    def mean_rms(seat):
        tl = pipeline.compile_file(_write(folder, seat))
        plan, traj = pipeline.plan(tl)
        perf = simulate(tl, traj)
        return float(np.mean([v for _, _, v in metrics.stroke_rms_mm(perf, plan)]))

    standing = mean_rms(None)
    for seat in SEATS:
        assert mean_rms(seat) <= 1.5 * standing, (seat, standing)
