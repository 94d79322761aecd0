"""The bench's fixed scenarios are what they claim to be (stroke counts, drums, variety)."""

from __future__ import annotations

import pytest

from percscore import dsl
from percscore.bench import scenarios
from percscore.types import LOCATIONS


@pytest.mark.parametrize("n", [1, 16, 17, 1000])
def test_compile_score_has_the_requested_strokes(n):
    tl = dsl.compile_text(scenarios.compile_score(n), "c.pscore")
    assert len(tl.strokes) == -(-n // scenarios.COMPILE_STROKES_PER_BAR) * scenarios.COMPILE_STROKES_PER_BAR
    assert not tl.warnings


def test_compile_score_is_varied_and_written_out():
    text = scenarios.compile_score(640)
    assert "repeat" not in text  # every stroke is parsed, not expanded
    tl = dsl.compile_text(text, "c.pscore")
    assert {s.mode for s in tl.strokes} == {"legato", "tenuto", "accent", "vertical-accent", "staccato"}
    assert {s.location for s in tl.strokes} == set(LOCATIONS)
    assert {s.drum for s in tl.strokes} == set(scenarios.DRUM_IDS)
    assert len({s.dynamic for s in tl.strokes}) >= 3
    assert len({round(s.tempo_bpm, 3) for s in tl.strokes}) > 2  # the tempo ramps are there


@pytest.mark.parametrize("seconds", [2.0, 60.0])
def test_exercise_lasts_long_enough_on_four_drums_with_both_hands(seconds):
    tl = dsl.compile_text(scenarios.exercise(seconds), "e.pscore")
    assert seconds <= tl.duration_s < seconds + 2.0  # whole bars of 2 s at 120 bpm
    assert {s.hand for s in tl.strokes} == {"R", "L"}
    assert len(tl.drums) == 4
    if seconds >= 12:
        assert {s.drum for s in tl.strokes} == set(scenarios.DRUM_IDS)
    # 4 strokes/s, alternating: each hand plays every 0.5 s
    rights = [s.time_s for s in tl.strokes if s.hand == "R"]
    assert min(b - a for a, b in zip(rights, rights[1:])) == pytest.approx(0.5)
    assert not tl.warnings


def test_scenarios_are_fixed():
    assert scenarios.compile_score(500) == scenarios.compile_score(500)
    assert scenarios.exercise(10) == scenarios.exercise(10)


def test_slice_performance_cuts_frames_impacts_and_timeline():
    from tests.live.live_helpers import make_performance

    from percscore.bench.stages import slice_performance

    perf = make_performance([0.1 * k for k in range(20)], tail_s=0.5)
    cut = slice_performance(perf, 1.0)
    assert cut.t[-1] == pytest.approx(1.0)
    assert len(cut.t) == cut.geom_pos.shape[0] == cut.tip.shape[1] == 251
    assert [i.stroke for i in cut.impacts] == list(range(10))  # impacts at k*0.1 + 0.4 ms up to 1.0 s
    assert cut.timeline.duration_s == pytest.approx(1.0)
    assert len(cut.timeline.strokes) == 11  # strokes at 0.0 ... 1.0 s
