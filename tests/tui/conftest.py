"""Fixtures for the preview tests: small scores written to a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest
from .tui_helpers import SHORT_SCORE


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
