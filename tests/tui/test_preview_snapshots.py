"""SVG snapshots of the main screen at the smallest supported and a roomy terminal size.

Regenerate on purpose with ``pytest tests/tui/test_preview_snapshots.py --snapshot-update`` and look at the SVGs
(the report pytest-textual-snapshot writes shows old and new side by side).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from .tui_helpers import settle

from percscore.tui.app import PreviewApp

SHOWCASE = Path(__file__).parent / "data" / "showcase.pscore"


async def _ready(pilot) -> None:
    app = pilot.app
    app.editor.cursor_blink = False  # a blinking cursor would make the picture flaky
    await settle(pilot)
    app.editor.cursor_location = (14, 30)  # an L stroke in bar 4, highlighted in the timeline
    await pilot.pause()
    await pilot.pause()


@pytest.mark.parametrize("size", [(80, 24), (120, 40)], ids=["80x24", "120x40"])
def test_main_screen(snap_compare, size: tuple[int, int]) -> None:
    assert snap_compare(PreviewApp(SHOWCASE), terminal_size=size, run_before=_ready)


def test_main_screen_with_an_error(snap_compare, tmp_path: Path) -> None:
    p = tmp_path / "broken.pscore"
    p.write_text(SHOWCASE.read_text(encoding="utf-8").replace("-R4@high", "-R4@hihg"), encoding="utf-8")
    assert snap_compare(PreviewApp(p), terminal_size=(80, 24), run_before=_ready)
