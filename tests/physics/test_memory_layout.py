"""The memory-saving layouts of the physics stage give the same bytes as the whole-piece
evaluations they replace: J# kept as its arm blocks, the feed-forward and the
Hermite interpolation evaluated a chunk of ticks at a time (the q̈_t low-pass and the
finite difference carried across chunks), the command comparison done in chunks."""

from __future__ import annotations

import numpy as np
import pytest

from percscore.physics import control, simulation
from percscore.physics.ik import full_pinv
from percscore.physics.simulation import SimSettings, run_simulation

FIELDS = ("geom_pos", "geom_mat", "rest_pos", "rest_mat", "tip", "wrist", "elbow")


def test_arm_blocks_rebuild_the_full_pseudo_inverse(french):
    """With the trunk held, J# is zero outside the two 7x3 arm blocks: rebuilding it from
    them is exact, and the track's blocks are its solve's."""
    from percscore.physics.model import build_scene
    from percscore.physics.ik import KinematicLayer

    tl, _, traj, _ = french
    layer = KinematicLayer(build_scene(tl))
    q0 = np.tile(layer.seed(), (3, 1))
    x = np.stack([traj.tip[:, k] for k in (0, 40, 80)]) if len(traj.hands) == 2 else None
    if x is None:
        pytest.skip("needs both hands")
    r = layer.solve_batch(q0, x, trunk=q0[:, :3])
    assert r.pinv_arms.shape == (3, 2, 7, 3)
    assert np.array_equal(full_pinv(r.pinv_arms), r.pinv)
    assert np.count_nonzero(r.pinv[:, :3]) == 0 and np.count_nonzero(r.pinv[:, 3:10, 3:]) == 0
    assert np.count_nonzero(r.pinv_arms) > 0.9 * r.pinv_arms.size


@pytest.mark.parametrize("control_name", ["hybrid", "id"])
def test_small_chunks_give_the_same_performance(control_name, french, french_id, monkeypatch):
    """short.pscore fits one chunk (the whole-piece evaluation); with chunks of 97 and 101
    ticks every chunk boundary is crossed: the passes, frames and impacts must not change
    by a bit.  The first pass is commanded 5 ms early (``time_advance_s``), so its strokes
    land early and a correction pass (the spliced path) runs."""
    tl, _, traj, _ = french if control_name == "hybrid" else french_id
    assert len(traj.t) + 100 < control.PINV_CHUNK   # the whole piece is one chunk
    settings = SimSettings(time_advance_s=0.005)
    perf, first = run_simulation(tl, traj, control=control_name, settings=settings)
    assert first.passes >= 2   # a correction pass ran (the spliced path)
    monkeypatch.setattr(control, "PINV_CHUNK", 97)
    monkeypatch.setattr(simulation, "COMMAND_CHUNK", 101)
    again, stats = run_simulation(tl, traj, control=control_name, settings=settings)
    assert stats.passes == first.passes
    for f in FIELDS:
        assert np.array_equal(getattr(again, f), getattr(perf, f)), f
    assert [i.to_json_dict() for i in again.impacts] == [i.to_json_dict() for i in perf.impacts]
    assert again.missing == perf.missing
