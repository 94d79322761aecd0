"""``percscore simulate FILE [--control hybrid|id] -o perf.npz --impacts impacts.json``."""

from __future__ import annotations

import argparse
import sys

from percscore.cli.inputs import add_input_options

NAME = "simulate"
HELP = "play a score with the MuJoCo percussionist; write the performance and its impacts"
DESCRIPTION = """Compile a score, plan its gestures and play them with the physics-simulated
percussionist (an upper body with two mallets at the timpani, MuJoCo).  The performance
(body and mallet states at 250 Hz, every drawable solid, the impacts with their force
series) goes to -o as NPZ; --impacts writes the percscore.impacts/1 JSON: every contact
with its drum, surface (membrane, hoop, bowl), the mallet's part (felt, shaft), onset
time, scored time, position on the head (r/R, angle), speed, peak force and duration,
linked to the stroke it realises
(null for a stray hit), plus the strokes that got no impact.  Outputs are written
atomically; the same score gives the same bytes.  The summary line on stderr counts the
strokes struck and the passes played: the first, and the timing correction's passes that
re-play the strokes landing late, early, off the axis or not at all (docs/physics.md)."""
EPILOG = """examples:
  percscore simulate examples/validation-legato.pscore -o legato.npz --impacts legato.json
  percscore simulate examples/german-grip.pscore --control id --impacts german-id.json"""
ORDER = 40


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="a .pscore score")
    p.add_argument("--control", choices=("hybrid", "id"), default="hybrid",
                   help="hybrid: IK + inverse dynamics + PD (default); id: joint PD on an offline IK (thesis baseline)")
    p.add_argument("-o", "--output", metavar="PERF.npz", help="write the performance here")
    p.add_argument("--impacts", metavar="IMPACTS.json", help="write the impacts JSON here")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    add_input_options(p)


def run(args: argparse.Namespace) -> int:
    from percscore import pipeline
    from percscore.io import atomic_write_text, canonical_json
    from percscore.progress import stage_bars

    if not args.output and not args.impacts:
        print("percscore simulate: nothing to write; give -o PERF.npz and/or --impacts IMPACTS.json",
              file=sys.stderr)
        return 2
    timeline = pipeline.compile_file(args.file)
    _, trajectory = pipeline.plan(timeline)
    with stage_bars(not args.quiet) as bar:
        perf, passes = pipeline.simulate_counted(timeline, trajectory, control=args.control, progress=bar("physics"))
    if args.output:
        perf.save(args.output)
    if args.impacts:
        atomic_write_text(args.impacts, canonical_json(perf.impacts_json()))
    n = sum(1 for i in perf.impacts if i.stroke is not None)
    stray = len(perf.strays())
    # the passes: the first, the timing correction's and its repair's (docs/physics.md)
    print(f"{args.file}: {n}/{len(timeline.strokes)} strokes struck, "
          f"{stray} stray, {len(perf.missing)} missing, {passes} pass{'' if passes == 1 else 'es'}", file=sys.stderr)
    return 0
