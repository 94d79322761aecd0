"""Where a score's tip error comes from: each mode's tip RMS split by time from the impact.

    python tools/error_budget.py SCORE.pscore [...] [--control hybrid|id] [--profile] [--json FILE]

Per score and playing mode: the mean of the strokes' tip RMS over their gesture units
(``percscore.evaluation.metrics.stroke_rms_mm``, the held-out target's figure; both read
``metrics.stroke_tip_errors``), and for each window of time relative to the stroke's
impact the RMS of the tip error there and its share of the mode's squared error.  Read from what the simulation returns (the
simulated tip and its target at every frame), so it needs no access to the controller.

``--profile`` adds, per mode, the sign of the error after the impact: the median over the
mode's strokes of the tip's height above its target at PROFILE_S after the planned impact
(negative: the felt below its target, still on the head or lagging while the target
rises; positive: above it, an overshoot).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from percscore.evaluation import metrics

# Window edges (s, relative to each stroke's impact): the approach, the contact and the
# first of the rebound, the rest of the rebound, the recovery.
EDGES_S = (-np.inf, -0.05, 0.0, 0.02, 0.05, 0.1, np.inf)


def _label(a: float, b: float) -> str:
    if not np.isfinite(a):
        return f"before {b * 1000:+.0f} ms"
    if not np.isfinite(b):
        return f"after {a * 1000:+.0f} ms"
    return f"{a * 1000:+.0f} to {b * 1000:+.0f} ms"


WINDOWS = tuple(_label(a, b) for a, b in zip(EDGES_S[:-1], EDGES_S[1:]))
# Instants after each stroke's planned impact (s) where --profile reads the height error:
# the contact and the first of the rebound (a felt's contact lasts ~4-5 ms), the rest of
# the rebound, the recovery.
PROFILE_S = (0.008, 0.016, 0.024, 0.032, 0.048, 0.064)
PROFILE_LABELS = tuple(f"+{1000 * t:.0f} ms" for t in PROFILE_S)


def budget(perf, plan) -> dict[str, dict]:
    """mode -> {"strokes", "tip_rms_mm" (the mean of the strokes' RMS), "windows":
    {window: {"rms_mm", "share"}}}: ``perf`` a Performance, ``plan`` its GesturePlan."""
    per: dict[str, dict] = {}
    for _, mode, dt, e in metrics.stroke_tip_errors(perf, plan):
        e2 = (e * 1000.0) ** 2   # mm^2
        row = per.setdefault(mode, {"rms": [], "sq": np.zeros(len(WINDOWS)), "n": np.zeros(len(WINDOWS))})
        row["rms"].append(float(np.sqrt(np.mean(e2))))
        for i, (a, b) in enumerate(zip(EDGES_S[:-1], EDGES_S[1:])):
            m = (dt >= a) & (dt < b)
            row["sq"][i] += float(e2[m].sum())
            row["n"][i] += int(m.sum())
    out = {}
    for mode, row in per.items():
        total = row["sq"].sum()
        out[mode] = {
            "strokes": len(row["rms"]),
            "tip_rms_mm": float(np.mean(row["rms"])),
            "windows": {w: {"rms_mm": float(np.sqrt(sq / n)) if n else None,
                            "share": float(sq / total) if total > 0 else 0.0}
                        for w, sq, n in zip(WINDOWS, row["sq"], row["n"])},
        }
    return out


def height_profile(perf, plan) -> dict[str, dict[str, float | None]]:
    """mode -> {"+8 ms": mm, ...}: the median over the mode's strokes of the simulated tip's
    height minus its target's at each of PROFILE_S after the stroke's planned impact (the
    frame nearest that instant, inside the stroke's gesture unit); None where no stroke
    of the mode has such a frame.  ``perf`` a Performance, ``plan`` its GesturePlan."""
    modes = {s.index: s.mode for s in perf.timeline.strokes}
    t0, rate = float(perf.t[0]), float(perf.frame_rate_hz)
    cols: dict[str, list[list[float]]] = {}
    for u in plan.units:
        if u.hand not in perf.hands:
            continue
        h = perf.hands.index(u.hand)
        row = cols.setdefault(modes[u.stroke], [[] for _ in PROFILE_S])
        for i, dt in enumerate(PROFILE_S):
            f = int(round((u.t_impact + dt - t0) * rate))
            if 0 <= f < len(perf.t) and u.t_start <= perf.t[f] <= u.t_end:
                row[i].append(1000.0 * float(perf.tip[h, f, 2] - perf.tip_target[h, f, 2]))
    return {mode: {lab: float(np.median(v)) if v else None for lab, v in zip(PROFILE_LABELS, row)}
            for mode, row in cols.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scores", nargs="+", type=Path, help=".pscore files")
    ap.add_argument("--control", default="hybrid", choices=("hybrid", "id"))
    ap.add_argument("--profile", action="store_true",
                    help="also print each mode's median height error (mm) at fixed instants after the impact")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    args = ap.parse_args(argv)
    from percscore import pipeline
    from percscore.errors import PercscoreError

    doc = {}
    for path in args.scores:
        try:
            tl = pipeline.compile_file(path)
            plan, traj = pipeline.plan(tl)
            perf = pipeline.simulate(tl, traj, control=args.control)
        except PercscoreError as exc:
            print(exc, file=sys.stderr)
            return 1
        doc[str(path)] = b = budget(perf, plan)
        print(f"{path.name}  ({args.control})")
        print(f"  {'mode':16s} {'n':>3s} {'tip RMS':>8s}  " + "  ".join(f"{w:>16s}" for w in WINDOWS))
        for mode, row in b.items():
            cells = [f"{c['rms_mm']:6.1f} mm {c['share']:4.0%}" if c["rms_mm"] is not None else f"{'-':>16s}"
                     for c in row["windows"].values()]
            print(f"  {mode:16s} {row['strokes']:3d} {row['tip_rms_mm']:6.2f} mm  " + "  ".join(f"{c:>16s}" for c in cells))
        if args.profile:
            print(f"  {'height - target':16s}     {'(median, mm)':>10s}  " + "  ".join(f"{lab:>8s}" for lab in PROFILE_LABELS))
            for mode, prof in height_profile(perf, plan).items():
                b[mode]["height_profile_mm"] = prof
                print(f"  {mode:16s} {'':14s}  " + "  ".join(f"{v:8.1f}" if v is not None else f"{'-':>8s}"
                                                            for v in prof.values()))
    if args.json:
        from percscore.io import atomic_write_text

        atomic_write_text(args.json, json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
