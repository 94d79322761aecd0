"""Module-scoped renders shared by the sound tests (each render is made once)."""

from __future__ import annotations

from pathlib import Path

import pytest

from . import helpers

from percscore.sound import synthesize

RATE = 48000


@pytest.fixture(scope="session")
def drum_set():
    return helpers.drums()


@pytest.fixture(scope="session")
def solo_thirds(drum_set):
    """One mezzo-forte one-third stroke on each drum, rendered alone: {drum id: samples (N, 2)}."""
    out = {}
    for d in drum_set:
        perf = helpers.performance(drum_set, [helpers.stroke(drum_set, d.id, 0.05, speed=3.0)])
        out[d.id] = synthesize(perf, sample_rate=RATE).samples
    return out


@pytest.fixture(scope="session")
def locations(drum_set):
    """The same stroke on the 26" drum at center, one-third and rim (r/R 0, 2/3, 0.93)."""
    out = {}
    for name, rr in (("center", 0.0), ("one-third", 2 / 3), ("rim", 0.93)):
        perf = helpers.performance(drum_set, [helpers.stroke(drum_set, "d26", 0.05, speed=4.0, r_over_R=rr)])
        out[name] = synthesize(perf, sample_rate=RATE).samples
    return out


SCORES = Path(__file__).parent / "scores"


def _simulate(name: str):
    from percscore import dsl, gestures, physics

    timeline = dsl.compile_file(SCORES / name)
    _, trajectory = gestures.build(timeline)
    return physics.simulate(timeline, trajectory)


@pytest.fixture(scope="session")
def chain():
    """The real chain on the four-drum test score: compile -> gestures -> MuJoCo physics."""
    return _simulate("chain.pscore")


@pytest.fixture(scope="session")
def chain_outer():
    """The real chain on the two outer drums (32", 23") of the set."""
    return _simulate("chain-outer.pscore")
