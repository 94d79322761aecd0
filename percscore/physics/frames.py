"""Recording what the video and the evaluation need, one frame per task tick.

:class:`FrameRecorder` is the only place the simulation loop writes its per-frame
output, so how frames are stored (which geoms, which precision) is decided here and in
:class:`percscore.types.Performance`, not in the loop.
"""

from __future__ import annotations

import mujoco
import numpy as np

from percscore.physics import model_constants as C
from percscore.physics.model import Scene


class FrameRecorder:
    """Per-frame poses of every geom, and the tip / wrist / elbow of both hands.

    ``record(k, d)`` stores frame ``k`` (0..T-1) from the MuJoCo state ``d``;
    ``arrays()`` returns the Performance fields it filled: geom_pos (T, G, 3) float32 m,
    geom_mat (T, G, 3, 3) float32, tip/wrist/elbow (2, T, 3) float64 m in (R, L) order.
    """

    def __init__(self, scene: Scene, T: int) -> None:
        m = scene.model
        self.G = G = m.ngeom
        self.geom_pos = np.zeros((T, G, 3), dtype=np.float32)
        self.geom_mat = np.zeros((T, G, 3, 3), dtype=np.float32)
        self.tip = np.zeros((2, T, 3))
        self.wrist = np.zeros((2, T, 3))
        self.elbow = np.zeros((2, T, 3))
        self._heads = [scene.hands[h].head_geom for h in ("R", "L")]
        self._wrists = [scene.hands[h].wrist_body for h in ("R", "L")]
        self._elbows = [scene.hands[h].elbow_body for h in ("R", "L")]

    def record(self, k: int, d: mujoco.MjData) -> None:
        self.geom_pos[k] = d.geom_xpos
        self.geom_mat[k] = d.geom_xmat.reshape(self.G, 3, 3)
        # the recorded tip is the felt's lowest point, the IK targets' convention
        self.tip[:, k] = d.geom_xpos[self._heads]
        self.tip[:, k, 2] -= C.MALLET_HEAD_RADIUS_M
        self.wrist[:, k] = d.xpos[self._wrists]
        self.elbow[:, k] = d.xpos[self._elbows]

    def arrays(self, hand_rows: list[int]) -> dict[str, np.ndarray]:
        """The Performance fields, hands in ``hand_rows`` order (0 = R, 1 = L)."""
        return dict(geom_pos=self.geom_pos, geom_mat=self.geom_mat, tip=self.tip[hand_rows],
                    wrist=self.wrist[hand_rows], elbow=self.elbow[hand_rows])
