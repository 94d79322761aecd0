"""``percscore import``: a timpani part in MusicXML -> a .pscore that compiles."""

from __future__ import annotations

import argparse
import sys
import warnings

NAME = "import"
ORDER = 45
HELP = "turn a timpani part in MusicXML (.musicxml .xml .mxl) into a .pscore"
DESCRIPTION = """\
Read a timpani part written in a notation program and write it as .pscore text:
pitches become drums (sizes whose ranges, thesis TAB 4.1, cover the pitches), accents,
marcato, tenuto, staccato and slurs become playing modes, tremolos become rolls, tempo
marks and dynamics carry over, rests, meters, pickups and ties are kept, and the hands
come from automatic sticking (alternating, crossing over sensibly between drums).

Anything the .pscore cannot say (retunings, grace notes, text instructions, ...) is
listed as a warning on stderr and as a comment at the top of the output."""
EPILOG = """\
examples:
  percscore import timpani-part.musicxml -o part.pscore
  percscore import symphony.mxl -o timp.pscore --part Timpani
  percscore import part.musicxml -o part.pscore && percscore sheet part.pscore -o part.pdf
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("part_file", metavar="PART", help="MusicXML file: .musicxml .xml .mxl")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the .pscore file to write")
    p.add_argument("--part", metavar="NAME", default=None,
                   help="the part to import, by name or id (default: the timpani part, or the only part)")


def run(args: argparse.Namespace) -> int:
    from percscore import sheets
    from percscore.io import atomic_write_text
    from percscore.sheets.importer import ImportWarning_

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ImportWarning_)
        text = sheets.import_part(args.part_file, part=args.part)
    for w in caught:
        if issubclass(w.category, ImportWarning_):
            print(f"{args.part_file}: warning: {w.message}", file=sys.stderr)
    atomic_write_text(args.output, text)   # a failed write is an OutputFileError
    print(args.output, file=sys.stderr)
    return 0
