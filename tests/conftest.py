"""Project-wide pytest options.

``--update-goldens`` rewrites golden files instead of comparing against them (run it
deliberately after a change of output, then review the diff; CI never passes it).
Golden tests of every stage take the ``update_goldens`` fixture.
"""

from __future__ import annotations

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update-goldens", action="store_true", default=False,
                     help="rewrite golden files under tests/goldens/ instead of comparing")


@pytest.fixture
def update_goldens(request: pytest.FixtureRequest) -> bool:
    """True when the run was asked to rewrite golden files."""
    return bool(request.config.getoption("--update-goldens"))
