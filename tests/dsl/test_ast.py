"""The parser gives typed, frozen AST nodes that keep their source spans."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import pytest

from percscore import dsl
from percscore.dsl import ast
from percscore.errors import PercscoreError


def test_stroke_token_fields_and_span():
    score = dsl.parse("tempo 4.=60\n  >R8.c@A!ff z4 |", "s.pscore")
    tempo, stroke, rest, bar = score.items
    assert isinstance(tempo, ast.Tempo) and tempo.spec.bpm == 60 and tempo.spec.unit_q == Fraction(3, 2)
    assert stroke == ast.StrokeTok("accent", "R", Fraction(3, 4), "center", "A", "ff", ">R8.c@A!ff",
                                   ast.Span("s.pscore", 2, 3, 13))
    assert rest.duration_q == 1 and rest.span.col == 14
    assert isinstance(bar, ast.BarLine) and bar.span.col == 17


def test_nodes_are_frozen():
    node = dsl.parse("R4").items[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        node.hand = "L"  # type: ignore[misc]


def test_blocks_nest():
    (rep,) = dsl.parse("repeat 2 { triplet { R8 L R } }").items
    assert isinstance(rep, ast.Repeat) and rep.count == 2
    (tup,) = rep.body
    assert (tup.actual, tup.normal) == (3, 2) and len(tup.body) == 3


def test_ramps():
    a, c = dsl.parse("accel 60 to 4=120 over 2 bars exp cresc ff over 3 beats").items
    assert (a.kind, a.start.bpm, a.target.bpm, a.amount, a.unit, a.curve) == ("accel", 60, 120, 2, "bars", "exp")
    assert (c.kind, c.target, c.amount, c.unit) == ("cresc", "ff", 3, "beats")


def test_parse_raises_on_syntax_error():
    with pytest.raises(PercscoreError) as e:
        dsl.parse("repeat { R4 }", "x.pscore")
    assert e.value.diagnostics[0].line == 1 and e.value.diagnostics[0].col == 8


def test_parsing_in_threads_keeps_files_apart():
    """The TUI checks in a background thread while the CLI or tests may parse too."""
    from concurrent.futures import ThreadPoolExecutor

    texts = {f"f{k}.pscore": ("R4 L R L | " * (20 + k)) + ("mode stacato" if k % 2 else "R1 |") for k in range(8)}
    serial = {name: [d.format() for d in dsl.check_text(t, name)] for name, t in texts.items()}
    with ThreadPoolExecutor(4) as pool:
        futures = {name: pool.submit(dsl.check_text, t, name) for name, t in texts.items()}
        threaded = {name: [d.format() for d in f.result()] for name, f in futures.items()}
    assert threaded == serial
    assert all(d.startswith(name) for name, ds in threaded.items() for d in ds)
