"""Every number the controllers use: control.py, the stroke model (strokes.py), the
correction passes (simulation.py).  The fitted lag model's coefficients stay with it
(lag.py), the body's and the drums' numbers in model_constants.py.

Each constant states its source or a one-line derivation; "measured" names the decision
record with the measurement (docs/decisions/).  The impact-relative windows are applied
per stroke by the stroke model (percscore.physics.strokes), which also says which of the
two rebound policies a stroke follows ("wait" or "lead", below): that policy, not a mode
name, selects the rebound numbers; no number here is keyed by a playing mode.
"""

import math

from percscore.physics import model_constants as C

# ----- timing -------------------------------------------------------------------------
# The command at t is the target at t + TIME_ADVANCE_S[grip] (plus half a tick: ctrl is
# held for a tick, aim at its middle).  Measured residual servo lag of the first pass on
# the examples once the rebound policies below are in force (0011): French strokes land
# ~0.4 ms early, German ~1 ms late; the same for both controllers.
TIME_ADVANCE_S = {"french": -0.0004, "german": 0.001}
# The stroke's arrival speed is read this long before its impact (three task ticks: the
# approach's last full tick before the contact window opens, 0005).
ARRIVAL_PROBE_S = 0.012
# The felt's contact with the head, from the impact: at most 6 ms (DESIGN.md §3: 3-6 ms
# for felt mallets; model_constants.MEMBRANE_SOLREF gives a mf stroke 4-5.5 ms).
FELT_CONTACT_S = 0.006

# ----- the impact dip: the target goes a little below the head --------------------------
# A cos^2 bump of depth d, IMPACT_DIP_HALF_WIDTH_S in and IMPACT_DIP_RELEASE_S out (the
# felt must not be pressed on once it has hit).  German strokes start from rest just
# above the head and the servo sag k_s^-1 G leaves them grazing without 10 mm (0011);
# French ones land and rebound without one (3-6 mm made them land early, 0011).
IMPACT_DIP_M = {"french": 0.0, "german": 0.010}
IMPACT_DIP_HALF_WIDTH_S = 0.015
IMPACT_DIP_RELEASE_S = 0.004    # one task tick
# A slow stroke (arrival below SLOW_SPEED_MPS) dips up to SLOW_DIP_M[grip] (at rest),
# linearly less up to SLOW_SPEED_MPS: the servo lag of a small stroke is a larger part of
# its travel (0011).  A dip d over the half-width w adds up to d pi / (2 w) to the arrival
# speed, so a French slow dip is capped at SLOW_DIP_SPEED_FRACTION of the target's own
# arrival (0.1: +0.8 dB of level, 0080); a German one only by DIP_SPEED_FRACTION (below).
SLOW_DIP_M = {"french": 0.006, "german": 0.012}
SLOW_DIP_SPEED_FRACTION = {"french": 0.1, "german": math.inf}
SLOW_SPEED_MPS = 2.5
# Whatever its depth, a dip adds at most DIP_SPEED_FRACTION of the target's arrival speed:
# one marking step, so no stroke is struck as the marking above its own.  The markings
# span 0.5 -> 6.5 m/s in five steps (gestures constants.DYNAMIC_SPEED_DECADES,
# measured-references §3), a speed ratio of 13^(1/5) = 1.669 (+4.5 dB) per step.
# Uncapped, a German pp legato (0.47 m/s) got the grip's 10 mm and its slow 10 mm and
# arrived at 1.05-1.15 m/s (+7.5 dB; ff only 17-18 dB above pp); capped, 0.68-0.72.
# Half a step left a German mp roll at 14/s grazing the head (decision 0214).  Deep dips
# stay for loud strokes (a ff arrival of 6 m/s allows 38 mm); the French slow dip's own
# bound above is tighter.
DIP_SPEED_FRACTION = 13.0 ** 0.2 - 1.0

# ----- the rebound: two policies (the stroke model's StrokePhases.rebound) ---------------
# "wait": the hand lets the membrane reverse the felt: no inertial feed-forward from the
# impact on (FF_OFF_*) and the command keeps to the target, unshifted (0006, 0200).  Only a
# French stroke with a whole preparation to wait in (REBOUND_FAST_INTERVAL_S to its hand's
# neighbouring impacts: the examples' same-hand intervals are >= 0.62 or <= 0.56 s) that
# arrives fast enough to rebound on its own (REBOUND_MIN_SPEED_MPS; slower, waiting held a
# pp stroke on the head 6.1 ms, 0006).  A German hand always leads: waiting, the German
# example's legato and vertical accents went 4.9 -> 9.2 and 5.6 -> 8.9 mm of tip RMS (0239).
# "lead": every other stroke: at the impact the command jumps REBOUND_ADVANCE_S
# ahead along the target over REBOUND_RISE_S and makes it up over REBOUND_DECAY_S (or half
# the interval to the next impact): the servo lag after the contact, which held the felt
# while the target already rose (0006).  3 ms is the lead at which the simulated felt's
# rise in the 4-40 ms after the impact keeps time with its target's (the time shift that
# fits one to the other best): median lag +1.5 ms with no lead, 0.0-0.5 ms at 3 ms, -3 ms
# (ahead) at the former 10 ms, on 1 172 leading strokes of the tuning seeds 3100 and 3400
# (0226); more lead than the lag only puts the felt above its target.  A French lead
# starts at the impact (centred half its rise after: -rise / 2, REBOUND_EARLY_S), lest the
# command brake the felt's arrival (0081).  (A waiting stroke's shift keyed by its mode,
# from -8 ms for accents to +4 ms for staccato, is gone: with the feedback gain of
# CARTESIAN_GAIN it cost the examples' accents 1.7 mm of tip RMS and gained the other
# modes < 0.05 mm, 0200.)
WAITING_GRIPS = ("french",)
REBOUND_FAST_INTERVAL_S = 0.6
REBOUND_MIN_SPEED_MPS = 1.8
REBOUND_ADVANCE_S = 0.003
REBOUND_RISE_S = 0.006
REBOUND_EARLY_S = {"french": -0.003, "german": 0.0}
REBOUND_DECAY_S = 0.150

# ----- the fingers: grip relaxation ----------------------------------------------------
# From GRIP_RELAX_BEFORE_S (one task tick) before each impact to GRIP_RELAX_AFTER_S
# after (the felt's contact and its rebound off the head) the fulcrum spring drops to
# this fraction of its stiffness (model_constants.FULCRUM_FREQ_HZ 30 Hz -> 30 sqrt(0.15)
# = 12 Hz: the "let it bounce" of timpani technique, so a hand still coming down does
# not press the felt on and strike twice; 0006).
GRIP_RELAX_STIFFNESS = 0.15
GRIP_RELAX_BEFORE_S = 0.004
GRIP_RELAX_AFTER_S = 0.030

# ----- the hybrid controller's Cartesian feedback --------------------------------------
# q_cmd = q_t + CARTESIAN_GAIN J#_t (X_t - X_sim) (thesis EQU 5.2).  The term closes a
# loop around the joint servos (model_constants.SERVO_FREQ_HZ, damping ratio
# SERVO_DAMPING_RATIO 0.9): it raises their stiffness to (1 + gain) k_s with the same
# damping, so the damping ratio falls to 0.9 / sqrt(1 + gain); the gain that keeps it at
# 1/sqrt(2) (no resonant peak; 4 % overshoot) is 2 (0.9)^2 - 1 = 0.62.  (Formerly
# 1.5, ratio 0.57, tuned on the examples: after each fast rebound the catch-up overshot
# the target by 30-60 mm; 2.5 went unstable on generated scores; decision 0180.)
CARTESIAN_GAIN = 2.0 * C.SERVO_DAMPING_RATIO ** 2 - 1.0
# Off from FEEDBACK_OFF_BEFORE_S before to FEEDBACK_OFF_AFTER_S after each impact (there
# the membrane, not the controller, reverses the felt), back over FEEDBACK_RAMP_S (0006,
# 0008: 30 -> 10 ms after lowered the tip RMS 0.3-1.0 mm per mode on the examples).
FEEDBACK_OFF_BEFORE_S = 0.010
FEEDBACK_OFF_AFTER_S = 0.010
FEEDBACK_RAMP_S = 0.020
# Off around impacts: French only the vertical part (pressing down is what would strike
# twice; the horizontal part keeps the strokes on their point), German every part (kept
# on, it upset that grip's small grazing strokes' timing correction).  The feedback's
# reference follows a stroke's timing correction, up to FEEDBACK_OFF_BEFORE_S (0088, 0239).
FEEDBACK_KEEP_XY = {"french": True, "german": False}

# ----- the inverse-dynamics feed-forward ----------------------------------------------
# q''_t by finite difference, low-passed y += FF_SMOOTHING (x - y) per task tick (a
# one-tick time constant: the target's velocity reversal at an impact is the membrane's,
# not a torque spike, 0005).  Off (q''_t = 0) from FF_OFF_BEFORE_S before to FF_OFF_AFTER_S
# after a waiting stroke's impact: fed forward, that reversal asked the shoulder for ~185
# N m (its limit is 80) and flung the felt up at 4-5 m/s (0006).  The low-pass is causal,
# so the reversal's spike reaches q''_t only from the impact on: before it the feed-forward
# is the planned approach's, its braking included (ik.REVERSAL_SMOOTH_S).  (Off from 30 ms
# before, the arm came down without that braking and waiting strokes struck 8.7 % faster
# than written, ff at 6.7 m/s for 6.1; 0203.)
FF_SMOOTHING = 0.5
FF_OFF_BEFORE_S = 0.0
FF_OFF_AFTER_S = 0.020

# ----- the trunk -----------------------------------------------------------------------
# The trunk follows a slow planned lean: the full IK at every scheduled impact, joined by
# a shape-preserving cubic and smoothed over TRUNK_SMOOTH_S (one trunk servo period at
# model_constants.SERVO_FREQ_HZ["trunk"] 4 Hz is 0.25 s; 40 ms removes the cubic's
# corners only); solved TRUNK_PLAN_ITERATIONS times per impact (a warm-started recursion
# whose start is forgotten within a few impacts: 0.92^8), in blocks of TRUNK_PLAN_BLOCK
# impacts side by side, each started TRUNK_PLAN_WARMUP impacts early (0003).
TRUNK_SMOOTH_S = 0.04
# Where a target lies farther from its shoulder than the tracked arm (the trunk on its
# plan) gets, by more than REACH_TOLERANCE_M (half the 5 mm tip-RMS target, docs/physics.md:
# a kinematic layer off by more spends it before the dynamics add their own error), the
# trunk leans as the full IK does at the worst tick of each such run, spread over
# +-REACH_LEAN_HALF_WIDTH_S: one trunk servo period (model_constants.SERVO_FREQ_HZ["trunk"]
# 4 Hz), a lean the trunk can follow.  The tracked arms miss by up to 107 mm on a third of
# the tuning seeds' scores (standing, 3-4 drums); the lean gives those strokes back
# (decisions 0206, 0207).  The bundled examples' arms reach within 1.2 mm: no lean.
REACH_TOLERANCE_M = 0.0025
REACH_LEAN_HALF_WIDTH_S = 1.0 / C.SERVO_FREQ_HZ["trunk"]
TRUNK_PLAN_ITERATIONS = 8
TRUNK_PLAN_WARMUP = 48
TRUNK_PLAN_BLOCK = 32

# Where a hand without any stroke rests its mallet tip (lab frame, m; x mirrored for L):
# beside the body at hip height of a 1.75 m player.
REST_TIP = (0.30, 0.30, 1.00)

# ----- dead strokes --------------------------------------------------------------------
# A dead stroke's damped contact starts this long before its scheduled impact (the
# correction tolerance is a few ms: it must be in force from the contact's onset), and
# never within DEAD_OTHER_S (a stroke's contact and rebound) of the other hand's stroke
# on that drum, which rebounds as usual (0132).
DEAD_CONTACT_BEFORE_S = 0.010
DEAD_OTHER_S = 0.020
# While a dead stroke holds the felt on the head, the Cartesian feedback presses it there
# with the gain its hold was measured with (0087): a quasi-static press, with no
# motion to overshoot, so the damping argument for CARTESIAN_GAIN does not apply (at
# 0.62 the felt of a dead stroke left the head and was laid back).
DEAD_HOLD_FEEDBACK_GAIN = 1.5

# ----- the timing correction (simulation.run_simulation) -------------------------------
# Another pass is run while a stroke lands more than CORRECT_IF_ABOVE_S off its scored
# time (the timing target's median, 1 ms, plus the tick alignment's rounding), or is
# missing (MISSED_EXTRA_DIP_M more dip, a mf stroke's servo sag, plus how far above the head
# its felt stayed, measured in that pass: 0212), or a center stroke lands
# more than CENTER_TOLERANCE_M off the axis (5 cm off it the (1,1) mode is only 14 dB
# down; instrument.py); each corrected stroke's command moves by its whole measured error
# (an iterative-learning step), up to MAX_PASSES passes; the best is kept (0011, 0012).
# A pass that lands every stroke, centres its center strokes and meets the timing targets
# (docs/physics.md: |error| median <= 1 ms, p99 <= 3 ms; evaluation.heldout.TARGETS) ends
# the correction even with a few strokes 1.5-3 ms off: a further pass would only buy
# margin below the targets, at the cost of another re-simulation.
TIMING_MEDIAN_TARGET_S = 0.001
TIMING_P99_TARGET_S = 0.003
CORRECT_IF_ABOVE_S = 0.0015
MISSED_EXTRA_DIP_M = 0.006
CENTER_TOLERANCE_M = 0.002
MAX_PASSES = 3
