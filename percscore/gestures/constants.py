"""Numbers of the gesture stage, each with where it comes from.

Heights are lab-frame metres of the mallet tip (z up, floor at 0).  The bundled library is
modelled directly in that frame: the drum heads are at ``instrument.HEAD_HEIGHT_M`` =
0.74 m and the thesis's TAB 4.3 heights are used *as they are* (French mean 1.1 m, German
0.9 m, German rest E2 = 0.8 m, i.e. ~6 cm above the head).  That is the height convention
of the whole stage: TAB 4.3 numbers are absolute lab heights with the head at 0.74 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from percscore.instrument import HEAD_HEIGHT_M

# Capture rate of the thesis's Vicon 460 session (§4.2): 250 Hz.  Library units and the
# TipTrajectory are sampled at this rate.
RATE_HZ = 250.0

# Beat-centered profile half-width (§4.3.4: "a window of 120 milli-second, 60 milli-second
# before and after the beat impact").  This part of a unit is never time-warped.
PROFILE_HALF_S = 0.060

# --- TAB 4.3 (thesis p. 66), the reference statistics --------------------------------------
# mean height M (m), "Var" and "RoM" columns as printed, extrema (phase, height m).  Phase is
# the fraction of the beat-to-beat gesture (impact to next impact of the same hand).
TAB_4_3: dict[str, dict[str, float]] = {
    "french": {"M": 1.1, "Var": 0.1, "RoM": 0.04,
               "E1_t": 0.21, "E1_z": 1.3, "E2_t": 0.47, "E2_z": 1.1, "E3_t": 0.68, "E3_z": 1.3},
    "german": {"M": 0.9, "Var": 0.05, "RoM": 0.02,
               "E1_t": 0.12, "E1_z": 0.9, "E2_t": 0.68, "E2_z": 0.8, "E3_t": 0.85, "E3_z": 1.0},
}
# --- strokes of a real timpanist (measured-references.md §1) -------------------------------
# Optical capture at 250 Hz of a professional's mallet head, French grip, a steady slow roll,
# medians per mode: impact-to-impact duration of a hand (s), range of motion (m), peak
# downward (arrival) speed and leave speed after the impact (m/s), the preparation's highest
# point (0 = previous impact, 1 = this impact), and the heights 40 ms before / after the
# impact (m above the head).  The capture has one grip, the French: the German grip keeps
# TAB 4.3 (below) for its heights and phases, and takes its per-mode speeds from here.
@dataclass(frozen=True)
class CaptureStroke:
    duration_s: float
    rom_m: float
    v_in: float
    v_out: float
    peak_phase: float
    h_before_m: float
    h_after_m: float


CAPTURE_STROKES: dict[str, CaptureStroke] = {
    "legato":          CaptureStroke(1.58, 0.42, 2.2, 2.5, 0.22, 0.074, 0.084),
    "tenuto":          CaptureStroke(1.76, 0.47, 2.8, 1.7, 0.77, 0.102, 0.054),
    "accent":          CaptureStroke(1.41, 0.43, 2.8, 3.4, 0.19, 0.093, 0.124),
    "vertical-accent": CaptureStroke(1.80, 0.42, 4.4, 2.2, 0.83, 0.152, 0.059),
    "staccato":        CaptureStroke(1.37, 0.52, 1.9, 4.5, 0.18, 0.048, 0.117),
    "piston":          CaptureStroke(1.07, 0.28, 4.2, 3.0, 0.23, 0.136, 0.092),
}
# The instant of §1's "height 40 ms before / after" (s).
CAPTURE_NEAR_S = 0.040

# Recognition rates the thesis reports (TAB 4.4-4.6): grips > 97 %, modes > 94 % / 93 %.
THESIS_GRIP_ACCURACY = 0.97
THESIS_MODE_ACCURACY = {"french": 0.947, "german": 0.930}

# Training fractions of the thesis's protocol (§4.3.3, §4.3.4).
GRIP_TRAIN_FRACTION = 1.0 / 8.0
MODE_TRAIN_FRACTION = 1.0 / 4.0

# --- planning / blending -------------------------------------------------------------------
# Most a unit's preparation or retraction may be slowed down (time stretch factor) before
# the planner inserts a hold instead; and, beyond the unit's uniform compression at speed
# (plan.py, step 3), most one side may be sped up further (uneven gaps: dotted rhythms)
# before the planner uses only the part of that side nearest the impact.
MAX_STRETCH = 1.8
MAX_SPEEDUP = 1.8
# Beyond this uniform compression a stroke turns, by a smoothstep until twice it, into the
# rebound arc (plan.rebound_blend): a slow stroke's shape squeezed into a roll asks the arm for
# ~20 times the acceleration the arc needs for the same arrival.  Measured with the hybrid
# physics: strokes compressed up to 4.2 times (legato 8ths at quarter = 160) all struck, at
# the marking's level; in rolls-dynamics, strokes compressed 6.8-9.6 times missed the head (15
# of its 107 strokes) without the arc, none with it.
ARC_FROM_COMPRESSION = 4.5
# A roll stroke is the whole rebound arc from ROLL_ARC_FROM_COMPRESSION on, and turns into
# it from its captured shape (r0 = 1) (plan.arc_weight): the technique of a timpani roll is
# a single stroke let to rebound.  Not uncompressed: a roll's first stroke after a rest, as
# an arc, fell from the articulation point before, v T / 2 above the head (1.1 m for an f
# stroke after a half note at quarter = 143), and the simulation went unstable.  Twice
# compressed, the captured shape has given up half its time.  Measured with the hybrid
# physics, a pp -> ff whole-note roll at quarter = 60 (each hand every 0.25 s, compressed
# 5.6-6.5 times: 0.1-0.35 arc by compression alone) asked 100-250 m/s² of its f and ff
# strokes in their last 60 ms, up to three times MAX_TIP_ACCEL_MPS2, and arrived at 0.5-0.9 of
# their targets' speed; as arcs, 16-45 m/s².
ROLL_ARC_FROM_COMPRESSION = 2.0
# Length of the smooth change of warp rate next to the unwarped profile (s).
WARP_RAMP_S = 0.08
# Crossfade between consecutive units, centred on the articulation point (s, at most), and
# never more than this fraction of the inter-onset interval.
BLEND_MAX_S = 0.16
BLEND_FRACTION = 0.5
# Crossfade into / out of a held rest pose (s).
REST_BLEND_S = 0.30
# Rest pose: height of the tip above the floor while a hand waits (m).  German: the E2 rest
# "just above the membrane" (TAB 4.3, 0.8 m); French: its air-beat height lowered a little.
REST_HEIGHT_M = {"french": 0.95, "german": 0.80}
# ...and how far the resting tip is drawn back towards the performer from its strike point (m).
REST_PULLBACK_M = 0.06

# Virtual penetration: captured tips bounce off the head (a local minimum at the impact), but
# a *target* must cross the head moving down, so the controller drives the mallet into it.
# Between the samples next to the impact the planner replaces the height by two cubic
# Hermite pieces: from the captured approach one sample before, through the head at the
# impact instant at the measured approach speed (the last captured sample's slope), a
# millimetre or two below it, and back onto the captured rebound one sample after.  C1;
# every 250 Hz sample keeps its captured value, so the sampled target has the captured
# beat-centered profile (and the analysis recognises its mode, docs/gestures.md).
VIRTUAL_BEFORE_S = 0.004
VIRTUAL_AFTER_S = 0.004

# How fast a hand may move between strike points and repeat: playability.py.

# --- dynamics as arrival speed ----------------------------------------------------------
# A marking sets the mallet head's arrival speed (measured-references.md §3: the sound
# pressure of a struck membrane grows about linearly with it; timpanists' downstrokes span
# ~0.5 m/s at pp to 5-6.5 m/s at ff).  The mapping is log-spaced (even steps in dB):
#     v(mode, intensity) = CAPTURE_STROKES[mode].v_in * 10 ** (DYNAMIC_SPEED_DECADES * (intensity - CAPTURE_INTENSITY))
# with intensity pp 0, p 0.2, ... ff 1.  The capture of §1 has one, unstated, dynamic level;
# it is taken as mezzo-forte (CAPTURE_INTENSITY).  The span is §3's: 0.5 m/s at pp to
# 6.5 m/s at ff, a ratio of 13 (22.3 dB, 4.5 dB per marking step), so a legato stroke
# arrives at 0.47 m/s at pp, 2.2 m/s at mf (§1) and 6.1 m/s at ff.  The mode's own factor
# (§1's arrival speed of the mode over legato's: accent x1.27, vertical accent x2.0,
# staccato x0.86, ...) is how an accent adds on top of the dynamic.
CAPTURE_INTENSITY = 0.6
DYNAMIC_SPEED_DECADES = math.log10(6.5 / 0.5)
# Fastest arrival asked of a hand (m/s): the top of §3's range of real downstrokes.
MAX_ARRIVAL_SPEED_MPS = 6.5
# How high a stroke may rise above its impact point, as a multiple of the tallest stroke of
# its grip in the library (the bundled French units are modelled on §1's captured strokes,
# whose median range of motion reaches 0.52 m for staccato; its tallest French unit rises
# 0.54 m, German 0.42 m).  Placed, a unit is scaled by its arrival speed (an ff
# stroke 2.8 times the capture's, at a slow tempo a staccato rose 1.5 m above the head
# where the arm cannot follow it).  A louder stroke is both a faster and a longer fall;
# taking the speed factor half in each (its square root) bounds the height at ff to
# sqrt(2.8) = 1.67 times the capture's.  Strokes no taller than the capture's tallest are
# not changed; above, the height bends towards the ceiling (``blend.HeightCap``), keeping
# the arrival speed: §3's "players keep the arrival speed with less height".
HEIGHT_CEILING_FACTOR = math.sqrt(10.0 ** (DYNAMIC_SPEED_DECADES * (1.0 - CAPTURE_INTENSITY)))
# Largest tip acceleration a hand is asked for (m/s²) when it must reverse between strokes.
# Derivation from §1: the staccato stroke leaves at 4.5 m/s and is 117 mm up 40 ms later, a
# mean braking of 2 (v t - h) / t² = 2 (0.180 - 0.117) / 0.040² = 79 m/s², the largest of
# the table's strokes.  A tip leaving the head at speed v and arriving again at v after T
# seconds, never accelerating by more than this, reaches at most v = MAX_TIP_ACCEL * T / 2
# (up at full braking until T/2, down at full push after): ``dynamics.reachable_speed``.
MAX_TIP_ACCEL_MPS2 = 79.0

HEAD_Z_M = HEAD_HEIGHT_M

# --- mocap import ------------------------------------------------------------------------
# Impact detection (§4.3.1): a local minimum of tip height with a downward-then-upward
# velocity, lower than this above the take's lowest point (m), and separated from the next
# candidate by at least this (s).
IMPACT_MAX_ABOVE_FLOOR_M = 0.05
IMPACT_MIN_SEPARATION_S = 0.08

# The largest capture file read (C3D or CSV): a 10-minute C3D take of 50 markers at 250 Hz
# (4 float32 per marker and frame) is 600 * 250 * 50 * 16 B = 120 MB.
MAX_CAPTURE_BYTES = 512 * 1024 * 1024
