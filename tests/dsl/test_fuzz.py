"""Random and mutated scores only ever end in PercscoreError (never another exception).

Example counts are kept modest so tests/dsl stays fast; the strategies mix plain random
text, text built from the notation's own alphabet (far more likely to get deep into the
compiler) and single/multiple mutations of the example scores.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from percscore import dsl
from percscore.errors import PercscoreError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SOURCES = {p.name: p.read_text(encoding="utf-8") for p in sorted(EXAMPLES.glob("*.pscore"))}

FUZZ = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Pieces of the notation: keywords, strokes, numbers, punctuation.
ATOMS = [
    "R", "L", "R4", "L8.", ">R8c", "^L16r", ".R", "-L2", "*R1", "~R4o", "z4", "z8.", "|", "{", "}",
    "repeat", "triplet", "tuplet", "3:2", "pattern", "roll", "at", "32", "14/s", "accel", "rit",
    "to", "over", "bars", "beats", "exp", "linear", "cresc", "dim", "mode", "location", "dynamic",
    "drum", "grip", "sticking", "tempo", "meter", "4/4", "6/8", "title", '"x"', "include",
    '"missing.pscore"', "seed", "performer", "height", "mass", "seat", "setup", "low-left", "library",
    "A", "B", "29in", "26in", "F2", "C3", "p", "mf", "ff", "staccato", "rim", "german", "0", "-1",
    "1000000", "4.=60", "120", "1.5", "@A", "!ff", "#", "\n", " ", "\t", "é", "\x00",
]


def _compile_only_percscore_errors(text: str) -> None:
    diags = dsl.check_text(text, "fuzz.pscore", base_dir=EXAMPLES)
    assert all(d.line >= 0 and d.col >= 0 for d in diags)
    for d in diags:
        d.format()  # must render
    try:
        dsl.compile_text(text, "fuzz.pscore", base_dir=EXAMPLES)
    except PercscoreError as e:
        assert e.diagnostics
        assert any(d.severity == "error" for d in e.diagnostics)
    else:
        assert not [d for d in diags if d.severity == "error"]


@FUZZ
@given(st.text(max_size=300))
def test_random_text(text):
    _compile_only_percscore_errors(text)


@FUZZ
@given(st.lists(st.sampled_from(ATOMS), max_size=60).map(" ".join))
def test_random_token_soup(text):
    _compile_only_percscore_errors(text)


@st.composite
def mutated_example(draw):
    text = SOURCES[draw(st.sampled_from(sorted(SOURCES)))]
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["delete", "insert", "replace", "duplicate", "atom"]))
        i = draw(st.integers(0, max(0, len(text) - 1)))
        j = min(len(text), i + draw(st.integers(1, 12)))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + draw(st.text(max_size=6)) + text[i:]
        elif op == "replace":
            text = text[:i] + draw(st.text(min_size=1, max_size=3)) + text[j:]
        elif op == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        else:
            text = text[:i] + " " + draw(st.sampled_from(ATOMS)) + " " + text[i:]
    return text


@FUZZ
@given(mutated_example())
def test_mutated_examples(text):
    _compile_only_percscore_errors(text)


@settings(max_examples=40, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes(data):
    diags = dsl.check_bytes(data, "bytes.pscore")
    for d in diags:
        d.format()


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_every_prefix_of_an_example_is_handled(name):
    """Typing a score character by character (as in the TUI) never crashes the checker."""
    text = SOURCES[name]
    step = max(1, len(text) // 25)
    for k in range(0, len(text) + 1, step):
        _compile_only_percscore_errors(text[:k])
