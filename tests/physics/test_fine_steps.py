"""The fine 0.1 ms step is taken only where a mallet may touch a drum (simulation._ClosingPairs),
and stepping coarse elsewhere changes nothing that is measured: the same score simulated
with the fine step over the whole detection gap (the earlier rule) lands the same impacts."""

from __future__ import annotations

import numpy as np
import pytest

from percscore import pipeline
from percscore.physics import SimSettings, model_constants as C, simulation

SCORE = "examples/validation-accent.pscore"
ONE_PASS = SimSettings(correct_timing=False)


@pytest.fixture(scope="module")
def accent():
    tl = pipeline.compile_file(SCORE)
    _, traj = pipeline.plan(tl)
    return tl, traj


def _run(tl, traj):
    return simulation.run_simulation(tl, traj, settings=ONE_PASS)


def test_fine_steps_only_around_contacts(accent):
    tl, traj = accent
    perf, st = _run(tl, traj)
    assert len(perf.impacts) == len(tl.strokes) and perf.missing == ()
    # predicted, never caught late: no coarse tick had to be redone
    assert st.rewound_ticks == 0
    # a 5-6 ms contact, the 2 ms that close its episode and the approach: a few ticks
    # per stroke (the gap rule stepped fine for ~12 per stroke here)
    assert st.fine_ticks <= 5 * len(perf.impacts)
    for im in perf.impacts:
        # the whole force series is at the fine rate, from a zero-force start to release
        assert im.force_rate_hz == pytest.approx(1.0 / C.FINE_TIMESTEP_S)
        assert len(im.force_n) == round(im.contact_ms * 1e-3 * im.force_rate_hz)
        assert 3.0 <= im.contact_ms <= 6.5


def test_coarse_approach_lands_the_same_impacts(accent, monkeypatch):
    tl, traj = accent
    perf, st = _run(tl, traj)
    # the earlier rule: fine whenever any pair is within the detection gap
    monkeypatch.setattr(C, "FINE_FLOOR_M", C.NEAR_MARGIN_M)
    ref, st_ref = _run(tl, traj)
    assert st_ref.fine_ticks >= 2 * st.fine_ticks
    assert [im.stroke for im in perf.impacts] == [im.stroke for im in ref.impacts]
    dt = np.array([a.time_s - b.time_s for a, b in zip(perf.impacts, ref.impacts)])
    assert np.abs(dt).max() < 0.5e-3
    f = np.array([a.peak_force_n / b.peak_force_n for a, b in zip(perf.impacts, ref.impacts)])
    assert np.abs(f - 1.0).max() < 0.05
