"""Positions are exact whatever the tuplet or roll, and strokes are whole Strokes.

The scheduler counts integer ticks (constants.TICKS_PER_QUARTER) and falls back to a
Fraction of ticks for a position that is not a whole tick; either way each time is the
closed form evaluated on the exact position, rounded once.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

from percscore import dsl
from percscore.dsl import constants as C
from percscore.types import Stroke


def test_a_seventeen_tuplet_is_not_whole_ticks_and_is_still_exact():
    assert (C.TICKS_PER_QUARTER * 16) % 17 != 0  # the case the fallback exists for
    tl = dsl.compile_text("tempo 60 tuplet 17:16 { " + "R16 " * 17 + "} R4")
    for k, s in enumerate(tl.strokes[:17]):
        q = Fraction(k, 4) * Fraction(16, 17)
        assert s.offset_q == float(q)
        assert s.time_s == 60.0 * float(q) / 60.0  # constant tempo: t = 60·q/bpm
        assert s.written_q == float(Fraction(1, 4) * Fraction(16, 17))
    assert tl.strokes[17].offset_q == 4.0 and tl.strokes[17].time_s == 4.0


def test_a_roll_of_23_strokes_has_exact_subdivisions():
    tl = dsl.compile_text("tempo 60 roll R1 at 5.75/s R4")  # 4 s x 5.75/s = 23 strokes
    roll = [s for s in tl.strokes if s.roll]
    assert len(roll) == 23
    for k, s in enumerate(roll):
        q = Fraction(4 * k, 23)
        assert s.offset_q == float(q) and s.time_s == 60.0 * float(q) / 60.0
    assert tl.strokes[-1].offset_q == 4.0


def test_exponential_ramp_time_is_the_closed_form_on_the_exact_position():
    import math

    tl = dsl.compile_text("tempo 60 accel to 120 over 1 bar exp tuplet 7:4 { " + "R8 " * 7 + "} R4")
    L, r = 4.0, 2.0
    for k, s in enumerate(tl.strokes[:7]):
        u = float(Fraction(k, 2) * Fraction(4, 7))
        assert s.time_s == 60.0 * L / (60.0 * math.log(r)) * (1.0 - r ** (-u / L))


def test_compiled_strokes_equal_constructed_strokes():
    tl = dsl.compile_text("drum A 29in F2 drum B 26in C3 p cresc to ff over 1 bar >R8c@A L@B R L R4 L |")
    names = [f.name for f in dataclasses.fields(Stroke)]
    for s in tl.strokes:
        assert type(s) is Stroke and list(vars(s)) == names
        assert Stroke(**{n: getattr(s, n) for n in names}) == s
