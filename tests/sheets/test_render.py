"""SVG / PDF output: deterministic, paged, and the music font really drawn."""

from __future__ import annotations

import io
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image
from pypdf import PdfReader

from percscore.sheets import render, write_sheet
from percscore.sheets.engrave import engrave

from .conftest import make_timeline


def _ink(png: bytes) -> int:
    a = np.asarray(Image.open(io.BytesIO(png)).convert("L"))
    return int((a < 128).sum())


def test_svg_is_identical_on_two_runs(tmp_path, rich_timeline):
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    write_sheet([rich_timeline], a)
    write_sheet([rich_timeline], b)
    assert a.read_bytes() == b.read_bytes()
    text = a.read_text()
    assert "verovio.org" not in text.split("</desc>", 1)[1]  # no footer
    assert 'class="legend"' in text


def test_metronome_note_is_outlined_and_drawn(rich_timeline):
    """The pitfall: the note of '♩ = 96' is music-font text that cairo cannot draw."""
    raw_pages = render.svg_pages(render.musicxml_bytes(engrave(rich_timeline)), legend=False)
    svg = raw_pages[0]
    assert 'font-family="Leipzig"' not in svg  # no music-font text left
    assert svg.count('class="music-glyph"') == 2  # two metronome marks (96, 120)
    # Remove the outlined glyphs: the page loses ink, so cairo did draw them.
    import re

    bare = re.sub(r'<g class="music-glyph">.*?</g>', "", svg)
    lost = _ink(render.png_bytes(svg)) - _ink(render.png_bytes(bare))
    assert lost > 200  # two note heads with stems at 1240 px page width


def test_pdf_book_pages(tmp_path, rich_timeline):
    # 40 bars of eighths need two pages at the sheet's staff size.
    long = make_timeline([{"q": 0.5, "drum": "29" if i % 3 else "26"} for i in range(8 * 40)], title="Long one")
    out = tmp_path / "book.pdf"
    write_sheet([rich_timeline, long, rich_timeline], out)
    reader = PdfReader(str(out))
    assert len(reader.pages) == 1 + 2 + 1
    for page in reader.pages:
        assert len(page.get_contents().get_data()) > 2000  # drawn, not blank
        w, h = float(page.mediabox.width), float(page.mediabox.height)
        assert abs(w - 595.3) < 1.5 and abs(h - 841.9) < 1.5  # A4 in points
    assert "Long one" in reader.pages[1].extract_text()
    assert "Long one" not in reader.pages[2].extract_text()  # the title is on the first page only
    # Same input, same bytes.
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    write_sheet([rich_timeline], a)
    write_sheet([rich_timeline], b)
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="pdftoppm not installed")
def test_pdf_page_rasterises_with_ink(tmp_path, rich_timeline):
    out = tmp_path / "one.pdf"
    write_sheet([rich_timeline], out)
    subprocess.run(["pdftoppm", "-png", "-r", "50", "-f", "1", "-l", "1", str(out), str(tmp_path / "pg")], check=True)
    png = next(tmp_path.glob("pg*.png")).read_bytes()
    assert _ink(png) > 1000


def test_svg_pages_get_numbered_files(tmp_path):
    long = make_timeline([{"q": 0.5} for _ in range(8 * 40)])
    written = write_sheet([long], tmp_path / "long.svg")
    assert [p.name for p in written] == ["long-1.svg", "long-2.svg"]
    assert all(p.exists() for p in written)
