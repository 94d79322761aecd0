"""Real OSC over UDP on 127.0.0.1: every stroke arrives once, in order, on time.

Jitter is measured on the receiver: for each impact message, (arrival perf_counter) −
(its scheduled offset in the performance).  A constant start-up offset cancels out; what
is left is how unevenly the messages were paced, which must stay within 5 ms.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from percscore.live import play
from percscore.live.constants import ADDRESS_IMPACT, ADDRESS_START, ADDRESS_STOP, ADDRESS_TIP, LOOP_GAP_S

from .live_helpers import make_performance

JITTER_LIMIT_S = 0.005


def _wait_for(got, address, n, timeout=2.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and len(got.of(address)) < n:
        time.sleep(0.01)
    return got.of(address)


def test_every_stroke_once_in_order_within_jitter(osc_receiver):
    host, port, got = osc_receiver
    times = [0.05 + 0.09 * k for k in range(16)]  # a 16-stroke roll at ~11 strokes/s
    perf = make_performance(times)
    report = play(perf, osc=(host, port), lead_in_s=0.1)
    msgs = _wait_for(got, ADDRESS_IMPACT, len(times))
    strokes = [a[2] for _, a in msgs]
    assert strokes == list(range(len(times)))  # each once, in order
    arrival = np.array([t for t, _ in msgs])
    offsets = np.array([i.time_s for i in perf.impacts])
    d = arrival - offsets
    assert d.max() - d.min() <= JITTER_LIMIT_S
    # against the player's own t0 the messages are neither early nor much late
    lateness = arrival - (report.t0 + offsets)
    assert lateness.min() >= 0.0
    assert np.median(lateness) <= JITTER_LIMIT_S
    assert report.impacts_sent == len(times) and report.send_errors == 0
    assert report.latency.count == len(times) and report.latency.spread_ms <= JITTER_LIMIT_S * 1000
    assert [a[0] for _, a in got.of(ADDRESS_START)] == ["live test"]
    assert len(_wait_for(got, ADDRESS_STOP, 1)) == 1


def test_two_passes_and_tip_stream(osc_receiver):
    host, port, got = osc_receiver
    perf = make_performance([0.02, 0.12, 0.22], tail_s=0.1)
    report = play(perf, osc=(host, port), passes=2, tip_rate_hz=25.0, lead_in_s=0.05)
    msgs = _wait_for(got, ADDRESS_IMPACT, 6)
    assert [a[2] for _, a in msgs] == [0, 1, 2, 0, 1, 2]
    arrival = np.array([t for t, _ in msgs])
    period = float(perf.t[-1]) + LOOP_GAP_S
    # the second pass is the first shifted by one period (+ gap)
    assert np.abs((arrival[3:] - arrival[:3]) - period).max() <= JITTER_LIMIT_S
    tips = _wait_for(got, ADDRESS_TIP, report.tips_sent)
    assert len(tips) == report.tips_sent > 0
    assert {a[0] for _, a in tips} == {"R", "L"}
    assert report.passes == 2


def test_stop_event_ends_an_endless_loop(osc_receiver):
    host, port, got = osc_receiver
    perf = make_performance([0.05, 0.15], tail_s=0.05)
    stop = threading.Event()
    timer = threading.Timer(0.6, stop.set)
    timer.start()
    t = time.perf_counter()
    report = play(perf, osc=(host, port), passes=0, stop=stop, lead_in_s=0.02)
    elapsed = time.perf_counter() - t
    timer.cancel()
    assert report.stopped
    assert elapsed < 3.0  # bounded: returned soon after stop was set
    assert report.passes >= 1  # each pass lasts 0.2 + 0.5 s gap
    # whatever was sent arrived, still in order within each pass
    strokes = [a[2] for _, a in _wait_for(got, ADDRESS_IMPACT, report.impacts_sent)]
    assert strokes == [0, 1] * (len(strokes) // 2) + [0] * (len(strokes) % 2)


def test_without_sound_device_or_library_playback_goes_on(osc_receiver):
    """Audio requested: either a device plays it, or the report says clearly why not."""
    from percscore.types import Audio

    host, port, got = osc_receiver
    perf = make_performance([0.05, 0.1])
    audio = Audio(samples=np.zeros((4800, 2)), sample_rate=48000)
    report = play(perf, osc=(host, port), audio=audio, lead_in_s=0.05)
    assert report.audio_status.startswith(("audio: playing", "no audio: "))
    try:
        import sounddevice  # noqa: F401
    except (ImportError, OSError):
        assert "sounddevice" in report.audio_status or "PortAudio" in report.audio_status
    assert [a[2] for _, a in _wait_for(got, ADDRESS_IMPACT, 2)] == [0, 1]


def test_bad_arguments():
    perf = make_performance([0.1])
    with pytest.raises(ValueError):
        play(perf, passes=-1)


def test_realtime_priority_is_restored_after_play():
    import os

    from percscore.live.pacer import realtime_priority

    before = os.sched_getscheduler(0)
    with realtime_priority() as what:
        inside = os.sched_getscheduler(0)
        assert (inside == os.SCHED_FIFO) == what.startswith("SCHED_FIFO")
    assert os.sched_getscheduler(0) == before
    with realtime_priority(False) as what:
        assert what.startswith("normal") and os.sched_getscheduler(0) == before
