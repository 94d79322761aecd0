"""``percscore library import|info``: build gesture libraries from motion capture."""

from __future__ import annotations

import argparse
import sys

NAME = "library"
ORDER = 72
HELP = "import motion capture (C3D, Vicon CSV) into a gesture library, or describe one"
DESCRIPTION = """\
import: read C3D files or Vicon Nexus/Tracker CSV exports, take the mallet tip from a tip
marker (or from a rigid body's pose plus --tip-offset), segment strokes at the impacts
(local minima of the tip height with the velocity turning from down to up), drop the first
and last strokes of each take, label each take from its file name
(e.g. french_staccato_rim.c3d) or a --manifest CSV (file,grip,mode,location), and write a
.lib that a score selects with its `library` header line.

info: counts per label, the sample rate and the mean tip heights of a library (default:
the bundled one, which is modelled, not captured: see docs/gestures.md)."""
EPILOG = """\
examples:
  percscore library import session/*.c3d -o my.lib
  percscore library import takes/*.csv --manifest takes/labels.csv -o my.lib --marker R=RSTICK --marker L=LSTICK
  percscore library import body.csv -o my.lib --tip-offset 0,0,-380 --up y --forward -z
  percscore library info my.lib
  percscore library info --json
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    imp = sub.add_parser("import", help="import capture files into a .lib",
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    imp.add_argument("paths", nargs="+", metavar="PATH", help=".c3d or .csv capture files")
    imp.add_argument("-o", "--output", required=True, metavar="OUT.lib")
    imp.add_argument("--manifest", metavar="CSV", help="labels per file: file,grip,mode,location")
    imp.add_argument("--marker", action="append", default=[], metavar="HAND=NAME",
                     help="name of the tip marker or rigid body of a hand (R or L); repeatable")
    imp.add_argument("--up", default="z", help="capture axis pointing up (default z; e.g. y, -z)")
    imp.add_argument("--forward", default="y", help="capture axis pointing from the player to the drum (default y)")
    imp.add_argument("--tip-offset", default="0,0,0", metavar="X,Y,Z",
                     help="tip position in a rigid body's frame, mm (default 0,0,0)")
    imp.add_argument("--rate", type=float, metavar="HZ", help="frame rate of CSV files without one (default 250)")
    imp.add_argument("--name", default="imported", help="library name")
    inf = sub.add_parser("info", help="describe a library")
    inf.add_argument("lib", nargs="?", metavar="LIB", help="a .lib file (default: the bundled library)")
    inf.add_argument("--json", action="store_true")


def run(args: argparse.Namespace) -> int:
    from percscore.errors import PercscoreError
    from percscore.gestures.library import GestureLibrary, bundled
    from percscore.io import canonical_json

    if args.action == "import":
        from percscore.gestures.mocap import import_files

        markers = {}
        for m in args.marker:
            hand, _, name = m.partition("=")
            if hand.upper() not in ("R", "L") or not name:
                raise PercscoreError(f"--marker {m!r}: write R=NAME or L=NAME")
            markers[hand.upper()] = name
        try:
            offset = [float(x) for x in args.tip_offset.split(",")]
            assert len(offset) == 3
        except (ValueError, AssertionError):
            raise PercscoreError(f"--tip-offset {args.tip_offset!r}: write three numbers in mm, e.g. 0,0,-380") from None
        lib = import_files(args.paths, manifest=args.manifest, markers=markers or None, up=args.up,
                           forward=args.forward, tip_offset_mm=offset, rate_hz=args.rate, name=args.name)
        lib.save(args.output)
        info = lib.info()
        print(f"{args.output}: {info['takes']} takes, {info['units']} units, {len(info['counts'])} labels",
              file=sys.stderr)
        return 0
    lib = GestureLibrary.load(args.lib) if args.lib else bundled()
    info = lib.info()
    if args.json:
        sys.stdout.write(canonical_json(info))
        return 0
    lines = [f"{info['name'] or '(unnamed)'}: {info['takes']} takes, {info['units']} units at {info['rate_hz']:g} Hz"]
    if info["description"]:
        lines.append(f"  {info['description']}")
    for grip, g in info["grips"].items():
        lines.append(f"  {grip}: {g['units']} units, mean tip height {g['mean_height_m']:.3f} m, "
                     f"highest {g['max_height_m']:.3f} m")
    lines.append("  units per label (grip/mode/location/hand):")
    lines += [f"    {k:<40} {v}" for k, v in info["counts"].items()]
    sys.stdout.write("\n".join(lines) + "\n")
    return 0
