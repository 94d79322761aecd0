"""The first pass's predicted lag: what is known about each stroke's landing before simulating.

``simulation.run_simulation`` gives its first pass the corrections of :func:`first_pass`,
so that pass already lands close and the correction passes only touch the few strokes
that still fail (docs/decisions/0012-predicted-first-pass.md):

* the tick alignment (:func:`schedule_offsets`), exact: the gesture stage plans each
  impact on a task tick, up to half a tick (2 ms) off its scored time, and the servos
  land it there;
* the servos' lag of the hybrid controller's leading French strokes, predicted by a
  model fitted on generated scores (:func:`predicted_lag`, ``LAG_MODEL_MS``): from the
  arrival speed, the reach, the interval and the hand's sideways travel since its
  previous impact (:func:`lag_terms`, of :func:`stroke_features`; fitted by
  ``fit_lag_model`` of tools/lag_training.py; numbers in docs/decisions/0012-predicted-first-pass.md);
* a deeper dip for the leading French strokes whose approach speeds up late, which the
  servos do not follow (:func:`late_dip_m`), and the lag that dip gives them;
* and, for a correction pass, how early a missed stroke's deeper dip will land it
  (:func:`rescue_lag`, from :func:`dip_lead_s`: how early the dip brings the target to the
  head; docs/decisions/0208-corrections-reschedule-the-whole-stroke.md).
"""

from __future__ import annotations

import math

import numpy as np

from percscore.physics import control_constants as K
from percscore.physics.preroll import PREROLL_IF_IMPACT_BEFORE_S
from percscore.physics.strokes import stroke_model
from percscore.types import StrokeModel, StrokePhases, Timeline, TipTrajectory

# What a stroke's lag is fitted on (tools/lag_training.py).  Speeds are the target's downward tip
# speed (m/s) control_constants.ARRIVAL_PROBE_S before the impact and just before it; gaps the same
# hand's inter-impact intervals (s, log, capped at GAP_CAP_S: beyond a second the hand is
# at rest either way); reach the impact point relative to the hand's side of the body (m, x mirrored for
# the left hand); the other hand's largest target speed within OTHER_WINDOW_S of the
# impact (its reaction torques move the trunk).  Travel: the impact point minus the same
# hand's previous impact point (m; 0 for a hand's first stroke), horizontal distance,
# its sideways part towards the hand's own side (outward, x mirrored for the left hand)
# and its forward part; drum_change 1 when that previous stroke was on another drum;
# other_travel_out the other hand's sideways travel towards its own side (m) between its
# last impacts up to this hand's previous impact and up to this one (both hands moving
# at once lean the trunk).
FEATURE_NAMES = (
    "bias", "german", "waits", "v_probe", "v_probe_sq", "v_impact", "log_gap_prev", "log_gap_next",
    "first", "left", "reach_x", "reach_y", "reach_z", "other_speed", "center", "rim",
    "intensity", "mode_staccato", "mode_vaccent", "mode_accent", "mode_tenuto",
    "travel_xy", "travel_out", "travel_y", "drum_change", "other_travel_out",
)
GAP_CAP_S = 2.0
OTHER_WINDOW_S = 0.05

# The grips whose first pass gets the prediction.  Not German: its example's strokes start
# from a rest just above the head and graze it, and any change of their commands moves
# which of them miss (aligned, 2 of its 17 strokes still missed after three passes; with
# 6 mm more dip as well, 1 missed and 11 landed 2-4 ms off) — it keeps the first
# correction of every stroke, which lands all 17.  (A German first pass predicted from its
# dip lead, lag = -1.35 - 0.565 u ms with u of dip_lead_s, was measured and not adopted:
# docs/decisions/0208-corrections-reschedule-the-whole-stroke.md.)
PREDICTED_GRIPS = ("french",)

# (A deeper first-pass dip for every fast French stroke, once needed for rolls, went with
# the velocity reference as the rate of q_t, docs/decisions/0012-predicted-first-pass.md;
# the first pass's dips now go by how late a stroke speeds up: late_dip_m, below.)

# The servos' own lag of French hybrid strokes (ms; positive = late), predicted before
# simulating from what is known of each stroke, per rebound policy (the stroke model's ``rebound``):
#     lag = c0 + c1 / v + c2 (reach_x - LAG_HOME_X_M)^2 + c3 reach_y + c4 log(min(gap_prev, 0.6 s) / 0.6 s)
#           + c5 max(-u, 0) + c6 max(u, 0)        (u: the travel's sideways speed, below)
# v the target's downward speed control_constants.ARRIVAL_PROBE_S before the impact (m/s, at least
# LAG_MIN_SPEED_MPS: a lag that falls with the arrival speed is a position offset, the
# tip running c1 mm ahead of or behind its target), reach the impact point (m; x towards
# the hand's own side, y forward), gap_prev the same hand's previous interval (s).  The
# lag grows (strokes land earlier) with the forward reach and with the reach sideways
# away from where the hand plays on its own side (0.3 m), crossing over included: a
# linear term in reach_x, tried first, fitted the hand's own side and got crossing
# strokes (reach_x < 0: two-drums) wrong by ~2 ms.  Least squares with two rounds of
# dropping residuals above 3 ms, on the first pass (tick alignment only) of generated
# scores, four in five of them: python tools/lag_training.py --controls
# hybrid --scores 30 --seed 3 (1-4 drums) and --scores 30 --seed 4 --drums 4
# (GENERATOR_VERSION 2), 1 394 French strokes; never the examples or the bench exercise.
# Held out (every fifth score): strokes more than 1.5 ms off 15 -> 3 of 113 waiting ones
# and 88 -> 38 of 304 others, median |residual| 0.70 -> 0.37 and 0.90 -> 0.43 ms (the
# linear-in-reach_x form: 2 and 40, 0.46 and 0.46 ms).
#
# Travel terms (docs/decisions/0012-predicted-first-pass.md), c5 max(-u, 0) + c6 max(u, 0) with u = travel_out /
# gap_prev (m/s), the sideways speed of the hand's travel from its previous impact,
# outward positive: the bench exercise's first stroke after a drum change landed early
# (left 32" -> 29" -2.15 ms mean, 29" -> 32" -0.70; right 23" -> 26" -1.16, 26" -> 23"
# -0.90; same drum -0.18 / -0.30).  c0-c4 kept as fitted above and c5, c6 fitted on what
# they leave, same protocol (lag_training.fit_lag_model(..., fixed=c0-c4); python
# tools/lag_training.py --controls hybrid --fit-lag ROWS3 ROWS4 ROWS5 --keep 5),
# on the rows of the two sets above plus --scores 30 --seed 5 --drums 4 --changes (drum
# changes within bars too): 1 961 leading French strokes trained on, 179 of them after a
# drum change.  Held out: leading strokes more than 1.5 ms off 56 -> 54 of 446, median
# |residual| 0.516 -> 0.496 ms; after a drum change 6 -> 5 of 55, mean -0.23 -> +0.03 ms.
# A small gain: the generated scores' drum changes land only a little early under c0-c4
# (-0.2 ms mean; few travel faster than 0.9 m/s, where the bench's do).  Tried and not
# kept: the travel distance instead of its speed (held out 55 of 446, bench drum changes
# moved 0.1-0.2 ms; all terms refitted), the horizontal speed and its square (57; it
# extrapolates), the other hand's travel (the generated scores give it the opposite
# sign of the bench's); all seven refitted at once (54 of 446 too, but rolls-dynamics'
# p99 0.98 -> 1.06 ms; c0-c4 alone refitted on today's rows, (1.756, -2.418, -3.949,
# -2.533, -0.835), also leave 56).  Applied, the bench's first pass: strokes > 1.5 ms 8 ->
# 5 (the left's first reach, -4.1 ms, and four left 32" -> 29" ones), drum changes
# left -1.89 / -0.34, right -0.94 / -0.57 ms mean; the default simulate still 3 passes,
# re-simulated ticks 1.32 -> 1.29 one pass's, p99 1.40 -> 1.36 ms; every example the
# same passes and timing as before (tools/bench/timing_check.py).
# Refitted, same protocol, for the strokes refitted to the real capture (roll strokes as
# rebound arcs, the fast lead starting at the impact): c0-c4 on the rows of --scores 30
# --seed 3 and --scores 30 --seed 4 --drums 4 (1 467 leading French strokes trained on),
# then c5, c6 with --keep 5 on those and --seed 5 --drums 4 --changes (2 159, 274 after a
# drum change).  Held out: leading strokes more than 1.5 ms off 118 (tick alignment alone)
# -> 54 of 528, median |residual| 0.90 -> 0.51 ms; after a drum change 17 -> 8 of 71.  The
# former coefficients on the same held-out rows: 179 of 528, mean +0.90 ms.  The travel
# terms come out near zero.
LAG_MODEL_MS = {
    # not applied: refitted on the rows above (the current controller, waiting strokes
    # with the thesis's velocity reference), (0.594, -1.800, -6.350, -0.974, 0.0, -1.827,
    # -0.334) took held-out waiting strokes > 1.5 ms from 60 to 16 of 198, but on the
    # examples it landed their waiting strokes ~0.5 ms late (median 0.16-0.56 -> 0.35-1.03
    # ms, p99 up to 1.43, two-drums 1 -> 2 passes)
    "waits": None,
    "fast": (0.909, -0.401, -3.784, -1.568, -0.383, 0.078, -0.220),
}
LAG_MODEL_CONTROLS = ("hybrid",)
# lag_terms' columns, in order (LAG_MODEL_MS's coefficients, ms per unit)
LAG_TERMS = ("1", "1/v (s/m)", "(reach_x - LAG_HOME_X_M)^2 (m^2)", "reach_y (m)",
             "log(min(gap_prev, LAG_GAP_REF_S) / LAG_GAP_REF_S)",
             "travel_out / gap_prev inward (m/s)", "travel_out / gap_prev outward (m/s)")
LAG_HOME_X_M = 0.3
LAG_MIN_SPEED_MPS = 0.5
LAG_GAP_REF_S = 0.6
LAG_CLIP_S = 0.003


def schedule_offsets(timeline: Timeline, traj: TipTrajectory) -> dict[int, float]:
    """stroke -> s: the planned impact instant minus the scored time.  The gesture stage
    aligns each impact to a task tick (4 ms at 250 Hz), so a stroke between two ticks is
    planned up to 2 ms off its scored time (an eighth at 120 bpm, 62.5 ticks, alternates
    -2 / +2 ms), and the servos land it there: this part of the first pass's error is
    known exactly, without any fit."""
    score = {s.index: s.time_s for s in timeline.strokes}
    return {int(k): float(t) - score[int(k)] for t, k in zip(traj.impact_t, traj.impact_stroke) if int(k) in score}


def stroke_features(timeline: Timeline, traj: TipTrajectory,
                    strokes: StrokeModel | None = None) -> dict[int, np.ndarray]:
    """stroke index -> (len(FEATURE_NAMES),) features, for every scheduled impact.

    ``strokes``: the run's stroke model (made from ``traj`` when None); it gives each
    stroke's arrival speed and rebound policy, on any clock (the simulator's, with its
    pre-roll, or the plan's): the features read no time from it."""
    if strokes is None:
        strokes = stroke_model(timeline, traj)
    model = strokes.by_stroke()
    strokes = {s.index: s for s in timeline.strokes}
    rate = float(traj.rate_hz)
    T = len(traj.t)
    german = 1.0 if timeline.grip == "german" else 0.0
    out: dict[int, np.ndarray] = {}
    speed = np.linalg.norm(traj.vel, axis=2)   # (H, T)
    order = {}
    for row in range(len(traj.hands)):
        sel = np.flatnonzero(traj.impact_hand == row)
        order[row] = sel[np.argsort(traj.impact_t[sel])]

    def other_travel(row: int, t0: float, t1: float) -> float:
        out = 0.0
        for r2, sel2 in order.items():
            if r2 == row or not len(sel2):
                continue
            t2 = traj.impact_t[sel2]
            a, b = np.searchsorted(t2, t0, side="right") - 1, np.searchsorted(t2, t1, side="right") - 1
            if a >= 0 and b > a:
                sx2 = 1.0 if traj.hands[r2] == "R" else -1.0
                out += sx2 * float(traj.impact_point[sel2[b], 0] - traj.impact_point[sel2[a], 0])
        return out

    for row, h in enumerate(traj.hands):
        sel = np.flatnonzero(traj.impact_hand == row)
        sel = sel[np.argsort(traj.impact_t[sel])]
        imps = traj.impact_t[sel]
        if not len(imps):
            continue
        planned = [model[int(traj.impact_stroke[i])] for i in sel]
        v_probe = np.array([st.arrival_mps for st in planned])
        waits = np.array([st.rebound == "wait" for st in planned], dtype=bool)
        gaps = np.diff(imps)
        prev = np.minimum(np.r_[GAP_CAP_S, gaps], GAP_CAP_S)
        nxt = np.minimum(np.r_[gaps, GAP_CAP_S], GAP_CAP_S)
        sx = 1.0 if h == "R" else -1.0
        w = int(round(OTHER_WINDOW_S * rate))
        for j, i in enumerate(sel):
            k = int(traj.impact_stroke[i])
            s = strokes.get(k)
            ki = int(np.clip(round(imps[j] * rate), 0, T - 1))
            v_imp = max(0.0, -float(traj.vel[row, max(0, ki - 1), 2]))
            other = 0.0
            for r2 in range(len(traj.hands)):
                if r2 != row:
                    other = max(other, float(speed[r2, max(0, ki - w):ki + w + 1].max()))
            p = traj.impact_point[i]
            mode = s.mode if s else "legato"
            loc = s.location if s else "one-third"
            if j:
                i0 = sel[j - 1]
                d = p - traj.impact_point[i0]
                s0 = strokes.get(int(traj.impact_stroke[i0]))
                change = 1.0 if (s and s0 and s.drum != s0.drum) else 0.0
            else:
                d, change = np.zeros(3), 0.0
            out[k] = np.array([
                1.0, german, float(waits[j]), v_probe[j], v_probe[j] ** 2, v_imp,
                math.log(max(prev[j], 1e-3)), math.log(max(nxt[j], 1e-3)),
                1.0 if j == 0 else 0.0, 1.0 if h == "L" else 0.0,
                sx * float(p[0]), float(p[1]), float(p[2]), other,
                1.0 if loc == "center" else 0.0, 1.0 if loc == "rim" else 0.0,
                float(s.intensity) if s else 0.5,
                1.0 if mode == "staccato" else 0.0, 1.0 if mode == "vertical-accent" else 0.0,
                1.0 if mode == "accent" else 0.0, 1.0 if mode == "tenuto" else 0.0,
                math.hypot(float(d[0]), float(d[1])), sx * float(d[0]), float(d[1]), change,
                other_travel(row, float(imps[j - 1]), float(imps[j])) if j else 0.0,
            ])
    return out


def first_pass(timeline: Timeline, traj: TipTrajectory, control: str,
               strokes: StrokeModel | None = None) -> tuple[dict[int, float], dict[int, float]]:
    """The first pass's per-stroke corrections (stroke -> s, how late it is expected to
    land: ``SimSettings.corrections``) and extra dips (stroke -> m); ``strokes`` as for
    :func:`stroke_features`."""
    corr = schedule_offsets(timeline, traj)
    dips: dict[int, float] = {}
    if timeline.grip in PREDICTED_GRIPS and control in LAG_MODEL_CONTROLS:
        strokes = strokes or stroke_model(timeline, traj)
        for k, lag_s in predicted_lag(timeline, traj, strokes).items():
            corr[k] = corr.get(k, 0.0) + lag_s
        for st in strokes.strokes:
            d = late_dip_m(st)
            if d > 0.0:
                dips[st.stroke] = d
                corr[st.stroke] = corr.get(st.stroke, 0.0) + DIP_LEAD_FOLLOW * added_dip_lead_s(st, d)
    return corr, dips


# A French stroke whose target speeds up in its last ARRIVAL_PROBE_S (from arrival_mps at the
# probe to impact_mps at the head: staccato and accent gestures, strokes after a short
# preparation) leaves its felt short of the head: the servos do not follow that late
# acceleration, and the rebound's lead lifts the command before the felt arrives.  On
# the tuning seeds' French first passes (3100, 3400: 558 strokes) 122 missed the head:
# none of those whose speed did not rise (impact / probe speed < 1), 11 % at 1-1.2, 42 %
# at 1.5-2, 54-65 % above 2 (staccato 62 of 95).  Had the felt not accelerated at all in
# that window it would be short by the distance the speed rise adds there: for a linear
# rise over T = ARRIVAL_PROBE_S, (v_impact - v_probe) T / 2.  The first pass dips the
# command that much deeper (LATE_DIP_S = T / 2 s of the speed rise).  Measured on the same
# first passes, dips of 4 / 6 / 8 / 12 ms of the rise: missed 56 / 38 / 29 / 19 of the
# 558, strokes more than 1.5 ms off 26 / 24 / 22 / 22 % (none: 31 %).
LATE_DIP_S = K.ARRIVAL_PROBE_S / 2.0
# A deeper dip brings the target to the head its dip lead u earlier (dip_lead_s); the felt
# follows part of it: the same first passes with a 4 mm dip everywhere landed -1.32 ms
# (median) without a correction for it and +1.09 ms with all of u: DIP_LEAD_FOLLOW of it
# (0208's German fit found 0.57, a German first pass's least squares here 0.39-0.41).
DIP_LEAD_FOLLOW = 0.55


def late_dip_m(stroke: StrokePhases) -> float:
    """m: the first pass's extra dip for ``stroke`` (LATE_DIP_S of its speed rise in the
    last ARRIVAL_PROBE_S; 0 for a waiting stroke, which the membrane reverses on its own)."""
    if stroke.rebound == "wait":
        return 0.0
    return LATE_DIP_S * max(0.0, stroke.impact_mps - stroke.arrival_mps)


def added_dip_lead_s(stroke: StrokePhases, added_m: float) -> float:
    """s: how much earlier ``added_m`` more dip than its own brings ``stroke``'s target to
    the head (negative: a lag, earlier is less late; 0 for no more dip)."""
    base = stroke.dip_m + stroke.slow_dip_m
    w = stroke.dip_window_s[0]
    return -(dip_lead_s(stroke.impact_mps, base + added_m, w) - dip_lead_s(stroke.impact_mps, base, w))


def predicted_lag(timeline: Timeline, traj: TipTrajectory,
                  strokes: StrokeModel | None = None) -> dict[int, float]:
    """stroke -> s: the servos' lag LAG_MODEL_MS predicts for each scheduled impact
    (clipped to +-LAG_CLIP_S), from :func:`stroke_features` (``strokes`` as there)."""
    i = {n: j for j, n in enumerate(FEATURE_NAMES)}
    # a stroke the simulation pre-rolls (its approach is the pre-roll's lowering, not a
    # gesture unit) keeps the tick alignment alone: with the model its felt stayed on
    # the head 6.0-6.2 ms instead of 5.7-5.9 (validation-legato, short.pscore)
    prerolled = {int(k) for t, k in zip(traj.impact_t, traj.impact_stroke) if t < PREROLL_IF_IMPACT_BEFORE_S}
    out = {}
    for k, f in stroke_features(timeline, traj, strokes).items():
        if k in prerolled:
            continue
        c = LAG_MODEL_MS["waits" if f[i["waits"]] else "fast"]
        if c is None:
            continue
        ms = float(np.dot(c, lag_terms(f[None, :])[0, :len(c)]))
        out[k] = float(np.clip(ms * 1e-3, -LAG_CLIP_S, LAG_CLIP_S))
    return out


def dip_lead_s(speed_mps: float, dip_m: float, half_width_s: float) -> float:
    """s: how long before its impact a target descending at ``speed_mps`` with a cos^2 dip
    of ``dip_m`` over ``half_width_s`` reaches the head: the root in [0, w] of
    v u = d cos^2(pi u / 2 w) (bisection; 0 without a dip, w for a target at rest)."""
    if dip_m <= 0.0:
        return 0.0
    lo, hi = 0.0, half_width_s
    for _ in range(50):
        u = 0.5 * (lo + hi)
        if speed_mps * u < dip_m * math.cos(math.pi * u / (2.0 * half_width_s)) ** 2:
            lo = u
        else:
            hi = u
    return 0.5 * (lo + hi)


# A stroke the previous pass missed gets control_constants.MISSED_EXTRA_DIP_M more dip
# (simulation.run_simulation); where the first pass leaves French soft strokes short of the head, the
# rescued stroke lands early by about its dip lead u (dip_lead_s with the extra dip): lag = c0 + c1 u
# (ms; u in ms): the felt follows the deeper target's crossing of the head (c1 ~ -1), from a stroke
# that was running late (c0).  Least squares on the rescued French strokes of the tuning seeds
# 3100-3400 (164 strokes in 24 scores; four scores in five, the fifth held out): held out, strokes more
# than 1.5 ms off 73 % -> 3 % of 33.  German rescued strokes follow no such line (18 in 9 scores,
# +1.8 ms median; a fit of their own leaves 67 % of them more than 1.5 ms off, the French one 72 %):
# None, no prediction.
RESCUE_LAG_MS = {"french": (3.793, -1.058), "german": None}


def rescue_lag(stroke: StrokePhases, extra_dip_m: float, grip: str, first_dip_m: float = 0.0) -> float:
    """s: how late a missed stroke (``stroke``: its StrokePhases) is expected to land with
    ``extra_dip_m`` more dip (RESCUE_LAG_MS; 0 where the grip has no model), relative to
    the plain prediction.  ``first_dip_m``: the first pass's own extra dip for it
    (:func:`late_dip_m`), whose lead that pass's correction took DIP_LEAD_FOLLOW of: the
    fit reads the whole dip, so that part is given back."""
    c = RESCUE_LAG_MS.get(grip)
    if c is None:
        return 0.0
    u_ms = 1e3 * dip_lead_s(stroke.impact_mps, stroke.dip_m + stroke.slow_dip_m + first_dip_m + extra_dip_m,
                            stroke.dip_window_s[0])
    return (c[0] + c[1] * u_ms) * 1e-3 - DIP_LEAD_FOLLOW * added_dip_lead_s(stroke, first_dip_m)


def lag_terms(features: np.ndarray) -> np.ndarray:
    """(N, len(FEATURE_NAMES)) stroke features -> (N, len(LAG_TERMS)) the lag model's
    terms (LAG_MODEL_MS's coefficients multiply the first len(c) of them; units: ms per
    the term's unit, see LAG_TERMS)."""
    i = {n: j for j, n in enumerate(FEATURE_NAMES)}
    f = np.atleast_2d(np.asarray(features, dtype=float))
    v = np.maximum(f[:, i["v_probe"]], LAG_MIN_SPEED_MPS)
    g = np.minimum(f[:, i["log_gap_prev"]], math.log(LAG_GAP_REF_S)) - math.log(LAG_GAP_REF_S)
    # the sideways travel's speed over the previous interval (m/s), inwards and outwards
    out = f[:, i["travel_out"]] / np.exp(f[:, i["log_gap_prev"]])
    return np.stack([
        np.ones(len(f)), 1.0 / v, (f[:, i["reach_x"]] - LAG_HOME_X_M) ** 2, f[:, i["reach_y"]], g,
        np.maximum(-out, 0.0), np.maximum(out, 0.0),
    ], axis=1)
