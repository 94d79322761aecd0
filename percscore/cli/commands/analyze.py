"""``percscore analyze [LIB_OR_TRAJECTORY] [--json]``: the thesis's chapter-4 analysis."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from percscore.cli.inputs import add_input_options

NAME = "analyze"
ORDER = 70
HELP = "gesture analysis: TAB 4.3 statistics and grip/mode recognition (TAB 4.4-4.9)"
DESCRIPTION = """\
With a gesture library (default: the bundled one): extract the 16 extrema features of
every unit (E1-E3 of the beat-to-beat preparation; velocity and acceleration extrema of
the ±60 ms beat-centered profile), print the TAB 4.3 statistics next to the thesis's, and
run its recognition protocol: RBF-SVM and k-NN, grips trained on 1/8 of the data, playing
modes within a grip on 1/4, over seeded random splits, as confusion matrices (in % of
the true class) like TAB 4.4-4.9.

With a trajectory (.npz from 'percscore trajectory') or a score (.pscore): the statistics
per hand and the grip and mode recognised for each stroke, by classifiers trained on the
library given with --library (default: bundled).

--json prints {"grip_accuracy", "mode_accuracy": {"french", "german"}, "confusion",
"stats", ...} with accuracies as fractions; a grip accuracy that cannot be measured (a
one-grip library) is null, with "grip_accuracy_reason" saying why (for a trajectory:
{"stats", "strokes"}, and "grip_recognition" when the training library has one grip)."""
EPILOG = """\
examples:
  percscore analyze
  percscore analyze my.lib --json > my-analysis.json
  percscore analyze traj.npz
  percscore analyze examples/mixed-modes-6.4a.pscore --json
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", nargs="?", metavar="LIB_OR_TRAJECTORY",
                   help="a .lib library, a trajectory .npz, or a .pscore score (default: the bundled library)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("-o", "--output", metavar="OUT", help="write the report here instead of standard output")
    p.add_argument("--repeats", type=int, default=10, metavar="N", help="random splits per test (default 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the splits (default 0)")
    p.add_argument("--library", metavar="LIB", help="training library for a trajectory (default: bundled)")
    p.add_argument("--features", choices=("thesis", "robust"), default="thesis",
                   help="mode features for a trajectory: the thesis's subsets (default), or heights and "
                        "peak speeds only (robust to a simulated contact)")
    add_input_options(p)


def _pct(x: float) -> str:
    return f"{100 * x:5.1f}"


def format_library_report(r: dict) -> str:
    from percscore.gestures.constants import THESIS_GRIP_ACCURACY, THESIS_MODE_ACCURACY

    out = ["TAB 4.3 - tip height statistics over beat-to-beat gestures (this library | thesis)"]
    out.append(f"  {'grip':<8} {'M [m]':>13} {'SD [m]':>7} {'Var':>13} {'RoM [m]':>13} "
               f"{'E1 [t/m]':>19} {'E2 [t/m]':>19} {'E3 [t/m]':>19}")
    for grip, s in r["stats"].items():
        ref = r["reference"][grip]
        cells = [f"{s['M']:.3f} | {ref['M']:.2f}", f"{s['SD']:.3f}", f"{s['Var']:.4f} | {ref['Var']:.2f}",
                 f"{s['RoM']:.3f} | {ref['RoM']:.2f}"]
        for e in (1, 2, 3):
            cells.append(f"{s[f'E{e}_t']:.2f}/{s[f'E{e}_z']:.2f} | {ref[f'E{e}_t']:.2f}/{ref[f'E{e}_z']:.1f}")
        out.append(f"  {grip:<8} {cells[0]:>13} {cells[1]:>7} {cells[2]:>13} {cells[3]:>13} "
                   f"{cells[4]:>19} {cells[5]:>19} {cells[6]:>19}")
    tables = [("svm_grips", "TAB 4.4 - SVM recognition of grips (position extrema)"),
              ("svm_modes_french", "TAB 4.5 - SVM recognition of French modes (velocity + acceleration extrema)"),
              ("svm_modes_german", "TAB 4.6 - SVM recognition of German modes (position + acceleration extrema)"),
              ("knn_grips", "TAB 4.7 - k-NN recognition of grips"),
              ("knn_modes_french", "TAB 4.8 - k-NN recognition of French modes"),
              ("knn_modes_german", "TAB 4.9 - k-NN recognition of German modes")]
    for key, caption in tables:
        c = r["confusion"].get(key)
        if not c:
            continue
        out += ["", f"{caption}: mean {_pct(c['accuracy']).strip()} % over {r['repeats']} splits "
                    f"({c['queries_per_split']} queries each); rows: true class, % recognised as"]
        names = [x[:9] for x in c["classes"]]
        out.append("  " + " " * 16 + "".join(f"{n:>10}" for n in names))
        for name, row in zip(c["classes"], c["matrix"]):
            out.append(f"  {name:<16}" + "".join(f"{_pct(v):>10}" for v in row))
    out += ["", f"grips: {_pct(r['grip_accuracy']).strip()} % (thesis > {100 * THESIS_GRIP_ACCURACY:.0f} %)"
            if r.get("grip_accuracy") is not None else f"grips: {r.get('grip_accuracy_reason', 'not measurable')}"]
    for grip, acc in r["mode_accuracy"].items():
        robust = r.get("robust_mode_accuracy", {}).get(grip)
        extra = f"; robust subset {_pct(robust).strip()} %" if robust is not None else ""
        out.append(f"{grip} modes: {_pct(acc).strip()} % (thesis {100 * THESIS_MODE_ACCURACY[grip]:.1f} %){extra}")
    return "\n".join(out) + "\n"


def format_trajectory_report(r: dict) -> str:
    out = ["tip height statistics per hand (TAB 4.3 quantities)"]
    for hand, s in r["stats"].items():
        out.append(f"  {hand}: M {s['M']:.3f} m, SD {s['SD']:.3f} m, RoM {s['RoM']:.3f} m, "
                   + ", ".join(f"E{e} {s[f'E{e}_t']:.2f}/{s[f'E{e}_z']:.2f}" for e in (1, 2, 3)))
    out += ["", "stroke  hand  recognised grip  recognised mode"]
    for d in r["strokes"]:
        out.append(f"{d['stroke']:>6}  {d['hand']:>4}  {d['grip']:>15}  {d['mode'] or '-':>15}")
    return "\n".join(out) + "\n"


def run(args: argparse.Namespace) -> int:
    from percscore.gestures import analysis
    from percscore.gestures.library import GestureLibrary, bundled
    from percscore.io import atomic_write_text, canonical_json

    path = Path(args.input) if args.input else None
    suffix = path.suffix.lower() if path else ".lib"
    if suffix in (".npz", ".pscore"):
        if suffix == ".npz":
            from percscore.cli.inputs import load_trajectory

            traj = load_trajectory(str(path))
        else:
            from percscore import gestures, pipeline

            _, traj = gestures.build(pipeline.compile_file(path))
        train = GestureLibrary.load(args.library) if args.library else None
        result = analysis.analyze_trajectory(traj, train, features=args.features)
        text = canonical_json(result) if args.json else format_trajectory_report(result)
    else:
        lib = GestureLibrary.load(path) if path else bundled()
        result = analysis.evaluate(lib, repeats=max(1, args.repeats), seed=args.seed)
        text = canonical_json(result) if args.json else format_library_report(result)
    if args.output:
        atomic_write_text(args.output, text)
    else:
        sys.stdout.write(text)
    return 0
