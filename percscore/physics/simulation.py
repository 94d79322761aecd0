"""The simulation loop: targets at the task rate, IK + PD control, adaptive stepping.

Per task tick (250 Hz, thesis ALG 5.2's outer loop):

1. save the state (for the timing correction's passes, see :meth:`_Sim.rerun`);
2. the controller writes the ``ctrl`` of MuJoCo's per-joint servo actuators from joint
   targets q_t, q̇_t and a feed-forward torque computed for every tick before the loop
   (from the mallet-tip targets X_t, advanced in time and dipped below the head around each
   scheduled impact — see :mod:`percscore.physics.control`) and, for the hybrid
   controller, the Cartesian feedback on the simulated tips: MuJoCo applies
   τ = k_s (q_t − q) + k_d (q̇_t − q̇) + τ_ff at every simulation step in C, so no
   Python runs per step away from the drums;
3. advance one tick: 8 coarse steps in one ``mj_step(m, d, 8)`` call, or 40 fine steps
   (0.1 ms) one by one while a contact episode is open or a mallet may touch a drum
   during the tick (:class:`_ClosingPairs`: a mallet/drum pair closer than
   ``FINE_FLOOR_M`` or than ``FINE_LOOKAHEAD`` times what it closed over the last tick),
   recording each contact's normal force at 10 kHz.  If a contact ever appears at the end
   of a coarse tick (it should not: the lookahead covers the stroke's acceleration) the
   tick is rewound and redone fine.

Why two timesteps: a 3-6 ms contact needs tens of force samples for the sound stage's
excitation (0.1 ms steps give ~50), but 0.1 ms everywhere would cost 5x the time for the
~90 % of a performance when no mallet is about to touch a drum.  (Stepping fine whenever
a mallet was within the 35 mm detection gap made 24 % of the bench exercise's ticks fine;
the lookahead makes 6 %, with no tick rewound, and lands the examples' impacts within
0.2 ms of that rule, median 0.08 ms, peak forces within ~1 %: tests/physics/test_fine_steps.py.)  The membrane contact (solref time
constant 11 ms, damping ratio 0.15, impedance ramping over 6 mm) is soft enough to be
stable at both steps, so the head behaves the same whichever step is in force.
"""

from __future__ import annotations

import bisect
import copy
import math
from contextlib import contextmanager
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from percscore.errors import Diagnostic, PercscoreError
from percscore.physics import control_constants as K, lag, model_constants as C
from percscore.physics.frames import FrameRecorder
from percscore.physics.control import Controller, make_controller, prepare_targets
from percscore.physics.impacts import MATCH_WINDOW_S, ContactRecorder, episodes_to_impacts, match_impacts
from percscore.physics.model import Scene, build_scene
from percscore.physics.preroll import with_preroll
from percscore.physics.strokes import stroke_model
from percscore.progress import ProgressFn
from percscore.types import Performance, StrokeModel, Timeline, TipTrajectory

CONTROLS = ("hybrid", "id")


# Segments: a piece at least two SEGMENT_S long is simulated in floor(duration /
# SEGMENT_S) equal segments side by side, one thread each (_Sim._run_segments).  Each
# segment after the first starts on the kinematic layer (q_t and its rate) and is joined
# where it agrees with the segment before it within the splice tolerances; from the
# kinematic state the simulation rejoins the tick-after-tick one within 0.9-1.4 s
# (measured from 22 starting points on the bench exercise and 16 on the longer examples,
# hybrid and ID), so each segment runs SEGMENT_OVERLAP_S past the next one's start.
SEGMENT_S = 15.0
SEGMENT_OVERLAP_S = 2.0
# "processes": forked workers where the platform forks, else threads; "threads": threads.
SEGMENT_WORKERS = "processes"


@dataclass(frozen=True)
class SimSettings:
    """Knobs for experiments and tests; the defaults are the tuned model.

    ``time_advance_s``: None = the tuned per-controller lag compensation;
    ``max_joint_speed``: the runaway guard (rad/s); ``fine_timestep_s``: contact step.
    """

    time_advance_s: float | None = None
    impact_dip_m: float | None = None
    max_joint_speed: float = C.MAX_JOINT_SPEED
    fine_timestep_s: float = C.FINE_TIMESTEP_S
    coarse_timestep_s: float = C.COARSE_TIMESTEP_S
    # Timing correction (see run_simulation): on by default; the per-stroke corrections
    # (stroke, s) and extra dips (stroke, m) are what a first pass measured.
    correct_timing: bool = True
    corrections: tuple[tuple[int, float], ...] = ()
    extra_dip: tuple[tuple[int, float], ...] = ()
    shifts: tuple[tuple[int, float, float], ...] = ()   # (stroke, dx, dy) m: landing error
    # The first pass's commands are corrected by the predicted lag (percscore.physics.lag:
    # the tick alignment of each planned impact and the fitted per-stroke lag), so the
    # correction passes only re-simulate around the few strokes that still fail.  False:
    # the first pass plays the plan as is and the first correction moves every stroke.
    predict_lag: bool = True
    # Segmented runs (see SEGMENT_S; 0: always tick after tick) and the threads that run
    # the segments (0: one per available CPU; the result does not depend on it).
    segment_s: float = SEGMENT_S
    jobs: int = 0


def tick_steps(rate_hz: float, settings: SimSettings | None = None) -> tuple[tuple[int, float], tuple[int, float]]:
    """((coarse steps per task tick, their step s), (fine steps per tick, their step s)):
    the settings' timesteps rounded so that whole steps fill one tick at ``rate_hz``."""
    settings = settings or SimSettings()
    out = []
    for dt in (settings.coarse_timestep_s, settings.fine_timestep_s):
        n = max(1, int(round(1.0 / (rate_hz * dt))))
        out.append((n, 1.0 / (rate_hz * n)))
    return out[0], out[1]


def _stroke_of_hand(strokes, t: float, hand: str | None):
    """The stroke that ``hand`` is playing or moving to at ``t``: its first stroke scored
    no earlier than MATCH_WINDOW_S before ``t`` (the window in which an impact still
    belongs to its stroke), else its last; any hand's nearest stroke when ``hand`` is None
    or plays none."""
    own = [s for s in strokes if s.hand == hand] if hand else []
    if not own:
        return min(strokes, key=lambda s: abs(s.time_s - t))
    later = [s for s in own if s.time_s >= t - MATCH_WINDOW_S]
    return min(later, key=lambda s: (s.time_s, s.index)) if later else max(own, key=lambda s: (s.time_s, s.index))


def _instability_hint(timeline: Timeline, s) -> str:
    """What to change at stroke ``s`` that may help: the tempo only where the hand is
    fast there (the playability rule's warning rate or carry speed), else the sticking or
    the drum order."""
    from percscore.gestures import playability   # the shared rule (a leaf module)

    other = "L" if s.hand == "R" else "R"
    own = sorted((x for x in timeline.strokes if x.hand == s.hand), key=lambda x: (x.time_s, x.index))
    k = next(i for i, x in enumerate(own) if x.index == s.index)
    gaps = [own[i + 1].time_s - own[i].time_s for i in (k - 1, k) if 0 <= i < len(own) - 1]
    gap = min(gaps, default=math.inf)
    rate = 1.0 / gap if gap > 0 else math.inf
    carry = max((m.peak_mps for m in playability.moves(timeline.strokes, timeline.drums, timeline.setup)
                 if m.stroke == s.index or (k + 1 < len(own) and m.stroke == own[k + 1].index)), default=0.0)
    if rate > playability.RATE_WARN_HZ or carry > playability.MOVE_WARN_MPS:
        what = (f"{rate:.0f} strokes a second" if rate > playability.RATE_WARN_HZ
                else f"a carry peaking at {carry:.1f} m/s")
        return (f"hand {s.hand} is fast here ({what}): slow the tempo, or give some of its strokes to hand {other}; "
                "report it if the passage is playable")
    pace = f": {gap:.2f} s between its strokes here" if math.isfinite(gap) else ""
    return (f"not a matter of speed (hand {s.hand}{pace}): give this stroke to hand {other} (the sticking), or set "
            "its drum nearer the hand (the drum order, `setup`); report it if the passage is playable")


class Unstable(PercscoreError):
    """The simulated percussionist became unstable (NaN, a runaway joint, a mallet sunk
    into a drum): an error at the stroke being played, with a hint (:func:`_instability`)."""


def _instability(timeline: Timeline, t: float, reason: str, hand: str | None = None) -> Unstable:
    """An error at the stroke that ``hand`` (the hand whose joint or mallet failed; None:
    the trunk, or not known) is playing or moving to, naming its time, bar and beat, with
    a hint of what to change there."""
    strokes = timeline.strokes
    if strokes:
        s = _stroke_of_hand(strokes, t, hand)
        where = f"bar {s.bar}, beat {s.beat:g}"
        whose = f" (hand {hand}, playing or moving to this stroke)" if hand and s.hand == hand else ""
        hint = (_instability_hint(timeline, s) if s.hand in ("R", "L")
                else "give this stroke to the other hand or set its drum nearer; report it if the passage is playable")
        diag = Diagnostic(file=s.file or timeline.source, line=s.line, col=s.col,
                          message=f"the simulated percussionist became unstable at {t:.3f} s ({where}): {reason}{whose}",
                          hint=hint)
    else:
        diag = Diagnostic(file=timeline.source, line=0, col=0,
                          message=f"the simulated percussionist became unstable at {t:.3f} s: {reason}")
    err = Unstable(diag)
    err.stroke = s.index if strokes else None  # the pipeline names the stroke's gesture unit from it
    return err


@dataclass(frozen=True)
class SimStats:
    """Where the time went: task ticks run coarse / fine / rewound, and the pre-roll (of
    the pass returned), and how many passes the timing correction ran."""

    ticks: int
    fine_ticks: int
    rewound_ticks: int
    preroll_ticks: int
    passes: int = 1
    resimulated_ticks: int = 0   # ticks simulated, all passes together (a full pass: ticks + 1)


def simulate(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
             progress: ProgressFn | None = None, settings: SimSettings | None = None) -> Performance:
    """Play ``trajectory`` with the MuJoCo percussionist (see :func:`run_simulation`)."""
    return run_simulation(timeline, trajectory, control=control, progress=progress, settings=settings)[0]


# Timing correction (control_constants.CORRECT_IF_ABOVE_S ... MAX_PASSES): a correction
# pass corrects only the strokes that still fail (late or early, missing, a center stroke
# off the axis), the others keeping the commands they landed with, except the first
# correction after a first pass without the predicted lag (SimSettings.predict_lag=False),
# which moves every stroke and every center stroke.  A missed stroke gets more dip
# (MISSED_EXTRA_DIP_M), and the first time also the command shift of the lag that dip is
# expected to give it (lag.rescue_lag).  A
# stroke's correction moves its hand's command between its neighbouring impacts, so a
# pass re-simulates from the first corrected stroke's previous impact to where the state
# has re-joined the previous pass (see _Sim.rerun).  Every correction pass also moves each
# center stroke's target by its landing error (the felt slides a few mm on the head as
# the arm recoils); only center strokes: moving the others' targets upset the German
# example's grazing strokes' timing correction.


def run_simulation(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
                   progress: ProgressFn | None = None,
                   settings: SimSettings | None = None) -> tuple[Performance, SimStats]:
    """Play ``trajectory`` (see :func:`_run_once`), with the timing correction: the first
    pass gets the predicted lag (:func:`percscore.physics.lag.first_pass`: the tick
    alignment of every planned impact and deeper dips for fast strokes; French scores,
    ``settings.predict_lag``); while a pass lands a stroke more than CORRECT_IF_ABOVE_S off
    (or misses one, or puts a center stroke off the axis), another pass corrects those
    strokes, up to MAX_PASSES; the best pass is returned (the fewest missing strokes and stray
    contacts, then the fewest timing targets missed, then the smallest worst error).  A correction pass that becomes
    unstable ends the correction: the best pass before it is returned (only the first pass's
    instability is an error).  When the correction ends, strokes the last pass misses that
    an earlier pass struck, and the strokes either side of a stray contact where an earlier
    pass had none (:func:`_stray_gaps`), are played again with the commands of the latest
    pass without that fault, the others keeping theirs (:func:`_reverted`), and that repair
    counts as a pass.

    A correction pass changes the commands only around the strokes it corrects (between
    the hand's neighbouring impacts), so it is not simulated from the start: it restarts
    from the previous pass's saved state just before the first changed tick and joins that
    pass again once the commands agree and the state has re-converged (``_Sim.rerun``).
    """
    settings = settings or SimSettings()
    if not settings.correct_timing:
        return _run_once(timeline, trajectory, control=control, progress=progress, settings=settings)
    # the stroke model, made once: the first pass's lag prediction and every pass's
    # controller read it (on the clock the simulator plays, its pre-roll included)
    strokes = stroke_model(timeline, with_preroll(trajectory)[0])
    predicted = settings.predict_lag and timeline.grip in lag.PREDICTED_GRIPS
    if predicted:
        settings = _with_predicted_lag(settings, timeline, trajectory, control, strokes)
    first_dips = dict(settings.extra_dip)   # the first pass's own dips (lag.late_dip_m)
    best = None
    passes = 0
    centers = {s.index for s in timeline.strokes if s.location == "center"}
    by_stroke = strokes.by_stroke()
    scene = build_scene(timeline)
    sim = rec = None
    resimulated = 0
    last_is_best = False
    history = []   # every pass before: its settings, the strokes it missed, its strays' gaps
    hand_strokes = {}   # hand -> (its strokes' score times, their indices), in time order
    for st in sorted(timeline.strokes, key=lambda st: st.time_s):
        times, indices = hand_strokes.setdefault(st.hand, ([], []))
        times.append(st.time_s)
        indices.append(st.index)

    def judge(perf: Performance) -> tuple:
        # a pass is judged by its failed strokes first, missed or struck twice (a stray
        # contact of a mallet), then by the timing targets it misses, then by its worst
        # timing or centering error
        errs = {im.stroke: im.time_s - im.score_time_s for im in perf.impacts if im.stroke is not None}
        worst = max((abs(e) for e in errs.values()), default=0.0)
        offs = _landing_errors(perf, trajectory)
        off_center = {k: math.hypot(*offs[k]) for k in centers if k in offs}
        failed = len(perf.missing) + len(perf.strays())
        return ((failed, _timing_missed(errs), max(worst, 0.75 * max(off_center.values(), default=0.0))),
                errs, worst, offs, off_center)

    for p in range(K.MAX_PASSES):
        passes += 1
        part = None if progress is None else (lambda f, p=p: progress((p + f) / K.MAX_PASSES))
        if sim is None:
            sim = _Sim(timeline, trajectory, control, settings, scene=scene, strokes=strokes)
            rec = sim.run(part)
        else:
            sim = _Sim(timeline, trajectory, control, settings, scene=scene, previous=sim.ctl, strokes=strokes)
            # the last pass's frames are copied only while they are the best pass's (kept
            # in ``best``); otherwise nothing reads them again and this pass takes them over
            perf = None
            try:
                rec = sim.rerun(rec, part, copy_frames=last_is_best)
            except Unstable:
                # the corrected commands are not playable: the best pass so far stands (it
                # was played without them, and ``rerun`` left its frames alone)
                break
        resimulated += rec.resimulated_ticks
        perf, stats = sim.performance(rec)
        score, errs, worst, offs, off_center = judge(perf)
        last_is_best = best is None or score < best[0]
        if last_is_best:
            best = (score, perf, stats)
        # strokes missed now that an earlier pass struck, each with the latest such pass;
        # and the strokes either side of a stray contact no earlier pass had there (the
        # same hand, between the same two of its strokes), each with the latest pass
        # without it
        struck_in = {}
        gaps = _stray_gaps(perf, hand_strokes)
        for i, (_, missed, had) in enumerate(history):
            struck_in.update({k: i for k in perf.missing if k not in missed})
            for gap in gaps - had:
                struck_in.update({k: i for k in gap[1:] if k is not None})
        lost = sorted(struck_in)
        done = not perf.missing and _done(errs, worst, off_center)
        if lost and (done or p == K.MAX_PASSES - 1):
            # The correction lost strokes an earlier pass struck (a soft stroke that only
            # grazed the head, moved a millisecond, misses it), or made a contact no earlier
            # pass had (a felt falling back on the head, a hand grazing it as it starts):
            # those strokes get back their commands of the latest pass without the fault,
            # the others keep their corrections, and only the windows around them are
            # played again (the repair is not another correction: it moves nothing to a
            # new place).
            back = settings
            for i in sorted(set(struck_in.values())):
                back = _reverted(back, history[i][0], [k for k in lost if struck_in[k] == i])
            fix = _Sim(timeline, trajectory, control, back, scene=scene, previous=sim.ctl, strokes=strokes)
            try:
                fixed = fix.rerun(rec, None, copy_frames=last_is_best)
            except Unstable:
                fixed = None
            if fixed is not None:
                passes += 1
                resimulated += fixed.resimulated_ticks
                fperf, fstats = fix.performance(fixed)
                fscore = judge(fperf)[0]
                if fscore < best[0]:
                    best = (fscore, fperf, fstats)
            break
        history.append((settings, set(perf.missing), gaps))
        # the first correction moves every stroke by its error (as tuned); later ones only
        # the strokes that still fail (so they re-simulate only around those)
        every = p == 0 and not predicted
        late = {k for k, e in errs.items() if abs(e) > (0.0 if every else K.CORRECT_IF_ABOVE_S)}
        recenter = {k for k, o in off_center.items() if every or o > K.CENTER_TOLERANCE_M}
        if done:
            break
        if p == K.MAX_PASSES - 1:
            break
        sh = {k: (dx, dy) for k, dx, dy in settings.shifts}
        for k in recenter:
            dx, dy = offs[k]
            ox, oy = sh.get(k, (0.0, 0.0))
            sh[k] = (ox + dx, oy + dy)
        corr = dict(settings.corrections)
        for k in late:
            corr[k] = corr.get(k, 0.0) + errs[k]
        dips = dict(settings.extra_dip)
        # a missed stroke dips deeper by the servo's sag plus what its felt was measured short
        short = _shortfalls(perf, trajectory, list(perf.missing))
        for k in perf.missing:
            extra = K.MISSED_EXTRA_DIP_M + short.get(k, 0.0)
            if dips.get(k, 0.0) == first_dips.get(k, 0.0) and k in by_stroke:
                # a first rescue: its command moves by how early the deeper dip lands it
                corr[k] = corr.get(k, 0.0) + lag.rescue_lag(by_stroke[k], extra, timeline.grip,
                                                            first_dips.get(k, 0.0))
            dips[k] = dips.get(k, 0.0) + extra
        settings = _with_corrections(settings, corr, dips, sh)
    if progress is not None:
        progress(1.0)
    return best[1], replace(best[2], passes=passes, resimulated_ticks=resimulated)


def _done(errs: dict[int, float], worst: float, off_center: dict[int, float]) -> bool:
    """Does a pass that misses no stroke end the correction?  Its center strokes are centred
    and its strokes within CORRECT_IF_ABOVE_S, or at least on the timing targets."""
    return max(off_center.values(), default=0.0) <= K.CENTER_TOLERANCE_M and (
        worst <= K.CORRECT_IF_ABOVE_S or _timing_met(errs))


def _stray_gaps(perf: Performance, hand_strokes: dict[str, tuple[list, list]]) -> set[tuple]:
    """Where ``perf``'s stray contacts are: per stray, (hand, the hand's stroke before it,
    the one after it), None where the hand has none."""
    out = set()
    for im in perf.strays():
        times, indices = hand_strokes.get(im.hand, ((), ()))
        j = bisect.bisect_right(times, im.time_s)
        out.add((im.hand, indices[j - 1] if j else None, indices[j] if j < len(indices) else None))
    return out


def _timing_missed(errs: dict[int, float]) -> int:
    """How many of the two timing targets (|error| median TIMING_MEDIAN_TARGET_S, 99th
    percentile TIMING_P99_TARGET_S) the landed strokes' errors (stroke -> s) miss."""
    if not errs:
        return 0
    e = np.abs(np.fromiter(errs.values(), dtype=float))
    return int(np.median(e) > K.TIMING_MEDIAN_TARGET_S) + int(np.percentile(e, 99) > K.TIMING_P99_TARGET_S)


def _timing_met(errs: dict[int, float]) -> bool:
    """Do the landed strokes' |timing errors| (stroke -> s) meet the timing targets?"""
    return _timing_missed(errs) == 0


def _with_corrections(settings: SimSettings, corr: dict, dips: dict, shifts: dict) -> SimSettings:
    """``settings`` with the per-stroke corrections (s), extra dips (m) and landing shifts
    ((dx, dy) m) given as dicts by stroke."""
    return replace(settings, corrections=tuple(sorted(corr.items())), extra_dip=tuple(sorted(dips.items())),
                   shifts=tuple(sorted((k, dx, dy) for k, (dx, dy) in shifts.items())))


def _reverted(settings: SimSettings, before: SimSettings, strokes: list[int]) -> SimSettings:
    """``settings`` with ``strokes``' corrections, extra dips and landing shifts as in
    ``before`` (the pass before the correction that lost them)."""
    def back(now: dict, then: dict) -> dict:
        out = {k: v for k, v in now.items() if k not in strokes}
        out.update({k: then[k] for k in strokes if k in then})
        return out

    return _with_corrections(settings, back(dict(settings.corrections), dict(before.corrections)),
                             back(dict(settings.extra_dip), dict(before.extra_dip)),
                             back({k: (dx, dy) for k, dx, dy in settings.shifts},
                                  {k: (dx, dy) for k, dx, dy in before.shifts}))


def _with_predicted_lag(settings: SimSettings, timeline: Timeline, trajectory: TipTrajectory,
                        control: str, strokes: StrokeModel) -> SimSettings:
    """``settings`` with the lag model's first-pass corrections and dips added to its own
    (see :func:`percscore.physics.lag.first_pass`; ``strokes``: the run's stroke model)."""
    corr, dips = lag.first_pass(timeline, trajectory, control, strokes)
    c = dict(corr)
    for k, v in settings.corrections:
        c[k] = c.get(k, 0.0) + v
    d = dict(dips)
    for k, v in settings.extra_dip:
        d[k] = d.get(k, 0.0) + v
    return replace(settings, corrections=tuple(sorted(c.items())),
                   extra_dip=tuple(sorted((k, v) for k, v in d.items() if v)))


def _shortfalls(perf: Performance, trajectory: TipTrajectory, strokes: list[int]) -> dict[int, float]:
    """stroke -> m: how far above its aimed point the felt stayed, at its lowest within
    MATCH_WINDOW_S of the stroke's time, for the (missed) ``strokes`` (0 where it went lower)."""
    aim = {int(k): float(trajectory.impact_point[j][2]) for j, k in enumerate(trajectory.impact_stroke)}
    hands = list(perf.hands)
    out = {}
    for k in strokes:
        st = perf.timeline.strokes[k]
        if k not in aim or st.hand not in hands:
            continue
        a, b = np.searchsorted(perf.t, [st.time_s - MATCH_WINDOW_S, st.time_s + MATCH_WINDOW_S])
        if b > a:
            out[k] = max(0.0, float(perf.tip[hands.index(st.hand), a:b, 2].min()) - aim[k])
    return out


def _landing_errors(perf: Performance, trajectory: TipTrajectory) -> dict[int, tuple[float, float]]:
    """stroke -> (dx, dy) m: where its membrane impact landed minus the aimed point."""
    from percscore import instrument

    place = {p.drum.id: p for p in instrument.place_drums(perf.timeline.drums, perf.timeline.setup)}
    aim = {int(k): trajectory.impact_point[j] for j, k in enumerate(trajectory.impact_stroke)}
    out = {}
    for im in perf.impacts:
        if im.stroke is None or im.surface != "membrane" or im.stroke not in aim:
            continue
        p = place[im.drum]
        x = p.center[0] + im.r_over_R * p.radius_m * math.cos(im.theta_rad)
        y = p.center[1] + im.r_over_R * p.radius_m * math.sin(im.theta_rad)
        out[im.stroke] = (x - float(aim[im.stroke][0]), y - float(aim[im.stroke][1]))
    return out


@dataclass
class _Pass:
    """One pass's per-tick record (tick kk = 0 .. K-1 includes the pre-roll), enough to
    restart the simulation at any tick and to splice another pass into it.

    states (K, S) : MuJoCo's physics state (time, qpos, qvel, act, warm start) at the
        start of each tick, before its ``ctrl`` is written;
    heads (K, 6) : the felt centres then (what the hybrid controller's feedback reads);
    near (K,) : a mallet was near a drum then (the tick ran fine); open_ (K,) : a contact
        episode was open then; rewound (K,) : a coarse tick that had to be redone fine;
    episodes : the contact episodes (sim time, pre-roll included), sorted;
    frames : the FrameRecorder; max_depth : the deepest contact (m).
    """

    states: np.ndarray
    heads: np.ndarray
    near: np.ndarray
    open_: np.ndarray
    rewound: np.ndarray
    episodes: list
    frames: FrameRecorder
    commands: dict
    q0: np.ndarray
    resimulated_ticks: int = 0
    windows: tuple = ()   # (first, end) ticks re-simulated by rerun
    base: int = 0         # the tick of row 0 of the per-tick arrays (a segment's first tick)

    @classmethod
    def empty(cls, n: int, nstate: int, frames: FrameRecorder, *, commands: dict, q0: np.ndarray,
              base: int = 0) -> "_Pass":
        """A record of ``n`` ticks from tick ``base``, all zero, its frames in ``frames``."""
        return cls(states=np.zeros((n, nstate)), heads=np.zeros((n, 6)), near=np.zeros(n, dtype=bool),
                   open_=np.zeros(n, dtype=bool), rewound=np.zeros(n, dtype=bool), episodes=[],
                   frames=frames, commands=commands, q0=q0, base=base)


# _Pass's per-tick arrays (what _copy_ticks copies besides the frames)
_TICK_ARRAYS = ("states", "heads", "near", "open_", "rewound")


def _copy_ticks(dst: _Pass, src: _Pass, k0: int, k1: int, n_pre: int, T: int) -> None:
    """Ticks k0 .. k1-1 of ``src`` into ``dst`` (each indexed from its own base), with
    their frames (frame k - n_pre of T at tick k)."""
    for name in _TICK_ARRAYS:
        getattr(dst, name)[k0 - dst.base:k1 - dst.base] = getattr(src, name)[k0 - src.base:k1 - src.base]
    f0 = max(0, k0 - n_pre)
    dst.frames.copy_range(src.frames, f0, max(f0, min(T, k1 - n_pre)))


class _Sim:
    """The scene, controller and loop of one simulation of ``trajectory``; :meth:`run`
    plays it all, :meth:`rerun` only where another pass's commands differ."""

    def __init__(self, timeline: Timeline, trajectory: TipTrajectory, control: str, settings: SimSettings,
                 scene: Scene | None = None, previous: Controller | None = None,
                 strokes: StrokeModel | None = None) -> None:
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {CONTROLS}, not {control!r}")
        self.timeline, self.trajectory, self.control, self.settings = timeline, trajectory, control, settings
        self.scene = scene = scene or build_scene(timeline)
        m = self.m = scene.model
        rate = float(trajectory.rate_hz)
        self.T = T = len(trajectory.t)
        if not (np.isfinite(trajectory.tip).all() and np.isfinite(trajectory.vel).all()):
            bad = int(np.argwhere(~np.isfinite(trajectory.tip).all(axis=(0, 2)) | ~np.isfinite(trajectory.vel).all(axis=(0, 2)))[0, 0])
            raise _instability(timeline, float(trajectory.t[bad]), "the mallet-tip target is not a finite number")
        traj_run, self.n_pre = with_preroll(trajectory)
        self.pre_s = self.n_pre / rate
        self.K = T + self.n_pre
        # the stroke model, made once per score (``strokes``, or the corrected pass's)
        if strokes is None:
            strokes = previous.targets.strokes if previous is not None else stroke_model(timeline, traj_run)
        targets = prepare_targets(scene, timeline, traj_run, control, settings, strokes=strokes)
        self.ctl: Controller = make_controller(control, scene, targets, previous)
        self.q0 = self.ctl.initial_posture()
        (self.n_coarse, self.dt_c), (self.n_fine, self.dt_f) = tick_steps(rate, settings)
        self.mallet_hand = {g: h for h, hi in scene.hands.items() for g in hi.mallet_geoms}
        self.heads_idx = [scene.hands[h].head_geom for h in ("R", "L")]
        drum_geoms = np.zeros(m.ngeom, dtype=bool)
        drum_geoms[list(scene.geom_drum)] = True
        self.drum_geoms = drum_geoms
        # The state that evolves: time, qpos, qvel, act and the solver's warm start.  Not
        # ctrl (written by the controller at every tick, before stepping, so a rewound tick
        # keeps its own command) nor the applied forces (always 0 here): 58 numbers per
        # tick instead of mjSTATE_INTEGRATION's 160, which matters for a 10-minute piece.
        S = mujoco.mjtState
        self.spec = S.mjSTATE_TIME | S.mjSTATE_QPOS | S.mjSTATE_QVEL | S.mjSTATE_ACT | S.mjSTATE_WARMSTART
        self.nstate = mujoco.mj_stateSize(m, self.spec)
        self.joint_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[k])) for k in range(m.nv)]
        # which hand each arm joint moves (the trunk's: none), for an instability's stroke
        self.joint_hand = {self.joint_names[int(k)]: h for h, hi in scene.hands.items() for k in hi.dof}

    def _restore_grip(self) -> None:
        """The model's fulcrum stiffness as built (the loop relaxes it around impacts), so
        the scene can serve another pass."""
        self.m.jnt_stiffness[self.ctl.fulcrum_jnt] = self.ctl.k_grip
        if self.ctl.grip_c is not None:
            self.m.dof_damping[self.ctl.fulcrum_dof] = self.ctl.c_grip
            self.m.qpos_spring[self.ctl.fulcrum_qpos] = self.ctl.ref_grip
        if self.ctl.contacts is not None:
            self.ctl.contacts.restore()

    def _recorder(self) -> ContactRecorder:
        sc = self.scene
        return ContactRecorder(self.m, sc.geom_drum, self.mallet_hand, {h: hi.head_geom for h, hi in sc.hands.items()})

    def run(self, progress: ProgressFn | None = None) -> _Pass:
        """The whole performance: tick after tick, or for a long piece in segments
        simulated side by side (:meth:`_run_segments`)."""
        bounds = segment_bounds(self.K, float(self.trajectory.rate_hz), self.settings.segment_s)
        if len(bounds) > 2:
            try:
                return self._run_segments(bounds, progress)
            except _SegmentFailed:
                pass   # a segment's warm-up went unstable: play it tick after tick
        return self._run_sequential(progress)

    def _run_sequential(self, progress: ProgressFn | None = None) -> _Pass:
        """The whole performance, tick after tick."""
        m = self.m
        d = mujoco.MjData(m)
        d.qpos[self.ctl.layer.qadr] = self.q0
        mujoco.mj_forward(m, d)
        K = self.K
        rec = _Pass.empty(K, self.nstate, FrameRecorder(self.scene, self.T), commands=self.ctl.commands(), q0=self.q0)
        recorder = self._recorder()
        try:
            self._loop(d, rec, recorder, 0, None, progress)
        finally:
            self._restore_grip()
        rec.episodes = recorder.finish()
        rec.resimulated_ticks = K
        return rec

    def _rerun_forked(self, old: _Pass, rec: _Pass, changed: np.ndarray,
                      progress: ProgressFn | None) -> list | None:
        """:meth:`rerun`'s windows simulated side by side in forked worker processes, or
        None where that is not worth it (one window, one CPU) or not possible (no fork).

        A window starts at each maximal run of changed ticks (moved back while ``old``
        had a contact open) and runs as in :meth:`rerun`, from ``old``'s state there to
        where it rejoins ``old``; one that starts before the window before it has
        rejoined was gone through by that window (which can only rejoin on an unchanged
        tick, after the whole run) and is dropped.  So the windows kept are those the
        tick-after-tick rerun simulates, from the same states: the same numbers.  Each
        worker writes into its own copy-on-write view of the pass; the windows' ticks are
        copied into ``rec`` here.  Returns [(start, end, episodes)] of the windows kept."""
        K = self.K
        c = changed[:K - 1]
        starts = np.flatnonzero(c & ~np.r_[False, c[:-1]])
        jobs = self.settings.jobs or _available_cpus()
        if len(starts) < 2 or jobs < 2 or not _can_fork():
            return None
        cand = []
        for a in starts:
            a = int(a)
            while a > 0 and old.open_[a]:
                a -= 1
            cand.append(a)
        kept = []
        end_prev = 0
        with _fork_pool((self, old, rec, changed), min(jobs, len(cand))) as (pool, key):
            for done, (a, res) in enumerate(zip(cand, pool.imap(_forked_window, [(key, a) for a in cand])), 1):
                if progress is not None:
                    progress(done / len(cand))
                res = _unwrap(res)
                if a < end_prev:
                    continue   # gone through by the window before
                end, part, eps = res
                _copy_ticks(rec, part, a, end, self.n_pre, self.T)
                kept.append((a, end, eps))
                end_prev = end
        return kept

    def _window(self, old: _Pass, rec: _Pass, changed: np.ndarray, a: int):
        """One window of :meth:`rerun` (in a forked worker): (end, its ticks, episodes)."""
        m = self.m
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, old.states[a], self.spec)
        recorder = self._recorder()
        try:
            end = self._loop(d, rec, recorder, a, (old, changed), None, False)
        finally:
            self._restore_grip()
        # ticks a .. end-1 with their frames: what the worker sends back (at the restart
        # tick the loop keeps the old pass's state and frame: the same numbers)
        f0 = max(0, a - self.n_pre)
        frames = FrameRecorder(self.scene, self.T, first=f0, count=max(0, min(self.T, end - self.n_pre) - f0))
        part = _Pass.empty(end - a, self.nstate, frames, commands={}, q0=self.q0, base=a)
        _copy_ticks(part, rec, a, end, self.n_pre, self.T)
        return end, part, recorder.finish()

    # --- segments -------------------------------------------------------------------
    def _segment_sim(self) -> "_Sim":
        """A shallow copy of this simulation that can run beside it in another thread:
        its own MjModel (the loop switches the timestep, the contact flag and the
        fulcrum stiffness on the model) and its own controller view (``apply`` keeps a
        chunk of per-tick terms); the per-tick command arrays are shared, read only."""
        sim = copy.copy(self)
        sim.m = copy.deepcopy(self.m)
        sim.scene = replace(self.scene, model=sim.m)
        ctl = copy.copy(self.ctl)
        ctl.scene = sim.scene
        ctl._chunk0, ctl._chunk_w = 0, np.zeros((0, 6))
        sim.ctl = ctl
        return sim

    def _kinematic_state(self, d: mujoco.MjData, k: int) -> None:
        """Start ``d`` at tick ``k`` on the kinematic layer: the joints at q_t, moving at
        its central-difference rate, the fulcrums at rest, no warm start.  The servos pull
        the arms from there onto the path the tick-after-tick simulation follows within
        ~1.4 s (SEGMENT_OVERLAP_S)."""
        q, rate = self.ctl.q_t, float(self.trajectory.rate_hz)
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qacc_warmstart[:] = 0.0
        d.time = k / rate
        d.qpos[self.ctl.layer.qadr] = q[k]
        d.qvel[self.ctl.layer.dadr] = (q[min(k + 1, len(q) - 1)] - q[max(k - 1, 0)]) * rate / 2.0
        mujoco.mj_forward(self.m, d)

    def _segment(self, a: int, e: int) -> "_Segment":
        """Ticks a .. e-1 simulated on their own (from the initial pose at tick 0, else
        from the kinematic state at ``a``), in a simulation copy of their own."""
        sim = self._segment_sim()
        d = mujoco.MjData(sim.m)
        if a == 0:
            d.qpos[sim.ctl.layer.qadr] = self.q0
            mujoco.mj_forward(sim.m, d)
        else:
            sim._kinematic_state(d, a)
        seg = _Segment(a)
        self._simulate_into(sim, d, seg, a, e)
        return seg

    def _simulate_into(self, sim: "_Sim", d: mujoco.MjData, seg: "_Segment", a: int, e: int) -> None:
        """Simulate ticks a .. e-1 into ``seg`` (``d`` at tick a, no contact open there):
        what ``seg`` held from tick a on is replaced."""
        seg.grow(self, e)
        recorder = sim._recorder()
        try:
            seg.e = sim._loop(d, seg.rec, recorder, a, None, None, stop=e)
        except PercscoreError as err:
            raise _SegmentFailed(str(err)) from err
        finally:
            sim._restore_grip()
        t_a = float(seg.rec.states[a - seg.a, 0])
        seg.episodes = [ep for ep in seg.episodes if ep.t_seen < t_a] + recorder.finish()
        seg.rec.frames.flush()

    def _extend(self, seg: "_Segment", e: int) -> int:
        """Simulate ``seg`` on to tick e: restarted from its last saved state with no
        contact open (so that the restart is the same wherever the segment was run);
        returns that restart tick."""
        a = seg.e - 1
        while a > seg.a and seg.rec.open_[a - seg.a]:
            a -= 1
        sim = self._segment_sim()
        d = mujoco.MjData(sim.m)
        mujoco.mj_setState(sim.m, d, seg.rec.states[a - seg.a], self.spec)
        mujoco.mj_forward(sim.m, d)
        self._simulate_into(sim, d, seg, a, e)
        return a

    def _run_segments(self, bounds: list[int], progress: ProgressFn | None) -> _Pass:
        """The whole performance in segments (``bounds``: their first ticks, then K), each
        simulated on its own — in forked worker processes where the platform has fork
        (the loop's Python holds the GIL for ~40 % of a tick), else in threads — and
        joined: segment i runs SEGMENT_OVERLAP_S past the start of segment i+1, which
        began on the kinematic layer, and is taken up to the first tick where both states
        agree within SPLICE_QPOS_TOL / SPLICE_QVEL_TOL with no contact open in either (the
        rule by which a correction pass rejoins the pass it corrects); segment i+1 is
        taken from there.  Should they not agree within the overlap, segment i is
        simulated on, another overlap at a time.  The segments and the joins depend on
        the score only, not on how or how many workers run them: the same bytes on any
        machine."""
        K, rate = self.K, float(self.trajectory.rate_hz)
        ov = int(round(SEGMENT_OVERLAP_S * rate))
        n = len(bounds) - 1
        spans = [(bounds[i], K if i == n - 1 else min(K, bounds[i + 1] + ov)) for i in range(n)]
        total = float(sum(e - a for a, e in spans))
        jobs = max(1, min(self.settings.jobs or _available_cpus(), n))
        done = [0.0]

        def finished(seg: "_Segment") -> "_Segment":
            done[0] += seg.e - seg.a
            if progress is not None:
                progress(min(1.0, done[0] / total))
            return seg

        if jobs == 1:
            segments = (finished(self._segment(a, e)) for a, e in spans)
            return self._join_segments(segments)
        if _can_fork():
            with _fork_pool(self, jobs) as (pool, key):
                results = pool.imap(_forked_segment, [(key, a, e) for a, e in spans])
                return self._join_segments(finished(_unwrap(r)) for r in results)
        import concurrent.futures as cf

        with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(self._segment, a, e) for a, e in spans]
            try:
                return self._join_segments(finished(f.result()) for f in futures)
            finally:
                for f in futures:
                    f.cancel()

    def _join_segments(self, segments) -> _Pass:
        """Stitch the segments (an iterator of :meth:`_segment` results, in order) into
        one pass, releasing each as soon as it is taken."""
        K, nq = self.K, self.m.nq
        nqv = nq + self.m.nv
        ov = int(round(SEGMENT_OVERLAP_S * float(self.trajectory.rate_hz)))
        final = _Pass.empty(K, self.nstate, FrameRecorder(self.scene, self.T), commands=self.ctl.commands(),
                            q0=self.q0)
        episodes: list = []
        simulated = 0
        it = iter(segments)
        cur = next(it)
        simulated += cur.e - cur.a
        k_from, t_from = 0, -math.inf
        for nxt in it:
            simulated += nxt.e - nxt.a
            lo = nxt.a
            while True:
                kk = _first_agreement(cur, nxt, max(lo, nxt.a), min(cur.e, nxt.e), nq, nqv)
                if kk is not None or cur.e >= nxt.e:
                    break
                # no agreement yet: the earlier segment is simulated on
                e0 = cur.e
                lo = self._extend(cur, min(nxt.e, cur.e + ov))
                simulated += cur.e - e0
            if kk is None:
                continue   # the earlier segment went all the way through the later one
            t_kk = float(cur.rec.states[kk - cur.a, 0])
            self._take(final, episodes, cur, k_from, kk, t_from, t_kk)
            k_from, t_from = kk, float(nxt.rec.states[kk - nxt.a, 0])
            cur = nxt
        if cur.e < K:   # the last segment was gone through by an earlier one that ends before K
            e0 = cur.e
            self._extend(cur, K)
            simulated += cur.e - e0
        self._take(final, episodes, cur, k_from, K, t_from, math.inf)
        final.episodes = sorted(episodes, key=lambda e: (e.t0, e.hand, e.drum))
        final.resimulated_ticks = simulated
        return final

    def _take(self, final: _Pass, episodes: list, seg: "_Segment", k0: int, k1: int, t0: float, t1: float) -> None:
        """Ticks k0 .. k1-1 of ``seg`` into ``final``, with its contact episodes first
        recorded between t0 and t1 (sim time); ``seg``'s arrays are released."""
        _copy_ticks(final, seg.rec, k0, k1, self.n_pre, self.T)
        episodes.extend(e for e in seg.episodes if t0 <= e.t_seen < t1)
        seg.rec = None
        seg.episodes = []

    def rerun(self, old: _Pass, progress: ProgressFn | None = None, copy_frames: bool = True) -> _Pass:
        """This simulation, given that ``old`` (a pass of the same score whose commands
        differ from ours only on some ticks) is what it would do elsewhere.

        Each run of ticks whose commands differ is re-simulated from ``old``'s state at its
        start (moved back while a contact was open there); the re-simulation goes on after
        the commands agree again until the state has re-converged to ``old``'s (see
        SPLICE_QPOS_TOL) with no contact open in either, and ``old`` is taken from there on.

        ``old`` is consumed: its states array becomes this pass's, and with ``copy_frames``
        False so do its frames (then nothing else may hold them, e.g. a Performance made
        from ``old``); its commands are dropped.  Its episodes, flags and heads stay.
        """
        new_cmd = self.ctl.commands()
        changed = _changed_ticks(new_cmd, old.commands, self.K)
        # old's commands are not read again: let the previous controller's arrays go
        old.commands = {}
        # The states are taken over, not copied: a tick's slot is read (restart, splice
        # test) before this pass writes it, and never after (the windows move forward,
        # each restarting at or after where the last one spliced); _loop compares a
        # re-simulated state in a scratch row before it overwrites old's.  ``old`` is
        # not played again (the next pass corrects this one), so its states may change.
        rec = _Pass(states=old.states, heads=old.heads.copy(), near=old.near.copy(), open_=old.open_.copy(),
                    rewound=old.rewound.copy(), episodes=[],
                    frames=copy.deepcopy(old.frames) if copy_frames else old.frames, commands=new_cmd,
                    q0=self.q0)
        old_states = old.states
        # a different initial pose (the first target moved): the first window starts fresh
        fresh = not np.array_equal(self.q0, old.q0)
        K = self.K
        done = None if fresh else self._rerun_forked(old, rec, changed, progress)
        if done is None:
            done = self._rerun_windows(old, rec, changed, progress, fresh)
        # each window's episodes replace those the old pass first recorded in it (by the
        # step that recorded them: an onset is back-dated into the step before); a window's
        # first and splice ticks still hold old's states (the loop writes neither a
        # restart tick's nor a splice tick's, and the windows do not overlap)
        episodes = list(old.episodes)
        for a, end, eps in done:
            t_a = float(old_states[a, 0])
            t_end = float(old_states[end, 0]) if end < K else math.inf
            episodes = [e for e in episodes if e.t_seen < t_a or e.t_seen >= t_end] + eps
        rec.episodes = sorted(episodes, key=lambda e: (e.t0, e.hand, e.drum))
        rec.resimulated_ticks = sum(end - a for a, end, _ in done)
        rec.windows = tuple((a, end) for a, end, _ in done)
        return rec

    def _rerun_windows(self, old: _Pass, rec: _Pass, changed: np.ndarray, progress: ProgressFn | None,
                       fresh: bool) -> list:
        """:meth:`rerun`'s windows one after another: [(start, end, episodes)]."""
        m, K = self.m, self.K
        d = mujoco.MjData(m)
        done = []
        kk = 0
        while True:
            nxt = np.flatnonzero(changed[kk:K - 1])
            if not len(nxt):
                break
            a = kk + int(nxt[0])
            while a > 0 and old.open_[a]:
                a -= 1
            if fresh:
                a = 0
                d.qpos[self.ctl.layer.qadr] = self.q0
                mujoco.mj_forward(m, d)
            else:
                mujoco.mj_setState(m, d, old.states[a], self.spec)
            recorder = self._recorder()
            try:
                end = self._loop(d, rec, recorder, a, (old, changed), progress, fresh)
                fresh = False
            finally:
                self._restore_grip()
            done.append((a, end, recorder.finish()))
            if end >= K - 1:
                break
            kk = end
        return done

    def _loop(self, d: mujoco.MjData, rec: _Pass, recorder: ContactRecorder, k_start: int,
              splice: tuple | None, progress: ProgressFn | None, fresh: bool = False,
              stop: int | None = None) -> int:
        """Simulate from tick ``k_start`` (``d`` holds the state at its start) into
        ``rec`` (its per-tick arrays start at tick ``rec.base``); with ``splice`` = (old
        pass, changed ticks), stop at the first tick where the state is back on the old
        pass's (returned); else run to the end (K), or with ``stop`` up to that tick (its
        state is then in ``d``; returned)."""
        # Everything read at every tick is bound to a local first: MuJoCo's arrays (views
        # that stay valid for ``d``'s life), its option and warning structs (live
        # wrappers), the methods called; a binding's attribute builds a new wrapper per
        # access, which at 250 ticks/s x ~15 reads was a tenth of the loop.  Frames are
        # staged by the recorder and flushed when the loop ends, however it ends.
        m, ctl, settings = self.m, self.ctl, self.settings
        K, n_pre, n_coarse, n_fine, dt_c, dt_f = self.K, self.n_pre, self.n_coarse, self.n_fine, self.dt_c, self.dt_f
        frames, states, heads, near_f, open_f, rewound = rec.frames, rec.states, rec.heads, rec.near, rec.open_, rec.rewound
        base = rec.base
        if base and splice is not None:
            raise ValueError("a splice needs the whole pass's arrays")
        end = K if stop is None else min(stop, K)
        heads_idx, drum_geoms, spec = np.asarray(self.heads_idx), self.drum_geoms, self.spec
        arm_dofs = ctl.layer.dadr
        max_speed = settings.max_joint_speed
        bad = [d.warning[int(w)] for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                                           mujoco.mjtWarning.mjWARN_BADQVEL)]
        nqv = m.nq + m.nv   # state layout after time: qpos, qvel, ...
        opt = m.opt
        # Coarse ticks step with contacts off: no mallet can touch a drum there (that is
        # what made them coarse), and MuJoCo's collision detection is a quarter of a
        # step's cost; the contacts of the tick's end state are then detected once, for
        # the next tick's choice and for the rewind test.
        flags = opt.disableflags
        flags_coarse = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        kinematics, collision = mujoco.mj_kinematics, mujoco.mj_collision
        geom_xpos, qvel = d.geom_xpos, d.qvel
        qv = np.empty(len(arm_dofs))
        mj_step, get_state, set_state = mujoco.mj_step, mujoco.mj_getState, mujoco.mj_setState
        record, apply, grip, rec_step = frames.record, ctl.apply, ctl.grip, recorder.step
        take_heads, take_qv, absolute = geom_xpos.take, qvel.take, np.abs
        timestep = None
        old = changed = None
        if splice is not None:
            old, changed = splice
            scratch = np.empty(states.shape[1])
        active = recorder.active
        closing_soon = _ClosingPairs(drum_geoms)
        restart = True
        try:
            for kk in range(k_start, end):
                r = kk - base
                if old is not None and not restart and not changed[kk]:
                    # back on the old pass's commands: splice once the state has re-converged
                    if not active and not old.open_[kk]:
                        # states[kk] is still old's here (rerun: the pass shares the array)
                        get_state(m, d, scratch, spec)
                        dif = np.abs(scratch[1:1 + nqv] - states[kk, 1:1 + nqv])
                        if dif[:m.nq].max() <= SPLICE_QPOS_TOL and dif[m.nq:].max() <= SPLICE_QVEL_TOL:
                            return kk
                        states[kk] = scratch
                k = kk - n_pre
                if restart and splice is not None and not fresh:
                    # the restart tick: its frame, head positions and near flag are the old
                    # pass's (the derived quantities of d are not part of the saved state)
                    x_sim = heads[r]
                    near = bool(near_f[r])
                else:
                    if k >= 0:
                        record(k, d)   # frame k: the state at t_k
                    if kk == K - 1:
                        break
                    get_state(m, d, states[r], spec)
                    x_sim = heads[r]
                    take_heads(heads_idx, axis=0, out=x_sim.reshape(2, 3))
                    near = closing_soon(d) or bool(active)
                    near_f[r] = near
                open_f[r] = bool(active)
                apply(d, kk, x_sim)
                grip(kk, force=restart)
                restart = False
                rewound[r] = False
                if not near:
                    if timestep != dt_c:
                        opt.timestep = timestep = dt_c
                    opt.disableflags = flags_coarse
                    mj_step(m, d, n_coarse)
                    opt.disableflags = flags
                    # the contacts of the tick's end state (the coarse steps skip them)
                    kinematics(m, d)
                    collision(m, d)
                    ncon = d.ncon
                    if ncon:
                        # a contact that began during the coarse tick: rewind, redo it fine
                        con = d.contact
                        on = drum_geoms[con.geom[:ncon]].any(axis=1) & (con.dist[:ncon] < 0)
                        if on.any():
                            rewound[r] = True
                            set_state(m, d, states[r], spec)
                            near = True
                if near:
                    if timestep != dt_f:
                        opt.timestep = timestep = dt_f
                    for _ in range(n_fine):
                        mj_step(m, d)
                        # contact rows in the constraint list (beyond limits/equalities/friction)
                        if active or d.nefc > d.nl + d.ne + d.nf:
                            rec_step(d, dt_f)
                # guards
                if bad[0].number or bad[1].number or bad[2].number:
                    raise _instability(self.timeline, float(d.time) - self.pre_s,
                                       "the equations of motion produced NaN accelerations")
                take_qv(arm_dofs, out=qv)
                absolute(qv, out=qv)
                if not qv.max() <= max_speed:
                    t_now = float(d.time) - self.pre_s
                    if not np.isfinite(qv).all() or not np.isfinite(d.qpos).all():
                        raise _instability(self.timeline, t_now, "the equations of motion produced NaN accelerations")
                    j = int(np.argmax(qv))
                    name = self.joint_names[arm_dofs[j]]
                    raise _instability(self.timeline, t_now, f"runaway joint speed {qv[j]:.0f} rad/s at {name}",
                                       hand=self.joint_hand.get(name))
                if recorder.max_depth > C.MAX_PENETRATION_M:
                    drum, surface = recorder.max_depth_where
                    hand = recorder.max_depth_hand
                    raise _instability(self.timeline, float(d.time) - self.pre_s,
                                       f"hand {hand}'s mallet sank {recorder.max_depth * 1000:.0f} mm into drum "
                                       f"{drum}'s {surface}", hand=hand)
                if progress is not None and kk % 25 == 0:
                    progress(kk / K)
        finally:
            frames.flush()
            opt.disableflags = flags
        m.opt.timestep = dt_c
        return end

    def performance(self, rec: _Pass) -> tuple[Performance, SimStats]:
        """The Performance and SimStats of a pass record."""
        trajectory, timeline = self.trajectory, self.timeline
        placements = {p.drum.id: p for p in self.scene.placements}
        episodes = [copy.copy(ep) for ep in rec.episodes]
        for ep in episodes:
            ep.t0 = max(0.0, ep.t0 - self.pre_s)
        impacts, missing = match_impacts(episodes_to_impacts(episodes, placements, self.dt_f), timeline)
        hand_rows = [0 if h == "R" else 1 for h in trajectory.hands]
        ticks = self.K - 1
        stats = SimStats(ticks=ticks, fine_ticks=int((rec.near[:ticks] | rec.rewound[:ticks]).sum()),
                         rewound_ticks=int(rec.rewound[:ticks].sum()), preroll_ticks=self.n_pre,
                         resimulated_ticks=rec.resimulated_ticks)
        return Performance(
            timeline=timeline, control=self.control, t=np.asarray(trajectory.t, dtype=np.float64).copy(),
            geoms=self.scene.geoms, hands=tuple(trajectory.hands),
            tip_target=np.asarray(trajectory.tip, dtype=np.float64).copy(),
            impacts=tuple(impacts), missing=missing, **rec.frames.arrays(hand_rows),
            frame_rate_hz=float(trajectory.rate_hz), sim_timestep_s=self.dt_f,
        ), stats


class _SegmentFailed(Exception):
    """A segment of a segmented run became unstable (perhaps only in its warm-up from the
    kinematic layer): the run is played tick after tick instead, which reports it if real."""


def _available_cpus() -> int:
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not on Linux
        return os.cpu_count() or 1


def segment_bounds(K: int, rate_hz: float, segment_s: float) -> list[int]:
    """The first ticks of a run's segments, then K: floor(duration / segment_s) segments
    of equal length (one, [0, K], for a piece shorter than two segments or with
    segment_s 0)."""
    if segment_s <= 0:
        return [0, K]
    n = int((K / rate_hz) // segment_s)
    if n < 2:
        return [0, K]
    return [int(round(i * K / n)) for i in range(n + 1)]


def _first_agreement(cur: "_Segment", nxt: "_Segment", lo: int, hi: int, nq: int, nqv: int) -> int | None:
    """The first tick in lo .. hi-1 where both segments' states agree within the splice
    tolerances with no contact open in either (``_Sim._loop``'s splice rule), or None."""
    if hi <= lo:
        return None
    a = cur.rec.states[lo - cur.a:hi - cur.a, 1:1 + nqv]
    b = nxt.rec.states[lo - nxt.a:hi - nxt.a, 1:1 + nqv]
    dif = np.abs(a - b)
    ok = ((dif[:, :nq].max(axis=1) <= SPLICE_QPOS_TOL) & (dif[:, nq:].max(axis=1) <= SPLICE_QVEL_TOL)
          & ~cur.rec.open_[lo - cur.a:hi - cur.a] & ~nxt.rec.open_[lo - nxt.a:hi - nxt.a])
    hit = np.flatnonzero(ok)
    return lo + int(hit[0]) if len(hit) else None


class _Segment:
    """One segment of a segmented run: ticks ``a`` .. ``e``-1 in ``rec`` (its rows from
    tick a) and the contact episodes recorded in them — plain arrays and records, so that
    a worker process can send it back."""

    def __init__(self, a: int) -> None:
        self.a = self.e = a
        self.rec: _Pass | None = None
        self.episodes: list = []

    def grow(self, sim: "_Sim", e: int) -> None:
        """Room for ticks up to e-1 (the rows recorded so far are kept)."""
        L = e - self.a
        f0 = max(0, self.a - sim.n_pre)
        fn = max(0, min(sim.T, e - sim.n_pre) - f0)
        old = self.rec
        if old is not None and len(old.states) >= L:
            return
        rec = _Pass.empty(L, sim.nstate, FrameRecorder(sim.scene, sim.T, first=f0, count=fn), commands={},
                          q0=sim.q0, base=self.a)
        if old is not None:
            _copy_ticks(rec, old, self.a, self.e, sim.n_pre, sim.T)
        self.rec = rec


# Simulations whose segments forked worker processes are running (id -> _Sim): the
# workers inherit it, so nothing but the span and the results cross the pipe.
_FORKED: dict = {}


def _forked_segment(job: tuple[int, int, int]):
    key, a, e = job
    try:
        return _FORKED[key]._segment(a, e)
    except _SegmentFailed as err:
        return err


def _can_fork() -> bool:
    """Forked workers only from a single-threaded process: a child forked while another
    thread holds a lock (the preview renders in a worker thread beside its event loop and
    checker threads) can block forever in the fork itself — seen as a preview render that
    never ended.  Nor from a daemonic process (a worker of the caller's own
    multiprocessing pool), which may not have children.  Other processes take the threads
    below, which give the same numbers."""
    import multiprocessing
    import threading

    return (SEGMENT_WORKERS == "processes" and "fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1 and not multiprocessing.current_process().daemon)


@contextmanager
def _fork_pool(shared, processes: int):
    """A pool of ``processes`` forked workers that find ``shared`` as _FORKED[key];
    yields (pool, key)."""
    import multiprocessing

    from percscore.interrupt import signals_held

    key = id(shared)
    _FORKED[key] = shared
    pool = None
    try:
        # made with the stopping signals held, so that none lands while the pool is half
        # made (its forked workers would outlive the command); one that came meanwhile is
        # raised as the block ends, inside this try, and the pool is terminated below
        with signals_held():
            pool = multiprocessing.get_context("fork").Pool(processes, initializer=_worker_init)
        yield pool, key
    finally:
        if pool is not None:
            pool.terminate()
        _FORKED.pop(key, None)


def _worker_init() -> None:
    """A forked worker leaves Ctrl-C and SIGHUP to its parent, which stops the pool and
    reports the interruption once, without a traceback per worker; the pool's SIGTERM ends
    it at once (it writes nothing; percscore.interrupt)."""
    from percscore.interrupt import worker_signals

    worker_signals()


def _forked_window(job: tuple[int, int]):
    key, a = job
    sim, old, rec, changed = _FORKED[key]
    try:
        return sim._window(old, rec, changed, a)
    except PercscoreError as err:
        return err


def _unwrap(result):
    if isinstance(result, Exception):
        raise result
    return result


class _ClosingPairs:
    """Whether a mallet may touch a drum during the next task tick (the loop then steps fine).

    MuJoCo reports every mallet/drum geom pair closer than NEAR_MARGIN_M (their contact
    gap: detected, not enforced).  A pair is "closing soon" when its distance is below
    FINE_FLOOR_M, or below FINE_LOOKAHEAD x how much it shrank over the last tick (a pair
    that was not reported then was at least NEAR_MARGIN_M away).  Called once per tick
    with the contacts MuJoCo holds at the tick's start (after a coarse tick: detected on
    its end state; after a fine one: by its last step, 0.1 ms earlier); remembers each
    reported pair's distance.  One to four pairs are reported at a time, so this is plain
    Python on lists: a tick with none costs one attribute read.
    """

    def __init__(self, drum_geoms: np.ndarray) -> None:
        self.drum = set(np.flatnonzero(drum_geoms).tolist())
        self.last: dict[tuple[int, int], float] = {}

    def __call__(self, d: mujoco.MjData) -> bool:
        n = d.ncon
        if not n:
            if self.last:
                self.last = {}
            return False
        con = d.contact
        last, drum, now = self.last, self.drum, {}
        far, floor, ahead = C.NEAR_MARGIN_M, C.FINE_FLOOR_M, C.FINE_LOOKAHEAD
        near = False
        for (g1, g2), dist in zip(con.geom[:n].tolist(), con.dist[:n].tolist()):
            if g1 in drum or g2 in drum:
                shrink = last.get((g1, g2), far) - dist
                if dist < floor or (shrink > 0.0 and dist < ahead * shrink):
                    near = True
                now[g1, g2] = dist
        self.last = now
        return near


# Splicing a correction pass back into the pass it corrects (``_Sim.rerun``).  Commands
# that differ by less than COMMAND_TOL (rad, or the ctrl units) are the same command: the
# kinematic layer's warm-started recursion forgets a change at ~0.92 per tick, so after a
# changed stroke its q_t approaches the old ones geometrically and this bounds how long
# the re-simulation must run after the targets agree again.  The state must then be back
# on the old pass's within SPLICE_QPOS_TOL (rad, m) and SPLICE_QVEL_TOL (rad/s), with no
# contact open, before the old pass is taken over.  Why that is safe: the rest of the
# old pass is then what this pass would simulate from a state that differs by at most
# 1e-9 rad (a micrometre at the tip, ~1e-6 of a stroke's tip travel and a fraction of a
# microsecond at 2 m/s), far below anything recorded (frames are float32, ~0.1 mm;
# onsets are resolved to the 0.1 ms step); and it is deterministic: the same inputs
# give the same splice points and the same bytes.
COMMAND_TOL = 1e-9
SPLICE_QPOS_TOL = 1e-9
SPLICE_QVEL_TOL = 1e-7
# Ticks compared at a time (a whole-piece |a - b| of J# was two (K, 17, 6) temporaries;
# a chunk of J# and its differences is ~3 MB).
COMMAND_CHUNK = 1024


def _changed_ticks(new: dict, old: dict, K: int) -> np.ndarray:
    """(K,) bool: the ticks where any command of ``new`` differs from ``old``'s by more
    than COMMAND_TOL, compared a chunk of ticks at a time; a command may be an array or
    a control._PerTick (formed per chunk, the same numbers as forming it whole)."""
    def part(a, sl):
        return a.chunk(sl) if hasattr(a, "chunk") else a[sl]

    changed = np.zeros(K, dtype=bool)
    for key, a in new.items():
        b = old[key]
        for c in range(0, K, COMMAND_CHUNK):
            sl = slice(c, min(K, c + COMMAND_CHUNK))
            diff = np.abs(part(a, sl) - part(b, sl))
            changed[sl] |= diff.reshape(sl.stop - sl.start, -1).max(axis=1) > COMMAND_TOL
    return changed


def _run_once(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
              progress: ProgressFn | None = None,
              settings: SimSettings | None = None) -> tuple[Performance, SimStats]:
    """Play ``trajectory`` with the MuJoCo percussionist of ``timeline``'s setup, once.

    control : "hybrid" (kinematic layer + inverse-dynamics feed-forward + PD with
        Cartesian feedback, the default) or "id" (joint PD tracking of the same kinematic
        layer, the thesis baseline).
    Returns a :class:`~percscore.types.Performance` with frames at the trajectory's rate.
    Raises PercscoreError if the simulation becomes unstable (NaN, runaway joint speed,
    a mallet sinking into a drum), naming the time, bar and beat.
    """
    sim = _Sim(timeline, trajectory, control, settings or SimSettings())
    rec = sim.run(progress)
    out = sim.performance(rec)
    if progress is not None:
        progress(1.0)
    return out
