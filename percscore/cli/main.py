"""Entry point of the ``percscore`` console script.

Subcommands are discovered from ``percscore.cli.commands``: each module there defines

* ``NAME`` (the subcommand), ``HELP`` (one line), optionally ``DESCRIPTION``/``EPILOG``
  (shown by ``--help``; put examples in the epilog) and ``ORDER`` (position in the list);
* ``add_arguments(parser)``;
* ``run(args) -> int`` (the exit status);
* optionally ``OUTPUT_FOLDER = True`` where its ``-o`` names a folder, not a file.

The files a command is told to write (OUTPUT_OPTIONS) are checked before it runs.

So adding a command is adding one file.  Exit statuses: 0 success, 1 bad input (a
:class:`~percscore.errors.PercscoreError`, printed as positioned diagnostics), 2 bad usage
(argparse), 130 interrupted (Ctrl-C), 143 / 129 ended by SIGTERM / SIGHUP (the same
cleanup as Ctrl-C: ``percscore.interrupt``).  No traceback ever reaches a user: an unexpected exception is
reported as an internal error with a one-line summary (set ``PERCSCORE_DEBUG=1`` to see it).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from types import ModuleType

from percscore import __version__
from percscore.cli.inputs import input_access
from percscore.errors import PercscoreError
from percscore.interrupt import Terminated, signals_interrupt
from percscore.io import check_output


def _commands() -> list[ModuleType]:
    from percscore.cli import commands

    mods = []
    for info in pkgutil.iter_modules(commands.__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"percscore.cli.commands.{info.name}")
        if hasattr(mod, "NAME"):
            mods.append(mod)
    return sorted(mods, key=lambda m: (getattr(m, "ORDER", 50), m.NAME))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="percscore",
        description="Compose timpani exercises as text; a simulated percussionist plays them.",
        epilog="Run 'percscore COMMAND --help' for a command's options and examples.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"percscore {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _commands():
        p = sub.add_parser(
            mod.NAME,
            help=mod.HELP,
            description=getattr(mod, "DESCRIPTION", mod.HELP),
            epilog=getattr(mod, "EPILOG", None),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _output_folder=getattr(mod, "OUTPUT_FOLDER", False))
    return parser


# The options that name a file a command writes (``output``: a folder of them where the
# command's module sets OUTPUT_FOLDER).  Checked before the command runs, so a render
# that could not be saved fails at once, not after minutes of simulation.
OUTPUT_OPTIONS = ("output", "impacts", "perf", "report")


def _check_outputs(args: argparse.Namespace) -> None:
    for dest in OUTPUT_OPTIONS:
        value = getattr(args, dest, None)
        if isinstance(value, str) and value:
            check_output(value, folder=dest == "output" and args._output_folder)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        _check_outputs(args)
        with signals_interrupt(), input_access(args):
            return int(args._run(args) or 0)
    except PercscoreError as e:
        print(e.format(), file=sys.stderr)
        return 1
    except Terminated as e:  # SIGTERM / SIGHUP: the same cleanup as Ctrl-C (percscore.interrupt)
        print(f"percscore: terminated ({e.name})", file=sys.stderr)
        return e.exit_status
    except KeyboardInterrupt:
        print("percscore: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as e:  # noqa: BLE001 - the last line of defence for the user
        if os.environ.get("PERCSCORE_DEBUG"):
            raise
        print(f"percscore: internal error: {type(e).__name__}: {e}", file=sys.stderr)
        print("    this is a bug in percscore; rerun with PERCSCORE_DEBUG=1 for details", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
