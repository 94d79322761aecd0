"""How much joint acceleration the kinematic layer asks of each arm joint, against what its
servo can give, and where in the stroke it asks for it.

For each score (``.pscore`` files, or the scores of a ``percscore evaluate --generated``
report): the hybrid controller's commanded joint path q_t (the kinematic layer after the
reversal hand-off, as the first pass plays it) is differentiated twice at the task rate;
each arm joint's |q̈_t| is divided by its acceleration capacity a_j = τ_max / I_j (the
actuator's force range over the inertia its servo gains were set from, I = k_s / ω²:
``model._set_servo_gains``).  Printed per score: the 99.9th percentile of the largest
ratio over the arm joints, the share of the ticks above 1.5× capacity that lie within
±12 ms of one of that hand's impacts, the joint that most often sets the largest ratio,
and the tracked layer's own tip error (the IK before the hand-off, against the target).
With a report, the score's hybrid tip RMS (worst mode) is printed beside it.

    python tools/capacity_demand.py out/heldout.json
    python tools/capacity_demand.py examples/validation-legato.pscore

This reads the simulation's internals (``simulation._Sim``): a research tool, not an API.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from percscore import pipeline  # noqa: E402
from percscore.physics import model_constants as C  # noqa: E402
from percscore.physics import model, simulation as S  # noqa: E402

NEAR_IMPACT_S = 0.012
OVER = 1.5


def capacities(sim) -> np.ndarray:
    """(14,) rad/s²: τ_max / I of the arm joints in the controller's order (R then L)."""
    m, ctl = sim.m, sim.ctl
    act = ctl.act[3:]
    tau = m.actuator_forcerange[act, 1]
    groups = [g for _ in range(2) for g in (model._joint_group(j) for j in C.ARM_JOINTS)]
    w2 = np.array([(2 * math.pi * C.SERVO_FREQ_HZ[g]) ** 2 for g in groups])
    return tau / (m.actuator_gainprm[act, 0] / w2)


def demand(path: Path) -> dict:
    tl = pipeline.compile_file(path)
    _, traj = pipeline.plan(tl)
    sim = S._Sim(tl, traj, "hybrid", S.SimSettings())
    ctl, dt = sim.ctl, sim.ctl.targets.dt
    qdd = np.gradient(np.gradient(ctl.q_t, dt, axis=0), dt, axis=0)[:, 3:]
    ratio = np.abs(qdd) / capacities(sim)
    t = np.arange(len(qdd)) * dt - sim.pre_s
    near, over_n, worst_joint = 0, 0, np.zeros(7)
    for h in range(2):
        r = ratio[:, 7 * h:7 * h + 7]
        imp = np.sort(traj.impact_t[traj.impact_hand == h])
        over = r.max(axis=1) > OVER
        over_n += int(over.sum())
        np.add.at(worst_joint, r.argmax(axis=1)[over], 1)
        if len(imp):
            j = np.searchsorted(imp, t)   # the hand's impacts either side of each tick
            d = np.minimum(np.abs(t - imp[np.maximum(j - 1, 0)]), np.abs(t - imp[np.minimum(j, len(imp) - 1)]))
            near += int((over & (d <= NEAR_IMPACT_S)).sum())
    tip = ctl.layer.kinematics(ctl.track.q)["tip"]
    err = np.linalg.norm(tip - ctl.targets.x, axis=2) * 1e3
    return {"demand_p999": float(np.percentile(ratio.max(axis=1), 99.9)),
            "over_near_impacts": near / over_n if over_n else None,
            "worst_joint": C.ARM_JOINTS[int(worst_joint.argmax())] if over_n else None,
            "tracked_err_max_mm": float(err.max()), "tracked_err_gt5mm": float(np.mean(err > 5.0))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+", type=Path, help=".pscore files or a heldout.json report")
    ap.add_argument("--json", type=Path, help="also write the rows to this file")
    a = ap.parse_args(argv)
    jobs: list[tuple[str, Path, float | None]] = []
    for p in a.inputs:
        if p.suffix == ".json":
            doc = json.loads(p.read_text())
            for r in doc["scores"]:
                jobs.append((r["score"], p.parent / r["file"], (r.get("figures") or {}).get("tip_rms_max_mm")))
        else:
            jobs.append((p.stem, p, None))
    rows = []
    print(f"{'score':44s} {'q̈/cap p99.9':>12s} {'near impacts':>12s} {'joint':>8s} {'IK err max':>10s} {'tip RMS':>8s}")
    for name, path, tip in jobs:
        try:
            r = demand(path)
        except Exception as e:  # noqa: BLE001 - a score that does not plan is reported, not fatal
            print(f"{name:44s} failed: {e}")
            continue
        r.update(score=name, tip_rms_max_mm=tip)
        rows.append(r)
        near = "-" if r["over_near_impacts"] is None else f"{100 * r['over_near_impacts']:.0f} %"
        print(f"{name:44s} {r['demand_p999']:12.2f} {near:>12s} {r['worst_joint'] or '-':>8s} "
              f"{r['tracked_err_max_mm']:8.1f}mm {'' if tip is None else f'{tip:6.1f}mm':>8s}", flush=True)
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
