import math

import numpy as np
import pytest

from percscore.instrument import (
    DRUM_RANGES, HAND_SPREAD_M, LOCATION_R_OVER_R, in_range, midi_number, pitch_frequency, place_drums, polar_on_head,
    strike_point,
)
from percscore.types import Drum


def drum(i, size, pitch):
    return Drum(id=i, size_in=size, pitch=pitch, frequency_hz=pitch_frequency(pitch))


@pytest.mark.parametrize("pitch,midi", [("A4", 69), ("C4", 60), ("Bb2", 46), ("F#3", 54), ("D2", 38)])
def test_midi_numbers(pitch, midi):
    assert midi_number(pitch) == midi


def test_frequency_equal_temperament():
    assert pitch_frequency("A2") == pytest.approx(110.0)
    assert pitch_frequency("A#2") / pitch_frequency("A2") == pytest.approx(2 ** (1 / 12))


@pytest.mark.parametrize("bad", ["H2", "C", "2C", "Cb", "", "A##2"])
def test_bad_pitch_names_rejected(bad):
    with pytest.raises(ValueError):
        midi_number(bad)


def test_ranges_match_tab_4_1():
    assert in_range(32, "D2") and in_range(32, "A2") and not in_range(32, "Bb2")
    assert in_range(23, "D3") and not in_range(23, "C3")
    assert set(DRUM_RANGES) == {23, 26, 29, 32}


def test_low_drum_on_the_left_by_default_and_right_in_german_setup():
    ds = [drum("high", 26, "D3"), drum("low", 32, "F2"), drum("mid", 29, "Bb2")]
    xs = {p.drum.id: p.center[0] for p in place_drums(ds)}
    assert xs["low"] < xs["mid"] < xs["high"]
    xs = {p.drum.id: p.center[0] for p in place_drums(ds, "low-right")}
    assert xs["low"] > xs["mid"] > xs["high"]


def test_drums_do_not_overlap():
    ds = [drum("a", 32, "D2"), drum("b", 29, "G2"), drum("c", 26, "C3"), drum("d", 23, "F3")]
    ps = place_drums(ds)
    for i in range(len(ps)):
        for j in range(i + 1, len(ps)):
            d = math.dist(ps[i].center[:2], ps[j].center[:2])
            assert d > ps[i].radius_m + ps[j].radius_m


@pytest.mark.parametrize("size", [20, 23, 26, 29, 32])
@pytest.mark.parametrize("location", ["one-third", "center", "rim"])
def test_strike_points_lie_at_their_radius_and_hands_apart(location, size):
    # each hand's spot sits at its location's own r/R, the hands HAND_SPREAD_M either
    # side of the beating line (round the head, not nearer its hoop)
    (p,) = place_drums([drum("g", size, "G2")])
    r = strike_point(p, location, "R")
    l = strike_point(p, location, "L")
    if location == "center":
        assert np.allclose(r, p.center) and np.allclose(l, p.center)
        return
    assert r[0] > l[0]  # right hand to the right
    assert np.linalg.norm(r[:2] - l[:2]) == pytest.approx(2 * HAND_SPREAD_M, abs=1e-9)
    for pt in (r, l):
        rr, _ = polar_on_head(p, pt)
        assert rr == pytest.approx(LOCATION_R_OVER_R[location], abs=1e-9)
        assert pt[2] == pytest.approx(p.center[2])
    # one-third / rim spots are on the performer's side of the head
    if location != "center":
        assert np.linalg.norm(r[:2]) < np.linalg.norm(p.center[:2])
