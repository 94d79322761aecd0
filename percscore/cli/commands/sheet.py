"""``percscore sheet``: engrave exercises as MusicXML, SVG, PDF or MIDI."""

from __future__ import annotations

import argparse
import sys

from percscore.cli.inputs import add_input_options

NAME = "sheet"
ORDER = 40
HELP = "engrave score(s) as a printable sheet (.pdf .svg .musicxml .mxl) or MIDI (.mid)"
DESCRIPTION = """\
Engrave compiled exercises with music21 in the thesis's timpani notation (TAB 6.1):
legato as a slur, tenuto (-), accent (>), vertical accent (^), staccato (.), the sticking
R/L above the notes, the impact location (o one-third, c center, r rim) below, dynamics
and hairpins, tuplets, rolls as tremolo strokes, accel./rit. with a dashed line to the new
tempo, and a legend of the symbols at the foot of the first page.

The extension of OUT picks the format. Several FILEs go into one PDF book (each exercise
starts a new page); for the other formats they become OUT-1.EXT, OUT-2.EXT, ... .
.mid writes the scored timeline (the simulated one comes from 'percscore render --midi').
Output is deterministic: the same score gives the same bytes."""
EPILOG = """\
examples:
  percscore sheet examples/validation-legato.pscore -o legato.pdf
  percscore sheet examples/*.pscore -o book.pdf
  percscore sheet examples/two-drums.pscore -o two-drums.svg --staff percussion
  percscore sheet examples/two-drums.pscore -o two-drums.musicxml   # open in MuseScore
  percscore sheet examples/two-drums.pscore -o two-drums.mid
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scores", nargs="+", metavar="FILE", help=".pscore file(s) to engrave")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output file: .pdf .svg .musicxml .xml .mxl .mid")
    p.add_argument("--staff", choices=("timpani", "percussion"), default="timpani",
                   help="timpani: bass clef at the drums' pitches (default); percussion: one-line staff")
    add_input_options(p)


def run(args: argparse.Namespace) -> int:
    from percscore import pipeline, sheets
    from percscore.errors import PercscoreError

    timelines, errors = [], []
    for path in args.scores:
        try:
            timelines.append(pipeline.compile_file(path))
        except PercscoreError as e:
            errors.extend(e.diagnostics)
    if errors:
        raise PercscoreError(errors)
    try:
        written = sheets.write_sheet(timelines, args.output, staff=args.staff)
    except PercscoreError:
        raise   # the output itself (percscore.io.OutputFileError): already says where and why
    except OSError as e:
        raise PercscoreError(f"cannot write '{args.output}': {e.strerror or e}") from None
    for p in written:
        print(p, file=sys.stderr)
    return 0
