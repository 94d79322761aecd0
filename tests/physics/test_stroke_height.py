"""A loud stroke with a long free time rises no higher than a player lifts the mallet.

The planner scales a stroke by its arrival speed: at ff a French staccato at quarter = 66,
its hand free for 1.8 s, was planned rising 1.6 m above the head (2.3 m above the floor
for a 1.65 m player); the arm could not follow, the stroke was missed and the shaft
struck the 32" hoop at 937 N.  Its height now bends towards a ceiling
(``gestures.constants.HEIGHT_CEILING_FACTOR`` times the tallest stroke of the grip in the
library) while the arrival speed stays the marking's.  Measured on the trajectory file
``percscore trajectory`` writes and on ``percscore simulate``'s impacts file."""

from __future__ import annotations

import json

import numpy as np

from percscore.cli.main import main
from percscore.gestures import dynamics
from percscore.gestures.library import bundled
from percscore.gestures.plan import height_caps
from percscore.instrument import HEAD_HEIGHT_M

SCORE = """title "ff strokes with a long free time"
grip french
tempo 66
meter 4/4
drum d32 32in F2
drum d23 23in Ab3
setup low-right
performer height 1.65 mass 67

ff
mode piston
drum d23
location center L4@d32 R .L8@d32 R R4 |
mode legato location one-third L R R8 L@d32 R L@d32 |
"""


def test_a_loud_stroke_after_a_long_rest_stays_below_the_ceiling_and_arrives_at_its_speed(tmp_path):
    score = tmp_path / "tall.pscore"
    score.write_text(SCORE)
    out = tmp_path / "t.npz"
    assert main(["trajectory", str(score), "-o", str(out)]) == 0
    d = np.load(out)
    cap = height_caps(bundled())["french"]
    assert 0.3 < cap.knee < cap.ceiling < 1.2   # 0.54 and 0.90 m in the bundled library
    rise = d["tip"][..., 2].max() - HEAD_HEIGHT_M
    assert rise < cap.ceiling, rise              # 1.61 m before the bound
    # the staccato (stroke 2) still arrives at what ff asks of it after its hand's 1.8 s
    k = list(d["impact_stroke"]).index(2)
    h = list(d["hands"]).index(d["impact_hand"][k])
    i = int(round(float(d["impact_t"][k]) * float(d["rate_hz"])))
    want = dynamics.planned_arrival_speed("staccato", 1.0, 1.818)
    assert abs(-d["vel"][h, i, 2] - want) < 0.01 * want, (d["vel"][h, i], want)
    # and the bent path's velocity is its derivative (central differences, away from impacts)
    rate = float(d["rate_hz"])
    fd = np.gradient(d["tip"], 1.0 / rate, axis=1)
    keep = np.ones(d["tip"].shape[1], bool)
    keep[:3] = keep[-3:] = False
    for t in d["impact_t"]:
        j = int(round(float(t) * rate))
        keep[max(0, j - 3): j + 4] = False
    assert np.abs(fd - d["vel"])[:, keep].max() < 0.3   # measured 0.24 m/s, where the tip brakes hardest


def test_a_loud_stroke_after_a_long_rest_is_struck_on_its_drum_and_no_hoop_is_hit(tmp_path):
    score = tmp_path / "tall.pscore"
    score.write_text(SCORE)
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "-q", "--impacts", str(js)]) == 0
    doc = json.loads(js.read_text())
    impacts = doc["impacts"]
    assert all(im["surface"] == "membrane" for im in impacts), [im for im in impacts if im["surface"] != "membrane"]
    assert sorted(im["stroke"] for im in impacts) == list(range(11))   # no stray, none missing
    assert doc.get("missing", []) == []
