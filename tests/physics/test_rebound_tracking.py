"""Fast rebounds: where the strokes lead their rebound (eighths at quarter = 112, each
hand every 0.54 s), the hybrid controller tracks the tip closer than the ID-only
baseline in every mode (the physics target: hybrid tip RMS below the baseline's)."""

from __future__ import annotations

import numpy as np
import pytest

from percscore import dsl, pipeline
from percscore.evaluation import metrics
from percscore.physics import simulate
from percscore.physics.strokes import stroke_model

SCORE = """title "fast rebounds"
tempo 112
meter 4/4
drum A 29in F2
drum B 26in Bb2
mode staccato
mf R8 L R L R L R L |
mode accent
R8 L R L R L R L |
mode staccato
ff R8 L R L
mode accent
mp R L R L |
"""


@pytest.fixture(scope="module")
def played():
    tl = dsl.compile_text(SCORE, "rebounds.pscore")
    plan, traj = pipeline.plan(tl)
    return tl, plan, traj, {c: simulate(tl, traj, control=c) for c in ("hybrid", "id")}


def _rms(perf, plan) -> dict[str, float]:
    rows: dict[str, list[float]] = {}
    for _, mode, v in metrics.stroke_rms_mm(perf, plan):
        rows.setdefault(mode, []).append(v)
    return {m: float(np.mean(v)) for m, v in rows.items()}


def test_these_strokes_lead_their_rebound(played):
    tl, _, traj, _ = played
    assert {s.rebound for s in stroke_model(tl, traj).strokes} == {"lead"}


def test_every_stroke_is_struck_and_the_hybrid_tracks_closer_than_the_baseline(played):
    tl, plan, _, perf = played
    for p in perf.values():
        assert p.missing == ()
        assert sum(i.stroke is None and not i.muffle for i in p.impacts) == 0
    hybrid, baseline = _rms(perf["hybrid"], plan), _rms(perf["id"], plan)
    assert set(hybrid) == {"staccato", "accent"}
    for mode in hybrid:
        assert hybrid[mode] < baseline[mode], (mode, hybrid[mode], baseline[mode])
