"""Performances built analytically, for testing the video stage without the simulator.

A stick percussionist (box torso, sphere head, capsule limbs, cylinder mallet shafts with
sphere heads) whose mallet tips bounce on the drums: hand h's tip touches its strike point
at t = phase_h + k * period and rises up to ``lift`` m between.  Impacts are recorded at
exactly those instants and points, so a test knows where each marker must be drawn.
"""

from __future__ import annotations

import math

import numpy as np

from percscore.instrument import place_drums, polar_on_head, strike_point
from percscore.types import Audio, Bar, Drum, GeomInfo, Impact, Performance, Stroke, Timeline

RATE = 250.0
HEAD_R = 0.019


def _axis_frame(d: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) whose third column is the unit vector along d."""
    z = d / np.linalg.norm(d, axis=-1, keepdims=True)
    ref = np.broadcast_to(np.array([0.0, 0.0, 1.0]), z.shape).copy()
    ref[np.abs(z[..., 2]) > 0.95] = (1.0, 0.0, 0.0)
    x = np.cross(ref, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def make_performance(*, duration: float = 2.0, period: float = 0.5, lift: float = 0.3,
                     locations: tuple[str, str] = ("one-third", "rim"), title: str = "Synthetic study",
                     still_hands: bool = False, every_geom_per_frame: bool = False) -> Performance:
    """The stick percussionist; like the simulator, only the geoms that move (arms, shafts,
    mallet heads) are stored per frame and the rest once (``every_geom_per_frame``: the
    older layout with all of them per frame, ``moving_geoms`` None)."""
    drums = (Drum("low", 29, "A2", 110.0), Drum("high", 26, "D3", 146.83))
    places = place_drums(drums)
    hands = ("R", "L")
    # Right hand plays the high drum, left hand the low one (low-left setup).
    hand_drum = {"R": 1, "L": 0}
    phase = {"R": 0.25, "L": 0.25 + period / 2}
    F = int(round(duration * RATE)) + 1
    t = np.arange(F) / RATE
    tip = np.zeros((2, F, 3))
    spots = {}
    for h, hand in enumerate(hands):
        pl = places[hand_drum[hand]]
        s = strike_point(pl, locations[h], hand)
        spots[hand] = s
        u = np.abs(np.sin(np.pi * (t - phase[hand]) / period)) ** 0.8
        if still_hands:
            u = np.ones_like(t)
        tip[h] = s + np.stack([np.zeros(F), -0.15 * u, HEAD_R + lift * u], axis=1)
    shoulder = np.array([[0.2, -0.05, 1.45], [-0.2, -0.05, 1.45]])
    # The wrist sits 0.3 m behind and above the tip; the elbow between wrist and shoulder,
    # a little lower and outward.
    wrist = tip + np.array([0.0, -0.30, 0.12])
    elbow = 0.5 * (wrist + shoulder[:, None, :]) + np.array([[0.08, 0, -0.12], [-0.08, 0, -0.12]])[:, None, :]

    geoms: list[GeomInfo] = [
        GeomInfo("floor", "plane", (0.0, 0.0, 0.1), (0.5, 0.5, 0.5, 1.0), "floor"),
        GeomInfo("drum_proxy", "cylinder", (0.3, 0.3, 0.0), (1, 0, 0, 1), "drum"),
        GeomInfo("torso", "box", (0.17, 0.10, 0.27), (0.30, 0.36, 0.52, 1.0), "body"),
        GeomInfo("head", "sphere", (0.10, 0.0, 0.0), (0.87, 0.72, 0.60, 1.0), "body"),
        GeomInfo("leg_r", "capsule", (0.065, 0.40, 0.0), (0.22, 0.22, 0.26, 1.0), "body"),
        GeomInfo("leg_l", "capsule", (0.065, 0.40, 0.0), (0.22, 0.22, 0.26, 1.0), "body"),
    ]
    pos = [np.tile([0.0, 0.0, 0.0], (F, 1)), np.tile([0.0, 0.8, 0.5], (F, 1)),
           np.tile([0.0, -0.05, 1.25], (F, 1)), np.tile([0.0, -0.05, 1.65], (F, 1)),
           np.tile([0.1, -0.05, 0.5], (F, 1)), np.tile([-0.1, -0.05, 0.5], (F, 1))]
    mat = [np.tile(np.eye(3), (F, 1, 1)) for _ in range(6)]
    for h, hand in enumerate(hands):
        for name, a, b, r, kind, rgba in (
            ("upper_arm", np.broadcast_to(shoulder[h], (F, 3)), elbow[h], 0.045, "capsule", (0.30, 0.36, 0.52, 1.0)),
            ("forearm", elbow[h], wrist[h], 0.037, "capsule", (0.87, 0.72, 0.60, 1.0)),
            ("shaft", wrist[h], tip[h], 0.006, "cylinder", (0.55, 0.40, 0.25, 1.0)),
        ):
            d = b - a
            half = float(np.linalg.norm(d[0])) / 2
            geoms.append(GeomInfo(f"{name}_{hand}", kind, (r, half, 0.0), rgba, "body" if name != "shaft" else "mallet"))
            pos.append(0.5 * (a + b))
            mat.append(_axis_frame(d))
        geoms.append(GeomInfo(f"mallet_head_{hand}", "sphere", (HEAD_R, 0, 0), (0.95, 0.95, 0.92, 1.0), "mallet"))
        pos.append(tip[h].copy())
        mat.append(np.tile(np.eye(3), (F, 1, 1)))
    geom_pos = np.stack(pos, axis=1)
    geom_mat = np.stack(mat, axis=1)
    layout: dict = {}
    if not every_geom_per_frame:
        n_static = 6  # floor, drum proxy, torso, head, legs: constant above
        layout = dict(moving_geoms=tuple(range(n_static, len(geoms))), rest_pos=geom_pos[0].copy(),
                      rest_mat=geom_mat[0].copy())
        geom_pos, geom_mat = geom_pos[:, n_static:].copy(), geom_mat[:, n_static:].copy()

    events = []
    for h, hand in enumerate(hands):
        k = 0
        while phase[hand] + k * period <= duration - 1e-9 and not still_hands:
            events.append((phase[hand] + k * period, hand, h))
            k += 1
    events.sort()
    tempo = 60.0 / (period / 2)
    strokes, impacts = [], []
    for i, (ts, hand, h) in enumerate(events):
        pl = places[hand_drum[hand]]
        beat_len = period / 2
        bar = 1 + int(i // 4)
        strokes.append(Stroke(index=i, time_s=ts, bar=bar, beat=1.0 + i % 4, hand=hand, grip="french",
                              mode="legato" if hand == "R" else "accent", location=locations[h],
                              drum=pl.drum.id, dynamic="mf" if hand == "R" else "f", intensity=0.6,
                              duration_s=beat_len, tempo_bpm=tempo, line=3 + i, col=1))
        rr, th = polar_on_head(pl, spots[hand])
        impacts.append(Impact(stroke=i, hand=hand, drum=pl.drum.id, surface="membrane", time_s=ts,
                              score_time_s=ts, location=locations[h], r_over_R=rr, theta_rad=th,
                              normal_velocity_mps=3.0, peak_force_n=80.0, impulse_ns=0.3, contact_ms=4.0,
                              force_n=np.zeros(4), force_rate_hz=1000.0))
    timeline = Timeline(title=title, composer="", grip="french", seed=0, meter=(4, 4), tempo_bpm=tempo,
                        drums=drums, strokes=tuple(strokes), duration_s=duration,
                        bars=tuple(Bar(b + 1, b * 4 * period / 2, 4.0, (4, 4)) for b in range(8)))
    return Performance(timeline=timeline, control="hybrid", t=t, geoms=tuple(geoms), geom_pos=geom_pos,
                       geom_mat=geom_mat, hands=hands, tip=tip, tip_target=tip.copy(), wrist=wrist, elbow=elbow,
                       impacts=tuple(impacts), frame_rate_hz=RATE, **layout)


def every_geom_per_frame(perf: Performance) -> Performance:
    """The same performance with every geom's pose stored per frame (moving_geoms None),
    built from :meth:`Performance.frame_poses`: what a percscore.performance/1 file holds."""
    import dataclasses

    poses = [perf.frame_poses(i) for i in range(len(perf.t))]
    G = len(perf.geoms)
    pos = np.stack([p for p, _ in poses]) if poses else np.zeros((0, G, 3), np.float32)
    mat = np.stack([m for _, m in poses]) if poses else np.zeros((0, G, 3, 3), np.float32)
    return dataclasses.replace(perf, geom_pos=pos, geom_mat=mat, moving_geoms=None, rest_pos=None, rest_mat=None)


def make_audio(perf: Performance, sample_rate: int = 48000, duration: float | None = None) -> Audio:
    """A decaying 110 Hz tone at each impact, panned by hand (enough to be an audio track)."""
    d = duration if duration is not None else float(perf.t[-1])
    n = int(round(d * sample_rate))
    x = np.zeros((n, 2))
    tt = np.arange(n) / sample_rate
    for imp in perf.impacts:
        k = int(imp.time_s * sample_rate)
        seg = tt[: n - k]
        s = 0.4 * np.sin(2 * math.pi * 110 * seg) * np.exp(-seg / 0.3)
        ch = 0 if imp.hand == "L" else 1
        x[k:, ch] += s
        x[k:, 1 - ch] += 0.5 * s
    return Audio(samples=x, sample_rate=sample_rate)
