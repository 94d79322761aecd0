"""Fixtures of the gesture-stage tests: the bundled library and every example score
compiled and planned once per session (helpers live in gesture_helpers.py)."""

from __future__ import annotations

import pytest

from .gesture_helpers import EXAMPLES


@pytest.fixture(scope="session")
def lib():
    from percscore.gestures.library import bundled

    return bundled()


@pytest.fixture(scope="session")
def planned_examples():
    """{name: (timeline, PlanResult)} for every example score."""
    from percscore.dsl import compile_file
    from percscore.gestures.plan import make_plan

    out = {}
    for p in EXAMPLES:
        tl = compile_file(p)
        out[p.stem] = (tl, make_plan(tl))
    return out
