"""Dynamics heard: the WAV of the whole pipeline (``percscore render``) on small generated
scores (never the examples).  Levels are compared between strokes of ONE rendered file, so
a per-file gain (loudness normalisation) cannot change the result.

Level of a stroke: the peak |sample| in the 30 ms after its simulated onset (the impacts
JSON's ``time_s``, shifted by the pre-roll the listening file records), in dB; a passage's
level is the median over its strokes.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.io import wavfile

from percscore.cli.main import main
from percscore.sound.writer import read_pre_roll_s

pytestmark = pytest.mark.slow

ATTACK_S = 0.030
BAR8 = "8 8 8 8 8 8 8 8 | "


def _render(tmp_path, name: str, header: str, body: str, grip: str = "french"):
    """(onset s, arrival m/s, level dB, stroke) of every membrane impact, in time order."""
    p = tmp_path / f"{name}.pscore"
    p.write_text(f'title "{name}"\ngrip {grip}\n{header}\nmeter 4/4\ndrum A 29in F2\nmode legato\nsticking R\n{body}\n',
                 encoding="utf-8")
    wav, imp = tmp_path / f"{name}.wav", tmp_path / f"{name}.json"
    assert main(["render", str(p), "-o", str(wav), "--impacts", str(imp), "--quiet"]) == 0
    rate, x = wavfile.read(wav)
    lead = read_pre_roll_s(wav)  # sample n of the file is at performance time n / rate - lead
    x = np.asarray(x, dtype=float)
    x = x.mean(axis=1) if x.ndim > 1 else x
    rows = []
    for i in sorted(json.loads(imp.read_text())["impacts"], key=lambda i: i["time_s"]):
        if i["stroke"] is None or i["surface"] != "membrane":
            continue
        a = int(round((i["time_s"] + lead) * rate))
        peak = float(np.abs(x[a: a + int(ATTACK_S * rate)]).max())
        rows.append((i["time_s"], i["normal_velocity_mps"], 20 * math.log10(peak + 1e-30), i["stroke"]))
    return rows


def _median(rows, lo, hi, col=2):
    return float(np.median([r[col] for r in rows if lo <= r[3] < hi]))


@pytest.mark.parametrize("grip", ["french", "german"])
@pytest.mark.parametrize("bpm", [60, 100, 160])
def test_ff_is_20_db_above_pp_at_any_tempo(tmp_path, bpm, grip):
    rows = _render(tmp_path, f"ppff{bpm}", f"tempo {bpm}", f"pp\n{BAR8 * 2}\nff\n{BAR8 * 2}", grip)
    assert len(rows) >= 30  # measured at 160: 31 of the 32 strokes reach the membrane
    # each passage without its first stroke (the hand's first stroke of a passage is
    # prepared at the previous marking)
    gap = _median(rows, 17, 32) - _median(rows, 1, 16)
    assert gap >= 20.0, (bpm, gap, _median(rows, 17, 32, 1), _median(rows, 1, 16, 1))


@pytest.mark.parametrize("bpm", [60, 160])
def test_a_german_pp_is_not_struck_as_the_next_marking(tmp_path, bpm):
    """The German grip's dip below the head (which keeps its small strokes from grazing
    it) adds at most one marking step to a stroke's arrival (physics control_constants
    DIP_SPEED_FRACTION: the markings' 22.3 dB over five steps): the pp passage's median
    arrival is less than a step above the planned pp legato speed (measured before the
    bound: 1.05-1.15 m/s for 0.47, +7.5 dB; with it 0.68-0.72, +3.2-3.7 dB)."""
    from percscore.gestures.dynamics import planned_arrival_speed
    from percscore.types import dynamic_intensity

    rows = _render(tmp_path, f"gpp{bpm}", f"tempo {bpm}", f"pp\n{BAR8 * 2}", "german")
    assert len(rows) == 16
    planned = planned_arrival_speed("legato", dynamic_intensity("pp"), 60.0 / bpm / 2)
    ratio = _median(rows, 1, 16, 1) / planned
    assert 20 * math.log10(ratio) < 20 * math.log10(6.5 / 0.5) / 5, (ratio, planned)


def test_a_constant_mf_sounds_alike_at_60_and_160(tmp_path):
    rows = _render(tmp_path, "mf", "tempo 60", f"mf\n{BAR8 * 2}\ntempo 160\n{BAR8 * 4}")
    slow, fast = _median(rows, 1, 16), _median(rows, 18, 48)
    assert abs(slow - fast) <= 4.0, (slow, fast, _median(rows, 1, 16, 1), _median(rows, 18, 48, 1))


def test_a_diminuendo_under_a_ritardando_falls_all_the_way(tmp_path):
    rows = _render(tmp_path, "dimrit", "tempo 160",
                   f"ff\nrit to 60 over 8 bars exp\ndim to pp over 8 bars\n{BAR8 * 8}")
    assert len(rows) == 64
    level = np.array([r[2] for r in rows])
    r = float(np.corrcoef(np.arange(len(level)), level)[0, 1])
    assert r <= -0.8, r


def test_a_crescendo_roll_grows_15_db(tmp_path):
    rows = _render(tmp_path, "roll", "tempo 60", "pp\ncresc to ff over 1 bars\nroll R1 | z1 |")
    first = np.median([r[2] for r in rows if r[0] < 1.0])
    last = np.median([r[2] for r in rows if 3.0 <= r[0] < 4.0])
    assert last - first >= 15.0, (first, last)


@pytest.mark.parametrize("marking", ["pp", "ff"])
def test_the_first_stroke_of_a_score_has_its_markings_speed(tmp_path, marking):
    """A downbeat at t = 0 has no time to prepare in the plan; the simulated player lifts the
    mallet before the start just enough to arrive at the target's speed.  Its arrival lies
    within the spread of the passage's other strokes, ±2 dB (x0.8 / x1.25)."""
    rows = _render(tmp_path, f"first{marking}", "tempo 100", f"{marking}\n{BAR8}")
    first = next(r for r in rows if r[3] == 0)
    rest = [r[1] for r in rows if r[3] > 0]
    assert len(rest) == 7
    assert 0.8 * min(rest) <= first[1] <= 1.25 * max(rest), (first, rest)


def test_a_single_pp_and_ff_stroke_differ_20_db_on_d2_and_g2(tmp_path):
    """The sound stage's pp -> ff figure (0.5 -> 5 m/s, measured-references §3: the level
    of the first 0.5 s rises >= 20 dB with the dynamics of the gesture stage) on the whole
    pipeline: single strokes with a bar's rest around them on a 32-inch D2 and a 29-inch G2."""
    p = tmp_path / "single.pscore"
    p.write_text('title "single"\ngrip french\ntempo 60\nmeter 4/4\ndrum low 32in D2\ndrum high 29in G2\n'
                 "mode legato\npp R4@low z z z | ff R4@low z z z | pp L4@high z z z | ff L4@high z z z |\n",
                 encoding="utf-8")
    wav, imp = tmp_path / "single.wav", tmp_path / "single.json"
    assert main(["render", str(p), "-o", str(wav), "--impacts", str(imp), "--quiet", "--loudness", "off"]) == 0
    rate, x = wavfile.read(wav)
    lead = read_pre_roll_s(wav)
    x = np.asarray(x, dtype=float)
    x = x.sum(axis=1) if x.ndim > 1 else x
    hits = sorted((i for i in json.loads(imp.read_text())["impacts"]
                   if i["stroke"] is not None and i["surface"] == "membrane"), key=lambda i: i["time_s"])
    assert [i["drum"] for i in hits] == ["low", "low", "high", "high"]
    level = []
    for i in hits:
        a = int(round((i["time_s"] + lead) * rate))
        level.append(10 * math.log10(float((x[a: a + rate // 2] ** 2).mean())))
    assert level[1] - level[0] >= 20.0 and level[3] - level[2] >= 20.0, level
