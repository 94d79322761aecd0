"""Shared simulations for the physics tests (module/session scoped: each runs once)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from percscore import pipeline
from percscore.physics import simulate
from percscore.physics.control import make_controller, prepare_targets
from percscore.physics.model import build_scene
from percscore.physics.preroll import with_preroll
from percscore.physics.simulation import SimSettings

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


def kinematic_layer(name: str, settings=None):
    """(timeline, trajectory, targets, hybrid controller with its kinematic layer computed)
    of the score ``name`` under tests/physics/data/."""
    tl = pipeline.compile_file(DATA / name)
    _, traj = pipeline.plan(tl)
    scene = build_scene(tl)
    run, _ = with_preroll(traj)
    tg = prepare_targets(scene, tl, run, "hybrid", settings or SimSettings())
    ctl = make_controller("hybrid", scene, tg)
    ctl.initial_posture()
    return tl, traj, tg, ctl


def felts_on_the_head(scene, layer):
    """The pose (17,) that puts both felts' lowest points 2 mm into the first drum's head,
    either side of its centre towards the player (``layer``: the scene's KinematicLayer)."""
    p = scene.placements[0]
    c = np.array(p.center)
    toward = -c[:2] / np.hypot(*c[:2])
    side = np.array([-toward[1], toward[0]])
    targets = np.array([[*(c[:2] + 0.35 * p.radius_m * (toward + s * side)), c[2] - 0.002] for s in (-1.0, 1.0)])
    pose = layer.settle(layer.seed(), targets)
    assert pose.err_m.max() < 1e-4
    return pose.q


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
