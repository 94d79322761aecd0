"""Camera presets and the projection they share with the tests.

A :class:`Camera` is a pinhole camera in the lab frame (z up, performer at the origin
facing +y).  ``project`` maps lab-frame points to pixel coordinates of the rendered
frame (x to the right from the left edge, y down from the top edge, pixel centres at
+0.5), exactly as the renderer rasterises them, so a test can look up the pixel where an
impact marker must be.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from percscore.instrument import DrumPlacement
from percscore.video import video_constants as C

CAMERAS: tuple[str, ...] = ("front", "side", "top", "orbit")
# The presets whose camera moves with time (the others are the same at every t).
MOVING_CAMERAS: frozenset[str] = frozenset({"orbit"})


@dataclass(frozen=True)
class Camera:
    """eye, target : (3,) m; view, proj : (4, 4) column-vector matrices (clip = proj @ view @ p)."""

    eye: np.ndarray
    target: np.ndarray
    view: np.ndarray
    proj: np.ndarray
    width: int
    height: int

    @property
    def key(self) -> tuple:
        """Hashable identity of the view (equal keys draw the same static background)."""
        return (self.width, self.height, self.view.tobytes(), self.proj.tobytes())

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) of lab-frame points (N, 3) (or (2,) for one (3,) point).

        Points behind the camera come out as NaN.
        """
        p = np.asarray(points, dtype=np.float64)
        single = p.ndim == 1
        p = np.atleast_2d(p)
        h = np.concatenate([p, np.ones((len(p), 1))], axis=1) @ self.view_proj.T
        w = h[:, 3:4]
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = np.where(w > 1e-9, h[:, :2] / w, np.nan)
        px = np.stack([(ndc[:, 0] + 1) * 0.5 * self.width, (1 - ndc[:, 1]) * 0.5 * self.height], axis=1)
        return px[0] if single else px


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0, 0, 1)) -> np.ndarray:
    """World -> camera matrix (camera looks down its -z, y up), OpenGL convention."""
    e, t, u = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    f = t - e
    f /= np.linalg.norm(f)
    s = np.cross(f, u)
    if np.linalg.norm(s) < 1e-9:  # looking along `up`: pick another up
        s = np.cross(f, (0.0, 1.0, 0.0))
    s /= np.linalg.norm(s)
    uu = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, uu, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def _scene_target(places: Sequence[DrumPlacement]) -> tuple[np.ndarray, float]:
    """Look-at point between the performer's chest and the drums, and the set's half-width."""
    chest = np.array(C.PERFORMER_CHEST)
    if not places:
        return chest * np.array([1, 1, 0.85]), 0.5
    centres = np.array([p.center for p in places])
    drums = centres.mean(axis=0)
    half_w = max(abs(c[0]) + p.radius_m for c, p in zip(centres, places))
    target = np.array([drums[0] * 0.5, drums[1] * 0.45, 0.5 * (drums[2] + chest[2])])
    return target, half_w


def _elevated(target: np.ndarray, azimuth: float, elevation_deg: float, distance: float) -> np.ndarray:
    """Eye at `distance` from `target`; azimuth 0 = in front of the performer (+y)."""
    el = math.radians(elevation_deg)
    return target + distance * np.array([math.sin(azimuth) * math.cos(el), math.cos(azimuth) * math.cos(el),
                                         math.sin(el)])


def camera_for(preset: str, places: Sequence[DrumPlacement], t: float, width: int, height: int) -> Camera:
    """The camera of a preset at time ``t`` (s) for a frame of width x height pixels.

    ``front``: facing the performer across the drums; ``side``: from the performer's
    right; ``top``: looking down at the membranes; ``orbit``: circling the scene once
    every ``ORBIT_PERIOD_S`` seconds, starting from the front.  Distances grow with the
    width of the drum set so four drums stay in frame.
    """
    if preset not in CAMERAS:
        raise ValueError(f"unknown camera {preset!r} (choose from {', '.join(CAMERAS)})")
    target, half_w = _scene_target(places)
    aspect = width / height
    # Horizontal half-angle: the distance that fits the set's half-width plus a margin.
    tan_hx = math.tan(math.radians(C.FOV_Y_DEG) / 2) * aspect
    fit = (half_w + 0.35) / tan_hx + 0.6
    up = (0.0, 0.0, 1.0)
    if preset == "front":
        eye = _elevated(target, 0.0, C.FRONT_ELEVATION_DEG, max(C.FRONT_DISTANCE_M, fit))
    elif preset == "side":
        eye = _elevated(target, math.pi / 2, C.SIDE_ELEVATION_DEG, max(C.SIDE_DISTANCE_M, fit))
    elif preset == "orbit":
        az = 2 * math.pi * (t / C.ORBIT_PERIOD_S)
        eye = _elevated(target, az, C.ORBIT_ELEVATION_DEG, max(C.ORBIT_DISTANCE_M, fit))
    else:  # top
        if places:
            centres = np.array([p.center for p in places])
            c = centres.mean(axis=0)
        else:
            c = np.array([0.0, 0.7, 0.74])
        target = np.array([c[0], c[1], c[2]])
        height_m = max(C.TOP_HEIGHT_M, (half_w + 0.25) / tan_hx)
        eye = np.array([c[0], c[1] - C.TOP_BACKOFF_M, c[2] + height_m])
        up = (0.0, 1.0, 0.0)
    view = look_at(eye, target, up)
    proj = perspective(C.FOV_Y_DEG, aspect, C.NEAR_M, C.FAR_M)
    return Camera(eye=np.asarray(eye, dtype=np.float64), target=np.asarray(target, dtype=np.float64), view=view, proj=proj, width=width, height=height)
