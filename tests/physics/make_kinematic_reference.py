"""Write tests/physics/data/kinematic_reference.npz: the kinematic layer's and the
controllers' numbers as computed by the implementation at hand.

    PYTHONPATH=. .venv/bin/python tests/physics/make_kinematic_reference.py

test_kinematic_reference.py checks the current code against the saved file (1e-10): the
kinematic layer's q_t and J#_t, the trunk plan, the ctrl offsets (q̇_t and τ_ff) and the
ctrl commands of apply(), so a restructuring for speed is shown to compute the same
numbers.  Regenerate it only when the controller is meant to change (say so in the
commit); a failure of that test otherwise means the numbers moved.
It was last regenerated when the IK's hoop-clearance step began to raise the shaft inside
the tip tasks' null space (docs/decisions/0086-hoop-clearance-in-the-null-space.md):
short.pscore's q_t moved up to 0.047 rad where a shaft passes near a hoop, and every array
computed from it with it; the planned targets did not change.  Then again when the step
began to raise a shaft that runs over a neighbouring drum's hoop too, not only the hoop of
the drum under the felt (docs/decisions/0170-clearance-between-drums.md): q_t moved up to
0.0032 rad.  And when the Cartesian feedback gain became 2 zeta^2 - 1 = 0.62
(docs/decisions/0180-stroke-model-and-control-constants.md): the ctrl commands moved, the
kinematic layer did not.  And when each hand's strike spot moved onto its location's
radius (docs/decisions/0216-strike-spots-keep-their-radius.md): the targets moved up to
5 mm, the initial pose up to 0.008 rad and q_t up to 0.052 rad.  And when the step began
to raise a shaft that runs beside a hoop without crossing its ring
(docs/decisions/0236-a-shaft-beside-a-hoop.md): q_t moved up to 0.012 rad.  And when a
joint held at its limit was held by the posture step too
(docs/decisions/0238-a-held-joint-is-held-by-the-posture-step.md): q_t moved up to
0.040 rad, the trunk plan's poses up to 0.12 rad.  And when the tracked arm began to hold
its joints 15 deg off their limits (docs/decisions/0246-joints-kept-off-their-limits.md):
q_t moved up to 0.31 rad where a wrist had sat at its limit.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from percscore import pipeline
from percscore.physics.control import make_controller, prepare_targets
from percscore.physics.model import build_scene
from percscore.physics.preroll import with_preroll
from percscore.physics.simulation import SimSettings

DATA = Path(__file__).parent / "data"
OUT = DATA / "kinematic_reference.npz"
CASES = (("short.pscore", "hybrid"), ("short.pscore", "id"), ("short-german.pscore", "hybrid"))
TICK_STEP = 10         # every 10th tick is stored (keeps the file small)
APPLY_TICKS = 24       # ticks where apply() is evaluated with a perturbed simulated tip


def ticks(T: int) -> np.ndarray:
    return np.unique(np.r_[np.arange(0, T, TICK_STEP), T - 1])


def apply_ticks(T: int) -> np.ndarray:
    return np.linspace(0, T - 1, APPLY_TICKS).round().astype(int)


def x_sim_for(ctl, k: int) -> np.ndarray:
    """A deterministic simulated felt-centre pair (6,) m near the target of tick k."""
    rng = np.random.default_rng(k)
    x = ctl.targets.x_now[k].copy()
    x[:, 2] += 0.0125   # roughly the felt centre
    return x.ravel() + rng.normal(0.0, 0.004, 6)


def compute(score: str, control: str) -> dict[str, np.ndarray]:
    tl = pipeline.compile_file(DATA / score)
    _, traj = pipeline.plan(tl)
    scene = build_scene(tl)
    run, _ = with_preroll(traj)
    tg = prepare_targets(scene, tl, run, control, SimSettings())
    ctl = make_controller(control, scene, tg)
    q0 = ctl.initial_posture()
    T = len(tg.x)
    ks = ticks(T)
    out = dict(T=np.array(T), ticks=ks, q0=q0, q_t=ctl.q_t[ks], pinv_arms=ctl.pinv_arms[ks],
               trunk_ref=ctl.trunk_ref[ks], trunk_vel=ctl.trunk_vel[ks],
               plan_poses=ctl.trunk_plan[2], plan_ticks=ctl.trunk_plan[3])
    if control == "hybrid":
        out["offset"] = ctl.offset[ks]
    else:
        out["u"] = ctl.u[ks]
    d = mujoco.MjData(scene.model)
    ak = apply_ticks(T)
    ctrl = np.empty((len(ak), len(ctl.act)))
    for i, k in enumerate(ak):
        ctl.apply(d, int(k), x_sim_for(ctl, int(k)))
        ctrl[i] = d.ctrl[ctl.act]
    out["apply_ticks"], out["ctrl"] = ak, ctrl
    return out


def main() -> None:
    arrays = {}
    for score, control in CASES:
        tag = f"{Path(score).stem}-{control}"
        for key, val in compute(score, control).items():
            arrays[f"{tag}/{key}"] = val
    np.savez_compressed(OUT, **arrays)
    print(OUT, OUT.stat().st_size, "bytes")


if __name__ == "__main__":
    main()
