"""``percscore evaluate FILE... -o report/``: the thesis's measurements on our simulations."""

from __future__ import annotations

import argparse
import sys

from percscore.cli.inputs import add_input_options

NAME = "evaluate"
HELP = "simulate scores with both controllers and write the accuracy report (JSON + PNG)"
DESCRIPTION = """Simulate each score with the hybrid (IK + inverse dynamics + PD) and the
ID-only (joint PD) controllers and measure what the thesis measured (chapter 5): mallet-tip
RMS error per playing mode for both controllers (FIG 5.5), tip/wrist/elbow heights (FIG 5.4),
impact timing error (median and 99th percentile of |simulated - scored|), impact precision
and recall against the score, impact locations per class (FIG 6.7) and the recognition of
the simulated strokes' playing modes by an SVM trained on the gesture library (TAB 5.1).
Writes metrics.json and fig5_4_heights.png, fig5_5_rms.png, fig6_7_locations.png to -o.

With --generated N --seed S, the scores are N seeded held-out exercises (each clean under
'percscore check'; 1-4 drums, tempo 40-208, 4/4 3/4 6/8, both grips, every mode, rolls,
hairpins, drum changes, cross-sticking), written to DIR/scores/; each is simulated with
both controllers and its precision, recall, off-membrane impacts, timing error and tip
RMS per mode are compared with the physics targets (met / not met), and the passes the
default simulate ran are counted (at most 2: at most one timing-correction pass). A score
that cannot be compiled or simulated is a failed row with its message. Writes DIR/heldout.json and
prints the distribution over scores and the worst score (or the JSON with --json)."""
EPILOG = """examples:
  percscore evaluate examples/validation-*.pscore -o report/
  percscore evaluate examples/german-grip.pscore examples/legato-rim.pscore -o report-small/
  percscore evaluate --generated 12 --seed 1001 -o heldout/
  percscore evaluate --generated 2 --seed 7 -o /tmp/h --json > h.json"""
ORDER = 45
OUTPUT_FOLDER = True  # -o names the report's folder


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", metavar="FILE", nargs="*", help=".pscore scores")
    p.add_argument("-o", "--output", metavar="DIR",
                   help="report folder (created; required with FILE, default heldout-SEED/ with --generated)")
    p.add_argument("--generated", metavar="N", type=int, help="evaluate N seeded held-out scores instead of FILEs")
    p.add_argument("--seed", metavar="S", type=int, default=0, help="the held-out scores' seed (default 0)")
    p.add_argument("--json", action="store_true", help="with --generated: print the report's JSON on stdout")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    add_input_options(p)


def run(args: argparse.Namespace) -> int:
    if args.generated is not None:
        if args.files:
            print("percscore evaluate: give FILEs or --generated N, not both", file=sys.stderr)
            return 2
        if args.generated < 1:
            print("percscore evaluate: --generated needs N >= 1", file=sys.stderr)
            return 2
        return _run_generated(args)
    if not args.files:
        print("percscore evaluate: give .pscore FILEs, or --generated N --seed S", file=sys.stderr)
        return 2
    if not args.output:
        print("percscore evaluate: give the report folder with -o DIR", file=sys.stderr)
        return 2
    if args.json:
        print("percscore evaluate: --json goes with --generated", file=sys.stderr)
        return 2
    from percscore.evaluation import evaluate
    from percscore.progress import stage_bars

    with stage_bars(not args.quiet) as bar:
        doc = evaluate(args.files, args.output, progress=bar("evaluate"))

    def f(x, unit=""):
        return "n/a" if x is None else f"{x:.3g}{unit}"

    t = doc["timing_error_ms"]
    print(f"precision {f(doc['precision'])}  recall {f(doc['recall'])}  timing |err| median "
          f"{f(t['median_abs'], ' ms')} p99 {f(t['p99_abs'], ' ms')}  location median "
          f"{f(doc['location_error_mm']['median'], ' mm')}  simulated-mode accuracy "
          f"{f(doc['simulated_mode_accuracy'])}", file=sys.stderr)
    for m, v in doc["tip_rms_mm"].items():
        print(f"  tip RMS {m:<16} hybrid {f(v['hybrid'], ' mm')}  id {f(v['id'], ' mm')}", file=sys.stderr)
    return 0


def _run_generated(args: argparse.Namespace) -> int:
    import time

    from percscore.evaluation import heldout
    from percscore.io import canonical_json

    out = args.output or f"heldout-{args.seed}"
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if not args.quiet:
            print(f"[{time.perf_counter() - t0:6.0f} s] {msg}", file=sys.stderr, flush=True)

    doc = heldout.evaluate_generated(args.generated, args.seed, out, say=say)
    if args.json:
        sys.stdout.write(canonical_json(doc))   # the same text as DIR/heldout.json
    else:
        print(heldout.table(doc))
    say(f"wrote {out}/heldout.json and {len(doc['scores'])} scores under {out}/scores/")
    return 0
