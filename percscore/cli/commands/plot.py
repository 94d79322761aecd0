"""``percscore plot FILE -o heights.png``: mallet-tip heights with the impacts marked."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from percscore.cli.inputs import add_input_options

NAME = "plot"
ORDER = 24
HELP = "plot the mallet-tip height of each hand over time (PNG/SVG/PDF)"
DESCRIPTION = """\
Draw the planned mallet-tip height of each hand over time, with every impact marked and
labelled with its playing mode, like the thesis's FIG 6.2b / 6.5b: a teacher sees the
French arcs and air-beats, the German rests just above the head, how accents rise higher.
FILE is a .pscore score or a trajectory written by 'percscore trajectory'.  The output is
deterministic (no dates in the file)."""
EPILOG = """\
examples:
  percscore plot examples/mixed-modes-6.4a.pscore -o heights.png
  percscore plot examples/accel-decel-legato.pscore -o accel.svg --from 2 --to 10
  percscore plot traj.npz -o traj.pdf
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="a .pscore score or a trajectory .npz")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".png, .svg or .pdf")
    p.add_argument("--library", metavar="LIB", help="gesture library for a score (default: its own, else bundled)")
    p.add_argument("--from", dest="t0", type=float, metavar="S", help="start of the window (s)")
    p.add_argument("--to", dest="t1", type=float, metavar="S", help="end of the window (s)")
    add_input_options(p)


def run(args: argparse.Namespace) -> int:
    from percscore.cli.inputs import load_trajectory
    from percscore.gestures.figure import plot_heights

    labels = None
    if Path(args.file).suffix.lower() == ".npz":
        traj = load_trajectory(str(args.file))
        title = Path(args.file).name
    else:
        from percscore import gestures, pipeline

        timeline = pipeline.compile_file(args.file)
        _, traj = gestures.build(timeline, library=args.library)
        title = timeline.title
        labels = {s.index: s.mode for s in timeline.strokes}
    plot_heights(traj, args.output, title=title, t0=args.t0, t1=args.t1, labels=labels)
    print(args.output, file=sys.stderr)
    return 0
