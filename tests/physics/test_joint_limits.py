"""A stroke the arm reaches with joints at their limits is played on time: ``percscore
simulate``'s impacts JSON has every stroke struck within the timing target's p99 (3 ms).

The score: a seated French player, the drums low-right, the left hand carried from the
29" drum to the 23" one at the far left for an accent.  The left shoulder's rotation and
wrist deviation sit at their limits through the move.  When the kinematic layer's posture
step moved a joint held at its limit off it, the next tick's task step pushed it back, and
the joint chattered there a tick on and a tick off; the commanded path then had steps the
servos could not follow, and this accent landed 11.6 ms late after the timing correction
(docs/decisions/0238-a-held-joint-is-held-by-the-posture-step.md)."""

from __future__ import annotations

import json

from percscore.cli.main import main

EDGE = """title "left hand at the edge of its reach"
grip french
tempo 66
meter 4/4
drum d29 29in A2
drum d26 26in Bb2
drum d23 23in Ab3
setup low-right
performer height 1.74 mass 74 seat 0.61

f
mode accent
location one-third R8@d26 L@d29 L2@d23 R4@d26 |
"""


def test_a_stroke_played_with_joints_at_their_limits_lands_on_time(tmp_path, capsys):
    score = tmp_path / "edge.pscore"
    score.write_text(EDGE)
    out = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(out), "-q"]) == 0
    impacts = json.loads(out.read_text())["impacts"]
    struck = {im["stroke"]: im for im in impacts if im["stroke"] is not None}
    assert sorted(struck) == [0, 1, 2, 3]
    assert all(im["surface"] == "membrane" for im in impacts)
    late = {k: round((im["time_s"] - im["score_time_s"]) * 1e3, 2) for k, im in struck.items()}
    assert max(abs(v) for v in late.values()) <= 3.0, late
