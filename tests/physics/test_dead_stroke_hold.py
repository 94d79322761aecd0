"""A dead stroke in the simulation: the hand presses the mallet into the head and keeps it
there, so the impacts file shows one contact for it — no rebound, no second touch — lasting
from the impact until the hand lets go (its written duration, or half-way to that hand's
next stroke), and the recorded tip stays on the head meanwhile.  On a small score and on
seeded generated scores the controller was not tuned on."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from percscore.dsl import compile_text
from percscore.gestures.constants import CAPTURE_STROKES
from percscore.gestures.dynamics import arrival_speed
from percscore.gestures.muffle import dead_holds
from percscore.instrument import place_drums
from percscore.types import DEAD_STRIKE_S, Performance

# The slowest arrival a marking asks for (pp, the slowest mode: 0.41 m/s; a marking sets the
# arrival speed from the real timpanist's strokes, 0.5 m/s at pp times the mode's factor,
# docs/decisions/0080): a dead stroke's own contact is a stroke, a touch stays below (the
# lifting felt's re-touches arrive at 0.02-0.26 m/s).
SLOWEST_STROKE_MPS = min(arrival_speed(mode, 0.0) for mode in CAPTURE_STROKES)
SMALL = "drum A 29in F2\ndrum B 26in C3\ntempo 60\nf dead R4@A z4 dead L4@B z4 |\nff dead R4@A L@B R@A L@B |\n"
MAX_PENETRATION_M = 0.015
# physics.control: REBOUND_ADVANCE_S (a 3 ms lead) plus the timing correction's few ms, with room
LEAD_S = 0.020
# A free felt's rebound leaves the head and comes back within ~40 ms (0.03-0.04 s after
# the impact before the hold); a dead stroke's ring is choked DEAD_STRIKE_S + decay in.
REBOUND_S = 0.1   # physics.model_constants: the simulation stops beyond it


def generated(seed: int) -> str:
    """Three 4/4 bars on two drums: quarters, eighths and halves, hands alternating, a
    quarter of the slots rests, 40 % of the strokes dead, a dynamic per bar."""
    rng = np.random.default_rng(seed)
    lines = ["drum A 29in F2", "drum B 26in C3", f"tempo {int(rng.integers(60, 111))}"]
    hand = "R"
    for _ in range(3):
        dyn = str(rng.choice(["p", "mp", "mf", "f", "ff"]))
        items, beats = [dyn], 0.0
        while beats < 4:
            dur = int(rng.choice([4, 8, 2]))
            while beats + 4 / dur > 4:
                dur *= 2
            if rng.random() < 0.25 and items[-1] != dyn:
                items.append(f"z{dur}")
            else:
                items.append(f"{'dead ' if rng.random() < 0.4 else ''}{hand}{dur}@{rng.choice(['A', 'B'])}")
                hand = "L" if hand == "R" else "R"
            beats += 4 / dur
        lines.append(" ".join(items) + " |")
    return "\n".join(lines) + "\n"


def render(tmp_path, text: str):
    (tmp_path / "s.pscore").write_text(text)
    r = subprocess.run([sys.executable, "-m", "percscore", "simulate", "s.pscore", "--impacts", "s.json",
                        "-o", "s.npz"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads((tmp_path / "s.json").read_text()), Performance.load(tmp_path / "s.npz"), r.stderr


def check_holds(text: str, doc: dict, perf: Performance, *, whole: bool = True) -> int:
    """Every held dead stroke of ``text``: its own contact lasts the hold (``whole``: until
    the hand lets go; else at least REBOUND_S, past where a felt's rebound would have left
    and come back, and the ring's choke), no other contact of that hand before then, no
    second stroke until the hand is back on its path, the tip on the head while held."""
    tl = compile_text(text)
    heads = {p.drum.id: p.center[2] for p in place_drums(tl.drums, tl.setup)}
    holds = dead_holds(tl)
    for m, (a, b, c, d) in holds:
        own = [i for i in doc["impacts"] if i["stroke"] == m.stroke]
        assert own and not own[0].get("muffle") and own[0]["normal_velocity_mps"] >= SLOWEST_STROKE_MPS, (text, m)
        hit = own[0]
        until = c - LEAD_S if whole else min(c - LEAD_S, hit["time_s"] + max(REBOUND_S, DEAD_STRIKE_S + m.decay_s))
        # one contact from the impact on
        assert hit["time_s"] + hit["contact_ms"] / 1000.0 >= until, (text, m.stroke, hit["contact_ms"])
        again = [i for i in doc["impacts"] if i["hand"] == m.hand and i is not hit and a - 0.01 <= i["time_s"] <= until]
        assert not again, (text, m.stroke, again)
        # no second stroke while held or let go
        after = [i for i in doc["impacts"] if i["hand"] == m.hand and i is not hit and a < i["time_s"] <= d
                 and i["drum"] == m.drum]
        assert all(i["normal_velocity_mps"] < SLOWEST_STROKE_MPS for i in after), (text, m.stroke, after)
        # the recorded tip lies on the head while it is held
        h = perf.hands.index(m.hand)
        k = (perf.t >= hit["time_s"] + 0.01) & (perf.t <= until)
        z = perf.tip[h, k, 2] - heads[m.drum]
        assert len(z) and z.max() <= 0.002 and z.min() >= -MAX_PENETRATION_M, (text, m.stroke, z.min(), z.max())
    return len(holds)


def test_a_dead_stroke_stays_on_the_head_with_no_second_contact(tmp_path):
    doc, perf, err = render(tmp_path, SMALL)
    assert "0 stray, 0 missing" in err
    assert doc["missing"] == [] and doc["unmatched"] == []
    assert check_holds(SMALL, doc, perf) == 3
    assert not any(i.get("muffle") for i in doc["impacts"])  # nothing is laid back: it never left
    # the marking still sets the arrival: the same strokes not dead arrive as fast (within
    # 2.5 % measured; the fingers closed in one step at the impact's tick made the first
    # f dead stroke 9.7 % faster than free)
    free, _, _ = render(tmp_path, SMALL.replace("dead ", ""))
    for m in compile_text(SMALL).muffles:
        v_dead = next(i["normal_velocity_mps"] for i in doc["impacts"] if i["stroke"] == m.stroke)
        v_free = next(i["normal_velocity_mps"] for i in free["impacts"] if i["stroke"] == m.stroke)
        assert v_dead == pytest.approx(v_free, rel=0.05)


@pytest.mark.parametrize("seed", [101, 102, 103, 104, 105, 106])
def test_dead_strokes_of_generated_scores_are_held(tmp_path, seed):
    text = generated(seed)
    doc, perf, _ = render(tmp_path, text)
    assert doc["missing"] == [], text
    check_holds(text, doc, perf, whole=False)
