"""Measurements on rendered audio: pitch, partials, locations, dynamics, onsets, level."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from . import helpers
from .conftest import RATE
from percscore.sound import excitation, felt, synthesize
from percscore.sound.synth import CEILING_DBFS

DYNAMIC_SPEEDS = {"pp": 1.5, "p": 2.3, "mp": 3.1, "mf": 4.0, "f": 5.0, "ff": 6.2}  # m/s, DESIGN.md §3 range


@pytest.mark.parametrize("drum_id", ["d32", "d29", "d26", "d23"])
def test_principal_tone_within_2_cents(drum_set, solo_thirds, drum_id):
    f11 = next(d.frequency_hz for d in drum_set if d.id == drum_id)
    x = solo_thirds[drum_id].sum(axis=1)[int(0.1 * RATE): int(4.1 * RATE)]  # 4 s after the attack
    freqs, mag = helpers.spectrum(x, RATE)
    f, _ = helpers.peak_near(freqs, mag, f11)
    assert abs(helpers.cents(f, f11)) <= 2.0


@pytest.mark.parametrize("drum_id", ["d32", "d29", "d26", "d23"])
def test_overtone_ratios_within_1_percent(drum_set, solo_thirds, drum_id):
    f11 = next(d.frequency_hz for d in drum_set if d.id == drum_id)
    x = solo_thirds[drum_id].sum(axis=1)[int(0.1 * RATE): int(4.1 * RATE)]
    freqs, mag = helpers.spectrum(x, RATE)
    f1, m1 = helpers.peak_near(freqs, mag, f11)
    for ratio in (1.50, 1.98, 2.44):
        f, m = helpers.peak_near(freqs, mag, f1 * ratio, rel=0.03)
        assert abs(f / f1 / ratio - 1) < 0.01, (ratio, f / f1)
        assert helpers.prominence_db(freqs, mag, f) > 20  # a real partial, standing out of its band


def test_center_stroke_has_no_principal(drum_set, locations):
    f11 = next(d.frequency_hz for d in drum_set if d.id == "d26")
    levels = {}
    for name in ("center", "one-third"):
        x = locations[name].sum(axis=1)[int(0.05 * RATE): int(2.05 * RATE)]
        freqs, mag = helpers.spectrum(x, RATE)
        # magnitude at the principal's frequency (the center stroke has no peak to find)
        levels[name] = 20 * math.log10(mag[np.argmin(abs(freqs - f11))] + 1e-300)
    assert levels["one-third"] - levels["center"] >= 30.0


def test_rim_is_brighter_than_one_third(locations):
    # centroid of the first 300 ms: the timbre of the stroke, before the long (m,1) ring dominates
    c = {k: helpers.centroid(v.sum(axis=1)[int(0.05 * RATE): int(0.35 * RATE)], RATE) for k, v in locations.items()}
    assert c["rim"] > 1.1 * c["one-third"]


@pytest.fixture(scope="module")
def dynamics_render(drum_set):
    times = {dyn: 0.2 + 1.5 * i for i, dyn in enumerate(DYNAMIC_SPEEDS)}
    impacts = [helpers.stroke(drum_set, "d29", times[d], speed=v) for d, v in DYNAMIC_SPEEDS.items()]
    perf = helpers.performance(drum_set, impacts)
    return times, synthesize(perf, sample_rate=RATE).samples


def test_dynamics_graded_pp_to_ff(dynamics_render):
    times, x = dynamics_render
    mono = x.sum(axis=1)
    peaks = []
    for dyn in DYNAMIC_SPEEDS:
        i = int(times[dyn] * RATE)
        peaks.append(20 * math.log10(np.abs(mono[i: i + int(0.2 * RATE)]).max()))
    assert all(b > a + 1.5 for a, b in zip(peaks, peaks[1:])), peaks
    # Sound pressure grows about linearly with the arrival speed (measured-references §3):
    # the span is at least 20·log10 of the speed ratio, less 1 dB.
    speeds = list(DYNAMIC_SPEEDS.values())
    assert peaks[-1] - peaks[0] >= 20 * math.log10(speeds[-1] / speeds[0]) - 1.0, peaks


def test_harder_strokes_are_brighter(drum_set):
    cents_ = []
    for v in (1.5, 6.2):
        x = synthesize(helpers.performance(drum_set, [helpers.stroke(drum_set, "d29", 0.05, speed=v)])).samples
        cents_.append(helpers.centroid(x.sum(axis=1)[int(0.05 * RATE): int(0.35 * RATE)], RATE))
    assert cents_[1] > 1.15 * cents_[0]


@pytest.fixture(scope="module")
def phrase(drum_set):
    """A four-drum phrase with a flam (two impacts 12 ms apart) and a hoop hit."""
    spec = [("d32", 0.100), ("d29", 0.437), ("d26", 0.811), ("d23", 1.123), ("d26", 1.5004),
            ("d26", 1.5124), ("d29", 1.9), ("d32", 2.35)]
    impacts = [helpers.stroke(drum_set, d, t, speed=3.0 + 0.3 * k) for k, (d, t) in enumerate(spec)]
    impacts.append(helpers.stroke(drum_set, "d23", 2.7, speed=4.0, r_over_R=1.0, surface="hoop"))
    perf = helpers.performance(drum_set, impacts)
    return perf, synthesize(perf, sample_rate=RATE).samples


def test_onsets_within_1ms_of_impacts(phrase):
    """Each impact's own contribution (the render minus the render without it — the synth
    is linear below the ceiling) starts within 1 ms of its time."""
    perf, full = phrase
    assert np.abs(full).max() < 10 ** (CEILING_DBFS / 20)  # no global rescale: linear regime
    for k, imp in enumerate(perf.impacts):
        rest = dataclasses.replace(perf, impacts=perf.impacts[:k] + perf.impacts[k + 1:])
        other = synthesize(rest, sample_rate=RATE).samples
        own = helpers.own_contribution(full, other, imp.time_s, RATE)
        onset = np.flatnonzero(own > 0.01 * own.max())[0] / RATE  # −40 dB of the stroke's peak
        assert abs(onset - imp.time_s) <= 0.001, (k, onset, imp.time_s)


def test_isolated_onset_from_silence(solo_thirds):
    x = np.abs(solo_thirds["d26"]).sum(axis=1)
    onset = np.flatnonzero(x > 10 ** (-50 / 20) * x.max())[0] / RATE
    assert abs(onset - 0.05) <= 0.001
    # silence before the stroke: nothing until the interpolator's reach (< 1 ms) before it,
    # and below −100 dB of the stroke inside that reach
    assert np.all(x[: int(0.049 * RATE)] == 0.0)
    assert x[: int(0.05 * RATE)].max() < 1e-5 * x.max()


def test_close_impacts_stay_two(drum_set, phrase):
    """The flam's two impacts sound as two: their sum, not one glued, stronger stroke."""
    perf, full = phrase
    flam = [i for i in perf.impacts if 1.5 <= i.time_s <= 1.52]
    assert len(flam) == 2
    one = synthesize(dataclasses.replace(perf, impacts=(flam[0],)), sample_rate=RATE).samples
    two = synthesize(dataclasses.replace(perf, impacts=(flam[1],)), sample_rate=RATE).samples
    both = synthesize(dataclasses.replace(perf, impacts=tuple(flam)), sample_rate=RATE).samples
    n = int(3.0 * RATE)  # before the end fade (whose place depends on the last impact)
    assert np.abs(both[:n] - (one[:n] + two[:n])).max() <= 1e-5 * np.abs(both).max()
    # (test_onsets_within_1ms_of_impacts finds the second one's own sound starting 12 ms later)


def test_never_above_full_scale_even_for_loud_rolls(drum_set):
    # a dense ff roll on all four drums, each stroke doubled by a second mallet within
    # 2 ms: ~+20 dB over the calibrated level, far past the ceiling
    impacts = [helpers.stroke(drum_set, d.id, 0.05 + k / 20 + dt, speed=6.5)
               for k in range(30) for d in drum_set for dt in (0.0, 0.002, 0.0031)]
    x = synthesize(helpers.performance(drum_set, impacts), sample_rate=RATE).samples
    peak = np.abs(x).max()
    assert peak <= 10 ** (CEILING_DBFS / 20) + 1e-12
    assert peak > 10 ** ((CEILING_DBFS - 0.01) / 20)  # scaled to the ceiling, not beyond
    # a uniform gain, not a limiter: no run of samples pinned at the peak
    assert np.count_nonzero(np.abs(x) > peak * (1 - 1e-9)) <= 2


def test_no_clicks_at_the_ends(solo_thirds, phrase):
    for x in (solo_thirds["d32"], phrase[1]):
        assert np.all(x[0] == 0.0)
        tail = np.abs(x[-int(0.1 * RATE):]).max()
        assert tail < 10 ** (-70 / 20)  # the ring-out is complete before the file ends
        assert np.abs(x[-1]).max() < 1e-7


def test_pan_follows_the_set(drum_set, solo_thirds):
    # low-left setup: heard from the audience (the default) the low 32" is on the right,
    # the high 23" on the left; from the player's place the reverse
    rms = {k: np.sqrt((v ** 2).mean(axis=0)) for k, v in solo_thirds.items()}
    assert rms["d32"][1] > 2 * rms["d32"][0]
    assert rms["d23"][0] > 2 * rms["d23"][1]
    for d in ("d32", "d23"):
        perf = helpers.performance(drum_set, [helpers.stroke(drum_set, d, 0.05, speed=3.0)])
        p = synthesize(perf, sample_rate=RATE, listener="player").samples
        # mirrored (within the dense layer's two independent noises)
        assert np.allclose(np.sqrt((p ** 2).mean(axis=0))[::-1], rms[d], rtol=0.05)


def test_deterministic_samples(phrase):
    perf, full = phrase
    again = synthesize(perf, sample_rate=RATE).samples
    assert np.array_equal(full, again)


def _shaft_on_the_hoop(stroke):
    """``stroke`` moved onto the hoop and struck by the shaft: a 1.5 ms contact at the
    same speed, its force sampled at the simulator's 10 kHz contact rate (the simulated
    shaft-on-hoop contacts of generated scores last 1.5-1.7 ms at 5-6 m/s)."""
    v = stroke.normal_velocity_mps
    k = felt.stiffness_for(0.0015, mass_kg=excitation.MALLET_EFFECTIVE_MASS_KG, speed_mps=v,
                           exponent=excitation.HERTZ_EXPONENT)
    f = excitation.hertz_pulse(v, rate_hz=10000.0, stiffness=k)
    return dataclasses.replace(stroke, surface="hoop", r_over_R=1.04, part="shaft", force_n=f,
                               force_rate_hz=10000.0, contact_ms=1.5, peak_force_n=float(f.max()),
                               impulse_ns=float(f.sum() / 10000.0))


def test_counterhoop_hit_is_metallic_and_bright(drum_set):
    """A shaft on the hoop (a metal-hard contact, its simulated force series): the
    counterhoop's ring, above 1 kHz, a few dB under a one-third stroke of the same impulse."""
    third = helpers.stroke(drum_set, "d26", 0.05, speed=3.0)
    hoop = dataclasses.replace(third, surface="hoop", r_over_R=1.04, contact_ms=1.5, force_rate_hz=2000.0,
                               part="shaft")
    x = {k: synthesize(helpers.performance(drum_set, [i]), sample_rate=RATE).samples.sum(axis=1)
         for k, i in (("third", third), ("hoop", hoop))}
    c = {k: helpers.centroid(v[int(0.05 * RATE): int(0.35 * RATE)], RATE) for k, v in x.items()}
    assert c["hoop"] > 2 * c["third"]
    high = {}
    for k, v in x.items():
        freqs, mag = helpers.spectrum(v[int(0.05 * RATE): int(0.55 * RATE)], RATE, pad=1)
        high[k] = float((mag[freqs > 1000] ** 2).sum())
    # the hoop's ring: ≥ 3 dB more above 1 kHz than a head stroke, whose felt noise and
    # dense upper modes already carry the recorded 0–50 ms brightness there
    assert high["hoop"] > 2 * high["third"]
    level = {k: 20 * math.log10(np.abs(v).max()) for k, v in x.items()}
    assert -12 < level["hoop"] - level["third"] < 0


def test_a_felt_on_the_hoop_knocks_where_the_shaft_rings(drum_set):
    """The same 3 m/s contact on the hoop, by the shaft and by the felt (``Impact.part``):
    the shaft's is the simulated 1.5 ms series, the felt's the felt law's 4 ms contact
    (the felt, not the steel, is the soft body), whose spectrum falls off below the
    counterhoop's modes (0.7 kHz up on this drum): at least 10 dB less above 500 Hz and
    a lower peak than the shaft's."""
    third = helpers.stroke(drum_set, "d26", 0.05, speed=3.0)
    shaft = _shaft_on_the_hoop(third)
    felt = dataclasses.replace(shaft, part="felt")
    x = {k: synthesize(helpers.performance(drum_set, [i]), sample_rate=RATE).samples.sum(axis=1)
         for k, i in (("shaft", shaft), ("felt", felt))}
    high = {}
    for k, v in x.items():
        freqs, mag = helpers.spectrum(v[int(0.05 * RATE): int(0.55 * RATE)], RATE, pad=1)
        high[k] = float((mag[freqs > 500] ** 2).sum())
    assert 10 * math.log10(high["felt"] / high["shaft"]) < -10.0
    assert np.abs(x["felt"]).max() < np.abs(x["shaft"]).max()


def test_contact_back_dated_before_zero(drum_set):
    """The simulator back-dates a contact by up to a step; one at t < 0 still sounds whole."""
    first = dataclasses.replace(helpers.stroke(drum_set, "d26", 0.0), time_s=-0.00005)
    x = synthesize(helpers.performance(drum_set, [first]), sample_rate=RATE).samples
    ref = synthesize(helpers.performance(drum_set, [helpers.stroke(drum_set, "d26", 0.0)]), sample_rate=RATE).samples
    # the same stroke, 50 µs early: same peak and energy, and no cut pulse (no click)
    assert np.abs(x).max() == pytest.approx(np.abs(ref).max(), rel=0.1)  # the dense layer picks its noise by the onset time
    assert np.sum(x ** 2) == pytest.approx(np.sum(ref ** 2), rel=0.02)
    assert np.abs(x[0]).max() < 1e-3 * np.abs(x).max()
