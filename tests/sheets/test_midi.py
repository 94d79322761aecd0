"""MIDI: scored onsets follow the compiled times; simulated ones the impacts."""

from __future__ import annotations

import mido
import numpy as np

from percscore.dsl import compile_text
from percscore.instrument import midi_number
from percscore.sheets import write_midi, write_sheet
from percscore.sheets.midi import V_MAX_MPS, V_MIN_MPS, impact_velocity, onset_seconds
from percscore.types import Impact

RAMP = """title "ramp"
tempo 72
meter 4/4
drum low 29in F2
drum high 26in C3
R4 L@high R L@high |
accel to 144 over 2 bars exp
R8 L R L R L R L | R L@high R L R L R L |
rit to 60 over 1 bar
roll R2 z2 |
"""


def test_scored_midi_notes_pitches_and_times(tmp_path):
    tl = compile_text(RAMP, "ramp.pscore")
    out = tmp_path / "s.mid"
    write_midi(tl, out)
    ons = onset_seconds(out)
    assert len(ons) == len(tl.strokes)  # every stroke sounds, each roll stroke included
    assert [n for _, n, _ in ons] == [midi_number(tl.drum(s.drum).pitch) for s in tl.strokes]
    # Onsets sit at the compiled times through the exponential accelerando and the rit.
    err = max(abs(t - s.time_s) for (t, _, _), s in zip(ons, tl.strokes))
    assert err < 1e-3
    mf = mido.MidiFile(str(out))
    assert mf.ticks_per_beat == 480
    progs = [m for m in mf.tracks[1] if m.type == "program_change"]
    assert progs and progs[0].program == 47  # GM Timpani
    # Same input, same bytes (write_sheet's .mid goes through the same writer).
    out2 = tmp_path / "t.mid"
    write_sheet([tl], out2)
    assert out.read_bytes() == out2.read_bytes()


def _impact(t, v, drum="low", surface="membrane", stroke=0):
    return Impact(stroke=stroke, hand="R", drum=drum, surface=surface, time_s=t, score_time_s=t,
                  location="one-third", r_over_R=0.66, theta_rad=0.0, normal_velocity_mps=v,
                  peak_force_n=100.0, impulse_ns=0.1, contact_ms=4.0)


def test_impact_midi_times_and_velocities(tmp_path):
    tl = compile_text(RAMP, "ramp.pscore")
    rng = np.random.default_rng(3)
    times = np.sort(rng.uniform(0.0, 5.0, 12))
    speeds = np.linspace(1.0, 7.0, 12)
    imps = [_impact(float(t), float(v), drum="low" if i % 2 else "high") for i, (t, v) in enumerate(zip(times, speeds))]
    imps.append(_impact(2.0, 4.0, drum="nowhere"))  # a stray hit on no declared drum is skipped
    out = tmp_path / "i.mid"
    write_midi(tl, out, impacts=imps)
    ons = onset_seconds(out)
    assert len(ons) == 12
    assert max(abs(a - b) for (a, _, _), b in zip(ons, times)) < 2e-3  # 1 tick = 1.04 ms at 120 bpm
    vel = [v for _, _, v in ons]
    assert vel == sorted(vel) and vel[0] == 1 and vel[-1] == 127  # clipped below 1.5, above 6.5 m/s
    assert [n for _, n, _ in ons] == [midi_number("C3") if i % 2 == 0 else midi_number("F2") for i in range(12)]


def test_velocity_mapping():
    assert impact_velocity(V_MIN_MPS) == 1 and impact_velocity(V_MAX_MPS) == 127
    mid = impact_velocity((V_MIN_MPS + V_MAX_MPS) / 2)
    assert 70 < mid < 90  # (1/2)^(1/1.6) = 0.65 -> 83
    assert impact_velocity(5.0, "hoop") == round(impact_velocity(5.0) / 2)
