"""Each contact says which part of the mallet made it: the felt, or the shaft (a shaft
laid on a hoop), by the part that carried most of its normal force; the impacts file
(``percscore.impacts/1``) gives it as ``part``."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np

from percscore import pipeline
from percscore.cli.main import main
from percscore.physics import SimSettings
from percscore.physics.ik import KinematicLayer
from percscore.physics.impacts import ContactRecorder, episodes_to_impacts
from percscore.physics.model import build_scene, build_spec

from .conftest import felts_on_the_head

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_a_hoop_under_the_shaft_is_the_shafts_contact_and_the_head_the_felts():
    tl = pipeline.compile_file(EXAMPLES / "validation-staccato.pscore")
    scene = build_scene(tl)
    layer = KinematicLayer(scene)
    q = felts_on_the_head(scene, layer)   # both felts 2 mm into the first drum's head
    p = scene.placements[0]
    d = mujoco.MjData(scene.model)
    d.qpos[layer.qadr] = q
    mujoco.mj_kinematics(scene.model, d)
    shaft = scene.hands["R"].mallet_geoms[0]
    # the same scene with one capsule of that drum's hoop moved under the right shaft (a
    # static geom: moved in the spec, so that MuJoCo's collision tree has it there)
    spec = build_spec(tl, scene.placements)
    name = f"drum_{p.drum.id}_hoop00"
    # (6 cm of it across the shaft, 40 % of the way from the felt to the shaft's middle,
    # its axis 15 mm under the shaft's: 0.5 mm into it)
    felt = d.geom_xpos[scene.hands["R"].head_geom]
    at = felt + 0.4 * (d.geom_xpos[shaft] - felt)
    axis = d.geom_xmat[shaft].reshape(3, 3)[:, 2]
    across = np.cross(axis, [0.0, 0.0, 1.0])
    across *= 0.03 / np.linalg.norm(across)
    below = at - [0.0, 0.0, 0.015]
    spec.geom(name).fromto = np.r_[below - across, below + across]
    m = spec.compile()
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name) == mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_GEOM, name)
    m.opt.timestep = SimSettings().fine_timestep_s
    d = mujoco.MjData(m)
    d.qpos[layer.qadr] = q
    d.ctrl[np.concatenate([scene.trunk_act, scene.hands["R"].act, scene.hands["L"].act])] = q
    mujoco.mj_forward(m, d)
    mallet_hand = {g: h for h, hi in scene.hands.items() for g in hi.mallet_geoms}
    recorder = ContactRecorder(m, scene.geom_drum, mallet_hand, {h: hi.head_geom for h, hi in scene.hands.items()})
    for _ in range(20):
        mujoco.mj_step(m, d)
        recorder.step(d, m.opt.timestep)
    impacts = episodes_to_impacts(recorder.finish(), {p.drum.id: p}, m.opt.timestep)
    parts = {(i.hand, i.surface): i.part for i in impacts}
    assert parts == {("R", "hoop"): "shaft", ("R", "membrane"): "felt", ("L", "membrane"): "felt"}
    assert {i.to_json_dict()["part"] for i in impacts} == {"felt", "shaft"}


def test_the_impacts_file_names_the_part_of_every_contact(tmp_path):
    score = tmp_path / "s.pscore"
    score.write_text("drum A 29in F2\ntempo 100\nmf R8 L R L R L R L |\n")
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js), "-q"]) == 0
    doc = json.loads(js.read_text())
    assert len(doc["impacts"]) == 8
    assert all(i["surface"] == "membrane" and i["part"] == "felt" for i in doc["impacts"])
