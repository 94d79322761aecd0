"""The thesis's measurements (§5.2.3, FIG 5.4/5.5, TAB 5.1, FIG 6.7) on our simulations."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from percscore import instrument
from percscore.types import GesturePlan, Performance, Timeline, TipTrajectory


@dataclass(frozen=True)
class ScoreRun:
    """One score simulated with both controllers."""

    name: str
    timeline: Timeline
    plan: GesturePlan
    trajectory: TipTrajectory
    perf: dict[str, Performance]   # control -> performance


def stroke_tip_errors(perf: Performance, plan: GesturePlan):
    """Per stroke with frames in its gesture unit: (stroke, mode, time of each frame from
    the stroke's impact (s), the tip's distance from its target there (m)), in the
    plan's unit order."""
    modes = {s.index: s.mode for s in perf.timeline.strokes}
    for u in plan.units:
        if u.hand not in perf.hands:
            continue
        h = perf.hands.index(u.hand)
        sel = (perf.t >= u.t_start) & (perf.t <= u.t_end)
        if not sel.any():
            continue
        e = np.linalg.norm(perf.tip[h, sel] - perf.tip_target[h, sel], axis=1)
        yield u.stroke, modes[u.stroke], perf.t[sel] - u.t_impact, e


def stroke_rms_mm(perf: Performance, plan: GesturePlan) -> list[tuple[int, str, float]]:
    """(stroke, mode, RMS tip error in mm over its gesture unit) per stroke (FIG 5.5)."""
    return [(k, mode, float(np.sqrt(np.mean(e**2)) * 1000.0))
            for k, mode, _, e in stroke_tip_errors(perf, plan)]


def correct_impacts(perf: Performance) -> dict[int, object]:
    """stroke index -> its impact, for impacts on the scored drum's membrane."""
    drums = {s.index: s.drum for s in perf.timeline.strokes}
    return {i.stroke: i for i in perf.impacts
            if i.stroke is not None and i.surface == "membrane" and i.drum == drums[i.stroke]}


def counts(perf: Performance) -> tuple[int, int, int]:
    """(correct impacts, all impacts, scored strokes) for precision and recall.  A damping
    hand's contacts (``Impact.muffle``: resting on the head to stop its ring) are not
    strikes: the impacts matching leaves them out of the strokes and the strays alike."""
    return (len(correct_impacts(perf)), sum(not i.muffle for i in perf.impacts),
            len(perf.timeline.strokes))


def timing_errors_ms(perf: Performance) -> np.ndarray:
    """Simulated onset minus scored time (ms) of every correct impact."""
    return np.array([(i.time_s - i.score_time_s) * 1000.0 for i in correct_impacts(perf).values()])


def location_records(perf: Performance) -> list[dict]:
    """Per correct impact: location class, r/R, theta, in-zone flag, error (mm) to the
    scored strike point of that stroke (FIG 6.7)."""
    place = {p.drum.id: p for p in instrument.place_drums(perf.timeline.drums, perf.timeline.setup)}
    strokes = {s.index: s for s in perf.timeline.strokes}
    out = []
    for k, im in sorted(correct_impacts(perf).items()):
        s = strokes[k]
        p = place[im.drum]
        target = instrument.strike_point(p, s.location, s.hand)
        pos = np.array([p.center[0] + im.r_over_R * p.radius_m * math.cos(im.theta_rad),
                        p.center[1] + im.r_over_R * p.radius_m * math.sin(im.theta_rad)])
        lo, hi = instrument.LOCATION_ZONES[s.location]
        out.append({"stroke": k, "location": s.location, "r_over_R": im.r_over_R, "theta_rad": im.theta_rad,
                    "in_zone": bool(lo <= im.r_over_R <= hi),
                    "error_mm": float(np.linalg.norm(pos - target[:2]) * 1000.0)})
    return out


def _hands_with_strokes(perf: Performance):
    """(hand row, that hand's correct impacts in time order, their scored strokes) for each
    hand with at least two such impacts (a stroke's features need the one before it)."""
    strokes = {s.index: s for s in perf.timeline.strokes}
    good = correct_impacts(perf)
    for h, hand in enumerate(perf.hands):
        ims = sorted((i for i in good.values() if i.hand == hand), key=lambda i: i.time_s)
        if len(ims) >= 2:
            yield h, ims, [strokes[i.stroke] for i in ims]


def _recognised(X, ss, clf) -> list[tuple[int, str, str]]:
    """(stroke, scored mode, recognised mode) for the rows of X (one per stroke after the
    first of ``ss``) that are defined and whose mode the classifier knows."""
    return [(s.index, s.mode, str(clf.predict(row)[0])) for row, s in zip(X, ss[1:])
            if np.isfinite(row).all() and s.mode in clf.classes]


def simulated_modes(perf: Performance, classifiers: dict) -> list[tuple[int, str, str]]:
    """(stroke, scored mode, recognised mode) for strokes whose features are defined.

    The features are the thesis's (§4.3.2) on the *simulated* tip height around the
    simulated impact onsets of each hand; the classifier is trained on the library
    (TAB 5.1's protocol).
    """
    from percscore.gestures import analysis

    clf = classifiers.get(perf.timeline.grip)
    if clf is None:
        return []
    out = []
    for h, ims, ss in _hands_with_strokes(perf):
        X = analysis.stroke_features(perf.tip[h, :, 2], [i.time_s for i in ims], rate_hz=perf.frame_rate_hz,
                                     t0=float(perf.t[0]), refine=True)
        out.extend(_recognised(X, ss, clf))
    return out


def simulated_tempo_rows(perf: Performance, unit_duration_s: float) -> list[tuple[object, np.ndarray]]:
    """(scored Stroke, (23,) ``analysis.tempo_features`` row) per correct impact after each
    hand's first: the *simulated* tip height around the simulated onsets (snapped to the
    contact onset, ``refine=True``), with the scored times and dynamics of the same strokes
    as the context the planner's scaling depends on.  Rows may hold NaN (window cut by the
    series' ends).  The query rows of ``simulated_modes_tempo`` and the training rows of
    ``tools/sim_training.py`` both come from here."""
    from percscore.gestures import analysis

    out = []
    for h, ims, ss in _hands_with_strokes(perf):
        X = analysis.tempo_features(perf.tip[h, :, 2], [i.time_s for i in ims], [s.time_s for s in ss],
                                    [s.intensity for s in ss], unit_duration_s=unit_duration_s,
                                    rate_hz=perf.frame_rate_hz, t0=float(perf.t[0]), refine=True)
        out.extend(zip(ss[1:], X))
    return out


def simulated_modes_tempo(perf: Performance, classifiers: dict) -> list[tuple[int, str, str]]:
    """As ``simulated_modes`` with a tempo-aware recogniser (an ``analysis.TempoModeClassifier``
    per grip: trained on planned strokes, or on simulated ones, ``recognition``) on the rows
    of ``simulated_tempo_rows``."""
    clf = classifiers.get(perf.timeline.grip)
    if clf is None:
        return []
    rows = simulated_tempo_rows(perf, clf.unit_duration_s)
    return [(s.index, s.mode, str(clf.predict(row)[0])) for s, row in rows
            if np.isfinite(row).all() and s.mode in clf.classes]
