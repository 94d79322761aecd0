"""Fixtures for the preview tests: small scores on disk and a helper that waits for the
app's background check to catch up with the editor."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest

# Two bars of four strokes on one line, so stroke k (0-based) starts at column 1 + 3k
# (bar line included: "R4 L4 R4 L4 | ..." puts bar 2's first stroke at column 15).
SHORT_SCORE = """\
# preview test score
title "Preview test"
meter 4/4
tempo 120
drum A 29in F2
mode legato location one-third mf
R4 L4 R4 L4 | >R4c .L4r -R4 ~L4
"""
MUSIC_LINE = 7  # 1-based line of the strokes above

# Three strokes: the cheapest score that still exercises physics, sound and the writer.
RENDER_SCORE = """\
title "Render test"
meter 2/4
tempo 150
drum A 29in F2
R8 L8 R4 |
"""


@pytest.fixture
def short_score(tmp_path: Path) -> Path:
    p = tmp_path / "short.pscore"
    p.write_text(SHORT_SCORE, encoding="utf-8")
    return p


@pytest.fixture
def long_score(tmp_path: Path) -> Path:
    """Twenty bars of sixteenths on separate lines: much wider than any terminal."""
    bars = "\n".join(f"R16 L R L R L R L R L R L R L R L |  # bar {b}" for b in range(1, 21))
    p = tmp_path / "long.pscore"
    p.write_text(f'title "Long"\nmeter 4/4\ntempo 100\ndrum A 29in F2\n{bars}\n', encoding="utf-8")
    return p


async def settle(pilot, timeout: float = 20.0) -> None:
    """Wait until the check of the latest edit has finished and its results are shown."""
    app = pilot.app
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        await pilot.pause(0.05)
        if app.checked_generation == app.edit_generation:
            await pilot.pause()
            return
    raise AssertionError(f"check did not finish in {timeout} s (gen {app.edit_generation}, "
                         f"checked {app.checked_generation})")


@pytest.fixture
def settle_app():
    return settle


def run(coro):
    return asyncio.run(coro)
