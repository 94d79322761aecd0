"""What the frames show: impact markers at the impacts' projected points, trails in the
hands' colours, the overlay's text and legend, the camera presets."""

from __future__ import annotations

import math

import numpy as np
import pytest
from .conftest import FPS, SMALL
from .synthetic import make_performance

from percscore import video
from percscore.instrument import place_drums
from percscore.video import video_constants as C
from percscore.video.overlay import info_state


def impact_point(perf, imp) -> np.ndarray:
    """The impact's point on the head, from its drum, r/R and theta (independently of the scene)."""
    pl = {p.drum.id: p for p in place_drums(perf.timeline.drums, perf.timeline.setup)}[imp.drum]
    r = imp.r_over_R * pl.radius_m
    return np.array([pl.center[0] + r * math.cos(imp.theta_rad), pl.center[1] + r * math.sin(imp.theta_rad),
                     pl.center[2]])


def colour_hits(frame: np.ndarray, centre: np.ndarray, radius_px: float, rgb, tol: int = 40) -> int:
    """Pixels within radius_px of centre whose colour is within tol (each channel) of rgb."""
    h, w = frame.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w]
    near = (xs + 0.5 - centre[0]) ** 2 + (ys + 0.5 - centre[1]) ** 2 <= radius_px ** 2
    target = np.round(np.asarray(rgb) * 255).astype(int)
    close = np.all(np.abs(frame.astype(int) - target) <= tol, axis=2)
    return int((near & close).sum())


@pytest.fixture(scope="module")
def lone():
    """One impact only (right hand, one-third, at 0.25 s): the period is longer than the take."""
    p = make_performance(duration=2.0, period=4.0)
    assert len(p.impacts) == 1
    return p


def test_marker_appears_at_the_impact_point_and_fades(lone):
    imp = lone.impacts[0]
    pt = impact_point(lone, imp)
    rgb = C.LOCATION_COLORS[imp.location]
    with video.Renderer(video.Scene(lone), 640, 360, "top") as r:
        cam = r.camera(imp.time_s)
        c = cam.project(pt)
        rad = float(np.linalg.norm(cam.project(pt + [C.MARKER_RADIUS_M, 0, 0]) - c))
        assert rad > 4  # big enough to measure
        before = colour_hits(r.frame(imp.time_s - 0.02), c, 1.5 * rad, rgb)
        at = colour_hits(r.frame(imp.time_s), c, 1.5 * rad, rgb)
        later = colour_hits(r.frame(imp.time_s + 0.5 * C.MARKER_FADE_S), c, 2.5 * rad, rgb, tol=40)
        gone = colour_hits(r.frame(imp.time_s + C.MARKER_FADE_S + 0.05), c, 2.5 * rad, rgb, tol=80)
        # Nowhere else: the other drum's head shows no marker.
        other = [p for p in place_drums(lone.timeline.drums) if p.drum.id != imp.drum][0]
        elsewhere = colour_hits(r.frame(imp.time_s), cam.project(np.array(other.center)), 6 * rad, rgb, tol=80)
    assert before == 0
    # The mallet head (19 mm) covers the centre of the 30 mm disc; the visible annulus
    # alone is more than a third of the disc's area.
    assert at > 0.35 * math.pi * rad ** 2
    assert later < at  # half-faded: blended toward the membrane
    assert gone == 0
    assert elsewhere == 0


def test_marker_in_the_decoded_video_at_the_impact_frame(top_video, perf):
    _, frames, _ = top_video
    cam = video.frame_camera(perf, 0.0, width=SMALL[0], height=SMALL[1], camera="top")
    for imp in perf.impacts[:4]:
        k = math.ceil(imp.time_s * FPS - 1e-9)  # first frame at or after the impact
        c = cam.project(impact_point(perf, imp))
        rad = float(np.linalg.norm(cam.project(impact_point(perf, imp) + [C.MARKER_RADIUS_M, 0, 0]) - c))
        hits = colour_hits(frames[k], c, 1.5 * rad, C.LOCATION_COLORS[imp.location], tol=50)
        assert hits >= 4, (imp.time_s, imp.location, hits)


def test_markers_coloured_by_mode(lone):
    imp = lone.impacts[0]
    mode = lone.timeline.strokes[imp.stroke].mode
    pt = impact_point(lone, imp)
    with video.Renderer(video.Scene(lone, color_by="mode"), 640, 360, "top") as r:
        cam = r.camera(imp.time_s)
        c = cam.project(pt)
        rad = float(np.linalg.norm(cam.project(pt + [C.MARKER_RADIUS_M, 0, 0]) - c))
        f = r.frame(imp.time_s)
    assert C.MODE_COLORS[mode] != C.LOCATION_COLORS[imp.location]
    assert colour_hits(f, c, 1.5 * rad, C.MODE_COLORS[mode]) > 0.35 * math.pi * rad ** 2
    assert colour_hits(f, c, 1.5 * rad, C.LOCATION_COLORS[imp.location], tol=25) == 0


def test_trails_follow_each_tip_in_its_hands_colour(perf):
    t = 1.0
    with video.Renderer(video.Scene(perf), 1280, 720, "top") as r:
        f = r.frame(t).astype(int)
        cam = r.camera(t)
    for h, hand in enumerate(perf.hands):
        rgb = np.asarray(C.HAND_COLORS[hand]) * 255
        ok = 0
        ages = np.arange(0.1, 0.45, 0.05)
        for age in ages:
            i = int(round((t - age) * perf.frame_rate_hz))
            x, y = cam.project(perf.tip[h, i])
            win = f[int(y) - 3:int(y) + 4, int(x) - 3:int(x) + 4].reshape(-1, 3)
            # The trail is the hand's colour blended with what lies behind: along the
            # colour's own direction it stands out from the grey-white scene.
            d = (win - win.mean()) @ (rgb - rgb.mean()) / np.linalg.norm(rgb - rgb.mean())
            ok += bool(d.max() > 60)
        assert ok >= len(ages) - 1, (hand, ok)


def test_info_state_follows_the_score(perf):
    tl = perf.timeline
    assert info_state(tl, 0.0).bar is None
    s0, s1 = tl.strokes[0], tl.strokes[1]
    a = info_state(tl, s0.time_s + 0.01)
    b = info_state(tl, s1.time_s)
    assert (a.bar, a.beat, a.dynamic, a.mode) == (s0.bar, s0.beat, s0.dynamic, s0.mode)
    assert (b.bar, b.beat, b.dynamic, b.mode) == (s1.bar, s1.beat, s1.dynamic, s1.mode)
    assert a.title == "Synthetic study" and a.tempo_bpm == pytest.approx(s0.tempo_bpm)


def test_overlay_panel_changes_with_the_beat_and_legend_shows_the_colours(perf):
    s0, s1 = perf.timeline.strokes[0], perf.timeline.strokes[1]
    with video.Renderer(video.Scene(perf), 640, 360, "front") as r:
        fa = r.frame(s0.time_s + 0.01).copy()
        fb = r.frame(s1.time_s + 0.01).copy()
    panel = (slice(0, 90), slice(0, 200))  # the information panel, top left
    changed = np.abs(fa[panel].astype(int) - fb[panel].astype(int)).max(axis=2) > 60
    assert changed.sum() > 30  # "beat 1" -> "beat 2", "mf legato" -> "f accent"
    # Text is dark on a light panel.
    assert np.median(fa[panel]) > 180 and fa[panel].min() < 80
    legend = fa[200:, :200]
    for rgb in list(C.LOCATION_COLORS.values()) + [C.HAND_COLORS["R"], C.HAND_COLORS["L"]]:
        target = np.round(np.asarray(rgb) * 255).astype(int)
        assert (np.abs(legend.astype(int) - target).max(axis=2) <= 2).sum() >= 10, rgb


@pytest.mark.parametrize("camera", video.CAMERAS)
def test_every_camera_frames_the_drums(perf, camera):
    cam = video.frame_camera(perf, 0.0, width=320, height=180, camera=camera)
    for pl in place_drums(perf.timeline.drums):
        for dx, dy in ((pl.radius_m, 0), (-pl.radius_m, 0), (0, pl.radius_m), (0, -pl.radius_m)):
            x, y = cam.project(np.array(pl.center) + [dx, dy, 0])
            assert 0 <= x < 320 and 0 <= y < 180, (camera, pl.drum.id)


def test_camera_orientation(perf):
    low, high = place_drums(perf.timeline.drums)  # low-left: the low drum at the player's left (-x)
    assert low.center[0] < high.center[0]
    top = video.frame_camera(perf, 0.0, width=320, height=180, camera="top")
    front = video.frame_camera(perf, 0.0, width=320, height=180, camera="front")
    # Seen from above (performer at the bottom), left stays left; from the front it is mirrored.
    assert top.project(np.array(low.center))[0] < top.project(np.array(high.center))[0]
    assert front.project(np.array(low.center))[0] > front.project(np.array(high.center))[0]
    # Front: the head of the performer is above the drums in the picture.
    assert front.project(np.array([0, 0, 1.65]))[1] < front.project(np.array(low.center))[1]
    # Orbit: circles at a constant distance, a quarter turn in a quarter period.
    o0 = video.frame_camera(perf, 0.0, camera="orbit")
    o1 = video.frame_camera(perf, C.ORBIT_PERIOD_S / 4, camera="orbit")
    v0, v1 = o0.eye - o0.target, o1.eye - o1.target
    assert np.allclose(o0.target, o1.target)
    assert np.linalg.norm(v0) == pytest.approx(np.linalg.norm(v1))
    assert v0[2] == pytest.approx(v1[2])
    assert np.dot(v0[:2], v1[:2]) == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError):
        video.frame_camera(perf, 0.0, camera="drone")


def test_presets_give_different_pictures(perf):
    pics = {}
    for cam in video.CAMERAS:
        with video.Renderer(video.Scene(perf), 160, 90, cam) as r:
            pics[cam] = r.frame(3.0).astype(int)  # the orbit has turned 45 degrees by then
    names = list(pics)
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            assert np.abs(pics[names[i]] - pics[names[j]]).mean() > 5, (names[i], names[j])
