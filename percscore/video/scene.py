"""What is on screen at time t, computed from a Performance with numpy alone.

:class:`Scene` is built once per render: it sorts the drawable geoms into instanced
primitive batches, places the drums, and precomputes marker positions.  Its methods turn a
time (s) into instance arrays (for the renderer) and marker positions (for the tests).

Instance rows are 19 float32: position (3), rotation columns (3 x 3), scale (3), rgba (4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percscore.instrument import HOOP_HEIGHT_ABOVE_HEAD_M, HOOP_WIDTH_M, DrumPlacement, place_drums
from percscore.types import Performance
from percscore.video import video_constants as C

INSTANCE_FLOATS = 19
PRIMITIVES: tuple[str, ...] = ("sphere", "hemisphere", "cylinder", "box")
# Geom groups drawn by the scene itself: the floor (a plane with a grid) and the drums,
# modelled from percscore.instrument.place_drums (the same placement physics uses) with a
# proper kettle, head and counterhoop rather than the simulator's collision proxies.
OWN_GROUPS = frozenset({"floor", "drum", "hoop", "bowl"})
COLOR_BY: tuple[str, ...] = ("location", "mode")


@dataclass(frozen=True)
class _Batch:
    """Geoms drawn with one unit primitive: geom indices, per-instance scale and colour,
    and (for capsule caps) an offset along the geom's local z, in m, and whether the cap
    faces -z (drawn turned half a turn about the geom's x axis)."""

    geom: np.ndarray     # (n,) int
    scale: np.ndarray    # (n, 3)
    rgba: np.ndarray     # (n, 4)
    z_offset: np.ndarray  # (n,)
    flip: np.ndarray     # (n,) bool


@dataclass(frozen=True)
class Markers:
    """Impact markers visible at one instant. pos : (n, 3) m; rgb : (n, 3); age : (n,) s."""

    pos: np.ndarray
    rgb: np.ndarray
    age: np.ndarray
    impact: np.ndarray  # (n,) index into performance.impacts


def _z_extent(g, mat: np.ndarray) -> float:
    """Half-height (m) of a geom's extent along lab z, for rotation ``mat`` (3, 3)."""
    r, h = float(g.size[0]), float(g.size[1])
    rz = np.abs(mat[2])  # |z component| of each local axis
    if g.kind == "sphere":
        return r
    if g.kind == "capsule":
        return rz[2] * h + r
    if g.kind == "cylinder":
        return rz[2] * h + r * float(np.sqrt(max(0.0, 1 - rz[2] ** 2)))
    if g.kind == "box":
        return float(rz @ np.asarray(g.size, dtype=np.float64))
    if g.kind == "ellipsoid":
        return float(np.sqrt(np.sum((mat[2] * np.asarray(g.size, dtype=np.float64)) ** 2)))
    return 0.0


class Scene:
    """Static preparation of a performance for drawing (see the module docstring)."""

    def __init__(self, performance: Performance, *, color_by: str = "location") -> None:
        if color_by not in COLOR_BY:
            raise ValueError(f"color_by must be one of {COLOR_BY}, got {color_by!r}")
        self.performance = p = performance
        self.color_by = color_by
        tl = p.timeline
        self.places: tuple[DrumPlacement, ...] = place_drums(tl.drums, tl.setup) if tl.drums else ()
        own = OWN_GROUPS if self.places else frozenset({"floor"})
        rows: dict[str, list[tuple[int, tuple[float, float, float], tuple[float, ...], float, bool]]] = {
            k: [] for k in PRIMITIVES}
        for gi, g in enumerate(p.geoms):
            if g.group in own or g.kind == "plane":
                continue
            s = tuple(float(x) for x in g.size)
            rgba = tuple(float(x) for x in g.rgba)
            if g.kind == "sphere":
                rows["sphere"].append((gi, (s[0], s[0], s[0]), rgba, 0.0, False))
            elif g.kind == "ellipsoid":
                rows["sphere"].append((gi, s, rgba, 0.0, False))
            elif g.kind == "box":
                rows["box"].append((gi, s, rgba, 0.0, False))
            elif g.kind == "cylinder":
                rows["cylinder"].append((gi, (s[0], s[0], s[1]), rgba, 0.0, False))
            elif g.kind == "capsule":
                # A capsule is a cylinder plus a round cap at each end of its axis: three
                # instances keep the caps round under instanced scaling.  Each cap is the
                # outer half of a sphere: the inner half lies inside the cylinder (or the
                # other cap), never seen nor casting a shadow of its own, and drawing it
                # cost a third of the body's triangles.
                rows["cylinder"].append((gi, (s[0], s[0], s[1]), rgba, 0.0, False))
                rows["hemisphere"].append((gi, (s[0], s[0], s[0]), rgba, s[1], False))
                rows["hemisphere"].append((gi, (s[0], s[0], s[0]), rgba, -s[1], True))
            else:
                raise ValueError(f"geom {g.name!r}: cannot draw kind {g.kind!r}")
        self.batches: dict[str, _Batch] = {}
        for k, r in rows.items():
            self.batches[k] = _Batch(
                geom=np.array([x[0] for x in r], dtype=np.int64),
                scale=np.array([x[1] for x in r], dtype=np.float64).reshape(-1, 3),
                rgba=np.array([x[2] for x in r], dtype=np.float64).reshape(-1, 4),
                z_offset=np.array([x[3] for x in r], dtype=np.float64),
                flip=np.array([x[4] for x in r], dtype=bool),
            )
        self._hip = self._find_hip()
        # + the stand-in legs (a seated player's: 4 leg and 2 stool cylinders, 6 joints)
        # and one footboard per drum
        self.max_instances = max([len(b.geom) for b in self.batches.values()] + [1]) + 6 + len(self.places)
        self._prepare_markers()
        self._prepare_pedals()

    @property
    def hip_geom(self) -> int | None:
        """Index into ``performance.geoms`` of the body solid the stand-in legs hang from
        (the pelvis: the lowest body solid that stays put), or None when that solid ends
        within LEGS_MIN_GAP_M (m) of the floor and no legs are drawn."""
        return self._hip

    # --- time ------------------------------------------------------------------------
    @property
    def duration_s(self) -> float:
        p = self.performance
        return float(p.t[-1] - p.t[0]) if len(p.t) else 0.0

    def frame_index(self, t: float) -> int:
        """Nearest recorded frame to time ``t`` (s); the video samples, never interpolates,
        so rotation matrices stay orthonormal and identical input gives identical frames."""
        p = self.performance
        if len(p.t) == 0:
            return 0
        i = int(np.floor((t - float(p.t[0])) * p.frame_rate_hz + 0.5 + 1e-9))
        return min(max(i, 0), len(p.t) - 1)

    # --- solids ----------------------------------------------------------------------
    def instances(self, t: float) -> dict[str, np.ndarray]:
        """Per primitive, an (n, 19) float32 array of instances at time ``t``."""
        p = self.performance
        out: dict[str, np.ndarray] = {}
        if len(p.t) == 0:
            return {k: np.zeros((0, INSTANCE_FLOATS), np.float32) for k in self.batches}
        i = self.frame_index(t)
        pos_all, mat_all = p.frame_poses(i)
        for k, b in self.batches.items():
            n = len(b.geom)
            a = np.empty((n, INSTANCE_FLOATS), dtype=np.float32)
            if n:
                mat = mat_all[b.geom]  # (n, 3, 3), columns are the geom's axes in the lab
                pos = pos_all[b.geom] + mat[:, :, 2] * b.z_offset[:, None]
                if b.flip.any():  # half a turn about local x: y and z reversed, still a rotation
                    mat = mat.copy()
                    mat[b.flip, :, 1:3] *= -1.0
                a[:, 0:3] = pos
                a[:, 3:12] = np.transpose(mat, (0, 2, 1)).reshape(n, 9)  # c0, c1, c2
                a[:, 12:15] = b.scale
                a[:, 15:19] = b.rgba
            out[k] = a
        if self._hip is not None:
            cyl, sph = self._legs(i)
            out["cylinder"] = np.concatenate([out["cylinder"], cyl])
            out["sphere"] = np.concatenate([out["sphere"], sph])
        if self.places:
            out["box"] = np.concatenate([out["box"], self._pedal_rows(i)])
        return out

    def _find_hip(self) -> int | None:
        """The body geom the stand-in legs hang from, or None when the body reaches the floor.

        The simulated percussionist is an upper body on a fixed pelvis (the legs do not
        play); drawn alone it floats.  When the lowest body solid ends above
        LEGS_MIN_GAP_M, two static legs are drawn from it to the floor: scenery, not
        simulation."""
        p = self.performance
        if len(p.t) == 0:
            return None
        best, best_z = None, np.inf
        for gi, g in enumerate(p.geoms):
            # The hip is a body solid that stays put (the pelvis), not a hand that dips low.
            if g.group != "body":
                continue
            pos, mat = p.geom_track(gi)
            if p.geom_moves(gi) and np.ptp(pos, axis=0).max() > 0.01:
                continue
            bottom = float(pos[0, 2]) - _z_extent(g, mat[0])
            if bottom < best_z:
                best, best_z = gi, bottom
        return best if best is not None and best_z > C.LEGS_MIN_GAP_M else None

    def _legs(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Stand-in legs at frame i: cylinder rows and sphere rows (n, 19) — straight to the
        floor for a standing player (2 cylinders, 4 spheres); for a seated one thighs along
        the seat, shins to the floor and the stool (6 cylinders, 6 spheres)."""
        hip_c = self.performance.geom_track(self._hip)[0][i]
        tl = self.performance.timeline
        r = C.LEG_RADIUS_M
        cyl, sph = [], []
        seat = tl.performer_seat_m
        for side in (-1.0, 1.0):
            hip = hip_c + np.array([side * C.HIP_HALF_WIDTH_M, 0.0, 0.0])
            if seat is None:
                joints = [hip, np.array([hip[0], hip[1], r])]
            else:
                a = np.radians(C.SEATED_THIGH_SPLAY_DEG)
                thigh = C.THIGH_LENGTH_FRACTION * float(tl.performer_height_m)
                knee = hip + thigh * np.array([side * np.sin(a), np.cos(a), 0.0])
                joints = [hip, knee, np.array([knee[0], knee[1], r])]
            foot = self.foot_position(i, side)
            if foot is not None:
                joints[-1] = foot
            for p0, p1 in zip(joints, joints[1:]):
                cyl.append(_cylinder_row(p0, p1, r, C.LEG_COLOR_BODY))
            for j in joints:
                srow = np.zeros(INSTANCE_FLOATS)
                srow[0:3] = j
                srow[3:12] = (1, 0, 0, 0, 1, 0, 0, 0, 1)
                srow[12:15] = (r, r, r)
                srow[15:19] = (*C.LEG_COLOR_BODY, 1.0)
                sph.append(srow)
        if seat is not None:
            top = np.array([hip_c[0], hip_c[1], float(seat)])
            below = top - np.array([0.0, 0.0, C.STOOL_SEAT_THICKNESS_M])
            cyl.append(_cylinder_row(below, top, C.STOOL_SEAT_RADIUS_M, C.STOOL_COLOR))
            cyl.append(_cylinder_row(np.array([top[0], top[1], 0.0]), below, C.STOOL_POST_RADIUS_M, C.STOOL_COLOR))
        return np.array(cyl, np.float32), np.array(sph, np.float32)

    # --- the pedals (kinematic: the legs are not simulated) ------------------------------
    def _prepare_pedals(self) -> None:
        """Each drum's footboard pose per frame (hinge point, direction towards the drum)
        and, per side, how far the foot is on a drum's pedal (0 at rest, 1 on it)."""
        p = self.performance
        F = len(p.t)
        D = len(self.places)
        self._pedal_hinge = np.zeros((D, 3))
        self._pedal_dir = np.zeros((D, 3))
        order = {d.id: k for k, d in enumerate(p.timeline.drums)}
        self._pedal_row = [order[pl.drum.id] for pl in self.places]
        for k, pl in enumerate(self.places):
            c = np.array(pl.center, dtype=float)
            u = np.array([c[0], c[1], 0.0])
            u /= max(1e-9, float(np.linalg.norm(u)))   # from the player towards the drum
            self._pedal_hinge[k] = (c[0], c[1], 0.0) - (pl.radius_m - C.PEDAL_INSET_M) * u
            self._pedal_dir[k] = u
        # the foot's weight on each drum's pedal: 1 while it moves, eased over FOOT_SET_S
        self._foot_w = np.zeros((D, F))
        if F > 1 and D:
            dt = 1.0 / p.frame_rate_hz
            for k in range(D):
                pos = np.asarray(p.pedal[self._pedal_row[k]], dtype=np.float64)
                moving = np.flatnonzero(np.abs(np.diff(pos)) > 1e-6)
                if not len(moving):
                    continue
                mt = np.r_[p.t[moving], p.t[moving + 1]]
                mt.sort()
                j = np.clip(np.searchsorted(mt, p.t), 1, len(mt) - 1)
                dist = np.minimum(np.abs(p.t - mt[j - 1]), np.abs(p.t - mt[j]))
                inside = (p.t >= mt[0]) & (p.t <= mt[-1]) & (dist <= dt * 1.5)
                dist[inside] = 0.0
                s = np.clip(1.0 - dist / C.FOOT_SET_S, 0.0, 1.0)
                self._foot_w[k] = s ** 3 * (10 - 15 * s + 6 * s * s)
        # each side's foot works the pedals of its own side's drums (x > 0: the right foot)
        self._side_of = np.array([1.0 if pl.center[0] >= 0 else -1.0 for pl in self.places])

    def pedal_angle_deg(self, i: int) -> np.ndarray:
        """(D,) each drum's footboard angle above the floor at frame ``i`` (self.places
        order): PEDAL_TRAVEL_DEG heel down (the drum's lowest pitch) to 0 toe down."""
        p = self.performance
        pos = np.asarray(p.pedal, dtype=np.float64)[self._pedal_row, min(i, len(p.t) - 1)]
        return C.PEDAL_TRAVEL_DEG * (1.0 - pos)

    def _board(self, k: int, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Footboard k's centre line at frame i: (hinge point, unit vector to the toe)."""
        a = np.radians(self.pedal_angle_deg(i)[k])
        u = self._pedal_dir[k]
        return self._pedal_hinge[k] + np.array([0.0, 0.0, C.PEDAL_HALF_THICKNESS_M]), \
            np.array([u[0] * np.cos(a), u[1] * np.cos(a), np.sin(a)])

    def foot_on(self, i: int, side: float) -> tuple[int | None, float]:
        """The drum (index into self.places) whose pedal the ``side`` foot (+1 right, -1
        left) is on at frame ``i``, and how far (0..1; (None, 0) at rest)."""
        if not len(self.places):
            return None, 0.0
        w = np.where(self._side_of == side, self._foot_w[:, min(i, self._foot_w.shape[1] - 1)], 0.0)
        k = int(np.argmax(w))
        return (k, float(w[k])) if w[k] > 0 else (None, 0.0)

    def foot_position(self, i: int, side: float) -> np.ndarray | None:
        """Where the stand-in ``side`` foot's lowest joint is at frame ``i`` while it works
        a pedal (blended from its rest below the leg), or None at rest."""
        k, w = self.foot_on(i, side)
        if k is None or self._hip is None:
            return None
        hip_c = self.performance.geom_track(self._hip)[0][i]
        tl = self.performance.timeline
        rest = hip_c + np.array([side * C.HIP_HALF_WIDTH_M, 0.0, 0.0])
        if tl.performer_seat_m is not None:
            a = np.radians(C.SEATED_THIGH_SPLAY_DEG)
            rest = rest + C.THIGH_LENGTH_FRACTION * float(tl.performer_height_m) * np.array(
                [side * np.sin(a), np.cos(a), 0.0])
        rest = np.array([rest[0], rest[1], C.LEG_RADIUS_M])
        h, u = self._board(k, i)
        on = h + C.FOOT_ON_BOARD * C.PEDAL_LENGTH_M * u + np.array([0.0, 0.0, C.LEG_RADIUS_M])
        return (1.0 - w) * rest + w * on

    def _pedal_rows(self, i: int) -> np.ndarray:
        """Box rows (D, 19): each drum's footboard at frame ``i``."""
        rows = []
        for k in range(len(self.places)):
            h, u = self._board(k, i)
            x = np.cross([0.0, 0.0, 1.0], u)
            x /= max(1e-9, float(np.linalg.norm(x)))
            z = np.cross(x, u)
            row = np.zeros(INSTANCE_FLOATS)
            row[0:3] = h + 0.5 * C.PEDAL_LENGTH_M * u
            row[3:12] = (*x, *u, *z)   # local x across, y along the board, z its normal
            row[12:15] = (C.PEDAL_HALF_WIDTH_M, 0.5 * C.PEDAL_LENGTH_M, C.PEDAL_HALF_THICKNESS_M)
            row[15:19] = (*C.PEDAL_COLOR, 1.0)
            rows.append(row)
        return np.array(rows, np.float32).reshape(-1, INSTANCE_FLOATS)

    # --- trails ----------------------------------------------------------------------
    def trail(self, hand_index: int, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Tip positions (n, 3) m of one hand over the last TRAIL_S and their ages (n,) s.

        Samples are taken at absolute indices that are multiples of TRAIL_STRIDE (plus the
        current one), so a point does not jump from one video frame to the next."""
        p = self.performance
        if len(p.t) == 0:
            return np.zeros((0, 3)), np.zeros(0)
        i = self.frame_index(t)
        n_back = int(round(C.TRAIL_S * p.frame_rate_hz))
        j0 = max(0, i - n_back)
        j0 += (-j0) % C.TRAIL_STRIDE
        idx = np.arange(j0, i + 1, C.TRAIL_STRIDE)
        if len(idx) == 0 or idx[-1] != i:
            idx = np.append(idx, i)
        ages = (i - idx) / p.frame_rate_hz
        return p.tip[hand_index, idx], ages

    # --- impact markers ----------------------------------------------------------------
    def _prepare_markers(self) -> None:
        p = self.performance
        by_id = {pl.drum.id: pl for pl in self.places}
        strokes = {s.index: s for s in p.timeline.strokes}
        pos, rgb, times, keep = [], [], [], []
        last_damp: dict[tuple[str, str], float] = {}
        for k, imp in enumerate(p.impacts):
            pl = by_id.get(imp.drum)
            if pl is None:
                continue
            if imp.muffle:
                # A damping hand laid on the head: one damp marker where it lands, not a
                # stray one for each of the contacts it makes while it rests there.
                key = (imp.hand, imp.drum)
                last, last_damp[key] = last_damp.get(key), imp.time_s + imp.contact_ms / 1000.0
                if last is not None and imp.time_s - last < C.MARKER_FADE_S:
                    continue
            r = imp.r_over_R * pl.radius_m
            z = pl.center[2] + C.MARKER_LIFT_M
            if imp.surface == "hoop":
                # A hoop hit: mark it on top of the counterhoop, at its middle.
                r = pl.radius_m + HOOP_WIDTH_M / 2
                z = pl.center[2] + HOOP_HEIGHT_ABOVE_HEAD_M + C.MARKER_LIFT_M
            pos.append((pl.center[0] + r * np.cos(imp.theta_rad), pl.center[1] + r * np.sin(imp.theta_rad), z))
            if imp.muffle:
                rgb.append(C.DAMP_COLOR)
            else:
                rgb.append(self.marker_color(imp.location, strokes[imp.stroke].mode
                                             if imp.stroke is not None and imp.stroke in strokes else None,
                                             imp.stroke is None))
            times.append(imp.time_s)
            keep.append(k)
        self._m_pos = np.array(pos, dtype=np.float64).reshape(-1, 3)
        self._m_rgb = np.array(rgb, dtype=np.float64).reshape(-1, 3)
        self._m_t = np.array(times, dtype=np.float64)
        self._m_idx = np.array(keep, dtype=np.int64)
        self.has_stray = bool(p.strays())
        self.has_damp = any(i.muffle for i in p.impacts)
        modes = []
        for s in p.timeline.strokes:
            if s.mode not in modes:
                modes.append(s.mode)
        self.modes_used = tuple(m for m in C.MODE_COLORS if m in modes)

    def marker_color(self, location: str | None, mode: str | None, stray: bool) -> tuple[float, float, float]:
        if stray:
            return C.STRAY_COLOR
        if self.color_by == "mode":
            return C.MODE_COLORS.get(mode or "", C.STRAY_COLOR)
        return C.LOCATION_COLORS.get(location or "", C.STRAY_COLOR)

    def markers(self, t: float) -> Markers:
        """Markers of the impacts with onset in (t - MARKER_FADE_S, t], oldest first."""
        age = t - self._m_t
        sel = np.nonzero((age >= -1e-9) & (age < C.MARKER_FADE_S))[0]
        return Markers(pos=self._m_pos[sel], rgb=self._m_rgb[sel], age=np.maximum(age[sel], 0.0),
                       impact=self._m_idx[sel])


def _cylinder_row(p0: np.ndarray, p1: np.ndarray, radius: float, rgb: tuple) -> np.ndarray:
    """An instance row for a cylinder of ``radius`` (m) from point p0 to p1 (3,): centred
    between them, its local z along p1 - p0 (the unit cylinder spans z in [-1, 1])."""
    d = np.asarray(p1, float) - np.asarray(p0, float)
    half = max(1e-3, float(np.linalg.norm(d)) / 2)
    z = d / (2 * half)
    if abs(z[0]) < 1e-12 and abs(z[1]) < 1e-12:   # vertical (a standing leg, the stool)
        x, y, z = np.eye(3)
    else:
        x = np.cross([0.0, 0.0, 1.0], z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
    row = np.zeros(INSTANCE_FLOATS)
    row[0:3] = (np.asarray(p0, float) + np.asarray(p1, float)) / 2
    row[3:12] = (*x, *y, *z)
    row[12:15] = (radius, radius, half)
    row[15:19] = (*rgb, 1.0)
    return row
