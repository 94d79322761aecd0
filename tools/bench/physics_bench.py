"""Physics benchmark: simulated seconds per wall second, and the ratio to bare mj_step.

    .venv/bin/python tools/bench/physics_bench.py [SCORE.pscore ...] [--quick]

For each score (default: a two-drum and a French one-drum example) and each controller:

* ``rt`` — simulated seconds per wall second of ``percscore.physics.simulate`` (scene
  build, IK, control, adaptive stepping, contact recording, frame recording: everything);
* ``bare_rt`` — the same model stepped by ``mj_step(m, d, n)`` alone for the same simulated
  time at the coarse timestep, with the arms held by their servos (no Python per step);
* ``x_bare`` = wall(simulate) / wall(bare): what our control and bookkeeping cost on top.
* ``fine_share`` — the fraction of task ticks run at the fine (contact) timestep;
* ``passes`` — how many simulations the timing correction ran (1-3; ``rt`` covers all),
  ``resim`` — the ticks they simulated, all passes together, over one pass's (a correction
  pass re-simulates only from its first changed tick to where it re-joins the pass it
  corrects), and ``rt_1`` — simulated seconds per wall second of one pass
  (``correct_timing=False``);
* ``vs_bare`` — bare wall time / our wall time (``percscore bench``'s ``physics_vs_bare_ratio``: 1 =
  the engine's own limit; the target is >= 0.5), with ``vs_bare_1`` for one pass.

``--exercise`` adds the bench's 60 s two-arm exercise (percscore.bench.scenarios).
``--cpu`` measures process CPU time instead of wall time (steadier on a shared machine).

Not a test: numbers depend on the machine and its load; compare ratios, not seconds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from percscore import pipeline  # noqa: E402
from percscore.physics import model_constants as C  # noqa: E402
from percscore.physics.simulation import SimSettings, run_simulation  # noqa: E402
from percscore.physics.model import build_scene  # noqa: E402

DEFAULT = ["examples/two-drums.pscore", "examples/validation-legato.pscore"]


def bare(timeline, seconds: float, clock=time.perf_counter) -> float:
    scene = build_scene(timeline)
    m = scene.model
    d = mujoco.MjData(m)
    n = int(round(seconds / C.COARSE_TIMESTEP_S))
    mujoco.mj_forward(m, d)
    t = clock()
    mujoco.mj_step(m, d, n)
    return clock() - t


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scores", nargs="*", default=DEFAULT)
    ap.add_argument("--quick", action="store_true", help="one score, hybrid only")
    ap.add_argument("--exercise", action="store_true", help="also the bench's 60 s two-arm exercise")
    ap.add_argument("--cpu", action="store_true", help="process CPU time instead of wall time")
    a = ap.parse_args()
    clock = time.process_time if a.cpu else time.perf_counter
    scores = a.scores[:1] if a.quick else list(a.scores)
    controls = ("hybrid",) if a.quick else ("hybrid", "id")
    print(f"{'score':<28} {'control':<7} {'sim s':>6} {'rt':>6} {'rt_1':>6} {'bare_rt':>8} {'vs_bare':>8} "
          f"{'vs_bare_1':>9} {'fine':>6} {'passes':>6} {'resim':>6}")
    jobs = [(Path(p).name, lambda p=p: pipeline.compile_file(ROOT / p if not Path(p).is_absolute() else p))
            for p in scores]
    if a.exercise:
        from percscore import dsl
        from percscore.bench import scenarios

        jobs.append(("bench exercise (60 s)", lambda: dsl.compile_text(scenarios.exercise(60.0), "bench-exercise.pscore")))
    for name, load in jobs:
        tl = load()
        _, traj = pipeline.plan(tl)
        sim_s = float(traj.t[-1])
        for c in controls:
            wb = bare(tl, sim_s, clock)
            t = clock()
            _, stats = run_simulation(tl, traj, control=c)
            w = clock() - t
            t = clock()
            run_simulation(tl, traj, control=c, settings=SimSettings(correct_timing=False))
            w1 = clock() - t
            share = stats.fine_ticks / stats.ticks
            resim = stats.resimulated_ticks / (stats.ticks + 1)
            print(f"{name:<28} {c:<7} {sim_s:6.1f} {sim_s / w:6.2f} {sim_s / w1:6.2f} {sim_s / wb:8.1f} "
                  f"{wb / w:8.3f} {wb / w1:9.3f} {share:6.1%} {stats.passes:6d} {resim:6.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
