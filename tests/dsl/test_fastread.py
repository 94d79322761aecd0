"""The fast reader gives lark's AST, spans included, or gives up (then lark parses).

Its contract (percscore/dsl/fastread.py): for any text, ``fastread.read`` returns either
exactly the items the lark parser and its builder make, or None.  Checked on the
examples and the benchmark score (where it must not give up: that is its reason to
exist) and on generated token soup and mutated examples (where it may give up, but never
disagree).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from percscore.bench.scenarios import compile_score, exercise
from percscore.dsl import fastread
from percscore.dsl.parser import parse_text
from percscore.dsl.report import Reporter

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SOURCES = {p.name: p.read_text(encoding="utf-8") for p in sorted(EXAMPLES.rglob("*.pscore"))}
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def parsed(text: str, fast: bool):
    """The AST (None when it did not parse) and every diagnostic, as printed."""
    rep = Reporter()
    score = parse_text(text, "f.pscore", rep, fast=fast)
    return (None if score is None else score.items), [(d.severity, d.format()) for d in rep.diagnostics]


def read_fast(text: str) -> bool:
    """Whether the fast reader reads the text (instead of giving up)."""
    rep = Reporter()
    rep.add_source("f.pscore", text)
    return fastread.read(text, "f.pscore", rep) is not None


def agree(text: str) -> bool:
    """True when the fast reader read the text; either way parse_text's result (AST and
    diagnostics) is lark's."""
    assert parsed(text, fast=True) == parsed(text, fast=False), text
    return read_fast(text)


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_examples_are_read_fast_and_identically(name):
    assert agree(SOURCES[name])


def test_benchmark_scores_are_read_fast_and_identically():
    assert agree(compile_score(400))
    assert agree(exercise(20))


@pytest.mark.parametrize("text", [
    'title "a#b"  composer "x" # comment\nmeter 6/8 tempo 4.=60 seed 3 setup low-right',
    "drum A 29in F2 drum B 26in C3 drum A R4@B!ff L8.c@A |R|L|",
    "drum\nlow\n32in\nD2\nperformer height 1.8 mass 70 height 1.7 R",
    "mode title sticking roll location c dynamic ff grip german",
    "accel to 100 over 2 bars exp exp rit 90 to 60 over 1.5 beats linear",
    "cresc to to over 2 bars dim pp over 3 beat cresc to-x over 1 bar cresc tofu over 1 bar",
    "roll R4 at 16 roll L2. at 12/s roll R at-x",
    "repeat 3{R8 L}triplet{R L R}tuplet 5:4 { R16 L R L R } pattern p { R4 } p",
    "R4#c\nL\t. - > ^ * ~ 8 16. z z4. z32 at to over",
])
def test_corners_read_as_lark_reads_them(text):
    assert agree(text)


@pytest.mark.parametrize("text", [
    "roll R at 7", "tuplet 0:2 { R }", "tempo 3=60", "R4|}", "{", "R4{", "R5 R4 {",
    "accel to 100 over 2bars", "meter 4/4x", "R4 L\x0bR", 'title "x', "accel tofu 100 over 1 bar",
])
def test_what_the_grammar_rejects_goes_to_lark(text):
    assert not agree(text)


@pytest.mark.parametrize("text", ["R5", "R4 L4x R", "z. z4", "R4!fff |", "roll R5 at 16", "R4 L R L | " * 50 + "R5"])
def test_typos_in_strokes_are_reported_by_the_fast_reader_as_lark_reports_them(text):
    assert agree(text)
    assert any(sev == "error" for sev, _ in parsed(text, fast=True)[1])


ATOMS = [
    "R", "L", "R4", "L8.", ">R8c", "^L16r", ".R", "-L2", "*R1", "~R4o", "z4", "z8.", "z", "|", "{", "}",
    "repeat", "triplet", "tuplet", "3:2", "pattern", "roll", "at", "32", "14/s", "accel", "rit",
    "to", "over", "bars", "beats", "exp", "linear", "cresc", "dim", "mode", "location", "dynamic",
    "drum", "grip", "sticking", "tempo", "meter", "4/4", "6/8", "title", '"x"', "include",
    "seed", "performer", "height", "mass", "seat", "setup", "low-left", "library", "A", "B", "29in",
    "F2", "F#3", "p", "mf", "ff", "staccato", "rim", "german", "0", "-1", "4.=60", "120", "1.5",
    "@A", "!ff", "R4@A!ff", "#", "\n", " ", "\t", "R5", "2", "8.", "...",
]


@FUZZ
@given(st.lists(st.sampled_from(ATOMS), max_size=40), st.sampled_from([" ", "", "\n"]))
def test_token_soup_never_disagrees(atoms, sep):
    agree(sep.join(atoms))


@FUZZ
@given(st.sampled_from(sorted(SOURCES)), st.integers(0, 10 ** 6), st.text(max_size=4))
def test_mutated_examples_never_disagree(name, where, insert):
    text = SOURCES[name]
    i = where % (len(text) + 1)
    agree(text[:i] + insert + text[i:])
    agree(text[:i] + text[i + 1:])
