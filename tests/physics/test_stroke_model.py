"""The stroke model (percscore.physics.strokes): each planned stroke's phases, arrival
speed, strike point, rebound policy and the hand's free time, read from a compiled plan."""

from __future__ import annotations

import math

import numpy as np

from percscore import dsl, pipeline
from percscore.physics.preroll import with_preroll
from percscore.physics.strokes import stroke_model

FRENCH = ("tempo 60\nmeter 4/4\ndrum A 29in F2\ndrum B 26in Bb2\n"
          "pp R4 L R L | ff R4 L R L | mf R16 L R L R L R L R L R L R L R L |\n")


def _model(text: str, name: str = "strokes.pscore"):
    """(timeline, the trajectory the simulator plays (pre-roll included), its stroke model)."""
    tl = dsl.compile_text(text, name)
    _, traj = pipeline.plan(tl)
    traj, _ = with_preroll(traj)
    return tl, traj, stroke_model(tl, traj)


def test_every_planned_impact_is_one_stroke_with_its_hand_point_and_free_time():
    tl, traj, model = _model(FRENCH)
    assert sorted(s.stroke for s in model.strokes) == sorted(int(k) for k in traj.impact_stroke)
    scored = {s.index: s for s in tl.strokes}
    tick = 1.0 / traj.rate_hz
    for h in ("R", "L"):
        own = model.of_hand(h)
        assert [s.hand for s in own] == [h] * len(own)
        assert all(scored[s.stroke].hand == h for s in own)
        assert math.isinf(own[0].free_s)
        for a, b in zip(own, own[1:]):
            # the free time is the hand's impact-to-impact interval: the scored one, to a tick
            assert abs(b.free_s - (scored[b.stroke].time_s - scored[a.stroke].time_s)) <= tick + 1e-9
            assert b.previous_s == a.impact_s and a.next_s == b.impact_s
    j = {int(k): i for i, k in enumerate(traj.impact_stroke)}
    for s in model.strokes:
        assert np.allclose(s.point, traj.impact_point[j[s.stroke]])


def test_phases_follow_each_other_and_the_approach_starts_at_the_top_of_the_arc():
    _, traj, model = _model(FRENCH)
    rate = traj.rate_hz
    for h in ("R", "L"):
        row = traj.hands.index(h)
        own = model.of_hand(h)
        for a, b in zip(own, own[1:]):
            assert a.recovery[1] == b.approach[0]   # a hand's phases tile its time
        z = traj.tip[row, :, 2]
        for j, s in enumerate(own):
            assert s.approach[0] < s.approach[1] == s.impact_s == s.contact[0]
            assert s.contact[1] == s.rebound_phase[0] <= s.rebound_phase[1] == s.recovery[0]
            k0, k1 = round(s.approach[0] * rate), round(s.impact_s * rate)
            lo = math.ceil(own[j - 1].rebound_phase[1] * rate - 1e-9) if j else 0
            # the approach starts at the top of the arc since the hand's last rebound, a
            # real stroke's height above the head it comes down to
            assert z[k0] >= z[lo:k1 + 1].max() - 1e-12
            assert z[k0] - z[k1] > 0.005, (s.stroke, z[k0] - z[k1])


def test_arrival_speed_follows_the_marking_and_fast_strokes_lead_the_rebound():
    """Dynamics are arrival speeds (pp slower than ff); a French hand waits for the
    rebound of its slow quarters but leads that of its sixteenths, and a German hand
    leads them all."""
    tl, _, model = _model(FRENCH)
    bar = {s.index: s.bar for s in tl.strokes}
    speeds = {b: [s.arrival_mps for s in model.strokes if bar[s.stroke] == b] for b in (1, 2, 3)}
    assert max(speeds[1]) < min(speeds[2])
    policy = {b: {s.rebound for s in model.strokes if bar[s.stroke] == b} for b in (1, 2, 3)}
    assert policy[2] == {"wait"} and policy[3] == {"lead"}
    _, _, german = _model("grip german\n" + FRENCH, "german.pscore")
    assert {s.rebound for s in german.strokes} == {"lead"}
    # a waiting stroke keeps no inertial feed-forward around its impact, a leading one does
    assert all((s.ff_off_s is None) == (s.rebound == "lead") for s in model.strokes)
