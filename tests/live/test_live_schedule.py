"""The OSC schedule built from a Performance: order, arguments, tip sampling."""

from __future__ import annotations

import numpy as np
import pytest
from pythonosc.osc_message import OscMessage

from percscore.live import build_schedule, impact_args
from percscore.live.constants import ADDRESS_DRUM, ADDRESS_IMPACT, ADDRESS_START, ADDRESS_STOP, ADDRESS_TIP, STRAY_STROKE

from .live_helpers import make_performance


def test_impacts_in_time_order_with_documented_arguments():
    perf = make_performance([0.5, 0.1, 0.3], stray=(2,))
    sched = build_schedule(perf)
    imps = sched.impacts
    assert [e.offset_s for e in imps] == sorted(i.time_s for i in perf.impacts)
    # the wire format decodes back to the same arguments, with OSC types s s i f f f f f
    by_time = sorted(perf.impacts, key=lambda i: i.time_s)
    for ev, imp in zip(imps, by_time):
        decoded = OscMessage(ev.message.dgram)
        assert decoded.address == ADDRESS_IMPACT
        params = decoded.params
        assert params[0] == "D1" and params[1] == imp.hand
        assert isinstance(params[2], int)
        assert params[3:] == pytest.approx([imp.score_time_s if imp.score_time_s is not None else imp.time_s,
                                            imp.normal_velocity_mps, imp.r_over_R, imp.theta_rad,
                                            imp.peak_force_n], rel=1e-6)
    stray = [e for e in imps if e.stroke is None]
    assert len(stray) == 1 and stray[0].args[2] == STRAY_STROKE
    assert stray[0].args[3] == pytest.approx(perf.impacts[2].time_s)  # stray: simulated time


def test_start_first_stop_last():
    perf = make_performance([0.0, 0.2])
    ev = build_schedule(perf).events
    assert ev[0].address == ADDRESS_START and ev[0].offset_s == 0.0
    assert ev[1].address == ADDRESS_DRUM and ev[1].args == ("D1", 29, "G2", 98.0)
    assert ev[-1].address == ADDRESS_STOP
    assert ev[-1].offset_s == pytest.approx(perf.t[-1])


def test_tip_messages_sample_the_recorded_tip():
    perf = make_performance([0.1, 0.2], tail_s=0.9)  # ~1.1 s
    rate = 20.0
    sched = build_schedule(perf, tip_rate_hz=rate)
    tips = [e for e in sched.events if e.address == ADDRESS_TIP]
    n_per_hand = int(np.floor(sched.period_s * rate + 1e-9)) + 1
    assert len(tips) == 2 * n_per_hand
    for e in tips:
        hand, t, x, y, z = e.args
        assert e.offset_s == pytest.approx(t)
        assert x == pytest.approx(t, abs=0.5 / perf.frame_rate_hz + 1e-9)  # the fixture's tip has x = t
        assert y == (0.0 if hand == "R" else 1.0) and z == 1.0


def test_simultaneous_impact_goes_before_tip_samples():
    perf = make_performance([0.5], onset_delay_s=0.0)
    ev = [e for e in build_schedule(perf, tip_rate_hz=10.0).events if abs(e.offset_s - 0.5) < 1e-12]
    assert [e.kind for e in ev] == ["impact", "tip", "tip"]


def test_tip_rate_bounds():
    perf = make_performance([0.1])
    with pytest.raises(ValueError):
        build_schedule(perf, tip_rate_hz=-1)
    with pytest.raises(ValueError):
        build_schedule(perf, tip_rate_hz=1000)


def test_impact_args_order():
    perf = make_performance([0.25])
    imp = perf.impacts[0]
    args = impact_args(imp)
    assert args == (imp.drum, imp.hand, 0, imp.score_time_s, imp.normal_velocity_mps, imp.r_over_R,
                    imp.theta_rad, imp.peak_force_n)
