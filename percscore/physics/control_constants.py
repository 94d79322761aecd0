"""Every number the controllers use (percscore.physics.control, strokes, simulation, lag).

Each constant carries its source or the measurement that set it; the stroke model
(percscore.physics.strokes) turns the impact-relative ones into each stroke's windows.
"""

import math

# Lag compensation per controller (s), and the impact dip (m) and its half-width (s).
# Measured on the examples (docs/decisions/0011-timing-correction-passes.md): with the rebound lead and grip relaxation
# below, the servos arrive ~2 ms early, hence a small *delay*; a dip below the head
# (tried at 3-6 mm) made French strokes land early and distorted their impact profile
# enough to break playing-mode recognition of the simulated strokes, so it is off for
# French; German strokes start from a rest just above the head and are small and slow,
# and without a 6 mm dip the servo sag leaves some of them grazing or missing the head.
TIME_ADVANCE_S = {("hybrid", "french"): -0.0004, ("id", "french"): -0.0004,
                  ("hybrid", "german"): 0.001, ("id", "german"): 0.001}
IMPACT_DIP_M = {"french": 0.0, "german": 0.010}
IMPACT_DIP_HALF_WIDTH_S = 0.015
# Extra dip for slow strokes: up to SLOW_DIP_M[grip] when the target's downward speed
# ARRIVAL_PROBE_S before the impact is 0, none above SLOW_SPEED_MPS.  French: 6 mm (12 mm
# made a pp stroke arrive at 2.1 m/s instead of its target's 1.6-1.9 and flattened the
# dynamics; the timing correction's extra dip catches a stroke that then grazes);
# German strokes start from a rest just above the head and need the 12 mm.
SLOW_DIP_M = {"french": 0.006, "german": 0.012}
# The dip is a command to move down faster at the end: a depth d over the half-width w
# adds up to d * pi / (2 w) to the arrival (6 mm over 15 ms: 0.63 m/s, more than a pp
# stroke's whole 0.47 m/s, so every pp stroke arrived at 0.7-1.3 m/s).  A French slow dip
# adds at most this fraction of the target's own arrival speed (0.8 dB of level).
SLOW_DIP_SPEED_FRACTION = {"french": 0.1, "german": math.inf}
SLOW_SPEED_MPS = 2.5
ARRIVAL_PROBE_S = 0.012
# The felt's contact with the head: at most 6 ms (DESIGN.md §3: 3-6 ms for felt mallets;
# model_constants.MEMBRANE_SOLREF is tuned so a mf stroke stays 4-5.5 ms): the stroke
# model's contact phase, from the impact.
FELT_CONTACT_S = 0.006
IMPACT_DIP_RELEASE_S = 0.004
# Rebound (see _rebound_advance): how far the command moves along the target at an
# impact (s; negative = it falls behind, positive = it jumps ahead), over how long, the
# longest time it takes to make the difference up, and how far before the impact the
# change is centred (negative = after).  The felt leaves the head at about the membrane's
# restitution times its arrival speed (an accent: ~2.4 m/s after arriving at 5 m/s), while
# the target is already 5-10 mm higher and rising at 2.9 m/s by the time the contact ends.
# A command that jumped ahead at the impact (a +10 ms "rebound lead") with the inertial
# feed-forward on made the servos catch up on that lag and fling the felt upwards at 4-5
# m/s, 40 mm above the target (validation exercises: legato leave speed 4.2 m/s against the
# target's 2.6; the strokes read as staccato / vertical accent).  The French grip's strokes
# "wait" (WAITING_GRIPS, _waits): no inertial feed-forward around the impact
# (FF_OFF_*), so the membrane, not the arm, reverses the felt; the command itself keeps to
# the target (0 s; accents, staccato and vertical accents: REBOUND_SHIFT_BY_MODE_S).
# Earlier it also fell 8 ms behind over the 16 ms after the impact and made that
# up over 150 ms; measured on the twelve French examples with waiting strokes (mean per
# score, hybrid), dropping that shift, with FF_OFF_AFTER_S 60 -> 20 ms and
# FEEDBACK_OFF_AFTER_S 30 -> 10 ms, took the tip RMS from legato 7.2, tenuto 5.0,
# accent 7.0, vertical accent 9.3, staccato 10.9 mm to 5.9 / 4.4 / 6.1 / 7.6 / 7.9 mm, with
# every impact's onset unchanged (the change starts at the impact) and contacts at most
# 6.1 ms (the shift alone: 6.3 / 4.8 / 6.5 / 7.5 / 8.1 mm; a 4 ms shift for the accents
# only was worse for the vertical accents, 7.9).  German keeps the 10 ms lead (jumping
# ahead over 6 ms centred on the impact) and the feed-forward: waiting, its example's
# timing correction left strokes 3.9-4.3 ms off, and its tip RMS stayed at 18-32 mm
# per mode either way (docs/decisions/0006-french-rebound-wait.md).  A French stroke less than
# REBOUND_FAST_INTERVAL_S from the same hand's previous or next one (rolls, tuplets) has
# no full preparation to wait in and keeps the lead and the feed-forward too ("fast"):
# waiting, the rolls example missed 8 of its 107 strokes, and the soft tuplet strokes
# (arriving at 1.3-1.6 m/s) held the head 6-7.5 ms; without the lead (0 or 5 ms) their
# contacts grew to 6.0-6.7 ms.  The examples' same-hand intervals are either >= 0.62 s or
# <= 0.56 s.
WAITING_GRIPS = ("french",)
REBOUND_ADVANCE_S = {"french": 0.0, "german": 0.010, "fast": 0.010}
REBOUND_RISE_S = {"french": 0.016, "german": 0.006, "fast": 0.006}
REBOUND_DECAY_S = 0.150
# A fast French stroke's lead starts at its impact (centred half its rise after it), not
# half its rise before: begun 3 ms early, the command turned upwards while the felt was
# still coming down and braked it.  Measured, hybrid: a pp -> ff roll at quarter = 60
# (each hand every 0.25 s, its strokes rebound arcs) delivered 0.6-1.0 of its last
# strokes' 4.5-5.7 m/s, 0.9-1.0 with the lead from the impact; the bench exercise's first
# pass (eighths at 120, each hand every 0.5 s) left 23 of 64 strokes off the head, now 3.
REBOUND_EARLY_S = {"french": -0.008, "german": 0.0, "fast": -0.003}
REBOUND_FAST_INTERVAL_S = 0.6
# ...except an accent, whose hand still falls 8 ms behind after the impact (the French
# REBOUND_RISE_S / REBOUND_EARLY_S / REBOUND_DECAY_S): without it the accents of
# validation-accent, simulated, read as accents to the library SVM 1 time in 11 (10 with
# the wait; 7 with the wait and the shorter FF_OFF_AFTER_S / FEEDBACK_OFF_AFTER_S), their
# leave speed being that of a vertical accent; it costs them 0.3 mm of tip RMS (5.7
# against 5.5 mm on that score).  Staccato strokes and vertical accents instead move a
# little *ahead* (docs/decisions/0017-staccato-rebound-lead.md): their target leaves the head fastest (staccato at ~4 m/s)
# while the felt still rests on it 5 ms, and the arm caught up late.  Measured on the
# examples (hybrid, mean per score): staccato +4 ms validation-staccato 4.77 -> 4.61,
# mixed-modes 6.4a / 6.5a 5.61 -> 5.29 mm (+2, +5, +6, +8 ms: 4.62, 4.65, 4.71, 4.91 on
# validation-staccato; -3 ms 5.32); vertical accents +2 ms 4.78 -> 4.69, 4.96-5.28 ->
# 4.88-5.15 mm (+4 ms: less); onsets within 0.05 ms, contacts unchanged.
REBOUND_SHIFT_BY_MODE_S: dict[str, float] = {"accent": -0.008, "staccato": 0.004, "vertical-accent": 0.002}
# Nor does a soft stroke, arriving slower than REBOUND_MIN_SPEED_MPS (the target's
# downward speed ARRIVAL_PROBE_S before the impact): its felt rebounds slowly, and waiting
# held it on the head (a pp stroke of the sound stage's four-drum score arriving at 1.6
# m/s: 6.1 ms).  Every waiting stroke of the examples probes at >= 2.5 m/s (a pre-roll
# arrives at 1.9).
REBOUND_MIN_SPEED_MPS = 1.8
# Around each impact the fingers loosen (the "let it bounce" of timpani technique): the
# fulcrum spring drops to this fraction of its stiffness, so the felt rebounds off the
# head instead of being pressed on by a hand that is still coming down.
GRIP_RELAX_STIFFNESS = 0.15
GRIP_RELAX_BEFORE_S = 0.004
GRIP_RELAX_AFTER_S = 0.030
# Where a hand without any stroke rests its mallet tip (lab frame, m; x mirrored for L).
REST_TIP = (0.30, 0.30, 1.00)
# Hybrid only: gain of the Cartesian feedback term, and the smoothing of q̈_t (0..1].
# The feedback is off from FEEDBACK_OFF_BEFORE_S before to FEEDBACK_OFF_AFTER_S after each
# impact (ramping back over FEEDBACK_RAMP_S): formerly 30 ms after; 10 ms lowered
# the tip RMS by 0.3-1.0 mm per mode on the French examples and the German one, onsets and
# contacts unchanged (the felt is off the head by then).
# Formerly 0.7; 1.5 with the stiffer servos (docs/decisions/0008-servo-gains.md) (model_constants.SERVO_FREQ_HZ): the
# sideways error after each impact is what this term can still correct (measured with the
# earlier servos: 1.5 lowered the validation exercises' tip RMS by 0.3-0.5 mm per mode;
# 2.5 was worse again, validation-staccato 7.5 against 7.1 mm, and moved onsets more).
CARTESIAN_GAIN = 1.5
FEEDBACK_OFF_BEFORE_S = 0.010
FEEDBACK_OFF_AFTER_S = 0.010
FEEDBACK_RAMP_S = 0.020
# The grips whose feedback reference moves with a stroke's timing correction (see
# prepare_targets; docs/decisions/0088-feedback-follows-the-timing-correction.md).  Not
# German: its approach rests just above the head, and on a held-out score at 195 bpm
# (seed 2468, #006) each correction pass moved that way lost a pp stroke (graze), so the
# uncorrected first pass (7.5 ms median error) was kept; with the plan's reference the
# correction lands it (0.66 ms).
FEEDBACK_FOLLOWS_CORRECTION_GRIPS = ("french",)
# French: only the vertical feedback is switched off around impacts (pressing down is what
# would strike twice); the horizontal one stays on (measured on the examples: p99 timing
# 2.1 -> 1.4 ms, median location error 5.4 -> 5.1 mm, tip RMS 0.1-0.9 mm lower per mode).
# German: off in all directions — kept on, it upset the timing correction of that grip's
# small, grazing strokes (2 of the example's 17 missed).
FEEDBACK_KEEP_XY = {"french": True, "german": False}
FF_SMOOTHING = 0.5
# VELOCITY_REFERENCE — for the strokes that lead (control._waits False: fast French
# strokes, German ones) the PD's velocity reference q̇_t is the rate of its position
# reference q_t (Controller._qd), not the thesis's J#_t Ẋ_t.  With the trunk on its plan,
# J#_t's arm blocks solve the whole tip velocity Ẋ_t while the trunk's planned rates,
# sent as the trunk's q̇_t, move the tip as well: J q̇_t counted the trunk's motion twice
# (measured on the bench exercise, whose trunk sways +-6 deg at 2 Hz between the hands'
# outer drums: 1.3-1.4 m/s too fast downwards 100 ms before an outer stroke), and the
# null-space drift of q_t (posture, elbow, hoop terms) and a joint held at its limit (the
# elbow, fully extended at a four-drum set's outer drums) were missing from it.  The PD
# then holds q a steady (k_d / k_s)(dq_t/dt - q̇_t) off q_t: outer strokes landed 2.5-4.8
# ms early with the tip 7-9 mm under its target, inner ones 0.5-1.9 ms, and rolls needed
# an 18 mm dip to reach the head.
# A stroke whose hand waits for the rebound keeps J#_t Ẋ_t over its whole gesture, from
# THESIS_RATE_AFTER_S after its hand's previous impact (ramping in over THESIS_RATE_RAMP_S)
# to THESIS_RATE_AFTER_S after its own (ramping out): the wait (command falling behind, no
# feed-forward, grip relaxation) and the lag compensation of those strokes were tuned
# with it, and with the rate (every stroke, evaluate of the examples) the simulated-mode
# recognition fell from 51.2 to 47.3 % (two-drums 9 -> 4 of 16, the validation five 54 ->
# 52 of 55; with the rate also after their impacts short.pscore's legato strokes read as
# staccato), though the tip RMS fell for every mode.  A German stroke keeps it from the
# tick whose central difference spans its impact (THESIS_RATE_BEFORE_S) to
# THESIS_RATE_AFTER_S after: without that its example needed 3 passes (2.30 x one pass's
# ticks, p99 2.26 ms), with it 2 (1.93, 0.77).  Fast French strokes take the rate
# throughout: with the window after their impacts too, rolls-dynamics needed 3 passes
# (1.95) instead of 2 (1.07).
THESIS_RATE_AFTER_S = 0.060
THESIS_RATE_RAMP_S = 0.040
THESIS_RATE_BEFORE_S = 0.0
THESIS_RATE_GRIPS = ("german",)
THESIS_RATE_RAMP_IN_S = 0.004   # a German window's ramp in (s)
# No inertial feed-forward (q̈_t = 0 in τ_ff) from FF_OFF_BEFORE_S before to FF_OFF_AFTER_S
# after each impact.  The target reverses the tip's velocity within a tick (-5 -> +3 m/s
# for an accent); fed forward, that reversal asked the shoulder for ~185 N m at the impact
# (saturating its 80 N m) and drove the arm upwards on top of the membrane's own rebound,
# the main cause of the 4-5 m/s leave speeds above.  The membrane reverses the felt; the
# arm, without the feed-forward there, follows under the PD (and the timing correction
# absorbs the approach's small extra lag).  The window also covers the last 30 ms of the
# approach: starting it 10 ms before the impact left half of the accents reading as
# vertical accents (validation exercises, 10 ms wait: 49/55 against 52/55).  It ends 20 ms
# after the impact (formerly 60; with the felt off the head after 4-6 ms the arm
# needs its feed-forward back to catch up with the rising target: see REBOUND_ADVANCE_S
# for the measurement; 8 ms was worse, staccato 8.8 against 7.9 mm).
# Only for the strokes whose hand waits for the rebound (see _waits; German and fast
# strokes keep the feed-forward throughout).
FF_OFF_BEFORE_S = 0.030
FF_OFF_AFTER_S = 0.020
# The trunk follows a slow planned lean instead of taking part in each stroke: the full
# IK is solved offline at every scheduled impact (where the reach is longest), the trunk
# angles of those poses are joined by a shape-preserving cubic (held before the first and
# after the last) and smoothed over TRUNK_SMOOTH_S, and the tracked IK then moves only
# the arms.  Solved jointly at every tick, the
# IK put part of each stroke's reversal into the trunk, whose feed-forward asked for
# thousands of N m at an impact; saturated at its 250 N m the trunk then bent on for tens
# of ms, the hands kept sinking after the impact and the felt struck again (double
# bounces), and the strokes needing a lean (outer drums) landed 8-10 ms early.
TRUNK_SMOOTH_S = 0.04
# The full IK at the impacts: TRUNK_PLAN_ITERATIONS per impact, each warm-started from the
# previous impact's pose, a recursion that forgets its start within a few impacts (8
# iterations at 0.92 each), so it is solved in blocks of TRUNK_PLAN_BLOCK impacts side by
# side, each but the first starting TRUNK_PLAN_WARMUP impacts early (ik.KinematicLayer.track).
TRUNK_PLAN_ITERATIONS = 8
TRUNK_PLAN_WARMUP = 48
TRUNK_PLAN_BLOCK = 32

# A dead stroke's contact starts this long before its scheduled impact (the timing
# correction's tolerance is a few ms; the contact must be the damped one from its onset)
# and ends when the hand is back on its path; never within DEAD_OTHER_S of the other
# hand's stroke on that drum (which must rebound as usual).
DEAD_CONTACT_BEFORE_S = 0.010
DEAD_OTHER_S = 0.020
