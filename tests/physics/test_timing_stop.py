"""The timing correction stops at the first pass that meets the timing targets."""

from pathlib import Path

import numpy as np

from percscore import dsl, pipeline
from percscore.evaluation.heldout import TARGETS
from percscore.physics import control_constants as K
from percscore.physics.simulation import run_simulation

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _errors_ms(perf) -> np.ndarray:
    return np.abs([(im.time_s - im.score_time_s) * 1e3 for im in perf.impacts if im.stroke is not None])


def test_a_pass_that_meets_the_timing_targets_is_the_last():
    """flams-drags (31 strokes, grace strokes 35 ms before their main stroke): its first
    correction pass lands every stroke with the |errors|' median and p99 within the
    targets, one stroke still more than CORRECT_IF_ABOVE_S off; that pass is returned
    and no third one is run (the per-stroke rule alone would have run it)."""
    text = (EXAMPLES / "flams-drags.pscore").read_text()
    timeline = dsl.compile_text(text, "flams-drags.pscore")
    _, trajectory = pipeline.plan(timeline)
    perf, stats = run_simulation(timeline, trajectory)
    e = _errors_ms(perf)
    assert not perf.missing and len(e) == len(timeline.strokes)
    assert np.median(e) <= TARGETS["timing_median_ms"][2] and np.percentile(e, 99) <= TARGETS["timing_p99_ms"][2]
    assert e.max() > 1e3 * K.CORRECT_IF_ABOVE_S
    assert stats.passes == 2 < K.MAX_PASSES
