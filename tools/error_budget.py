"""Where a score's tip error comes from: each mode's tip RMS split by time from the impact.

    python tools/error_budget.py SCORE.pscore [...] [--control hybrid|id] [--json FILE]

Per score and playing mode: the mean of the strokes' tip RMS over their gesture units
(``percscore.evaluation.metrics.stroke_rms_mm``, the held-out target's figure; both read
``metrics.stroke_tip_errors``), and for each window of time relative to the stroke's
impact the RMS of the tip error there and its share of the mode's squared error.  Read from what the simulation returns (the
simulated tip and its target at every frame), so it needs no access to the controller.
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scores", nargs="+", type=Path, help=".pscore files")
    ap.add_argument("--control", default="hybrid", choices=("hybrid", "id"))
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
    if args.json:
        from percscore.io import atomic_write_text

        atomic_write_text(args.json, json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
