"""The simulation loop: targets at the task rate, IK + PD control, adaptive stepping.

Per task tick (250 Hz, thesis ALG 5.2's outer loop):

1. read the mallet-tip targets X_t for both hands (advanced in time and dipped below the
   head around each scheduled impact — see :mod:`percscore.physics.control`);
2. the controller turns them into joint targets q_t, q̇_t and a feed-forward torque, which
   become the ``ctrl`` of MuJoCo's per-joint servo actuators: MuJoCo applies
   τ = k_s (q_t − q) + k_d (q̇_t − q̇) + τ_ff at every simulation step in C, so no
   Python runs per step away from the drums;
3. advance one tick: 8 coarse steps in one ``mj_step(m, d, 8)`` call while both mallets
   are far from every drum, or 40 fine steps (0.1 ms) one by one while a mallet is within
   ``NEAR_MARGIN_M`` of a drum, recording each contact's normal force at 10 kHz.  If a
   contact ever appears at the end of a coarse tick (it should not: the margin covers a
   tick of the fastest stroke) the tick is rewound and redone fine.

Why two timesteps: a 3-6 ms contact needs tens of force samples for the sound stage's
excitation (0.1 ms steps give ~50), but 0.1 ms everywhere would cost 5x the time for the
~80 % of a performance when no mallet is near a drum.  The membrane contact (solref time
constant 11 ms, damping ratio 0.15, impedance ramping over 6 mm) is soft enough to be
stable at both steps, so the head behaves the same whichever step is in force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from percscore.errors import Diagnostic, PercscoreError
from percscore.physics import model_constants as C
from percscore.physics.frames import FrameRecorder
from percscore.physics.control import Controller, make_controller, prepare_targets
from percscore.physics.impacts import ContactRecorder, episodes_to_impacts, match_impacts
from percscore.physics.model import Scene, build_scene
from percscore.progress import ProgressFn
from percscore.types import Performance, Timeline, TipTrajectory

CONTROLS = ("hybrid", "id")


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


def _instability(timeline: Timeline, t: float, reason: str) -> PercscoreError:
    """An error naming the time, bar and beat of the nearest scored stroke."""
    strokes = timeline.strokes
    if strokes:
        s = min(strokes, key=lambda s: abs(s.time_s - t))
        where = f"bar {s.bar}, beat {s.beat:g}"
        diag = Diagnostic(file=s.file or timeline.source, line=s.line, col=s.col,
                          message=f"the simulated percussionist became unstable at {t:.3f} s ({where}): {reason}",
                          hint="slow the tempo or soften the dynamics around this stroke; "
                               "report it if the passage is playable")
    else:
        diag = Diagnostic(file=timeline.source, line=0, col=0,
                          message=f"the simulated percussionist became unstable at {t:.3f} s: {reason}")
    return PercscoreError(diag)


# A hand whose first impact comes this early gets a pre-roll: the mallet is lifted
# PREROLL_LIFT_M above its first target and brought down over PREROLL_S before t = 0, so
# a stroke on the downbeat is a real stroke, not a mallet already lying on the head.
PREROLL_IF_IMPACT_BEFORE_S = 0.15
PREROLL_S = 0.25
PREROLL_LIFT_M = 0.25


def _with_preroll(traj: TipTrajectory) -> tuple[TipTrajectory, int]:
    """The trajectory with a pre-roll prepended (and its length in ticks), or as is."""
    if not len(traj.impact_t) or float(traj.impact_t.min()) >= PREROLL_IF_IMPACT_BEFORE_S:
        return traj, 0
    rate = float(traj.rate_hz)
    n = int(round(PREROLL_S * rate))
    P = n / rate
    tau = (np.arange(n) - n) / rate           # -P .. -1/rate
    s = -tau / P                              # 1 .. 1/n
    H = len(traj.hands)
    pre_tip = np.repeat(traj.tip[:, :1], n, axis=1).copy()
    pre_vel = np.zeros((H, n, 3))
    for h in range(H):
        first = traj.impact_t[traj.impact_hand == h]
        if len(first) and first.min() < PREROLL_IF_IMPACT_BEFORE_S:
            # z = z0 + A (2s - s^2): at rest at -P, arriving downwards at 2A/P at t = 0
            pre_tip[h, :, 2] += PREROLL_LIFT_M * (2 * s - s**2)
            pre_vel[h, :, 2] = -PREROLL_LIFT_M * (2 - 2 * s) / P
    T = len(traj.t)
    return TipTrajectory(
        t=np.arange(T + n) / rate, hands=traj.hands,
        tip=np.concatenate([pre_tip, traj.tip], axis=1), vel=np.concatenate([pre_vel, traj.vel], axis=1),
        impact_t=traj.impact_t + P, impact_hand=traj.impact_hand, impact_stroke=traj.impact_stroke,
        impact_point=traj.impact_point, rate_hz=rate,
    ), n


@dataclass(frozen=True)
class SimStats:
    """Where the time went: task ticks run coarse / fine / rewound, and the pre-roll (of
    the pass returned), and how many passes the timing correction ran."""

    ticks: int
    fine_ticks: int
    rewound_ticks: int
    preroll_ticks: int
    passes: int = 1


def simulate(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
             progress: ProgressFn | None = None, settings: SimSettings | None = None) -> Performance:
    """Play ``trajectory`` with the MuJoCo percussionist (see :func:`run_simulation`)."""
    return run_simulation(timeline, trajectory, control=control, progress=progress, settings=settings)[0]


# Timing correction: a second pass is run when a first one left a stroke more than
# CORRECT_IF_ABOVE_S off its scored time, or missing.  Each stroke's command is then
# shifted by CORRECTION_GAIN times its measured error, and a missed stroke gets
# MISSED_EXTRA_DIP_M more dip (an iterative-learning step, as a player adjusts in
# rehearsal).  The servo lag differs per stroke (its speed, the posture, the other arm):
# one constant advance leaves a 3-6 ms tail on fast rolls and soft strokes.
CORRECT_IF_ABOVE_S = 0.0015
CORRECTION_GAIN = 1.0
MISSED_EXTRA_DIP_M = 0.006
MAX_PASSES = 3   # the best pass (fewest missed strokes, then smallest worst error) is kept
# A center stroke must land on the axis (5 cm off it the (1,1) mode is only 14 dB down,
# instrument.py): one farther than CENTER_TOLERANCE_M from its strike point also asks
# for another pass, and every correction pass also moves each center stroke's target by
# its landing error (the felt slides a few mm on the head as the arm recoils).  Only
# center strokes: elsewhere a few mm do not matter, and moving the other strokes' targets
# upset the timing correction of the German example's grazing strokes.
CENTER_TOLERANCE_M = 0.002


def run_simulation(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
                   progress: ProgressFn | None = None,
                   settings: SimSettings | None = None) -> tuple[Performance, SimStats]:
    """Play ``trajectory`` (see :func:`_run_once`), with the timing correction: while a
    pass lands a stroke more than CORRECT_IF_ABOVE_S off (or misses one), another pass
    with the accumulated per-stroke corrections is run, up to MAX_PASSES; the best pass
    is returned."""
    from dataclasses import replace

    settings = settings or SimSettings()
    if not settings.correct_timing:
        return _run_once(timeline, trajectory, control=control, progress=progress, settings=settings)
    best = None
    passes = 0
    centers = {s.index for s in timeline.strokes if s.location == "center"}
    for p in range(MAX_PASSES):
        passes += 1
        part = None if progress is None else (lambda f, p=p: progress((p + f) / MAX_PASSES))
        perf, stats = _run_once(timeline, trajectory, control=control, progress=part, settings=settings)
        errs = {im.stroke: im.time_s - im.score_time_s for im in perf.impacts if im.stroke is not None}
        worst = max((abs(e) for e in errs.values()), default=0.0)
        offs = _landing_errors(perf, trajectory)
        off_center = max((math.hypot(*offs[s.index]) for s in timeline.strokes
                          if s.location == "center" and s.index in offs), default=0.0)
        score = (len(perf.missing), max(worst, 0.75 * off_center))
        if best is None or score < best[0]:
            best = (score, perf, stats)
        if not perf.missing and worst <= CORRECT_IF_ABOVE_S and off_center <= CENTER_TOLERANCE_M:
            break
        sh = {k: (dx, dy) for k, dx, dy in settings.shifts}
        for k, (dx, dy) in offs.items():
            if k not in centers:
                continue
            ox, oy = sh.get(k, (0.0, 0.0))
            sh[k] = (ox + dx, oy + dy)
        corr = dict(settings.corrections)
        for k, e in errs.items():
            corr[k] = corr.get(k, 0.0) + CORRECTION_GAIN * e
        dips = dict(settings.extra_dip)
        for k in perf.missing:
            dips[k] = dips.get(k, 0.0) + MISSED_EXTRA_DIP_M
        settings = replace(settings, corrections=tuple(sorted(corr.items())), extra_dip=tuple(sorted(dips.items())),
                           shifts=tuple(sorted((k, dx, dy) for k, (dx, dy) in sh.items())))
    if progress is not None:
        progress(1.0)
    return best[1], replace(best[2], passes=passes)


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


def _run_once(timeline: Timeline, trajectory: TipTrajectory, *, control: str = "hybrid",
              progress: ProgressFn | None = None,
              settings: SimSettings | None = None) -> tuple[Performance, SimStats]:
    """Play ``trajectory`` with the MuJoCo percussionist of ``timeline``'s setup.

    control : "hybrid" (online IK + inverse-dynamics feed-forward + PD, the default) or
        "id" (joint PD tracking of an offline IK of the whole target, the thesis baseline).
    Returns a :class:`~percscore.types.Performance` with frames at the trajectory's rate.
    Raises PercscoreError if the simulation becomes unstable (NaN, runaway joint speed,
    a mallet sinking into a drum), naming the time, bar and beat.
    """
    if control not in CONTROLS:
        raise ValueError(f"control must be one of {CONTROLS}, not {control!r}")
    settings = settings or SimSettings()
    scene = build_scene(timeline)
    m = scene.model
    d = mujoco.MjData(m)
    rate = float(trajectory.rate_hz)
    T = len(trajectory.t)
    if not (np.isfinite(trajectory.tip).all() and np.isfinite(trajectory.vel).all()):
        bad = int(np.argwhere(~np.isfinite(trajectory.tip).all(axis=(0, 2)) | ~np.isfinite(trajectory.vel).all(axis=(0, 2)))[0, 0])
        raise _instability(timeline, float(trajectory.t[bad]), "the mallet-tip target is not a finite number")

    traj_run, n_pre = _with_preroll(trajectory)
    pre_s = n_pre / rate
    targets = prepare_targets(scene, timeline, traj_run, control, settings)
    ctl: Controller = make_controller(control, scene, targets)
    q0 = ctl.initial_posture()
    d.qpos[ctl.layer.qadr] = q0
    mujoco.mj_forward(m, d)

    n_coarse = max(1, int(round(1.0 / (rate * settings.coarse_timestep_s))))
    n_fine = max(1, int(round(1.0 / (rate * settings.fine_timestep_s))))
    dt_c, dt_f = 1.0 / (rate * n_coarse), 1.0 / (rate * n_fine)

    mallet_hand = {g: h for h, hi in scene.hands.items() for g in hi.mallet_geoms}
    recorder = ContactRecorder(m, scene.geom_drum, mallet_hand, {h: hi.head_geom for h, hi in scene.hands.items()})
    drum_geoms = np.zeros(m.ngeom, dtype=bool)
    drum_geoms[list(scene.geom_drum)] = True
    state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.zeros(mujoco.mj_stateSize(m, state_spec))
    badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    arm_dofs = ctl.layer.dadr

    frames = FrameRecorder(scene, T)
    joint_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[k])) for k in range(m.nv)]

    def near() -> bool:
        if d.ncon == 0:
            return False
        g = d.contact.geom[: d.ncon]
        return bool(drum_geoms[g].any())

    def active_contact() -> bool:
        if d.ncon == 0:
            return False
        g = d.contact.geom[: d.ncon]
        on = drum_geoms[g].any(axis=1) & (d.contact.dist[: d.ncon] < 0)
        return bool(on.any())

    n_fine_ticks = n_rewound = 0

    def fine_tick() -> None:
        nonlocal n_fine_ticks
        n_fine_ticks += 1
        m.opt.timestep = dt_f
        for _ in range(n_fine):
            mujoco.mj_step(m, d)
            recorder.step(d, dt_f)

    for kk in range(T + n_pre):
        k = kk - n_pre
        if k >= 0:
            frames.record(k, d)   # frame k: the state at t_k
        if k == T - 1:
            break
        ctl.apply(d, kk)
        ctl.grip(kk)
        if near():
            fine_tick()
        else:
            mujoco.mj_getState(m, d, state, state_spec)
            m.opt.timestep = dt_c
            mujoco.mj_step(m, d, n_coarse)
            if active_contact():
                n_rewound += 1
                mujoco.mj_setState(m, d, state, state_spec)
                fine_tick()
        # guards
        t_now = float(d.time) - pre_s
        if d.warning[badqacc].number > 0 or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            raise _instability(timeline, t_now, "the equations of motion produced NaN accelerations")
        qv = np.abs(d.qvel[arm_dofs])
        j = int(np.argmax(qv))
        if qv[j] > settings.max_joint_speed:
            raise _instability(timeline, t_now, f"runaway joint speed {qv[j]:.0f} rad/s at {joint_names[arm_dofs[j]]}")
        if recorder.max_depth > C.MAX_PENETRATION_M:
            drum, surface = recorder.max_depth_where
            raise _instability(timeline, t_now, f"a mallet sank {recorder.max_depth * 1000:.0f} mm into drum {drum}'s {surface}")
        if progress is not None and kk % 25 == 0:
            progress(kk / (T + n_pre))
    m.opt.timestep = dt_c
    placements = {p.drum.id: p for p in scene.placements}
    episodes = recorder.finish()
    for ep in episodes:
        ep.t0 = max(0.0, ep.t0 - pre_s)
    impacts, missing = match_impacts(episodes_to_impacts(episodes, placements, dt_f), timeline)
    if progress is not None:
        progress(1.0)
    hand_rows = [0 if h == "R" else 1 for h in trajectory.hands]
    stats = SimStats(ticks=T + n_pre - 1, fine_ticks=n_fine_ticks, rewound_ticks=n_rewound, preroll_ticks=n_pre)
    return Performance(
        timeline=timeline, control=control, t=np.asarray(trajectory.t, dtype=np.float64).copy(),
        geoms=scene.geoms, hands=tuple(trajectory.hands),
        tip_target=np.asarray(trajectory.tip, dtype=np.float64).copy(),
        impacts=tuple(impacts), missing=missing, **frames.arrays(hand_rows),
        frame_rate_hz=rate, sim_timestep_s=dt_f,
    ), stats
