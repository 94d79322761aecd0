"""``percscore play`` as a user runs it: a separate process sending to our loopback server."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from percscore.live.constants import ADDRESS_IMPACT

from .live_helpers import make_performance


def _percscore(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "percscore", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture
def saved_perf(tmp_path):
    perf = make_performance([0.05 + 0.08 * k for k in range(12)], stray=(5,))
    path = tmp_path / "perf.npz"
    perf.save(path)
    return perf, path


def test_play_saved_performance_over_osc(osc_receiver, saved_perf, tmp_path):
    host, port, got = osc_receiver
    perf, path = saved_perf
    report = tmp_path / "latency.json"
    r = _percscore("play", str(path), "--osc", f"{host}:{port}", "--no-audio", "--report", str(report), "-q",
                   "--tip-rate", "20")
    assert r.returncode == 0, r.stderr
    end = time.monotonic() + 2
    while len(got.of(ADDRESS_IMPACT)) < 12 and time.monotonic() < end:
        time.sleep(0.01)
    msgs = got.of(ADDRESS_IMPACT)
    assert [a[2] for _, a in msgs] == [0, 1, 2, 3, 4, -1, 6, 7, 8, 9, 10, 11]
    doc = json.loads(report.read_text())
    assert doc["impacts_sent"] == 12 and doc["passes"] == 1
    assert doc["audio"] == "audio: off (--no-audio)"
    # the report's timing: due at the impacts' offsets, none sent early.  How evenly they
    # left depends on the machine's load: test_live_osc_loopback checks the pacing on a
    # simulated clock, and percscore bench measures it on this one (live_jitter_ms).
    assert [i["offset_s"] for i in doc["impacts"]] == pytest.approx([i.time_s for i in perf.impacts], abs=1e-9)
    assert doc["latency_ms"]["max"] >= doc["latency_ms"]["median"] >= 0
    assert min(i["latency_ms"] for i in doc["impacts"]) >= 0 and doc["spread_ms"] >= 0
    # the tip stream: both hands at 20 Hz over the pass (0 .. last frame)
    n_per_hand = int(np.floor(float(perf.t[-1]) * 20 + 1e-9)) + 1
    assert doc["tips_sent"] == 2 * n_per_hand
    tips = got.of("/percscore/tip")
    assert len(tips) == 2 * n_per_hand
    assert [a[1] for _, a in tips[::2]] == pytest.approx([k / 20 for k in range(n_per_hand)], abs=1e-6)


def test_play_without_osc_prints_each_impact(saved_perf):
    perf, path = saved_perf
    r = _percscore("play", str(path), "--no-audio", "--loop", "2")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if "stroke" in ln]
    assert len(lines) == 2 * len(perf.impacts)
    assert "printing the impacts" in r.stderr and "sent 24 impacts in 2 pass(es)" in r.stderr


def test_play_reports_missing_audio_support_and_goes_on(saved_perf):
    """Default (--audio auto): without sounddevice or a device, say so; never crash."""
    try:
        import sounddevice  # noqa: F401
        pytest.skip("sounddevice is importable here; this test is about its absence")
    except (ImportError, OSError):
        pass
    perf, path = saved_perf
    r = _percscore("play", str(path), "--audio")
    assert r.returncode == 0, r.stderr
    assert "no audio:" in r.stderr and "sounddevice" in r.stderr


@pytest.mark.parametrize("osc, status, text", [
    ("localhost", 2, "HOST:PORT"),
    ("127.0.0.1:99999", 2, "between 1 and 65535"),
    ("no-such-host.invalid:9000", 1, "cannot resolve host"),
])
def test_play_bad_osc_target(saved_perf, osc, status, text):
    _, path = saved_perf
    r = _percscore("play", str(path), "--osc", osc, "--no-audio")
    assert r.returncode == status
    assert text in r.stderr and "Traceback" not in r.stderr


def test_play_missing_or_bad_file(tmp_path):
    r = _percscore("play", str(tmp_path / "nope.pscore"), "--no-audio")
    assert r.returncode == 1 and "no such file" in r.stderr
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    r = _percscore("play", str(bad), "--no-audio")
    assert r.returncode == 1 and "not a readable percscore performance" in r.stderr and "Traceback" not in r.stderr


TINY = """title "tiny live"
meter 4/4
tempo 120
drum A 29in F2
mf
R4 L R L |
"""


def test_play_a_score_through_the_whole_chain(osc_receiver, tmp_path):
    """A real score: compiled, planned, simulated by MuJoCo in the player's process, then sent."""
    host, port, got = osc_receiver
    score = tmp_path / "tiny.pscore"
    score.write_text(TINY)
    report = tmp_path / "r.json"
    r = _percscore("play", str(score), "--osc", f"{host}:{port}", "--no-audio", "-q", "--report", str(report),
                   timeout=240)
    assert r.returncode == 0, r.stderr
    doc = json.loads(report.read_text())
    n = doc["impacts_sent"]
    end = time.monotonic() + 2
    while len(got.of(ADDRESS_IMPACT)) < n and time.monotonic() < end:
        time.sleep(0.01)
    msgs = got.of(ADDRESS_IMPACT)
    scored = [a[2] for _, a in msgs if a[2] >= 0]
    assert scored == sorted(set(scored)) == [0, 1, 2, 3]  # every stroke once, in order
    assert [a[1] for _, a in msgs if a[2] >= 0] == ["R", "L", "R", "L"]
    assert [a[3] for _, a in msgs if a[2] >= 0] == pytest.approx([0.0, 0.5, 1.0, 1.5], abs=1e-6)
    offsets = np.array([i["offset_s"] for i in doc["impacts"]])
    assert np.abs(offsets[[a[2] >= 0 for _, a in msgs]] - [0.0, 0.5, 1.0, 1.5]).max() < 0.05
    assert min(i["latency_ms"] for i in doc["impacts"]) >= 0  # none early (evenness: see above)
    drums = got.of("/percscore/drum")
    assert [a for _, a in drums] == [("A", 29, "F2", pytest.approx(87.307, abs=1e-3))]


def test_ctrl_c_ends_an_endless_loop_with_a_report(saved_perf, tmp_path):
    import signal

    _, path = saved_perf
    report = tmp_path / "r.json"
    p = subprocess.Popen([sys.executable, "-m", "percscore", "play", str(path), "--no-audio", "--loop",
                          "--report", str(report)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = 0
    while seen < 14:  # one whole pass and the start of the next, printed as they are played
        line = p.stdout.readline()
        assert line, p.stderr.read()
        seen += "stroke" in line
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    doc = json.loads(report.read_text())
    assert doc["stopped"] is True and doc["passes"] >= 1
    assert doc["impacts_sent"] >= 14
    assert "Traceback" not in err and "sent " in err
