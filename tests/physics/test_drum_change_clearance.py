"""Soft strokes carried between drums clear the hoops: ``percscore simulate``'s impacts JSON
counts no hoop contact and no stray (the physics target: every impact on the written drum's
membrane, none on a hoop unless the score writes the rim)."""

from __future__ import annotations

import json

import pytest

from percscore.cli.main import main


def _simulated(tmp_path, capsys, name: str, text: str) -> tuple[str, dict]:
    """``percscore simulate NAME --impacts``: its summary line (stderr) and impacts JSON."""
    score = tmp_path / name
    score.write_text(text)
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    return capsys.readouterr().err, json.loads(js.read_text())

# pp tenuto 8ths, the right hand carried to the neighbouring drum and back every half bar,
# the left hand on the low drum: a pp stroke's arc alone keeps the felt 5-8 mm above the
# heads, lower than the hoop it crosses.
CARRY = """grip {grip}
tempo {tempo}
meter 4/4
drum lo {lo}
drum hi {hi}
setup low-left
pp
mode tenuto
R8@lo L@lo R@hi L@lo R@lo L@lo R@hi L@lo | R8@lo L@lo R@hi L@lo R@lo L@lo R@hi L@lo |
"""


@pytest.mark.parametrize("grip, tempo, lo, hi", [
    ("french", 100, "26in F3", "23in Eb3"),
    ("french", 150, "26in F3", "23in Eb3"),
    ("german", 100, "29in F2", "26in C3"),
])
def test_a_soft_stroke_carried_to_the_next_drum_clears_the_hoops(tmp_path, capsys, grip, tempo, lo, hi):
    err, doc = _simulated(tmp_path, capsys, "carry.pscore", CARRY.format(grip=grip, tempo=tempo, lo=lo, hi=hi))
    assert "16/16 strokes struck, 0 stray, 0 missing" in err
    assert sum(i["surface"] == "hoop" for i in doc["impacts"]) == 0
    assert sum(i["surface"] == "bowl" for i in doc["impacts"]) == 0
    assert [i["drum"] for i in doc["impacts"]] == ["lo", "lo", "hi", "lo"] * 4


# Soft vertical accents on the 26" drum, then the right hand carried over a bar to the
# 32" drum: the carry passes that drum's hoop, where the simulated felt falls more than
# 10 mm below its target (two right-hand hoop contacts with the former 10 mm clearance).
LONG_CARRY = """grip french
tempo 117
meter 4/4
drum lo 32in D2
drum hi 26in Bb2
setup low-right
performer height 1.67 mass 67
pp
mode piston
drum hi
^R4c ^R L2 |
drum lo .R8 R R4 L@hi R |
"""


def test_a_soft_stroke_carried_over_a_bar_to_the_big_drum_clears_its_hoop(tmp_path, capsys):
    err, doc = _simulated(tmp_path, capsys, "long-carry.pscore", LONG_CARRY)
    assert "8/8 strokes struck, 0 stray, 0 missing" in err
    assert [i["surface"] for i in doc["impacts"]] == ["membrane"] * 8
    assert [i["drum"] for i in doc["impacts"]] == ["hi", "hi", "hi", "lo", "lo", "lo", "hi", "lo"]


def test_the_planners_felt_and_hoop_are_the_models():
    """The clearance the planner keeps is measured on the mallet and hoop the physics builds."""
    from percscore import instrument
    from percscore.gestures import clearance
    from percscore.physics import model_constants

    assert clearance.FELT_RADIUS_M == model_constants.MALLET_HEAD_RADIUS_M
    assert 2 * clearance.HOOP_RADIUS_M == instrument.HOOP_WIDTH_M


# Both hands meet on the 32" drum: the right hand, after soft 16ths on the 29", is carried
# in beside the left's accent.  Its low hand holds the shaft sloping down along the 32"'s
# hoop, outside the ring, where the shaft's axis never crosses the hoop's (the shaft struck
# the hoop with 470-660 N before the clearance term counted a shaft passing beside it).
MEET = """grip french
tempo 75
meter 4/4
drum d32 32in G2
drum d29 29in C3
drum d26 26in D3
drum d23 23in F3
setup low-right
performer height 1.66 mass 62
pp
mode tenuto
location one-third
R8@d29 R@d29 L@d26 L@d26 >L16@d29 R@d29 L@d29 R@d29 >L@d32 R@d32 L@d32 R@d32 |
"""


def test_a_hand_carried_in_beside_a_hoop_keeps_its_shaft_off_it(tmp_path, capsys):
    err, doc = _simulated(tmp_path, capsys, "meet.pscore", MEET)
    assert "12/12 strokes struck, 0 stray, 0 missing" in err
    assert [i for i in doc["impacts"] if i["surface"] == "hoop"] == []
