"""`percscore render` on one score: every side output, and their agreement with each other."""

import json
import subprocess
import sys

import mido
import numpy as np
import pytest
import soundfile as sf

SCORE = """\
title "Render smoke"
tempo 120
meter 2/4
drum A 29in G2
z4 R4o | L >R4 |
"""


def percscore(*args, cwd):
    return subprocess.run([sys.executable, "-m", "percscore", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("render")
    (d / "s.pscore").write_text(SCORE)
    r = percscore("render", "s.pscore", "-o", "s.wav", "--impacts", "s.json", "--perf", "s.npz",
                  "--midi", "s.mid", "--quiet", cwd=d)
    assert r.returncode == 0, r.stderr
    return d


def test_audio_is_24bit_stereo_and_starts_silent(rendered):
    info = sf.info(rendered / "s.wav")
    assert info.subtype == "PCM_24" and info.channels == 2 and info.samplerate == 48000
    y, rate = sf.read(rendered / "s.wav")
    assert np.abs(y).max() <= 1.0
    onset = json.loads((rendered / "s.json").read_text())["impacts"][0]["time_s"]
    assert onset > 0.4  # the score opens with a rest
    before = y[: int((onset - 0.01) * rate)]
    assert np.abs(before).max() < 1e-4  # nothing sounds before the first impact


def test_impacts_realise_each_stroke_once(rendered):
    doc = json.loads((rendered / "s.json").read_text())
    assert doc["schema"] == "percscore.impacts/1"
    strokes = [i["stroke"] for i in doc["impacts"] if i["stroke"] is not None]
    assert strokes == [0, 1, 2] and doc["unmatched"] == []


def test_midi_note_ons_sit_at_simulated_impacts(rendered):
    doc = json.loads((rendered / "s.json").read_text())
    mid = mido.MidiFile(rendered / "s.mid")
    t, ons = 0.0, []
    for msg in mid:  # iterating a MidiFile yields delta times in seconds
        t += msg.time
        if msg.type == "note_on" and msg.velocity > 0:
            ons.append(t)
    expect = [i["time_s"] for i in doc["impacts"] if i["stroke"] is not None]
    assert len(ons) == len(expect)
    assert np.max(np.abs(np.array(ons) - expect)) < 0.002


def test_synth_from_saved_performance_gives_the_same_bytes(rendered):
    r = percscore("synth", "s.npz", "-o", "again.wav", cwd=rendered)
    assert r.returncode == 0, r.stderr
    assert (rendered / "again.wav").read_bytes() == (rendered / "s.wav").read_bytes()


def test_bad_output_extension_is_a_positioned_error_and_writes_nothing(tmp_path):
    (tmp_path / "s.pscore").write_text(SCORE)
    r = percscore("render", "s.pscore", "-o", "s.ogg", cwd=tmp_path)
    assert r.returncode == 1
    assert "s.ogg: error: unknown output format '.ogg'" in r.stderr and "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.pscore"]


def test_score_error_exits_1_with_caret(tmp_path):
    (tmp_path / "bad.pscore").write_text('tempo 120\nR4 L R |\n')
    r = percscore("render", "bad.pscore", "-o", "x.wav", cwd=tmp_path)
    assert r.returncode == 1 and "bad.pscore:2:" in r.stderr and "^" in r.stderr
    assert not (tmp_path / "x.wav").exists()
