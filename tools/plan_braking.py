"""An experiment on the planner: brake the planned tip within the hand between strokes.

    python tools/plan_braking.py --scores 40 --seed 9001            # the plans' accelerations
    python tools/plan_braking.py --scores 40 --seed 9001 --evaluate OUT [--keep 0.06]

Not part of the planner (docs/decisions/0213-braking-the-plan-between-strokes.md says why).
The planner shapes each stroke from a captured unit, compresses it into the hand's time,
scales it to its marking's arrival speed and cross-fades it into the next; none of those
steps bounds what the path asks of the hand between two impacts.  This tool measures that
(the peak vertical acceleration of each stretch between a hand's impacts, outside
``REVERSAL_KEEP_S`` of each) on seeded generated scores, with and without the braking
below, and with ``--evaluate`` runs ``percscore evaluate --generated`` with the braking in
the planner (before its clearance step), for comparison with a plain run.

The braking: every run of samples whose vertical acceleration is above
``gestures.constants.MAX_TIP_ACCEL_MPS2``, widened by ``MARGIN_S`` on each side (more where
that is not enough, ``MARGIN_GROWTH``; clipped to the stretch), is blended towards the
cubic Hermite curve through the path's height and vertical speed at both ends of the
window (of the C1 curves with those ends, the one of least squared acceleration), by the
smallest weight that brings the window within the bound (bisection).  Heights and speeds at
the window's ends are kept, so the path stays C1 and every impact, its point and its
arrival speed are as planned.  Vertical only.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from percscore.gestures import constants as C

# The impact's own reversal, left alone on each side of it (s): the planner's virtual
# penetration (constants.VIRTUAL_BEFORE_S / VIRTUAL_AFTER_S, 4 ms) plus the felt's contact
# with the head (3-6 ms for felt mallets, DESIGN.md §3), rounded up to the 250 Hz grid:
# 10 ms -> three samples.
REVERSAL_KEEP_S = 0.012
# How far a smoothing window reaches beyond the samples that ask too much (s): the
# beat-centred profile's half-width (constants.PROFILE_HALF_S), the span over which the
# thesis keeps a stroke's shape around its impact; runs closer than twice this join.
MARGIN_S = C.PROFILE_HALF_S
# Where even the cubic asks too much at that reach (its acceleration is largest at its
# ends: a leave speed too fast for the window), the window is widened to these multiples
# of MARGIN_S, the first that brings it within the bound (else the least of them): at
# most 0.24 s on each side, within a stroke's own preparation and rebound.
MARGIN_GROWTH = (1, 2, 4)
# Bisection steps for the blend weight (2^-14: the weight to 6e-5).
BISECTION_STEPS = 14


def _hermite(s: np.ndarray, tau: float, p0: float, p1: float, v0: float, v1: float) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite height and its rate at s in [0, 1] over a window of tau seconds."""
    m0, m1 = v0 * tau, v1 * tau
    s2, s3 = s * s, s * s * s
    z = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1
    dz = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1) / tau
    return z, dz


def _peak_accel(z: np.ndarray, dt: float) -> float:
    return float(np.abs(np.diff(z, 2)).max()) / (dt * dt) if len(z) > 2 else 0.0


def _brake_window(z: np.ndarray, v: np.ndarray, dt: float, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """(height, rate) of one window blended towards its cubic (see the module docstring)."""
    tau = (len(z) - 1) * dt
    s = np.arange(len(z)) * dt / tau
    c, dc = _hermite(s, tau, float(z[0]), float(z[-1]), float(v[0]), float(v[-1]))
    lo, hi = 0.0, 1.0
    for _ in range(BISECTION_STEPS):
        w = 0.5 * (lo + hi)
        if _peak_accel((1.0 - w) * z + w * c, dt) <= limit:
            hi = w
        else:
            lo = w
    return (1.0 - hi) * z + hi * c, (1.0 - hi) * v + hi * dc


def limit_vertical_acceleration(impact_times: dict[str, list[float]], t: np.ndarray, tip: np.ndarray,
                                vel: np.ndarray, hands: tuple[str, ...],
                                limit: float = C.MAX_TIP_ACCEL_MPS2) -> int:
    """Brake the planned path between each hand's impacts, in place (module docstring).

    impact_times : hand -> its sorted impact times (s); t (N,) s, uniform; tip, vel
    (H, N, 3) m, m/s, the hands in ``hands`` order.  Returns the number of windows
    changed."""
    t = np.asarray(t, dtype=float)
    if len(t) < 3:
        return 0
    dt = float(t[1] - t[0])
    keep, margin = int(np.ceil(REVERSAL_KEEP_S / dt - 1e-9)), int(round(MARGIN_S / dt))
    changed = 0
    for h, hand in enumerate(hands):
        ticks = [int(round(x / dt)) for x in impact_times.get(hand, [])]
        for k0, k1 in zip(ticks, ticks[1:]):
            a, b = k0 + keep, min(k1 - keep, len(t) - 1)
            if b - a < 4:
                continue
            acc = np.abs(np.diff(tip[h, a:b + 1, 2], 2)) / (dt * dt)
            bad = np.flatnonzero(acc > limit) + a + 1
            if not len(bad):
                continue
            for run in np.split(bad, np.flatnonzero(np.diff(bad) > 2 * margin) + 1):
                best = None
                for grow in MARGIN_GROWTH:
                    i, j = max(a, int(run[0]) - grow * margin), min(b, int(run[-1]) + grow * margin)
                    z, v = _brake_window(tip[h, i:j + 1, 2], vel[h, i:j + 1, 2], dt, limit)
                    peak = _peak_accel(z, dt)
                    if best is None or peak < best[0]:
                        best = (peak, i, j, z, v)
                    if peak <= limit:
                        break
                _, i, j, z, v = best
                tip[h, i:j + 1, 2], vel[h, i:j + 1, 2] = z, v
                changed += 1
    return changed


def stretch_peaks(traj) -> list[float]:
    """Peak vertical |acceleration| (m/s²) of each stretch between a hand's consecutive
    impacts of a TipTrajectory, outside REVERSAL_KEEP_S of each."""
    dt = 1.0 / float(traj.rate_hz)
    keep = int(np.ceil(REVERSAL_KEEP_S / dt - 1e-9))
    peaks = []
    for h, hand in enumerate(traj.hands):
        ks = sorted(int(round(t / dt)) for t, hh in zip(traj.impact_t, traj.impact_hand) if traj.hands[hh] == hand)
        z = np.asarray(traj.tip)[h, :, 2]
        for a, b in zip(ks, ks[1:]):
            peaks.append(_peak_accel(z[a + keep:b - keep + 1], dt) if b - a - 2 * keep > 4 else 0.0)
    return peaks


def install() -> None:
    """Put the braking into the planner, just before its clearance step (this process)."""
    from percscore.gestures import clearance, plan

    lift = clearance.lift_clear

    def braked(impacts, places, t, tip, vel, hands):
        limit_vertical_acceleration(impacts, t, tip, vel, hands)
        return lift(impacts, places, t, tip, vel, hands)

    plan.clearance.lift_clear = braked


def main(argv: list[str] | None = None) -> int:
    global REVERSAL_KEEP_S
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scores", type=int, default=40, help="generated scores (default 40)")
    ap.add_argument("--seed", type=int, default=9001, help="generator seed (default 9001)")
    ap.add_argument("--keep", type=float, default=REVERSAL_KEEP_S, help="s left alone after/before each impact")
    ap.add_argument("--evaluate", metavar="OUT", help="run percscore evaluate --generated with the braking, into OUT")
    args = ap.parse_args(argv)
    REVERSAL_KEEP_S = args.keep
    from percscore import pipeline
    from percscore.dsl import compile_text
    from percscore.evaluation.generate import generate_scores

    if args.evaluate:
        install()
        from percscore.cli.main import main as cli

        return cli(["evaluate", "--generated", str(args.scores), "--seed", str(args.seed), "-o", args.evaluate, "-q"])
    plain = []
    braked = []
    for name, text in generate_scores(args.scores, args.seed):
        tl = compile_text(text, name + ".pscore")
        _, traj = pipeline.plan(tl)
        plain += stretch_peaks(traj)
        tip, vel = np.array(traj.tip), np.array(traj.vel)
        limit_vertical_acceleration({hand: sorted(t for t, hh in zip(traj.impact_t, traj.impact_hand) if traj.hands[hh] == hand)
                                     for hand in traj.hands}, traj.t, tip, vel, tuple(traj.hands))
        braked += stretch_peaks(replace(traj, tip=tip, vel=vel))
    for label, p in (("planned", plain), ("braked", braked)):
        p = np.asarray(p)
        print(f"{label:8s} stretches {len(p)}: above {C.MAX_TIP_ACCEL_MPS2:g} m/s² {np.mean(p > C.MAX_TIP_ACCEL_MPS2 * (1 + 1e-6)):.1%}, "
              f"above twice {np.mean(p > 2 * C.MAX_TIP_ACCEL_MPS2):.1%}, p99 {np.percentile(p, 99):.0f}, max {p.max():.0f} m/s²")
    return 0


if __name__ == "__main__":
    sys.exit(main())
