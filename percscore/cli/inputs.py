"""The options of every command that reads scores: where includes and libraries may come from.

A score reads its ``include`` and ``library`` files only from inside its own folder tree
unless the user allows more (docs/notation.md, "Includes"): ``--include-path DIR``
(repeatable) allows a folder, ``--allow-outside`` any file.  A command adds the options
with :func:`add_input_options`; the CLI applies them around the command's run
(:func:`input_access`), so every compile the command makes, in this process or in its
forked workers, follows them.
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Iterator


def _folder(text: str) -> Path:
    p = Path(text)
    if not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder")
    return p


def add_input_options(p: argparse.ArgumentParser) -> None:
    """``--include-path DIR`` (repeatable) and ``--allow-outside``."""
    g = p.add_argument_group("files a score may read (includes, library)")
    g.add_argument("--include-path", action="append", type=_folder, default=[], metavar="DIR",
                   help="also allow includes and libraries from DIR and below (repeatable); by default a score "
                        "reads only files inside its own folder")
    g.add_argument("--allow-outside", action="store_true",
                   help="allow includes and libraries from anywhere (only for scores you trust)")


@contextlib.contextmanager
def input_access(args: argparse.Namespace) -> Iterator[None]:
    """Apply ``args``' options, if the command has them, for the duration of the block."""
    if not hasattr(args, "allow_outside"):
        yield
        return
    from percscore.dsl import reading_access

    with reading_access(include_path=args.include_path, allow_outside=args.allow_outside):
        yield


PERFORMANCE_HINT = "save one with 'percscore render FILE -o x.wav --perf perf.npz' or 'percscore simulate FILE -o perf.npz'"


TRAJECTORY_HINT = "save one with 'percscore trajectory FILE -o traj.npz' (or give the .pscore score itself)"


def _load_saved(path: str, kind: str, hint: str, load, other: tuple[str, str, str] | None = None):
    """``load(path)`` for a saved .npz of ``kind``, or a PercscoreError that says what the
    file is instead: only a regular file is opened (percscore.io.check_regular_file);
    anything but a zip archive is refused from its first bytes, before numpy reads it
    (numpy takes other files for pickles, and says so); an archive without the arrays of
    ``kind`` says which it lacks, or, where it holds ``other`` = (array, its kind, the
    command that reads it), that it is one of those."""
    import zipfile

    from percscore.errors import Diagnostic, PercscoreError
    from percscore.io import InputFileError, check_regular_file, starts_as_npz

    try:
        check_regular_file(path)
    except InputFileError as e:
        raise InputFileError(e.message.replace("no such file", f"no such {kind} file"), hint, file=path) from None
    if not starts_as_npz(path):
        score = str(path).lower().endswith(".pscore")
        raise PercscoreError(Diagnostic(path, 0, 0, f"a score, not a saved {kind}" if score
                                        else f"not a readable percscore {kind}: not an .npz archive",
                                        hint=("render a score directly with 'percscore render FILE -o out.mp4'; "
                                              if score and kind == "performance" else "") + hint))
    try:
        return load(path)
    except KeyError as e:
        if other is not None:
            try:
                import numpy as np

                with np.load(path, allow_pickle=False) as z:
                    if other[0] in z.files:
                        raise PercscoreError(Diagnostic(path, 0, 0, f"a saved {other[1]}, not a {kind}",
                                                        hint=f"{other[2]}; {hint}")) from None
            except (ValueError, OSError, zipfile.BadZipFile):
                pass
        missing = str(e).split(" is not a file")[0].strip("'\"")
        raise PercscoreError(Diagnostic(path, 0, 0, f"not a readable percscore {kind} (it has no {missing!r} array)",
                                        hint=hint)) from None
    except (ValueError, TypeError, OSError, zipfile.BadZipFile) as e:
        raise PercscoreError(Diagnostic(path, 0, 0, f"not a readable percscore {kind} ({e})", hint=hint)) from None


def load_performance(path: str):
    """The :class:`~percscore.types.Performance` saved at ``path`` (an .npz from ``render
    --perf`` or ``simulate -o``), or a PercscoreError that says what the file is instead
    (see :func:`_load_saved`)."""
    from percscore.types import Performance

    return _load_saved(path, "performance", PERFORMANCE_HINT, Performance.load,
                       other=("impact_point", "trajectory", "'percscore plot' and 'percscore analyze' read it"))


def load_trajectory(path: str):
    """The :class:`~percscore.types.TipTrajectory` saved at ``path`` (an .npz from
    ``percscore trajectory``), or a PercscoreError that says what the file is instead."""
    from percscore.types import TipTrajectory

    return _load_saved(path, "trajectory", TRAJECTORY_HINT, TipTrajectory.load,
                       other=("geom_pos", "performance", "'percscore video', 'synth' and 'play' read it"))
