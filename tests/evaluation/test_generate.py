"""The held-out score generator: deterministic, playable (clean under check), and covering
what the physics targets must hold on (text and compiled timelines only: fast)."""

from __future__ import annotations

import re
from collections import Counter

import pytest

from percscore import dsl, instrument
from percscore.cli.main import main
from percscore.evaluation.generate import TEMPO_RANGE, generate, generate_scores
from percscore.types import LOCATIONS, MODES

SEED = 2024   # not a seed anything was tuned on
N = 40


@pytest.fixture(scope="module")
def scores():
    return generate_scores(N, SEED)


@pytest.fixture(scope="module")
def timelines(scores):
    return [dsl.compile_text(text, f"{name}.pscore") for name, text in scores]


def test_same_n_and_seed_give_the_same_bytes(scores):
    again = generate_scores(N, SEED)
    assert [t.encode() for _, t in again] == [t.encode() for _, t in scores]
    assert [n for n, _ in again] == [n for n, _ in scores]
    # a prefix does not depend on how many scores were asked for
    assert generate_scores(7, SEED) == scores[:7]
    other = generate_scores(N, SEED + 1)
    assert sum(a[1] == b[1] for a, b in zip(other, scores)) == 0
    assert len({n for n, _ in scores}) == N   # names are distinct (they name files)


def test_every_generated_score_passes_check(tmp_path, scores, capsys):
    paths = []
    for name, text in scores:
        p = tmp_path / f"{name}.pscore"
        p.write_text(text, encoding="utf-8")
        paths.append(str(p))
    assert main(["check", "--strict", *paths]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    assert out.out.count(": ok") == N


def test_refused_candidates_are_check_diagnostics_and_counted():
    g = generate(N, SEED)
    assert len(g.scores) == N and len(g.attempts) == N
    assert sum(g.attempts) == N + len(g.rejections)
    for r in g.rejections:
        assert re.match(r"^.+\.pscore:\d+:\d+: (error|warning): ", r.message), r.message
    assert g == generate(N, SEED)


def _beat_tempo(tl) -> float:
    # Timeline.tempo_bpm is in quarters a minute; a 6/8 mark is of the dotted quarter
    return tl.tempo_bpm / 1.5 if tl.meter == (6, 8) else tl.tempo_bpm


def test_covers_modes_grips_seats_drums_meters_tempi(timelines, scores):
    modes = {s.mode for tl in timelines for s in tl.strokes}
    assert modes == set(MODES)
    assert {s.location for tl in timelines for s in tl.strokes} == set(LOCATIONS)
    assert {tl.grip for tl in timelines} == {"french", "german"}
    seated = Counter((tl.grip, tl.performer_seat_m is not None) for tl in timelines)
    assert seated[("german", True)] >= 5 and seated[("german", False)] >= 5 and seated[("french", False)] >= 10
    assert seated[("french", True)] >= 3
    # the seated French scores are on several drum counts, not one
    assert len({len(tl.drums) for tl in timelines if tl.grip == "french" and tl.performer_seat_m}) >= 3
    # the first seven scores of a seed seat German players only
    assert all(tl.performer_seat_m is None for tl in timelines[:7] if tl.grip == "french")
    assert Counter(len(tl.drums) for tl in timelines).keys() == {1, 2, 3, 4}
    assert {tl.meter for tl in timelines} == {(4, 4), (3, 4), (6, 8)}
    assert {tl.setup for tl in timelines} == {"low-left", "low-right"}
    tempi = sorted(_beat_tempo(tl) for tl in timelines)
    lo, hi = TEMPO_RANGE
    assert lo <= tempi[0] and tempi[-1] <= hi
    # spread over the whole range: every sixth of it holds a score
    bins = Counter(min(5, int((t - lo) / (hi - lo) * 6)) for t in tempi)
    assert set(bins) == set(range(6)), tempi
    assert {s.dynamic for tl in timelines for s in tl.strokes} >= {"pp", "ff"}
    assert any("cresc to" in t for _, t in scores) and any("dim to" in t for _, t in scores)


def test_rolls_drum_changes_and_cross_sticking_are_present(timelines):
    rolls = drum_changes = crossed = 0
    crossed_both_orders = set()
    for tl in timelines:
        rolls += len({s.roll_id for s in tl.strokes if s.roll_id is not None})
        x = {p.drum.id: p.center[0] for p in instrument.place_drums(tl.drums, tl.setup)}  # +x: player's right
        last = {}
        for s in tl.strokes:
            if s.hand in last and last[s.hand].drum != s.drum:
                drum_changes += 1
            last[s.hand] = s
        for a, b in zip(tl.strokes, tl.strokes[1:]):
            if a.hand != b.hand and b.time_s - a.time_s <= 0.5:
                r, l_ = (a, b) if a.hand == "R" else (b, a)
                if x[r.drum] < x[l_.drum]:     # the right hand left of the left hand: arms crossed
                    crossed += 1
                    crossed_both_orders.add(a.hand)
    assert rolls >= 10
    assert drum_changes >= 20
    assert crossed >= 5 and crossed_both_orders == {"R", "L"}


def test_scores_are_short(timelines):
    # a few bars: ~5-15 s of music, so a run of both controllers over dozens stays affordable
    ends = [tl.strokes[-1].time_s for tl in timelines]
    assert max(ends) <= 15.0
    assert sorted(ends)[len(ends) // 2] >= 5.0
    assert min(len(tl.strokes) for tl in timelines) >= 4
