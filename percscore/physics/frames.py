"""Recording what the video and the evaluation need, one frame per task tick.

:class:`FrameRecorder` is the only place the simulation loop writes its per-frame
output, so how frames are stored (which geoms, which precision) is decided here and in
:class:`percscore.types.Performance`, not in the loop.

Only the geoms that can move are recorded per frame: a geom whose body is welded to the
world (no joint on its path to the world body, and not a mocap body) has the same pose at
every step, so its pose is stored once.  In the percussionist scene that is 110 of 123
geoms (the 96 hoop capsules, the bowls, membranes, floor and the fixed pelvis): a
10-minute piece's poses shrink from 845 MiB to 89 MiB (12 float32 per geom and frame,
250 frames/s).
"""

from __future__ import annotations

import mujoco
import numpy as np

from percscore.physics import model_constants as C
from percscore.physics.model import Scene


# Frames staged before they are written out (see FrameRecorder.record): ~0.4 MB of float64.
STAGE_TICKS = 256


def moving_geoms(model: mujoco.MjModel) -> np.ndarray:
    """(M,) int64, increasing: the geoms whose world pose can change during a simulation.

    MuJoCo's ``body_weldid`` is the body each body is rigidly welded to (0: the world, i.e.
    no joint between it and the world); a mocap body (always a child of the world) can be
    moved by the user, so its subtree counts as moving too."""
    body = model.geom_bodyid
    welded_to_world = model.body_weldid[body] == 0
    mocap_root = model.body_mocapid[model.body_rootid[body]] >= 0
    return np.nonzero(~welded_to_world | mocap_root)[0].astype(np.int64)


class FrameRecorder:
    """Per-frame poses of the moving geoms, the rest pose of every geom, and the tip /
    wrist / elbow of both hands.

    ``record(k, d)`` stores frame ``k`` (0..T-1) from the MuJoCo state ``d`` (staged:
    ``flush()``, called by ``arrays()`` and at the end of every simulated stretch, writes
    the staged frames out); ``arrays()`` returns the Performance fields it filled:
    geom_pos (T, M, 3) float32 m and geom_mat (T, M, 3, 3) float32 of the M geoms in
    moving_geoms, rest_pos (G, 3) and
    rest_mat (G, 3, 3) float32 (every geom at frame 0), tip/wrist/elbow (2, T, 3) float64 m
    in (R, L) order.
    """

    def __init__(self, scene: Scene, T: int, first: int = 0, count: int | None = None) -> None:
        """``T`` frames in the performance; this recorder holds frames ``first`` ..
        ``first + count - 1`` (default: all T), e.g. one segment of a segmented run
        (simulation._Sim.run), whose frames are then copied with :meth:`copy_range`."""
        m = scene.model
        self.G = G = m.ngeom
        self.T = T
        self.first = first
        n = T - first if count is None else count
        self.moving = moving_geoms(m)
        self._static = np.setdiff1d(np.arange(G), self.moving)
        M = len(self.moving)
        self.geom_pos = np.zeros((n, M, 3), dtype=np.float32)
        self.geom_mat = np.zeros((n, M, 3, 3), dtype=np.float32)
        self.rest_pos = np.zeros((G, 3), dtype=np.float32)
        self.rest_mat = np.zeros((G, 3, 3), dtype=np.float32)
        self.tip = np.zeros((2, n, 3))
        self.wrist = np.zeros((2, n, 3))
        self.elbow = np.zeros((2, n, 3))
        self._heads = [scene.hands[h].head_geom for h in ("R", "L")]
        self._wrists = [scene.hands[h].wrist_body for h in ("R", "L")]
        self._elbows = [scene.hands[h].elbow_body for h in ("R", "L")]
        # Frames are gathered tick by tick (three np.take into float64 staging rows: the
        # moving geoms' positions with the two felt heads, their rotations, the wrist and
        # elbow bodies) and written out a block of consecutive ticks at a time (the float32
        # casts, the tip's radius, the per-hand layout), the same numbers as storing each
        # frame as it comes, in a few calls per tick instead of a dozen.
        self._rows_pos = np.concatenate([self.moving, self._heads]).astype(np.int64)
        self._rows_body = np.array(self._wrists + self._elbows, dtype=np.int64)
        self._st_pos = np.empty((STAGE_TICKS, M + 2, 3))
        self._st_mat = np.empty((STAGE_TICKS, M, 9))
        self._st_body = np.empty((STAGE_TICKS, 4, 3))
        self._st_k0 = 0
        self._st_n = 0
        self._d = None
        self._views = ()

    def record(self, k: int, d: mujoco.MjData) -> None:
        """Frame ``k`` from the state in ``d`` (staged; :meth:`flush` writes it out)."""
        n = self._st_n
        if n and (k != self._st_k0 + n or n == STAGE_TICKS):
            self.flush()
            n = 0
        if k == self.first:   # frame 0's, or a segment's first (the static geoms' are the same)
            self.rest_pos[:] = d.geom_xpos
            self.rest_mat[:] = d.geom_xmat.reshape(self.G, 3, 3)
        elif k == self.T - 1:
            self._check_static(d)
        if not n:
            self._st_k0 = k
        if d is not self._d:
            # MjData's arrays are views valid for its life: bound once per MjData
            self._d, self._views = d, (d.geom_xpos.take, d.geom_xmat.take, d.xpos.take)
        take_pos, take_mat, take_body = self._views
        take_pos(self._rows_pos, axis=0, out=self._st_pos[n])
        take_mat(self.moving, axis=0, out=self._st_mat[n])
        take_body(self._rows_body, axis=0, out=self._st_body[n])
        self._st_n = n + 1

    def flush(self) -> None:
        """Write the staged frames into the per-frame arrays (and drop the bound MjData:
        the loop flushes when it ends, so a finished recorder holds no MuJoCo state)."""
        self._d, self._views = None, ()
        n = self._st_n
        if not n:
            return
        sl = slice(self._st_k0 - self.first, self._st_k0 - self.first + n)
        M = len(self.moving)
        self.geom_pos[sl] = self._st_pos[:n, :M]
        self.geom_mat[sl] = self._st_mat[:n].reshape(n, M, 3, 3)
        # the recorded tip is the felt's lowest point, the IK targets' convention
        self.tip[:, sl] = self._st_pos[:n, M:].transpose(1, 0, 2)
        self.tip[:, sl, 2] -= C.MALLET_HEAD_RADIUS_M
        self.wrist[:, sl] = self._st_body[:n, 0:2].transpose(1, 0, 2)
        self.elbow[:, sl] = self._st_body[:n, 2:4].transpose(1, 0, 2)
        self._st_n = 0

    def copy_range(self, src: "FrameRecorder", k0: int, k1: int) -> None:
        """Frames ``k0`` .. ``k1 - 1`` from another recorder of the same scene (flushed)
        into this one; frame 0's rest pose comes along with frame 0."""
        src.flush()
        if k1 <= k0:
            return
        a, b = slice(k0 - self.first, k1 - self.first), slice(k0 - src.first, k1 - src.first)
        self.geom_pos[a] = src.geom_pos[b]
        self.geom_mat[a] = src.geom_mat[b]
        self.tip[:, a] = src.tip[:, b]
        self.wrist[:, a] = src.wrist[:, b]
        self.elbow[:, a] = src.elbow[:, b]
        if k0 == 0:
            self.rest_pos[:] = src.rest_pos
            self.rest_mat[:] = src.rest_mat

    def _check_static(self, d: mujoco.MjData) -> None:
        """The geoms stored once must still be where they were at frame 0 (bit for bit, as
        float32): if the model ever gains a way to move them, fail here, not in a video."""
        s = self._static
        if not (np.array_equal(d.geom_xpos[s].astype(np.float32), self.rest_pos[s])
                and np.array_equal(d.geom_xmat.reshape(self.G, 3, 3)[s].astype(np.float32), self.rest_mat[s])):
            raise RuntimeError("a geom welded to the world moved during the simulation; "
                               "percscore.physics.frames.moving_geoms must record it")

    def arrays(self, hand_rows: list[int]) -> dict:
        """The Performance fields, hands in ``hand_rows`` order (0 = R, 1 = L)."""
        self.flush()
        return dict(geom_pos=self.geom_pos, geom_mat=self.geom_mat,
                    moving_geoms=tuple(int(k) for k in self.moving), rest_pos=self.rest_pos,
                    rest_mat=self.rest_mat, tip=self.tip[hand_rows],
                    wrist=self.wrist[hand_rows], elbow=self.elbow[hand_rows])
