"""The pre-roll (percscore.physics.preroll): how a hand whose first stroke comes right away
is brought in before t = 0 — from a lift above where its plan starts, joining the plan
with its position and velocity."""

from __future__ import annotations

import numpy as np
import pytest

from percscore import dsl, pipeline
from percscore.gestures.constants import MAX_TIP_ACCEL_MPS2
from percscore.physics.preroll import PREROLL_LIFT_M, with_preroll

# R strikes on the downbeat, L a sixteenth later (0.125 s at quarter = 120: before the
# pre-roll's 0.15 s), both well inside the pre-roll's reach
SCORE = "tempo 120\nmeter 4/4\ndrum A 29in F2\n{dyn} R16 L R L R4 L R |\n"


def _rolled(dyn: str):
    tl = dsl.compile_text(SCORE.format(dyn=dyn), "preroll.pscore")
    _, plan = pipeline.plan(tl)
    run, n = with_preroll(plan)
    return plan, run, n


@pytest.mark.parametrize("dyn", ["pp", "ff"])
def test_the_pre_roll_joins_each_hand_s_plan_in_position_and_velocity(dyn: str):
    plan, run, n = _rolled(dyn)
    assert n > 0
    dt = 1.0 / plan.rate_hz
    for h, hand in enumerate(plan.hands):
        z, v = run.tip[h, :, 2], run.vel[h, :, 2]
        # the step from the last pre-roll tick into the plan is the one their velocities give
        assert (z[n] - z[n - 1]) / dt == pytest.approx((v[n] + v[n - 1]) / 2, abs=0.02), hand
        # and the velocity carries across the join: no jump a hand could not brake in a tick
        assert abs(v[n] - v[n - 1]) <= MAX_TIP_ACCEL_MPS2 * dt, hand
        # and the pre-roll starts at rest, lifted above where the plan starts
        assert abs(run.vel[h, 0, 2]) <= MAX_TIP_ACCEL_MPS2 * dt
        assert z[0] >= plan.tip[h, 0, 2] - 1e-9


def test_a_hand_whose_first_stroke_comes_after_the_start_is_lifted_the_full_pre_roll():
    plan, run, n = _rolled("mf")
    left = plan.hands.index("L")
    assert run.tip[left, 0, 2] - plan.tip[left, 0, 2] == pytest.approx(PREROLL_LIFT_M, abs=1e-9)
    # its descent never brakes harder than the hand can
    acc = np.diff(run.vel[left, : n + 1, 2]) * plan.rate_hz
    assert np.abs(acc).max() <= MAX_TIP_ACCEL_MPS2
