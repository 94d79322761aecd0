"""Fixtures of the notation tests."""

from __future__ import annotations

from pathlib import Path

import pytest



@pytest.fixture
def write_score(tmp_path: Path):
    """Write a score into a temporary folder; returns its path."""

    def _write(text: str, name: str = "score.pscore") -> Path:
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
        return p

    return _write
