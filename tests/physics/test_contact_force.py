"""The contact recorder's normal force is MuJoCo's own (mj_contactForce), bit for bit, on
real contacts of a real simulation: it sums the pyramid's edge forces itself (one read of
``efc_force`` per step instead of a call per contact)."""

from __future__ import annotations

import mujoco
import numpy as np

from percscore import pipeline
from percscore.physics import SimSettings, simulation


def test_recorded_forces_are_mj_contact_force():
    tl = pipeline.compile_file("examples/validation-staccato.pscore")
    _, traj = pipeline.plan(tl)
    sim = simulation._Sim(tl, traj, "hybrid", SimSettings(correct_timing=False))
    rec = sim.run()
    m = sim.m
    k = int(np.flatnonzero(rec.open_)[0])   # the first tick with a contact episode open
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, rec.states[k - 1], sim.spec)
    mujoco.mj_forward(m, d)
    # the servos commanded as the simulation did at that tick (a state does not hold ctrl;
    # left at 0, the stiff servos pulled the felt off the head within 2 ms)
    x_sim = np.concatenate([d.geom_xpos[g] for g in sim.heads_idx])
    sim.ctl.apply(d, k - 1, x_sim)
    sim.ctl.grip(k - 1, force=True)
    m.opt.timestep = sim.dt_f
    recorder = sim._recorder()
    f6 = np.zeros(6)
    checked = 0
    for _ in range(300):
        mujoco.mj_step(m, d)
        before = {key: len(ep.forces) for key, ep in recorder.active.items()}
        recorder.step(d, sim.dt_f)
        expected = {}
        for i in range(d.ncon):
            if d.contact.efc_address[i] < 0:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            if f6[0] > 1e-9:
                g1, g2 = (int(g) for g in d.contact.geom[i])
                drum_g, mal_g = (g1, g2) if g1 in recorder.geom_drum else (g2, g1)
                key = (recorder.mallet_hand[mal_g], *recorder.geom_drum[drum_g])
                expected[key] = expected.get(key, 0.0) + float(f6[0])
        for key, f in expected.items():
            ep = recorder.active[key]
            assert len(ep.forces) == before.get(key, 0) + 1
            assert ep.forces[-1] == f   # the same bits
            checked += 1
    assert checked >= 40   # a whole 5 ms contact at 10 kHz
