"""``percscore render A B C -o out/ --format wav --jobs 2``: a batch with one broken score.

The whole chain runs for real (compile -> gestures -> MuJoCo -> modal sound) in worker
processes; the broken score must be reported with its positioned error while the two
good ones are rendered completely, and no temporary file may be left in out/.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import soundfile as sf

GOOD_A = """title "batch A"
meter 4/4
tempo 120
drum A 29in F2
mf
R4 L R L |
"""

GOOD_B = """title "batch B"
meter 3/4
tempo 100
drum B 26in D3
f
>R4 L R |
"""

# line 6, column 6: an unknown word where a stroke should be
BROKEN = """title "batch broken"
meter 4/4
tempo 120
drum A 29in F2
R4 L R L |
R4 L Q4 L |
"""


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    d = tmp_path_factory.mktemp("batch")
    (d / "good-a.pscore").write_text(GOOD_A)
    (d / "good-b.pscore").write_text(GOOD_B)
    (d / "broken.pscore").write_text(BROKEN)
    r = subprocess.run([sys.executable, "-m", "percscore", "render", "good-a.pscore", "broken.pscore",
                        "good-b.pscore", "-o", "out/", "--format", "wav", "--jobs", "2", "--quiet"],
                       cwd=d, capture_output=True, text=True, timeout=300)
    return d, r


def test_batch_exits_1_and_reports_the_failure_with_its_position(batch):
    d, r = batch
    assert r.returncode == 1, r.stderr
    assert "broken.pscore:6:6: error: unknown name 'Q4'" in r.stderr
    assert "R4 L Q4 L |" in r.stderr  # the source line under the message
    assert "rendered 2 of 3 scores" in r.stderr and "1 failed" in r.stderr
    assert "Traceback" not in r.stderr
    assert "good-a" not in r.stderr.split("rendered")[0]  # only the broken score is reported


def test_good_scores_are_complete_and_readable(batch):
    d, _ = batch
    for name, music_s in (("good-a", 2.0), ("good-b", 1.8)):
        path = d / "out" / f"{name}.wav"
        info = sf.info(path)
        assert info.samplerate == 48000 and info.channels == 2 and info.subtype == "PCM_24"
        y, sr = sf.read(path)
        assert len(y) == info.frames  # the header's length is all there: not truncated
        assert len(y) / sr > music_s  # the music plus the drums' ring-out
        assert np.abs(y).max() > 1e-3  # there is sound


def test_batch_output_equals_a_single_render(batch):
    """A worker process renders the same bytes as the one-score path (deterministic, complete)."""
    d, _ = batch
    r = subprocess.run([sys.executable, "-m", "percscore", "render", "good-b.pscore", "-o", "single.wav", "--quiet"],
                       cwd=d, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (d / "single.wav").read_bytes() == (d / "out" / "good-b.wav").read_bytes()


def test_no_partial_files_and_nothing_for_the_broken_score(batch):
    d, _ = batch
    names = sorted(p.name for p in (d / "out").iterdir())
    assert names == ["good-a.wav", "good-b.wav"]
    assert not list(d.rglob("*.part*"))
