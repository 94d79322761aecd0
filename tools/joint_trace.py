"""Which arm joints carry one stroke's tip error, tick by tick around its impact.

    python tools/joint_trace.py SCORE.pscore STROKE [--control hybrid|id]
        [--before 0.04] [--after 0.08] [--json FILE]

The score is compiled, planned and simulated once (the first pass, no timing
correction). For each task tick from ``--before`` seconds before to ``--after`` seconds
after the stroke's scheduled impact, the tool prints:

* each arm joint's lag behind its command, q − q_t (degrees);
* the felt displacement that lag makes, |J_j (q − q_j,t)| (mm). J_j is the felt centre's
  Jacobian column of joint j from ``mujoco.mj_jac`` at the simulated pose. The JSON also
  holds their vector sum and the exact displacement: the felt at the simulated pose
  minus the felt with that arm's joints put on their command;
* each servo's demanded force, k_s (q_t − q) + k_d (q̇_t − q̇) + τ_ff, before MuJoCo
  clips it. The Cartesian feedback is left out. It is printed as a fraction of the
  joint's limit; above 1, the servo gives only its limit.

A joint that lags degrees behind while its servo sits at its limit is one the command
asks more of than it can give (docs/decisions/0232, 0237). The tool reads the
simulation's internals (``simulation._Sim``, the controller's q_t and ctrl offsets): it
is a research tool, not an API.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from percscore import pipeline  # noqa: E402
from percscore.errors import PercscoreError  # noqa: E402
from percscore.physics import model_constants as C  # noqa: E402
from percscore.physics import simulation as S  # noqa: E402


def trace(path: Path, stroke: int, *, control: str = "hybrid", before_s: float = 0.04,
          after_s: float = 0.08) -> dict:
    """The rows described in the module docstring, and the joints' force limits."""
    tl = pipeline.compile_file(path)
    plan, traj = pipeline.plan(tl)
    unit = next((u for u in plan.units if u.stroke == stroke), None)
    if unit is None:
        raise PercscoreError(f"{path}: error: no stroke {stroke} (the score has {len(tl.strokes)})")
    sim = S._Sim(tl, traj, control, S.SimSettings(correct_timing=False))
    rec = sim.run()
    m, ctl = sim.m, sim.ctl
    rate = float(traj.rate_hz)
    arm = slice(3, 10) if unit.hand == "R" else slice(10, 17)
    qadr, dadr = ctl.layer.qadr, ctl.layer.dadr
    head = sim.heads_idx[0 if unit.hand == "R" else 1]
    k_imp = int(round(unit.t_impact * rate)) + sim.n_pre
    k0, k1 = max(1, k_imp - int(round(before_s * rate))), min(sim.K - 2, k_imp + int(round(after_s * rate)))
    qd_t = np.gradient(ctl.q_t, 1.0 / rate, axis=0)
    d = mujoco.MjData(m)
    jac = np.zeros((3, m.nv))
    rows = []
    for kk in range(k0, k1 + 1):
        st = rec.states[kk]
        q, v = st[1:1 + m.nq], st[1 + m.nq:1 + m.nq + m.nv]
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jac(m, d, jac, None, d.geom_xpos[head], int(m.geom_bodyid[head]))
        felt = d.geom_xpos[head].copy()
        lag = q[qadr[arm]] - ctl.q_t[kk, arm]
        moves = jac[:, dadr[arm]] * lag                                   # (3, 7) m
        # the same pose with this arm's joints on their command: the exact displacement
        d.qpos[qadr[arm]] = ctl.q_t[kk, arm]
        mujoco.mj_kinematics(m, d)
        exact = felt - d.geom_xpos[head]
        tau_ff = ctl.offset[kk] * ctl.kp - ctl.kd * qd_t[kk] if hasattr(ctl, "offset") else np.zeros(17)
        force = (ctl.kp * (ctl.q_t[kk] - q[qadr]) + ctl.kd * (qd_t[kk] - v[dadr]) + tau_ff)[arm]
        rows.append({"t_ms": (kk - k_imp) * 1000.0 / rate,
                     "lag_deg": np.degrees(lag).tolist(),
                     "felt_mm": (np.linalg.norm(moves, axis=0) * 1000.0).tolist(),
                     "felt_sum_mm": (moves.sum(axis=1) * 1000.0).tolist(),
                     "felt_exact_mm": (exact * 1000.0).tolist(),
                     "force_nm": force.tolist()})
    limits = m.actuator_forcerange[ctl.act[arm], 1]
    return {"score": str(path), "stroke": stroke, "hand": unit.hand, "control": control,
            "joints": list(C.ARM_JOINTS), "force_limit_nm": limits.tolist(), "rows": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("score", type=Path)
    ap.add_argument("stroke", type=int, help="the stroke's index (as in the impacts file)")
    ap.add_argument("--control", choices=S.CONTROLS, default="hybrid")
    ap.add_argument("--before", type=float, default=0.04, help="seconds before the impact (default 0.04)")
    ap.add_argument("--after", type=float, default=0.08, help="seconds after the impact (default 0.08)")
    ap.add_argument("--json", type=Path, help="also write the rows to this file")
    a = ap.parse_args(argv)
    try:
        doc = trace(a.score, a.stroke, control=a.control, before_s=a.before, after_s=a.after)
    except PercscoreError as e:
        print(e, file=sys.stderr)
        return 1
    names = [j[:7] for j in doc["joints"]]
    print(f"stroke {doc['stroke']} (hand {doc['hand']}, {doc['control']}); lag deg | felt mm | force / limit")
    print(f"{'ms':>6s} " + " ".join(f"{n:>7s}" for n in names) + " | " + " ".join(f"{n:>7s}" for n in names)
          + " | " + " ".join(f"{n:>7s}" for n in names))
    lim = doc["force_limit_nm"]
    for r in doc["rows"]:
        print(f"{r['t_ms']:6.0f} " + " ".join(f"{x:7.1f}" for x in r["lag_deg"]) + " | "
              + " ".join(f"{x:7.1f}" for x in r["felt_mm"]) + " | "
              + " ".join(f"{f / l:7.2f}" for f, l in zip(r["force_nm"], lim)))
    if a.json:
        a.json.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
