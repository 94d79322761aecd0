"""Shared simulations for the physics tests (module/session scoped: each runs once)."""

from __future__ import annotations

from pathlib import Path

import pytest

from percscore import pipeline
from percscore.physics import simulate

DATA = Path(__file__).parent / "data"


def simulate_generated(tmp_path: Path, seed: int, index: int) -> tuple[int, dict]:
    """``percscore simulate --impacts`` of generated score ``index`` of ``seed``, as a user
    runs it: (exit status, the impacts JSON, {} where none was written)."""
    import json

    from percscore.cli.main import main
    from percscore.evaluation.generate import generate_scores

    name, text = generate_scores(index + 1, seed)[index]
    score = tmp_path / f"{name}.pscore"
    score.write_text(text)
    js = tmp_path / "i.json"
    rc = main(["simulate", str(score), "--impacts", str(js)])
    return rc, json.loads(js.read_text()) if js.exists() else {}


def _run(name: str, control: str = "hybrid"):
    tl = pipeline.compile_file(DATA / name)
    plan, traj = pipeline.plan(tl)
    return tl, plan, traj, simulate(tl, traj, control=control)


@pytest.fixture(scope="session")
def french():
    """(timeline, plan, trajectory, performance) of the short French score, hybrid."""
    return _run("short.pscore")


@pytest.fixture(scope="session")
def french_id():
    return _run("short.pscore", "id")


@pytest.fixture(scope="session")
def german():
    return _run("short-german.pscore")


@pytest.fixture(scope="session")
def four_drums():
    """The sound stage's four-drum score (outer drums at the ends of a 170-degree arc,
    center and rim strokes, a stroke at every dynamic), hybrid."""
    path = Path(__file__).parent.parent / "sound" / "scores" / "chain.pscore"
    tl = pipeline.compile_file(path)
    plan, traj = pipeline.plan(tl)
    return tl, plan, traj, simulate(tl, traj)
