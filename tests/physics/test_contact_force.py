"""The contact recorder's normal force is MuJoCo's own (mj_contactForce), bit for bit, on
real contacts of the real scene: it sums the pyramid's edge forces itself (one read of
``efc_force`` per step instead of a call per contact)."""

from __future__ import annotations

import mujoco
import numpy as np

from percscore import pipeline
from percscore.physics import SimSettings
from percscore.physics.ik import KinematicLayer
from percscore.physics.impacts import ContactRecorder
from percscore.physics.model import build_scene

from .conftest import felts_on_the_head


def test_recorded_forces_are_mj_contact_force():
    tl = pipeline.compile_file("examples/validation-staccato.pscore")
    scene = build_scene(tl)
    m = scene.model
    layer = KinematicLayer(scene)
    q = felts_on_the_head(scene, layer)   # both felts 2 mm into the first drum's head
    d = mujoco.MjData(m)
    d.qpos[layer.qadr] = q
    d.ctrl[np.concatenate([scene.trunk_act, scene.hands["R"].act, scene.hands["L"].act])] = q
    m.opt.timestep = SimSettings().fine_timestep_s   # the simulation's contact step
    mujoco.mj_forward(m, d)
    mallet_hand = {g: h for h, hi in scene.hands.items() for g in hi.mallet_geoms}
    recorder = ContactRecorder(m, scene.geom_drum, mallet_hand, {h: hi.head_geom for h, hi in scene.hands.items()})
    f6 = np.zeros(6)
    checked = {"R": 0, "L": 0}
    for _ in range(300):
        mujoco.mj_step(m, d)
        before = {key: len(ep.forces) for key, ep in recorder.active.items()}
        recorder.step(d, m.opt.timestep)
        expected = {}
        for i in range(d.ncon):
            if d.contact.efc_address[i] < 0:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            if f6[0] > 1e-9:
                g1, g2 = (int(g) for g in d.contact.geom[i])
                if g1 in scene.geom_drum and g2 in mallet_hand:
                    drum_g, mal_g = g1, g2
                elif g2 in scene.geom_drum and g1 in mallet_hand:
                    drum_g, mal_g = g2, g1
                else:
                    continue
                key = (mallet_hand[mal_g], *scene.geom_drum[drum_g])
                expected[key] = expected.get(key, 0.0) + float(f6[0])
        for key, f in expected.items():
            ep = recorder.active[key]
            assert len(ep.forces) == before.get(key, 0) + 1
            assert ep.forces[-1] == f   # the same bits
            checked[key[0]] += 1
    assert min(checked.values()) >= 40   # each felt: at least a whole 5 ms contact at 10 kHz
