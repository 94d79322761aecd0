"""Dynamics as arrival speed, on the plan: a marking sets the mallet's arrival speed at any
tempo, hairpins move it continuously, an accent adds to it, a stroke the tempo cannot
reach is played as fast as the hand can and warned about (``percscore check`` too), and a
mode keeps its shape from slow to fast.  Small scores generated here, never the examples.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from percscore.cli.main import main
from percscore.dsl import compile_file
from percscore.gestures import analysis, dynamics
from percscore.gestures import constants as C
from percscore.gestures.plan import make_plan
from percscore.instrument import HEAD_HEIGHT_M
from percscore.types import DYNAMICS, dynamic_intensity

from .gesture_helpers import alternating, make_timeline

RATE = 250.0


def _score(tmp_path, body: str, *, tempo: int = 100, name: str = "s.pscore", mode: str = "legato"):
    p = tmp_path / name
    p.write_text(f'title "t"\ngrip french\ntempo {tempo}\nmeter 4/4\ndrum A 29in F2\nmode {mode}\nsticking R\n{body}\n',
                 encoding="utf-8")
    return p


def _impact_speeds(r):
    """{stroke: downward target speed at its impact sample (m/s)} of a PlanResult."""
    tr = r.trajectory
    out = {}
    for t, h, s in zip(tr.impact_t, tr.impact_hand, tr.impact_stroke):
        out[int(s)] = float(-tr.vel[int(h), int(round(t * RATE)), 2])
    return out


def test_the_mapping_spans_the_measured_range_log_spaced():
    v = [dynamics.arrival_speed("legato", dynamic_intensity(d)) for d in DYNAMICS]
    # §3: ~0.5 m/s at pp, 5-6.5 m/s at ff; §1: the capture's legato (taken as mf) 2.2 m/s
    assert v[0] == pytest.approx(0.5, rel=0.1) and 5.0 <= v[-1] <= 6.5
    assert v[DYNAMICS.index("mf")] == pytest.approx(C.CAPTURE_STROKES["legato"].v_in)
    assert 20 * math.log10(v[-1] / v[0]) >= 20.0
    steps = np.diff(20 * np.log10(v))
    assert np.allclose(steps, steps[0])  # even steps in dB
    # an accent adds on top of the dynamic, capped at the top of the real range
    for d in DYNAMICS:
        i = dynamic_intensity(d)
        assert dynamics.arrival_speed("accent", i) > dynamics.arrival_speed("legato", i)
        assert dynamics.arrival_speed("vertical-accent", i) <= C.MAX_ARRIVAL_SPEED_MPS


@pytest.mark.parametrize("bpm", [60, 100, 160])
def test_a_marking_sets_the_arrival_speed_at_any_tempo(tmp_path, bpm):
    eights = "8 8 8 8 8 8 8 8 | " * 2
    p = _score(tmp_path, f"pp\n{eights}\nmf\n{eights}\nff\n{eights}", tempo=bpm)
    tl = compile_file(p)
    r = make_plan(tl)
    got = _impact_speeds(r)
    for s in tl.strokes:
        assert got[s.index] == pytest.approx(dynamics.arrival_speed(s.mode, s.intensity), rel=1e-6), (bpm, s.index)
    assert not tl.warnings
    # the first stroke of the score too: it has its marking's speed
    assert got[0] == pytest.approx(dynamics.arrival_speed("legato", 0.0), rel=1e-6)


def test_at_speed_the_stroke_is_lower_not_softer():
    """Same mf 8ths at quarter = 60 and 160: the same arrival, the height ~ the time there is."""
    out = {}
    for bpm in (60, 160):
        ioi = 30.0 / bpm  # alternating eighths
        r = make_plan(make_timeline(alternating(16, ioi)))
        tr = r.trajectory
        peaks = [tr.tip[0, int(a * RATE): int(b * RATE), 2].max() - C.HEAD_Z_M
                 for a, b in zip(tr.impact_t[2:-2:2], tr.impact_t[4::2])]
        out[bpm] = (np.median(list(_impact_speeds(r).values())), np.mean(peaks))
    assert out[60][0] == pytest.approx(out[160][0], rel=1e-6)
    assert out[160][1] < 0.6 * out[60][1]


def test_hairpins_and_rolls_follow_the_intensity_continuously(tmp_path):
    p = _score(tmp_path, "pp\ncresc to ff over 1 bars\nroll R1 | z1 |", tempo=60)
    tl = compile_file(p)
    sp = _impact_speeds(make_plan(tl))
    v = np.array([sp[s.index] for s in tl.strokes])
    inten = np.array([s.intensity for s in tl.strokes])
    assert len(v) >= 24 and np.all(np.diff(inten) >= 0) and np.all(np.diff(v) > 0)
    assert 20 * math.log10(v[-1] / v[0]) >= 15.0
    # no step larger than a sixth of the span: a ramp, not the markings' stairs
    assert np.diff(np.log(v)).max() < np.log(v[-1] / v[0]) / 6


def test_an_unreachable_marking_is_played_as_fast_as_the_hand_can_and_warned(tmp_path, capsys):
    p = _score(tmp_path, "mf\n4 4 4 4 |\nff\nroll R1 at 20/s |", tempo=60)
    tl = compile_file(p)
    r = make_plan(tl)
    fast = [d for d in r.details if d.asked_speed_mps > d.arrival_speed_mps * (1 + 1e-9)]
    assert fast, "every roll stroke 100 ms after its hand's previous one"
    for d in fast:
        assert d.arrival_speed_mps == pytest.approx(dynamics.reachable_speed(0.1), rel=0.05)
    # positioned at the first such stroke, from check and from compile alike
    w = [x for x in tl.warnings if "m/s arrival" in x.message]
    assert len(w) >= 1 and (w[0].line, w[0].col) == (11, 6)
    assert main(["check", str(p)]) == 0
    err = capsys.readouterr().err
    assert f"{p}:11:6: warning: ff legato asks the right hand" in err and "dB softer" in err
    # a reachable score is clean
    q = _score(tmp_path, "ff\n8 8 8 8 8 8 8 8 |", tempo=160, name="q.pscore")
    assert main(["check", str(q)]) == 0
    assert "warning" not in capsys.readouterr().err


def test_a_mode_keeps_its_shape_from_slow_to_fast():
    """The preparation's highest point (the part of the stroke that dominates, §1) stays on
    its phase whatever the tempo: each hand every 1.6, 0.8 and 0.4 s."""
    for mode, ref in C.CAPTURE_STROKES.items():
        for ioi in (0.8, 0.4, 0.2):
            r = make_plan(make_timeline(alternating(12, ioi, mode=mode)))
            tr = r.trajectory
            sel = np.flatnonzero(tr.impact_hand == 0)
            m = analysis.capture_metrics(tr.tip[0, :, 2], tr.impact_t[sel])
            phase = np.nanmedian(m[1:-1, analysis.CAPTURE_METRICS.index("peak_phase")])
            assert abs(phase - ref.peak_phase) <= 0.1, (mode, ioi, phase)


def test_french_units_planned_at_the_capture_tempo_are_the_reference_strokes():
    """Each mode alone at mf, each hand striking every §1 duration (hands alternating): the
    planned tip against measured-references.md §1 — duration, range of motion, arrival and
    leave speeds within ±15 %, the highest point within ±0.1, the 40 ms heights ±25 %."""
    tol = (0.15, 0.15, 0.15, 0.15, None, 0.25, 0.25)
    for mode, ref in C.CAPTURE_STROKES.items():
        r = make_plan(make_timeline(alternating(14, ref.duration_s / 2, mode=mode)))
        tr = r.trajectory
        rows = []
        for h in (0, 1):
            sel = np.flatnonzero(tr.impact_hand == h)
            rows.append(analysis.capture_metrics(tr.tip[h, :, 2], tr.impact_t[sel])[1:-1])
        got = np.nanmedian(np.vstack(rows), axis=0)
        want = [ref.duration_s, ref.rom_m, ref.v_in, ref.v_out, ref.peak_phase, ref.h_before_m, ref.h_after_m]
        for name, g, w, rel in zip(analysis.CAPTURE_METRICS, got, want, tol):
            if rel is None:
                assert abs(g - w) <= 0.1, (mode, name, g, w)
            else:
                assert g == pytest.approx(w, rel=rel), (mode, name, g, w)


def test_a_loud_staccato_roll_rebounds_within_the_hands_braking(tmp_path):
    """A roll stroke is the rebound arc; as planned, its rise off the head brakes at most
    MAX_TIP_ACCEL_MPS2 to the apex halfway to the hand's next stroke, as its arrival is
    reached under the same bound.  An ff staccato roll's arcs left the head at 11.6-17 m/s
    (the captured staccato's leave speed scaled with its arrival) where that braking allows
    8-10 m/s, and rose 0.55-0.97 m above the head between strokes 0.2-0.25 s apart."""
    p = tmp_path / "roll.pscore"
    p.write_text('grip german\ntempo 106\nmeter 4/4\ndrum A 32in G2\nperformer height 1.68 mass 60 seat 0.60\n'
                 "mode staccato\nlocation center\nff roll R2 at 8/s roll L2 at 10/s |\n", encoding="utf-8")
    out = tmp_path / "roll.npz"
    assert main(["trajectory", str(p), "-o", str(out)]) == 0
    z = np.load(out)
    t, vel, hands = z["t"], z["vel"], [str(h) for h in z["hands"]]
    checked = 0
    for hand in ("R", "L"):
        row = hands.index(hand)
        ts = np.sort(z["impact_t"][z["impact_hand"] == hand])
        for a, b in zip(ts[:-1], ts[1:]):
            rise = vel[row, (t > a) & (t < b), 2].max()
            assert rise <= C.MAX_TIP_ACCEL_MPS2 * (b - a) / 2 * 1.02, (hand, a, rise)
            checked += 1
    assert checked >= 15


def test_an_ff_roll_after_quiet_strokes_rises_no_higher_than_its_stroke(tmp_path):
    """The first right-hand stroke of an ff vertical-accent roll, 0.84 s after the hand's
    last pp eighth: a roll stroke is the rebound arc, whose fall from rest to its arrival
    speed took the hand's whole half-gap, so it rose 1.33 m above the head and the
    crossfade into it lifted the tip at 12.7 m/s.  Capped at the height the captured
    stroke itself reaches at that arrival speed (the vertical accents of
    measured-references §1 rise 0.41-0.42 m to arrive at 4.4 m/s, so about 0.6 m at ff's
    6.5 m/s), it rises 0.66 m, at up to 5.9 m/s."""
    p = tmp_path / "roll.pscore"
    p.write_text('grip french\ntempo 79\nmeter 3/4\ndrum d32 32in E2\ndrum d29 29in B2\nsetup low-right\n'
                 "pp\nmode staccato\ndrum d29 R8 L R L R L |\n"
                 "mode vertical-accent drum d32 location rim ff roll L4 at 12/s z2 |\n", encoding="utf-8")
    out = tmp_path / "roll.npz"
    assert main(["trajectory", str(p), "-o", str(out)]) == 0
    z = np.load(out)
    right = [str(h) for h in z["hands"]].index("R")
    assert z["tip"][right, :, 2].max() - HEAD_HEIGHT_M < 0.8
    assert z["vel"][right, :, 2].max() < 8.0
