"""The timeline and gesture panels' drawing, checked cell by cell."""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np
from .tui_helpers import SHORT_SCORE, settle

from percscore import dsl
from percscore.tui.app import PreviewApp
from percscore.tui.gesture_view import IMPACT_STYLE, GesturePanel, braille_plot
from percscore.tui.timeline_view import CELL, draw, drum_legend, layout


def test_timeline_rows_show_bars_modes_locations_and_dynamics() -> None:
    tl = dsl.compile_text(SHORT_SCORE)
    cols = layout(tl)
    assert [c.bar for c in cols if c.bar] == [1, 2]
    assert [c.x for c in cols] == [0, 1, 4, 7, 10, 13, 14, 17, 20, 23]
    assert all(c.width == CELL for c in cols if c.bar is None)
    rows, _styles = draw(tl, cols)
    text = ["".join(r) for r in rows]
    assert text[0].startswith("│1 ♩=120     │2")
    assert text[1] == "│~o    ~o    │>c    -o    "
    assert text[2] == "│   ~o    ~o │   .r    ~o "
    assert text[3].startswith("│mf")


def test_timeline_names_each_onsets_drum_only_with_several_drums() -> None:
    tl = dsl.compile_text("drum low 29in F2\ndrum high 26in C3\nmeter 2/4\nR4@low L@high | R@high L@low |\n")
    rows, _ = draw(tl, layout(tl))
    assert len(rows) == 5
    assert "".join(rows[4]) == "│1  2  │2  1  "
    assert drum_legend(tl) == "1=low 2=high"
    one = dsl.compile_text("meter 2/4\nR4 L | R L |\n")
    assert len(draw(one, layout(one))[0]) == 4 and drum_legend(one) == ""


def test_braille_plot_of_a_ramp_climbs_from_the_bottom_left_to_the_top_right() -> None:
    ramp = np.linspace(0.0, 1.0, 8)  # 4 cells, 1 row: 2 x 4 dots each
    cells = braille_plot(ramp, 0.0, 1.0, rows=1)[0]
    assert len(cells) == 4
    first, last = ord(cells[0][0]) - 0x2800, ord(cells[-1][0]) - 0x2800
    assert first & 0x40  # left column, bottom dot
    assert last & 0x08  # right column, top dot
    assert not any(m for _, m in cells)
    marked = braille_plot(ramp, 0.0, 1.0, rows=2, marks=np.arange(8) == 5)
    assert [m for _, m in marked[0]] == [False, False, True, False]


def test_gesture_panel_marks_every_impact_of_each_hand(short_score: Path) -> None:
    async def go() -> None:
        app = PreviewApp(short_score, check_debounce_s=0.05)
        async with app.run_test(size=(120, 30)) as pilot:
            await settle(pilot)
            panel = app.query_one(GesturePanel)
            traj = panel.trajectory
            assert traj is not None
            text = panel.render()
            lines = text.split("\n")
            assert len(lines) == 2 * panel.rows_per_hand
            for h, hand in enumerate(traj.hands):
                row = lines[(h + 1) * panel.rows_per_hand - 1]  # a hand's lowest row
                marked = [s for s in row.spans if s.style == IMPACT_STYLE]
                cells = sum(s.end - s.start for s in marked)
                assert cells == int(np.sum(traj.impact_hand == h)) == 4, hand

    asyncio.run(go())
