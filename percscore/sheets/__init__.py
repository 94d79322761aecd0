"""Exercise sheets: engraving (music21), rendering (verovio), MIDI, and MusicXML import.

Entry points:

* :func:`write_sheet` — one or more compiled exercises -> ``.pdf`` / ``.svg`` /
  ``.musicxml`` (``.xml``, ``.mxl``) / ``.mid``, chosen by the file extension;
* :func:`write_midi` — scored MIDI, or MIDI at the simulated impact times;
* :func:`import_part` — a timpani part in MusicXML -> ``.pscore`` text.

See docs/sheets.md for the notation used on the sheets.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from percscore.errors import PercscoreError
from percscore.io import atomic_write_bytes, atomic_write_text
from percscore.sheets.midi import write_midi
from percscore.types import Timeline

__all__ = ["write_sheet", "write_midi", "import_part", "SHEET_FORMATS"]

SHEET_FORMATS: tuple[str, ...] = (".pdf", ".svg", ".musicxml", ".xml", ".mxl", ".mid", ".midi")


def write_sheet(timelines: Sequence[Timeline], out_path: str | Path, *, staff: str = "timpani") -> list[Path]:
    """Engrave ``timelines`` and write them to ``out_path`` (format from its extension).

    ``.pdf``: all exercises in one book, each starting on a new page, the symbol legend
    at the foot of each exercise's first page.  ``.svg``: one file per page; with one
    page it is ``out_path`` itself, otherwise ``NAME-1.svg``, ``NAME-2.svg``, ... (and
    ``NAME-EXERCISE-PAGE.svg`` for several exercises).  ``.musicxml``/``.xml``/``.mxl``
    and ``.mid``: one exercise per file; several exercises get ``NAME-1.EXT``, ... .
    ``staff``: ``"timpani"`` (bass clef, pitched) or ``"percussion"`` (one line).

    Returns the paths written.  Raises PercscoreError for an unknown extension or an
    empty input.
    """
    from percscore.sheets import engrave as eng
    from percscore.sheets import render

    out = Path(out_path)
    ext = out.suffix.lower()
    if ext not in SHEET_FORMATS:
        raise PercscoreError(f"cannot write '{out}': choose a file ending in {', '.join(SHEET_FORMATS)}")
    if staff not in eng.STAFF_KINDS:
        raise PercscoreError(f"unknown staff '{staff}': choose {' or '.join(eng.STAFF_KINDS)}")
    if not timelines:
        raise PercscoreError("no exercise to engrave")
    many = len(timelines) > 1

    def numbered(i: int, suffix: str = "") -> Path:
        return out.with_name(f"{out.stem}-{i}{suffix}{out.suffix}") if many else out

    written: list[Path] = []
    if ext in (".mid", ".midi"):
        for i, tl in enumerate(timelines, 1):
            write_midi(tl, numbered(i))
            written.append(numbered(i))
        return written
    xmls = [render.musicxml_bytes(eng.engrave(tl, staff=staff)) for tl in timelines]
    if ext in (".musicxml", ".xml"):
        for i, x in enumerate(xmls, 1):
            atomic_write_bytes(numbered(i), x)
            written.append(numbered(i))
    elif ext == ".mxl":
        for i, x in enumerate(xmls, 1):
            atomic_write_bytes(numbered(i), render.mxl_bytes(x))
            written.append(numbered(i))
    elif ext == ".svg":
        for i, x in enumerate(xmls, 1):
            pages = render.svg_pages(x)
            for k, svg in enumerate(pages, 1):
                if many:
                    p = out.with_name(f"{out.stem}-{i}-{k}.svg") if len(pages) > 1 else numbered(i)
                else:
                    p = out.with_name(f"{out.stem}-{k}.svg") if len(pages) > 1 else out
                atomic_write_text(p, svg)
                written.append(p)
    else:  # .pdf
        pages = [svg for x in xmls for svg in render.svg_pages(x)]
        atomic_write_bytes(out, render.pdf_bytes(pages))
        written.append(out)
    return written


def import_part(path: str | Path, *, part: str | None = None) -> str:
    """A timpani part in MusicXML (``.musicxml``/``.xml``/``.mxl``) as ``.pscore`` text.

    ``part``: the part's name or id when the file has several (default: the first part
    whose name mentions timpani, else the only part).  What the .pscore cannot say is
    listed in ``#`` comments at the top of the text and emitted as Python warnings
    (:class:`percscore.sheets.importer.ImportWarning_`).
    """
    from percscore.sheets.importer import import_part as _imp

    return _imp(path, part=part)
