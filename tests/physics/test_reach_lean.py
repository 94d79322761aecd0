"""A stroke beyond the arms' reach with the trunk on its plan is played: the trunk leans.

A standing German player's left hand on the far-right drum (the 23-inch drum of a
low-left set of three), then a roll there, reaches past what the arm alone covers with the trunk where its
plan (the full IK at the impacts) puts it between the strokes; the trunk leans there as
the full IK does, and ``percscore simulate``'s impacts JSON has every stroke, on that
drum's membrane (decisions 0206, 0207: 16/25, 9/16 and 15/20 struck without the lean)."""

from __future__ import annotations

import json

import pytest

from percscore.cli.main import main

FAR_ROLL = """grip german
tempo 53
meter 4/4
drum lo 32in D2
drum mid 26in C#3
drum hi 23in Eb3
setup low-left
performer height 1.75 mass 80
mf
mode legato
drum hi
cresc to f over 2 beats L4 L roll L2 at {rate}/s |
"""


@pytest.mark.parametrize("rate, strokes", [(6, 16), (8, 20), (10, 25)])
def test_a_far_reach_roll_is_struck_stroke_for_stroke(tmp_path, capsys, rate, strokes):
    score = tmp_path / "far-roll.pscore"
    score.write_text(FAR_ROLL.format(rate=rate))
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    assert f"{strokes}/{strokes} strokes struck, 0 stray, 0 missing" in capsys.readouterr().err
    doc = json.loads(js.read_text())
    assert [(i["drum"], i["surface"]) for i in doc["impacts"]] == [("hi", "membrane")] * strokes
