"""Physics benchmark: simulated seconds per wall second, and the ratio to bare mj_step.

    .venv/bin/python benchmarks/physics_bench.py [SCORE.pscore ...] [--quick]

For each score (default: a two-drum and a French one-drum example) and each controller:

* ``rt`` — simulated seconds per wall second of ``percscore.physics.simulate`` (scene
  build, IK, control, adaptive stepping, contact recording, frame recording: everything);
* ``bare_rt`` — the same model stepped by ``mj_step(m, d, n)`` alone for the same simulated
  time at the coarse timestep, with the arms held by their servos (no Python per step);
* ``x_bare`` = wall(simulate) / wall(bare): what our control and bookkeeping cost on top.
* ``fine_share`` — the fraction of task ticks run at the fine (contact) timestep;
* ``passes`` — how many simulations the timing correction ran (1-3; ``rt`` covers all),
  and ``rt_1`` — simulated seconds per wall second of one pass (``correct_timing=False``).

Not a test: numbers depend on the machine and its load; compare ratios, not seconds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from percscore import pipeline  # noqa: E402
from percscore.physics import model_constants as C  # noqa: E402
from percscore.physics.simulation import SimSettings, run_simulation  # noqa: E402
from percscore.physics.model import build_scene  # noqa: E402

DEFAULT = ["examples/two-drums.pscore", "examples/validation-legato.pscore"]


def bare(timeline, seconds: float) -> float:
    scene = build_scene(timeline)
    m = scene.model
    d = mujoco.MjData(m)
    n = int(round(seconds / C.COARSE_TIMESTEP_S))
    mujoco.mj_forward(m, d)
    t = time.perf_counter()
    mujoco.mj_step(m, d, n)
    return time.perf_counter() - t


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scores", nargs="*", default=DEFAULT)
    ap.add_argument("--quick", action="store_true", help="one score, hybrid only")
    a = ap.parse_args()
    scores = a.scores[:1] if a.quick else a.scores
    controls = ("hybrid",) if a.quick else ("hybrid", "id")
    print(f"{'score':<32} {'control':<7} {'sim s':>6} {'rt':>6} {'rt_1':>6} {'bare_rt':>8} {'x_bare':>7} {'fine':>6} {'passes':>6}")
    for path in scores:
        tl = pipeline.compile_file(ROOT / path if not Path(path).is_absolute() else path)
        _, traj = pipeline.plan(tl)
        sim_s = float(traj.t[-1])
        wb = bare(tl, sim_s)
        for c in controls:
            t = time.perf_counter()
            _, stats = run_simulation(tl, traj, control=c)
            w = time.perf_counter() - t
            t = time.perf_counter()
            run_simulation(tl, traj, control=c, settings=SimSettings(correct_timing=False))
            w1 = time.perf_counter() - t
            share = stats.fine_ticks / stats.ticks
            print(f"{Path(path).name:<32} {c:<7} {sim_s:6.1f} {sim_s / w:6.2f} {sim_s / w1:6.2f} {sim_s / wb:8.1f} "
                  f"{w / wb:7.1f} {share:6.1%} {stats.passes:6d}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
