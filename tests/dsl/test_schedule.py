"""The scheduler puts every stroke at the right instant, with the right attributes."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from scipy.integrate import quad

from percscore import dsl, instrument
from percscore.errors import PercscoreError
from percscore.types import dynamic_intensity


def tl(text: str, **kw):
    return dsl.compile_text(text, "t.pscore", **kw)


def times(t):
    return [s.time_s for s in t.strokes]


def test_constant_tempo_quarters():
    t = tl("tempo 90\nR4 L R L | R L R L |")
    assert times(t) == pytest.approx([i * 60 / 90 for i in range(8)], abs=1e-12)
    assert t.duration_s == pytest.approx(8 * 60 / 90)
    assert [s.hand for s in t.strokes] == list("RLRLRLRL")
    assert [(s.bar, s.beat) for s in t.strokes[:5]] == [(1, 1), (1, 2), (1, 3), (1, 4), (2, 1)]
    assert [b.time_s for b in t.bars] == pytest.approx([0, 4 * 60 / 90])
    assert all(s.duration_s == pytest.approx(60 / 90) for s in t.strokes)


def test_dotted_quarter_beat_unit_in_six_eight():
    t = tl("tempo 4.=60 meter 6/8\nR8 L R L R L | R4. L4. |")
    # a dotted quarter lasts 1 s, so an eighth lasts 1/3 s
    assert times(t) == pytest.approx([k / 3 for k in range(6)] + [2.0, 3.0])
    assert t.tempo_bpm == pytest.approx(90)  # quarter-note bpm
    assert [s.beat for s in t.strokes[:6]] == pytest.approx([1, 2, 3, 4, 5, 6])
    assert t.bars[0].meter == (6, 8) and t.bars[0].beats == 6


def test_durations_carry_forward_and_dots():
    t = tl("R8 L R4. L8 R4 | R1 |")
    assert [s.written_q for s in t.strokes] == [0.5, 0.5, 1.5, 0.5, 1.0, 4.0]
    assert [s.offset_q for s in t.strokes] == [0, 0.5, 1.0, 2.5, 3.0, 4.0]


def test_rests_take_time_and_count_in_the_previous_interval():
    t = tl("tempo 60\nR4 z4 L4 z8 R8 | R1 |")
    assert times(t) == pytest.approx([0, 2, 3.5, 4])
    assert t.strokes[0].duration_s == pytest.approx(1.0)  # its written value, not to the next stroke


def _quad_time(bpm_of_q, q):
    return quad(lambda x: 60.0 / bpm_of_q(x), 0, q, limit=200, epsabs=1e-12, epsrel=1e-12)[0]


@pytest.mark.parametrize("curve", ["linear", "exp"])
def test_accelerando_lands_every_stroke_at_the_integrated_instant(curve):
    # 1 bar at 60, then accel 60 -> 120 over 2 bars of 4/4 (8 quarters), then 120.
    t = tl(f"tempo 60\nR8 L R L R L R L |\naccel to 120 over 2 bars {curve}\n"
           "R8 L R L R L R L | R L R L R L R L |\nR8 L R L R L R L |")

    def bpm(q):
        if q < 4:
            return 60.0
        u = min((q - 4) / 8, 1.0)
        return 60 + 60 * u if curve == "linear" else 60 * 2 ** u

    expected = [_quad_time(bpm, 0.5 * k) for k in range(32)]
    assert times(t) == pytest.approx(expected, abs=1e-9)
    assert t.strokes[-1].tempo_bpm == pytest.approx(120)
    # The closed forms: total time of the ramp = 60 L ln(b1/b0)/(b1-b0) (linear) or
    # 60 L (1 - b0/b1)/(b0 ln(b1/b0)) (exp), L = 8 quarters.
    ramp = t.bars[3].time_s - t.bars[1].time_s
    closed = 60 * 8 * math.log(2) / 60 if curve == "linear" else 60 * 8 * (1 - 0.5) / (60 * math.log(2))
    assert ramp == pytest.approx(closed, rel=1e-12)


def test_rit_and_tempo_points():
    t = tl("tempo 120\nR4 L R L |\nrit 100 to 60 over 4 beats\nR L R L |\ntempo 90 R L R L |")
    pts = [(p.beat, p.bpm) for p in t.tempo]
    assert pts == [(0, 120), (4, 100), (8, 60), (8, 90)] or pts == [(0, 120), (4, 100), (8, 90)]
    b = [p for p in t.tempo if p.beat == 4][0]
    assert b.time_s == pytest.approx(2.0)
    # in the rit, stroke at beat 4 + x: time 2 + 60*4/(60-100)*ln(bpm(x)/100)
    s = t.strokes[5]
    x = 1.0
    bpm = 100 - 40 * x / 4
    assert s.time_s == pytest.approx(2.0 + 60 * 4 / (60 - 100) * math.log(bpm / 100))
    assert s.tempo_bpm == pytest.approx(bpm)
    assert t.strokes[8].tempo_bpm == 90


def test_accel_cut_short_by_an_immediate_tempo():
    t = tl("tempo 60 accel to 120 over 2 bars R4 L R L | tempo 60 R L R L |")
    assert t.strokes[4].tempo_bpm == 60
    assert t.strokes[5].time_s - t.strokes[4].time_s == pytest.approx(1.0)


def test_triplets_and_tuplets():
    t = tl("tempo 60\ntriplet { R8 L R } tuplet 5:4 { L16 R L R L } R4 L4 |")
    assert times(t)[:3] == pytest.approx([0, 1 / 3, 2 / 3])
    assert times(t)[3:8] == pytest.approx([1 + k / 5 for k in range(5)])
    assert t.strokes[0].tuplet == (3, 2) and t.strokes[3].tuplet == (5, 4) and t.strokes[8].tuplet is None
    assert t.strokes[0].written_q == pytest.approx(1 / 3)
    # a tuplet does not change the duration carried forward
    assert t.strokes[8].written_q == 1.0


def test_repeats_and_patterns_before_definition():
    t = tl("repeat 3 { groove | }\npattern groove { R8 L R R L R L L }")
    assert len(t.strokes) == 24
    assert "".join(s.hand for s in t.strokes[:8]) == "RLRRLRLL"
    assert [s.bar for s in t.strokes[::8]] == [1, 2, 3]


def test_roll_subdivision_alternates_and_shares_an_id():
    t = tl("tempo 60\nroll R2 z2 | roll L1 at 16 | roll R4 at 8/s z2. |")
    r0 = [s for s in t.strokes if s.roll_id == 0]
    r1 = [s for s in t.strokes if s.roll_id == 1]
    r2 = [s for s in t.strokes if s.roll_id == 2]
    assert len(r0) == 16  # a half note of 32nds
    assert "".join(s.hand for s in r0) == "RL" * 8
    assert [s.time_s for s in r0] == pytest.approx([k * 0.125 for k in range(16)])
    assert all(s.roll and s.written_q == 2.0 for s in r0)
    assert len(r1) == 16 and r1[0].hand == "L"
    assert len(r2) == 8  # 1 s at 8 strokes per second
    assert not t.strokes[-1].roll or t.strokes[-1].roll_id == 2


def test_auto_sticking_continues_from_written_hands():
    t = tl("R4 4 4 L4 | 4 4 sticking L 4 4 |")
    assert "".join(s.hand for s in t.strokes) == "RLRLRLLR"


def test_modes_locations_per_stroke_and_by_directive():
    t = tl("mode staccato location rim\nR4 >L ^R4c -L | ~R *L .R4o L |")
    assert [s.mode for s in t.strokes] == ["staccato", "accent", "vertical-accent", "tenuto",
                                           "legato", "piston", "staccato", "staccato"]
    assert [s.location for s in t.strokes] == ["rim", "rim", "center", "rim", "rim", "rim", "one-third", "rim"]


def test_dynamics_steps_hairpins_and_single_stroke_marks():
    t = tl("p R4 L R L | cresc to ff over 1 bar R L R L | R!pp L R L |")
    ins = [s.intensity for s in t.strokes]
    p, ff = dynamic_intensity("p"), dynamic_intensity("ff")
    assert ins[:4] == pytest.approx([p] * 4)
    assert ins[4:8] == pytest.approx([p + (ff - p) * k / 4 for k in range(4)])
    assert ins[8] == pytest.approx(dynamic_intensity("pp")) and ins[9] == pytest.approx(ff)
    assert [s.dynamic for s in t.strokes[4:8]] == ["p", "mp", "mf", "f"]
    assert all(0 <= x <= 1 for x in ins)


def test_default_dynamic_is_mf():
    assert tl("R1 |").strokes[0].dynamic == "mf"


def test_drums_by_declaration_directive_and_stroke():
    t = tl("drum low 29in F2\ndrum high 26in C3\nR4 L@high drum high R L |")
    assert [s.drum for s in t.strokes] == ["low", "high", "high", "high"]
    assert t.drum("high").frequency_hz == pytest.approx(instrument.pitch_frequency("C3"))
    assert t.drum("low").size_in == 29


def test_default_drum_when_none_declared():
    t = tl("R1 |")
    assert [(d.id, d.size_in, d.pitch) for d in t.drums] == [("T", 29, "F2")]


def test_header_fields(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lib.lib").write_bytes(_a_library())
    t = dsl.compile_text('title "T" composer "C" seed 42 performer height 1.82 mass 77\n'
                         'setup low-right library "lib.lib" grip german\nR1 |',
                         "score.pscore", base_dir=tmp_path)
    assert (t.title, t.composer, t.seed, t.grip, t.setup) == ("T", "C", 42, "german", "low-right")
    assert (t.performer_height_m, t.performer_mass_kg, t.performer_seat_m) == (1.82, 77, None)
    assert t.library == "lib.lib"
    seated = dsl.compile_text("performer seat 0.6 height 1.7 grip german\nR1 |", "score.pscore")
    assert (seated.performer_seat_m, seated.performer_height_m) == (0.6, 1.7)
    assert dsl.timeline_document(seated)["performer"] == {"height_m": 1.7, "mass_kg": 70.0, "seat_m": 0.6}
    assert t.strokes[0].grip == "german"


def test_defaults_of_an_empty_header():
    t = tl("R1 |")
    assert (t.title, t.grip, t.seed, t.setup, t.meter, t.tempo_bpm) == ("t", "french", 0, "low-left", (4, 4), 80)
    assert (t.performer_height_m, t.performer_mass_kg, t.library) == (1.75, 70.0, None)


def test_library_is_relative_to_the_score(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ex").mkdir()
    (tmp_path / "ex" / "g.lib").write_bytes(_a_library())
    (tmp_path / "ex" / "s.pscore").write_text('library "g.lib"\nR1 |')
    assert dsl.compile_file("ex/s.pscore").library == "ex/g.lib"


def _a_library() -> bytes:
    """The bytes of a gesture library (the bundled one): the compiler checks that the
    file a score names is an archive."""
    from percscore.gestures.library import bundled_path

    return bundled_path().read_bytes()


def test_grip_change_mid_score():
    t = tl("R4 L R L | grip german R L R L |")
    assert [s.grip for s in t.strokes] == ["french"] * 4 + ["german"] * 4
    assert t.grip == "french"


def test_meter_change_at_a_bar():
    t = tl("R4 L R L | meter 3/4 R L R | R L R |")
    assert [b.meter for b in t.bars] == [(4, 4), (3, 4), (3, 4)]
    assert [s.bar for s in t.strokes] == [1] * 4 + [2] * 3 + [3] * 3


def test_bars_are_implied_without_bar_lines():
    t = tl("meter 3/4 R4 L R L R L R")
    assert [s.bar for s in t.strokes] == [1, 1, 1, 2, 2, 2, 3]


def test_include_relative_to_the_including_file(tmp_path: Path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "a.pscore").write_text('include "b.pscore"\npattern a { b b }')
    (tmp_path / "parts" / "b.pscore").write_text("pattern b { R8 L }")
    main = tmp_path / "main.pscore"
    main.write_text('include "parts/a.pscore"\na a |')
    t = dsl.compile_file(main)
    assert len(t.strokes) == 8


def test_source_positions():
    t = tl("tempo 60\n  R4 >L8c\n")
    assert [(s.line, s.col) for s in t.strokes] == [(2, 3), (2, 6)]


def test_fast_hand_warning_once_per_run():
    t = tl("tempo 240 meter 2/4\nR16 R R R R R R R |")  # one hand, 16 strokes/s
    assert len(t.warnings) == 1
    assert "right hand strikes 16.0 times a second" in t.warnings[0].message
    ok = tl("tempo 120\nR16 L R L R L R L R L R L R L R L |")  # 4 per second per hand
    assert not ok.warnings


def test_drum_travel_warning():
    four = "drum a 32in D2 drum b 29in F2 drum c 26in Bb2 drum d 23in D3\n"
    t = tl(four + "tempo 100 R4@a R@d z2 |")  # 1.43 m in 0.6 s: 3.6 m/s at the peak
    (w,) = t.warnings
    assert "hand R must move 1.43 m from drum 'a' to drum 'd'" in w.message and "peak 3.6 m/s" in w.message
    assert (w.line, w.col) == (2, 16)
    with pytest.raises(PercscoreError, match="peak 14.7 m/s, over the 5.0 m/s limit"):
        tl(four + "tempo 200 R16@a z16 R16@d z16 z2. |")
    near = tl("drum a 29in F2 drum b 26in C3\ntempo 60 R4@a L@b R@a L@b |")
    assert not near.warnings


def test_stroke_limit(write_score):
    with pytest.raises(PercscoreError) as e:
        tl("repeat 1000 { repeat 300 { R32 } }")
    assert "the limit is 200000" in e.value.format()


def test_deterministic_document():
    from percscore import pipeline
    from percscore.io import canonical_json

    text = "tempo 90 cresc to ff over 2 bars roll R1 | triplet { R8 L R } R2. |"
    a = canonical_json(pipeline.compiled_document(tl(text), None))
    b = canonical_json(pipeline.compiled_document(tl(text), None))
    assert a == b


def test_timeline_document_has_the_design_fields():
    from percscore import pipeline

    doc = pipeline.compiled_document(tl("drum A 29in F2 R4 L R L |"), None)
    assert {"schema", "title", "grip", "seed", "duration_s", "drums", "strokes", "units"} <= set(doc)
    assert set(doc["drums"][0]) >= {"id", "pitch", "frequency_hz", "size_in"}
    assert set(doc["strokes"][0]) >= {"index", "time_s", "bar", "beat", "hand", "mode", "location",
                                      "drum", "dynamic", "line", "col"}
    assert doc["units"] == [] and doc["schema"] == "percscore.compiled/2"


def test_timeline_round_trips_through_json():
    from percscore.types import Timeline

    t = tl("triplet { R8 L R } roll R2 z4 | R1 |")
    assert Timeline.from_json(t.to_json()) == t
