"""``percscore simulate``: files, contract and errors, through the real console entry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from percscore.cli.main import main
from percscore.types import Performance

DATA = Path(__file__).parent / "data"


def test_simulate_writes_performance_and_impacts(tmp_path, capsys):
    npz, js = tmp_path / "perf.npz", tmp_path / "out" / "impacts.json"
    assert main(["simulate", str(DATA / "short.pscore"), "-o", str(npz), "--impacts", str(js)]) == 0
    err = capsys.readouterr().err
    assert "physics: 100%" in err and "8/8 strokes struck, 0 stray, 0 missing" in err
    # the passes played, as the held-out report counts them for the same score
    from percscore import pipeline

    timeline = pipeline.compile_file(DATA / "short.pscore")
    _, passes = pipeline.simulate_counted(timeline, pipeline.plan(timeline)[1])
    assert f"0 missing, {passes} pass{'' if passes == 1 else 'es'}\n" in err
    doc = json.loads(js.read_text())
    assert doc["schema"] == "percscore.impacts/1"
    assert [i["stroke"] for i in doc["impacts"]] == list(range(8))
    assert doc["unmatched"] == [] and doc["missing"] == []
    keys = {"stroke", "hand", "drum", "time_s", "score_time_s", "location", "r_over_R", "theta_rad",
            "normal_velocity_mps", "peak_force_n", "contact_ms"}
    assert keys <= set(doc["impacts"][0])
    assert [i["drum"] for i in doc["impacts"]] == ["low"] * 4 + ["high"] * 4
    perf = Performance.load(npz)
    assert len(perf.impacts) == 8 and perf.impacts[3].force_n.size > 20
    # no temporary files left beside the outputs
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "perf.npz"]


def test_simulate_bad_score_is_a_positioned_error(tmp_path, capsys):
    bad = tmp_path / "bad.pscore"
    bad.write_text('title "x"\ngrip french\ntempo 90\nmeter 4/4\ndrum low 29in F2\n\nR4 L R Q |\n')
    assert main(["simulate", str(bad), "--impacts", str(tmp_path / "i.json")]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:7:" in err and "error:" in err and "Traceback" not in err
    assert not (tmp_path / "i.json").exists()


def test_simulate_without_outputs_is_a_usage_error(capsys):
    assert main(["simulate", str(DATA / "short.pscore")]) == 2


CROSSED = ('title "crossed"\ngrip french\ntempo 4.=40\nmeter 6/8\nsetup low-left\n'
           "drum a 32in D2\ndrum b 29in F2\ndrum c 26in C3\ndrum d 23in D3\n\n")


def test_hands_crossed_over_the_set_are_refused_at_the_stroke_with_what_to_change(tmp_path, capsys):
    """R on the 32" drum at the player's left, L on the 23" at the right an eighth later:
    out of the arms' reach at any tempo.  simulate refuses it before any physics, at the
    stroke where the crossing starts, naming both hands' drums, and the hint says what to
    change (the sticking, the drum order), not the tempo."""
    score = tmp_path / "crossed.pscore"
    score.write_text(CROSSED + "R8@a L@d R@a L@d R@a L@d |\n")
    assert main(["simulate", str(score), "--impacts", str(tmp_path / "i.json")]) == 1
    err = capsys.readouterr().err
    lines = err.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith(f"{score}:11:1: error: "))
    assert "hand R on drum 'a'" in lines[head] and "hand L on drum 'd'" in lines[head]
    assert lines[head + 1].strip() == "R8@a L@d R@a L@d R@a L@d |" and lines[head + 2].strip() == "^~~~"
    hint = lines[head + 3]
    assert "hint:" in hint and "uncross the sticking" in hint and "setup low-right" in hint
    assert "slow" not in err and "Traceback" not in err and "physics:" not in err
    assert not (tmp_path / "i.json").exists()


def test_cross_sticking_between_neighbouring_drums_plays_in_both_directions(tmp_path, capsys):
    """R crosses over to the low drum at the left of L, then L over to the high drum at the
    right of R, an eighth apart: every stroke struck on its drum, no stray contact."""
    score = tmp_path / "neighbours.pscore"
    score.write_text(CROSSED + "R8@a L@b R@a L@b R@a L@b | z4. z4. | L8@d R@c L@d R@c L@d R@c |\n")
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    assert "12/12 strokes struck, 0 stray, 0 missing" in capsys.readouterr().err
    doc = json.loads(js.read_text())
    assert [i["drum"] for i in doc["impacts"]] == ["a", "b"] * 3 + ["d", "c"] * 3
    assert all(i["surface"] == "membrane" for i in doc["impacts"])


def test_loud_rim_strokes_on_a_small_head_stay_off_its_hoop(tmp_path, capsys):
    """ff vertical accents at the rim of a 23" head (29 mm from its edge at r/R 0.9), the
    hands moving to and from the neighbouring drums: every felt lands on the membrane in
    the rim zone and nothing touches a hoop (each hand's spot HAND_SPREAD_M to its side of
    the beating line had put the right felt 5 mm nearer the hoop, and it grazed it)."""
    score = tmp_path / "rim.pscore"
    score.write_text('title "rim"\ngrip french\ntempo 79\nmeter 3/4\n'
                     "drum d32 32in E2\ndrum d29 29in B2\ndrum d23 23in G3\nsetup low-right\n"
                     "ff\nmode vertical-accent\nlocation rim\n"
                     "^L8@d32 R@d23 L@d29 R@d23 >R16@d23 L@d29 R@d23 L@d29 |\ndrum d23 R4 R R |\n")
    js = tmp_path / "i.json"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    assert "11/11 strokes struck, 0 stray, 0 missing" in capsys.readouterr().err
    doc = json.loads(js.read_text())
    assert [i["surface"] for i in doc["impacts"]] == ["membrane"] * 11
    assert all(0.82 <= i["r_over_R"] <= 1.0 for i in doc["impacts"])


def test_a_seated_left_arm_swept_across_the_drums_keeps_its_posture(tmp_path):
    """The seated French player's left hand crosses from the far-right drum to the far-left
    one in half a second and strikes there, then rests: its rebound's top is within reach
    only with the arm lifted sideways above the shoulder, and the arm that took that posture
    stayed in it, 20-237 mm off its target, and was flung 0.6 m off it when it played again
    (docs/decisions/0233-the-elbow-stays-below-the-shoulder.md).  Measured on the
    performance file: the left felt against its target through the rest and the strokes
    after it."""
    out = tmp_path / "p.npz"
    score = Path(__file__).parent / "data" / "seated-left-back-from-rest.pscore"
    assert main(["simulate", "-q", str(score), "-o", str(out)]) == 0
    d = np.load(out)
    t, hand = d["t"], json.loads(str(d["meta"]))["hands"].index("L")
    err_mm = 1e3 * np.linalg.norm(d["tip"][hand] - d["tip_target"][hand], axis=1)
    rest, after = (t > 1.3) & (t < 2.9), (t > 3.0) & (t < 4.5)
    assert err_mm[rest].max() < 100.0      # 51 mm (the arm that flipped: 278)
    assert np.median(err_mm[after]) < 5.0  # 1.6 mm (18.9)
    assert err_mm[after].max() < 300.0     # 127 mm (614)


def test_a_seated_left_hand_back_from_a_rest_strikes_its_strokes_on_their_drums(tmp_path, capsys):
    """The seated French player's left hand after a half note and two beats of rest: its
    tracked arm had settled on another posture for a second, was flung a metre off its
    target, missed a stroke and struck another on the neighbouring drum; then, kept on its
    posture, it missed the stroke that ends its 0.83 m sweep from the far-right drum while
    a joint held at its limit chattered on and off it (0238)."""
    js = tmp_path / "i.json"
    score = Path(__file__).parent / "data" / "seated-left-back-from-rest.pscore"
    assert main(["simulate", str(score), "--impacts", str(js)]) == 0
    assert "7/7 strokes struck, 0 stray, 0 missing" in capsys.readouterr().err
    doc = json.loads(js.read_text())
    assert [i["drum"] for i in doc["impacts"]] == ["d26", "d29", "d23", "d23", "d23", "d23", "d23"]
