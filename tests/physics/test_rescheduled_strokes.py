"""A correction reschedules its whole stroke: the rebound's lead moves with it, and a rescue lands on time.

A correction (the first pass's predicted lag, or a correction pass's measured error)
reschedules its stroke's command (``SimSettings.corrections``); two things follow
(docs/decisions/0208-corrections-reschedule-the-whole-stroke.md):

* the rebound's lead moves with its stroke: left on the plan's clock it began before a
  later-commanded stroke's dip reached its bottom, and the felt stopped short of the head;
* a stroke the first pass missed gets a deeper dip and the lag that dip gives it
  (``lag.rescue_lag``), so it is not rescued a few ms early.
"""

from __future__ import annotations

import numpy as np
import pytest

from percscore import dsl, pipeline
from percscore.physics import lag
from percscore.physics.control_constants import CORRECT_IF_ABOVE_S, MISSED_EXTRA_DIP_M
from percscore.physics.simulation import SimSettings, run_simulation
from percscore.physics.strokes import stroke_model

# soft staccato eighths on the 32-inch drum: the first pass leaves some of them short
SOFT = """grip french
tempo 96
meter 4/4
drum lo 32in D2
drum hi 29in G2
pp
mode staccato
drum lo
L8 R L R L R L R | L R L R L R L R |
p L R L R L R L R | pp L4 R L R |
"""


def _errors_ms(perf) -> dict[int, float]:
    return {i.stroke: (i.time_s - i.score_time_s) * 1e3 for i in perf.impacts if i.stroke is not None}


def _first_passes(text: str, name: str):
    """(timeline, plan, first pass as planned, first pass with lag.first_pass's corrections, those)."""
    tl = dsl.compile_text(text, name)
    _, traj = pipeline.plan(tl)
    plain, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False))
    corr, dips = lag.first_pass(tl, traj, "hybrid")
    pred, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False, corrections=tuple(sorted(corr.items())),
                                                            extra_dip=tuple(sorted(dips.items()))))
    return tl, traj, plain, pred, corr


@pytest.fixture(scope="module")
def soft():
    return _first_passes(SOFT, "soft.pscore")


def test_corrections_do_not_cost_strokes(soft):
    """The first pass's corrections (tick alignment and lag, up to a few ms a stroke) leave
    as many soft strokes struck as the plan as is, give or take one: with the rebound's lead
    left on the plan's clock 15 of the 28 were missed (4 as planned).  As planned, the left
    hand's pp strokes are the ones that miss: their felt comes within 0.5 mm of the head
    (5 of the 28 with the reversal handed to the wrist near the impacts only, 11 with the
    arm low-passed at every tick; docs/decisions/0224-the-arm-carries-every-tick.md)."""
    tl, _, plain, pred, _ = soft
    assert len(plain.missing) < len(tl.strokes) // 2
    hand = {s.index: s.hand for s in tl.strokes}
    assert {hand[k] for k in plain.missing} <= {"L"}
    assert len(pred.missing) <= len(plain.missing) + 1


def test_a_rescued_soft_stroke_lands_on_time(soft):
    """The strokes the first pass missed, given the rescue's deeper dip: with the lag that
    dip gives them (``lag.rescue_lag``) they land within the correction's tolerance; without
    it 3.8-4.6 ms early."""
    tl, traj, _, _, _ = soft
    # the first pass's timing corrections without its late-acceleration dips (those land
    # every stroke of this score: test_late_dips_land_the_soft_strokes_in_the_first_pass)
    corr = lag.schedule_offsets(tl, traj)
    for k, v in lag.predicted_lag(tl, traj).items():
        corr[k] = corr.get(k, 0.0) + v
    pred, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False, corrections=tuple(sorted(corr.items()))))
    missed = sorted(pred.missing)
    assert missed
    phases = {st.stroke: st for st in stroke_model(tl, traj).strokes}
    dips = tuple((k, MISSED_EXTRA_DIP_M) for k in missed)

    def rescued(with_lag: bool) -> np.ndarray:
        c = dict(corr)
        if with_lag:
            for k in missed:
                c[k] = c.get(k, 0.0) + lag.rescue_lag(phases[k], MISSED_EXTRA_DIP_M, tl.grip)
        perf, _ = run_simulation(tl, traj, settings=SimSettings(correct_timing=False, corrections=tuple(sorted(c.items())),
                                                                extra_dip=dips))
        e = _errors_ms(perf)
        assert all(k in e for k in missed)
        return np.array([e[k] for k in missed])

    assert np.abs(rescued(True)).max() <= CORRECT_IF_ABOVE_S * 1e3
    assert (rescued(False) < -CORRECT_IF_ABOVE_S * 1e3).all()


def test_late_dips_land_the_soft_strokes_in_the_first_pass(soft):
    """The left hand's pp staccato strokes speed up in their last 12 ms (lag.late_dip_m):
    as planned their felt stops short of the head; with the first pass's dips for that and
    the lag the dips give them, every one of the 28 strokes is struck, within the timing
    target's p99."""
    tl, _, plain, pred, _ = soft
    assert plain.missing
    assert not pred.missing and not pred.strays()
    e = np.abs(list(_errors_ms(pred).values()))
    assert len(e) == len(tl.strokes) and e.max() <= 3.0
