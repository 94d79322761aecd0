"""Triangle meshes as numpy arrays: unit primitives for the instanced solids, and the
drums (kettle, head, counterhoop, legs) built once in lab coordinates.

Every mesh is an (N, 9) float32 array of non-indexed triangle vertices:
position (3, m), normal (3), colour (3, [0, 1]).  Unit primitives are white, so the
per-instance colour alone tints them.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from percscore.instrument import HOOP_HEIGHT_ABOVE_HEAD_M, HOOP_WIDTH_M, DrumPlacement
from percscore.video import video_constants as C

# Tessellation: 16 segments around and 8 rings keep a 4.5 cm arm or a 10 cm head round
# enough at 720p (the silhouette error of a 16-gon is 2 % of the radius, under 1 px for
# the head from the front camera); on llvmpipe, vertex shading runs in the calling thread,
# and 24 x 12 cost 3x more per frame (measured).  64 segments keep a 80 cm head smooth.
ROUND_SEGMENTS = 16
SPHERE_RINGS = 8
DRUM_SEGMENTS = 64


def indexed(mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge identical vertices: (unique (M, 9) float32, indices (N,) uint32).

    Drawn indexed, shared vertices are shaded once (Mesa's vertex cache), which is what
    keeps the instanced body cheap on a software rasteriser."""
    uniq, inv = np.unique(mesh, axis=0, return_inverse=True)
    return np.ascontiguousarray(uniq, dtype=np.float32), inv.reshape(-1).astype(np.uint32)


def _pack(pos: np.ndarray, nrm: np.ndarray, col: Sequence[float] | np.ndarray = (1.0, 1.0, 1.0)) -> np.ndarray:
    pos = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
    nrm = np.asarray(nrm, dtype=np.float64).reshape(-1, 3)
    n = np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm = nrm / np.where(n > 0, n, 1)
    col = np.broadcast_to(np.asarray(col, dtype=np.float64), pos.shape)
    return np.concatenate([pos, nrm, col], axis=1).astype(np.float32)


def _grid_triangles(P: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of a (rows, cols, 3) vertex grid (quads split in two)."""
    a, b = P[:-1, :-1], P[:-1, 1:]
    c, d = P[1:, :-1], P[1:, 1:]
    na, nb, nc, nd = N[:-1, :-1], N[:-1, 1:], N[1:, :-1], N[1:, 1:]
    tp = np.stack([a, c, b, b, c, d], axis=2).reshape(-1, 3)
    tn = np.stack([na, nc, nb, nb, nc, nd], axis=2).reshape(-1, 3)
    return tp, tn


def revolve(profile: Sequence[tuple[float, float]], segments: int, *, smooth: bool = True,
            color: Sequence[float] = (1, 1, 1), center: Sequence[float] = (0, 0, 0)) -> np.ndarray:
    """Surface of revolution about z of a polyline of (radius, z) points."""
    pr = np.asarray(profile, dtype=np.float64)
    phi = np.linspace(0, 2 * np.pi, segments + 1)
    cos, sin = np.cos(phi), np.sin(phi)
    d = np.diff(pr, axis=0)  # (m-1, 2) tangents along the profile
    seg_n = np.stack([d[:, 1], -d[:, 0]], axis=1)  # (dr, dz) rotated: normal in the r-z plane
    seg_n /= np.maximum(np.linalg.norm(seg_n, axis=1, keepdims=True), 1e-12)
    out = []
    if smooth:
        vn = np.zeros_like(pr)
        vn[:-1] += seg_n
        vn[1:] += seg_n
        vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-12)
        strips = [(pr, vn)]
    else:
        strips = [(pr[i:i + 2], np.repeat(seg_n[i:i + 1], 2, axis=0)) for i in range(len(d))]
    for pts, nr in strips:
        P = np.stack([pts[:, 0:1] * cos, pts[:, 0:1] * sin, np.repeat(pts[:, 1:2], len(phi), axis=1)], axis=2)
        N = np.stack([nr[:, 0:1] * cos, nr[:, 0:1] * sin, np.repeat(nr[:, 1:2], len(phi), axis=1)], axis=2)
        tp, tn = _grid_triangles(P, N)
        out.append(_pack(tp + np.asarray(center), tn, color))
    return np.concatenate(out)


def closed_solid(mesh: np.ndarray, centre: Sequence[float] | None = None) -> np.ndarray:
    """A closed convex mesh made ready for back-face culling: zero-area triangles (the
    poles' fans of a revolved grid) dropped, and every triangle wound counter-clockwise
    seen from outside, i.e. (b - a) x (c - a) pointing away from the solid's centre.

    (The stored normals cannot tell outside from inside: the revolved cylinder's point
    inward, which the two-sided shading hides.)  Neither change alters a pixel drawn
    without culling (a zero-area triangle covers none; rasterisation does not depend on
    winding); with culling, the renderer sets up only the triangles facing the camera,
    about half (measured: the instanced spheres 3.0 -> 1.4 ms per pass at 720p, llvmpipe).
    ``centre``: a point inside the solid (default: the mean of its vertices)."""
    t = mesh.reshape(-1, 3, mesh.shape[1]).copy()
    a, b, c = (t[:, k, 0:3].astype(np.float64) for k in range(3))
    n = np.cross(b - a, c - a)
    area2 = np.linalg.norm(n, axis=1)  # twice each triangle's area
    keep = area2 > 1e-9 * float(area2.max(initial=0.0))
    t, n = t[keep], n[keep]
    centre = (t[:, :, 0:3].reshape(-1, 3).astype(np.float64).mean(axis=0) if centre is None
              else np.asarray(centre, dtype=np.float64))
    inward = np.einsum("ij,ij->i", n, t[:, :, 0:3].mean(axis=1) - centre) < 0
    t[inward] = t[inward][:, ::-1]
    return t.reshape(-1, mesh.shape[1])


def unit_sphere() -> np.ndarray:
    """Radius 1 at the origin (a closed solid, see :func:`closed_solid`)."""
    th = np.linspace(0, np.pi, SPHERE_RINGS + 1)
    profile = [(math.sin(a), math.cos(a)) for a in th]
    m = revolve(profile, ROUND_SEGMENTS)
    m[:, 3:6] = m[:, 0:3]  # exact normals
    return closed_solid(m)


def unit_hemisphere() -> np.ndarray:
    """The z >= 0 half of :func:`unit_sphere` (the same vertices), open at its equator:
    a capsule's cap, whose other half is inside the capsule's cylinder."""
    th = np.linspace(0, np.pi / 2, SPHERE_RINGS // 2 + 1)
    profile = [(math.sin(a), math.cos(a)) for a in th]
    m = revolve(profile, ROUND_SEGMENTS)
    m[:, 3:6] = m[:, 0:3]  # exact normals
    return closed_solid(m, centre=(0.0, 0.0, 0.0))


def unit_cylinder() -> np.ndarray:
    """Radius 1, z from -1 to 1, capped (MuJoCo's cylinder is scaled by (r, r, half-length));
    a closed solid."""
    side = revolve([(1.0, 1.0), (1.0, -1.0)], ROUND_SEGMENTS, smooth=False)
    top = revolve([(0.0, 1.0), (1.0, 1.0)], ROUND_SEGMENTS, smooth=False)
    bottom = revolve([(1.0, -1.0), (0.0, -1.0)], ROUND_SEGMENTS, smooth=False)
    return closed_solid(np.concatenate([side, top, bottom]))


def unit_cube() -> np.ndarray:
    """[-1, 1]^3 (MuJoCo's box is scaled by its half-sizes); a closed solid."""
    tris = []
    for axis in range(3):
        for sgn in (-1.0, 1.0):
            u, v = [(a) for a in range(3) if a != axis]
            corners = []
            for cu, cv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u], p[v] = sgn, cu, cv
                corners.append(p)
            n = np.zeros(3)
            n[axis] = sgn
            q = [corners[i] for i in (0, 1, 2, 0, 2, 3)]
            tris.append(_pack(np.array(q), np.tile(n, (6, 1))))
    return closed_solid(np.concatenate(tris))


def unit_disc(segments: int = 32) -> np.ndarray:
    """Radius 1 in the z = 0 plane, normal +z (impact markers)."""
    return revolve([(0.0, 0.0), (1.0, 0.0)], segments, smooth=False)


def unit_ring(inner: float, segments: int = 48) -> np.ndarray:
    """Annulus from ``inner`` to 1 in the z = 0 plane, normal +z (marker outlines)."""
    return revolve([(inner, 0.0), (1.0, 0.0)], segments, smooth=False)


def floor_quad(half: float, z: float = 0.0) -> np.ndarray:
    p = np.array([[-half, -half, z], [half, -half, z], [half, half, z],
                  [-half, -half, z], [half, half, z], [-half, half, z]])
    return _pack(p, np.tile([0.0, 0.0, 1.0], (6, 1)), C.FLOOR_COLOR)


def drum_mesh(place: DrumPlacement) -> np.ndarray:
    """One timpano in lab coordinates: copper kettle, off-white head, chrome counterhoop
    standing HOOP_HEIGHT_ABOVE_HEAD_M proud of the head, three legs to the floor."""
    R = place.radius_m
    cx, cy, H = place.center
    W = HOOP_WIDTH_M
    # Kettle: a lip just under the hoop, then a rounded bowl about 0.85 R deep (timpani
    # kettles are roughly hemispherical to parabolic).
    kettle = [(R + 0.6 * W, H - 0.015), (R + 0.6 * W, H - 0.06)]
    for a in np.linspace(0.0, np.pi / 2, 10)[1:]:
        kettle.append(((R + 0.6 * W) * math.cos(a), H - 0.06 - 0.8 * R * math.sin(a)))
    kettle[-1] = (0.0, kettle[-1][1])
    parts = [revolve(kettle, DRUM_SEGMENTS, color=C.BOWL_COLOR, center=(cx, cy, 0.0))]
    parts.append(revolve([(0.0, H), (R, H)], DRUM_SEGMENTS, smooth=False, color=C.MEMBRANE_COLOR,
                         center=(cx, cy, 0.0)))
    top = H + HOOP_HEIGHT_ABOVE_HEAD_M
    hoop = [(R, H - 0.004), (R, top), (R + W, top), (R + W, H - 0.02), (R, H - 0.02)]
    parts.append(revolve(hoop, DRUM_SEGMENTS, smooth=False, color=C.HOOP_COLOR, center=(cx, cy, 0.0)))
    # Three legs from the kettle's flank to the floor, splayed a little outward.
    for k in range(3):
        a = 2 * math.pi * k / 3 + math.pi / 6
        p0 = np.array([cx + 0.75 * R * math.cos(a), cy + 0.75 * R * math.sin(a), H - 0.45 * R])
        p1 = np.array([cx + 0.95 * R * math.cos(a), cy + 0.95 * R * math.sin(a), 0.0])
        parts.append(_segment_cylinder(p0, p1, 0.012, C.LEG_COLOR))
    return np.concatenate(parts)


def _segment_cylinder(p0: np.ndarray, p1: np.ndarray, radius: float, color: Sequence[float]) -> np.ndarray:
    m = unit_cylinder()
    axis = p1 - p0
    half = np.linalg.norm(axis) / 2
    z = axis / (2 * half)
    x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z], axis=1)
    pos = (m[:, 0:3] * [radius, radius, half]) @ R.T + (p0 + p1) / 2
    nrm = (m[:, 3:6] / [radius, radius, half]) @ R.T
    return _pack(pos, nrm, color)


def _project_to_floor(p: np.ndarray, light: np.ndarray) -> np.ndarray:
    """Points (N, 3) pushed along the light direction onto z = 0 (their planar shadow)."""
    return p - light[None, :] * (p[:, 2:3] / light[2])


def drum_shadow(place: DrumPlacement, light: Sequence[float]) -> np.ndarray:
    """The drum's shadow on the floor as a few flat triangles: the convex hull of the
    kettle and hoop's projection, plus one quad per leg.

    Drawing the full drum mesh squashed flat would cover the same pixels dozens of times
    (every triangle of the kettle lands inside the hull); on a software rasteriser that
    overdraw is most of the cost of a moving camera."""
    from scipy.spatial import ConvexHull

    L = np.asarray(light, dtype=np.float64)
    L = L / np.linalg.norm(L)
    R = place.radius_m
    cx, cy, H = place.center
    phi = np.linspace(0, 2 * np.pi, DRUM_SEGMENTS, endpoint=False)
    rings = []
    for r, z in ((R + HOOP_WIDTH_M, H + HOOP_HEIGHT_ABOVE_HEAD_M), (R + 0.6 * HOOP_WIDTH_M, H - 0.06),
                 (0.7 * R, H - 0.06 - 0.8 * R * 0.7), (0.0, H - 0.06 - 0.8 * R)):
        rings.append(np.stack([cx + r * np.cos(phi), cy + r * np.sin(phi), np.full_like(phi, z)], axis=1))
    flat = _project_to_floor(np.concatenate(rings), L)[:, :2]
    hull = flat[ConvexHull(flat).vertices]
    c = hull.mean(axis=0)
    tris = []
    for k in range(len(hull)):
        tris += [c, hull[k], hull[(k + 1) % len(hull)]]
    for k in range(3):
        a = 2 * math.pi * k / 3 + math.pi / 6
        p0 = np.array([[cx + 0.75 * R * math.cos(a), cy + 0.75 * R * math.sin(a), H - 0.45 * R]])
        q0 = _project_to_floor(p0, L)[0, :2]
        q1 = np.array([cx + 0.95 * R * math.cos(a), cy + 0.95 * R * math.sin(a)])
        d = q1 - q0
        n = np.array([-d[1], d[0]]) / max(1e-9, np.linalg.norm(d)) * 0.012
        tris += [q0 - n, q0 + n, q1 + n, q0 - n, q1 + n, q1 - n]
    xy = np.array(tris)
    pos = np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)
    return _pack(pos, np.tile([0.0, 0.0, 1.0], (len(pos), 1)))


def static_scene(places: Sequence[DrumPlacement]) -> np.ndarray:
    """Every drum of the set, in one array (the floor is drawn separately)."""
    if not places:
        return np.zeros((0, 9), dtype=np.float32)
    return np.concatenate([drum_mesh(p) for p in places])


def static_shadows(places: Sequence[DrumPlacement], light: Sequence[float]) -> np.ndarray:
    """The drums' shadows, flat on the floor, in one array."""
    if not places:
        return np.zeros((0, 9), dtype=np.float32)
    return np.concatenate([drum_shadow(p, light) for p in places])
