"""The notation highlighter: every field of a stroke and each kind of word gets its style."""

from __future__ import annotations

from pathlib import Path

import pytest

from percscore.tui.editor import SYNTAX_STYLES, _byte_spans
from percscore.tui.highlight import PROBLEM_NAMES, STYLE_NAMES, highlight_line

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.pscore"))


def pieces(line: str) -> list[tuple[str, str]]:
    return [(line[s.start:s.end], s.name) for s in highlight_line(line)]


def test_a_stroke_token_is_split_into_its_fields() -> None:
    assert pieces(">R8.c@low!ff") == [(">", "mode"), ("R", "hand.R"), ("8.", "duration"), ("c", "location"),
                                      ("@low", "drum"), ("!ff", "dynamic")]
    assert pieces(".L16r") == [(".", "mode"), ("L", "hand.L"), ("16", "duration"), ("r", "location")]
    assert pieces("8") == [("8", "duration")]  # a duration alone is a stroke (auto sticking)


@pytest.mark.parametrize("line, expected", [
    ("tempo 80 seed 3", [("tempo", "keyword"), ("80", "value"), ("seed", "keyword"), ("3", "value")]),
    ("drum A 29in F2", [("drum", "directive"), ("A", "drum"), ("29in", "value"), ("F2", "value")]),
    ("drum B R4", [("drum", "directive"), ("B", "drum"), ("R", "hand.R"), ("4", "duration")]),
    ("mode staccato location rim", [("mode", "directive"), ("staccato", "mode"), ("location", "directive"),
                                    ("rim", "location")]),
    ("sticking L", [("sticking", "directive"), ("L", "hand.L")]),
    ("repeat 2 { R8 z8 } |", [("repeat", "keyword"), ("2", "value"), ("{", "bracket"), ("R", "hand.R"),
                              ("8", "duration"), ("z8", "rest"), ("}", "bracket"), ("|", "barline")]),
    ("accel 80 to 120 over 2 bars exp", [("accel", "directive"), ("80", "value"), ("to", "directive"),
                                         ("120", "value"), ("over", "directive"), ("2", "value"),
                                         ("bars", "directive"), ("exp", "directive")]),
    ("cresc to ff over 4 beats", [("cresc", "directive"), ("to", "directive"), ("ff", "dynamic"),
                                  ("over", "directive"), ("4", "value"), ("beats", "directive")]),
    ('title "A # not a comment" # a comment', [('title', "keyword"), ('"A # not a comment"', "string"),
                                              ("# a comment", "comment")]),
    ("R4 L?x", [("R", "hand.R"), ("4", "duration"), ("L?x", "invalid")]),
    ("across mf", [("across", "name"), ("mf", "dynamic")]),
])
def test_words_get_the_style_of_what_they_are(line: str, expected: list[tuple[str, str]]) -> None:
    assert pieces(line) == expected


def test_spans_are_ordered_disjoint_and_styled_on_every_example() -> None:
    assert EXAMPLES, "the examples folder is empty"
    assert set(STYLE_NAMES) | set(PROBLEM_NAMES) == set(SYNTAX_STYLES)
    for path in EXAMPLES:
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            spans = highlight_line(line)
            for a, b in zip(spans, spans[1:]):
                assert a.end <= b.start, (path.name, n)
            for s in spans:
                assert s.name in SYNTAX_STYLES and s.name != "invalid", (path.name, n, line[s.start:s.end])
                assert line[s.start:s.end].strip() == line[s.start:s.end] != ""


def test_byte_offsets_account_for_non_ascii_text() -> None:
    line = 'title "Pauke für Anfänger" R4'
    spans = _byte_spans(line)
    data = line.encode("utf-8")
    assert [(data[a:b].decode(), n) for a, b, n in spans] == [
        ("title", "keyword"), ('"Pauke für Anfänger"', "string"), ("R", "hand.R"), ("4", "duration")]
