"""The written MP4/GIF/PNG files, decoded and measured."""

from __future__ import annotations

import math

import numpy as np
import pytest
from .conftest import FPS, SMALL, decode, mp4_difference
from PIL import Image
from .synthetic import make_audio, make_performance

from percscore import video


def test_mp4_has_the_right_frames_size_rate_and_codec(top_video, perf, audio):
    _, frames, info = top_video
    n = video.video_frame_count(perf, FPS, audio)
    assert n == 60  # 2.0 s at 30 fps
    assert len(frames) == n
    assert (info["width"], info["height"]) == SMALL
    assert frames[0].shape == (SMALL[1], SMALL[0], 3)
    assert info["rate"] == FPS
    assert info["codec"] == "h264" and info["pix_fmt"] == "yuv420p"
    assert info["video_s"] == pytest.approx(n / FPS, abs=1e-6)


def test_audio_track_matches_the_video_length(top_video):
    _, frames, info = top_video
    a = info["audio"]
    assert a is not None and a["codec"] == "aac" and a["channels"] == 2 and a["rate"] == 48000
    assert abs(a["duration_s"] - len(frames) / FPS) <= 1 / FPS


def test_audio_longer_than_the_motion_extends_the_video(perf, tmp_path):
    long_audio = make_audio(perf, duration=2.5)
    out = tmp_path / "long.mp4"
    video.render_video(perf, out, audio=long_audio, width=160, height=90, fps=10)
    frames, info = decode(out)
    assert len(frames) == 25
    assert abs(info["audio"]["duration_s"] - 2.5) <= 0.1


def test_frames_are_not_blank_and_change_where_the_mallets_move(top_video, perf):
    _, frames, _ = top_video
    for f in frames[::10]:
        assert f.std() > 20  # drums, floor, body: far from a flat colour
    # Between two frames a sixth of a second apart the picture changes, and the change is
    # where the mallet tips are (the trails and heads), not everywhere.
    a, b = frames[15].astype(int), frames[20].astype(int)
    diff = np.abs(a - b).sum(axis=2) > 40
    assert 20 < diff.sum() < 0.25 * diff.size
    cam = video.frame_camera(perf, 0.5, width=SMALL[0], height=SMALL[1], camera="top")
    tips = cam.project(np.concatenate([perf.tip[:, 15 * 250 // 30], perf.tip[:, 20 * 250 // 30]]))
    ys, xs = np.nonzero(diff)
    changed = np.stack([xs, ys], axis=1)
    # Every changed pixel lies near one of the mallets (within 45 px of a tip at either time:
    # the shafts and the trail run from the tips toward the hands).
    near = np.min(np.linalg.norm(changed[:, None, :] - tips[None, :, :], axis=2), axis=1)
    assert np.percentile(near, 95) < 45


def test_still_hands_give_still_frames(tmp_path):
    p = make_performance(duration=1.0, still_hands=True)
    out = tmp_path / "still.mp4"
    video.render_video(p, out, width=160, height=90, fps=10)
    frames, info = decode(out)
    assert info["audio"] is None and len(frames) == 10
    # Nothing moves: what differs is encoder noise (a few levels at edges), never a change
    # of the size the moving mallets make (see the test above: > 60 levels).
    changed = max(int((np.abs(f.astype(int) - frames[0].astype(int)).max(axis=2) > 60).sum()) for f in frames[1:])
    assert changed == 0


def test_identical_input_gives_identical_frames_and_bytes(perf, audio, tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}.mp4"
        video.render_video(perf, out, audio=audio, width=160, height=90, fps=FPS, camera="front")
        outs.append(out)
    fa, _ = decode(outs[0])
    fb, _ = decode(outs[1])
    assert len(fa) == len(fb) == 60
    assert mp4_difference(outs[0], outs[1]) is None


def test_still_png_is_the_rendered_frame(perf, tmp_path):
    out = tmp_path / "still.png"
    video.render_still(perf, 0.8, out, width=320, height=180, camera="side")
    img = np.asarray(Image.open(out))
    assert img.shape == (180, 320, 3)
    with video.Renderer(video.Scene(perf), 320, 180, "side", samples=4) as r:
        assert np.array_equal(r.frame(0.8), img)
        assert not np.array_equal(r.frame(1.0), img)
    # Without multisampling it is exactly the video's frame; with it, only edges differ.
    video.render_still(perf, 0.8, tmp_path / "aliased.png", width=320, height=180, camera="side", samples=0)
    aliased = np.asarray(Image.open(tmp_path / "aliased.png")).astype(int)
    with video.Renderer(video.Scene(perf), 320, 180, "side") as r:
        assert np.array_equal(r.frame(0.8), aliased)
    edges = np.abs(aliased - img).max(axis=2) > 0
    assert 0 < edges.mean() < 0.1


def test_gif_has_every_frame(perf, tmp_path):
    out = tmp_path / "loop.gif"
    video.render_video(perf, out, width=160, height=90, fps=10)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.size == (160, 90)
        assert im.n_frames == 20
        im.seek(5)
        assert im.info["duration"] == 100
        assert np.asarray(im.convert("RGB")).std() > 15


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_a_failed_render_leaves_no_file(perf, tmp_path, exc):
    out = tmp_path / "broken.mp4"

    def progress(f: float) -> None:
        if f > 0.5:
            raise exc("stop")

    with pytest.raises(exc):
        video.render_video(perf, out, width=160, height=90, fps=10, progress=progress)
    assert list(tmp_path.iterdir()) == []


def test_progress_is_monotonic_and_ends_at_one(perf, tmp_path):
    seen = []
    video.render_video(perf, tmp_path / "p.mp4", width=160, height=90, fps=10, progress=seen.append)
    assert len(seen) == 20 and seen[-1] == 1.0 and all(b > a for a, b in zip(seen, seen[1:]))


def test_an_overlong_gif_is_refused_before_drawing(perf, tmp_path):
    from percscore.errors import PercscoreError

    with pytest.raises(PercscoreError, match="too large"):
        video.render_video(perf, tmp_path / "huge.gif", width=7680, height=4320, fps=240)
    assert list(tmp_path.iterdir()) == []


def test_bad_settings_are_refused(perf, tmp_path):
    with pytest.raises(ValueError, match="even"):
        video.render_video(perf, tmp_path / "x.mp4", width=161, height=90)
    with pytest.raises(ValueError, match="camera"):
        video.render_video(perf, tmp_path / "x.mp4", width=160, height=90, camera="drone")
    assert list(tmp_path.iterdir()) == []
    assert math.isfinite(video.video_frame_count(perf, 24))


def test_sound_and_picture_are_in_sync(tmp_path):
    """The impact's sound starts at the impact time in the decoded track: the AAC
    encoder's priming samples are skipped (the container's edit list), so picture frame
    k and sound sample k / fps * rate belong to the same instant."""
    import av

    p = make_performance(period=4.0)  # one impact, at 0.25 s
    out = tmp_path / "sync.mp4"
    video.render_video(p, out, audio=make_audio(p), width=160, height=90, fps=FPS)
    with av.open(str(out)) as c:
        x = np.concatenate([f.to_ndarray() for f in c.decode(audio=0)], axis=1)
    onset = int(np.argmax(np.abs(x).max(axis=0) > 0.05)) / 48000
    assert onset == pytest.approx(p.impacts[0].time_s, abs=0.002)


def test_audio_is_converted_one_aac_frame_at_a_time_with_silence_past_the_end():
    from percscore.video.encode import audio_chunk

    x = np.linspace(-1.5, 1.5, 2 * 2500).reshape(2500, 2)  # float64, partly out of range
    whole = np.clip(x.astype(np.float32), -1.0, 1.0).T       # the track as one planar array
    chunks = [audio_chunk(x, a, 1024) for a in range(0, 3072, 1024)]
    assert all(c.shape == (2, 1024) and c.dtype == np.float32 for c in chunks)
    joined = np.concatenate(chunks, axis=1)
    assert joined[:, :2500].tobytes() == np.ascontiguousarray(whole).tobytes()
    assert not joined[:, 2500:].any() and joined.max() == 1.0 and joined.min() == -1.0


def test_threaded_encoding_with_its_aac_thread_writes_the_same_file_as_inline(perf, audio, tmp_path):
    """Colour conversion + H.264 in one worker thread and AAC in another (ahead of the
    video) give the same bytes as encoding everything inline."""
    from fractions import Fraction

    from percscore.video.encode import Mp4Writer

    frames = [np.full((90, 160, 3), (k * 7) % 256, dtype=np.uint8) for k in range(25)]
    files = []
    for threaded in (False, True):
        out = tmp_path / f"t{int(threaded)}.mp4"
        w = Mp4Writer(out, 160, 90, Fraction(10), audio=audio, n_frames=len(frames), threaded=threaded)
        for f in frames:
            w.add(f)
        w.close()
        files.append(out.read_bytes())
    assert files[0] == files[1]
    _, info = decode(tmp_path / "t1.mp4")
    assert info["audio"]["codec"] == "aac" and abs(info["audio"]["duration_s"] - 2.5) <= 0.03


def test_a_failed_render_with_sound_stops_its_threads(perf, audio, tmp_path):
    import threading

    out = tmp_path / "broken.mp4"

    def progress(f: float) -> None:
        if f > 0.3:
            raise RuntimeError("stop")

    with pytest.raises(RuntimeError):
        video.render_video(perf, out, audio=audio, width=160, height=90, fps=10, progress=progress)
    assert list(tmp_path.iterdir()) == []
    assert not [t for t in threading.enumerate() if t.name in ("percscore-aac", "percscore-encode")]


def test_the_same_frames_encoded_again_and_again_give_one_file(tmp_path):
    """x264 is repeatable only without its macroblock tree: with it, on a CPU with
    AVX-512, the same 25 noisy 160x90 frames gave another file in about 2 encodes of 5
    (it reads memory it never wrote, and what was left there differs from encode to encode); 20 encodes then all but
    surely show one.  On other CPUs this passes either way."""
    from fractions import Fraction

    from percscore.video.encode import Mp4Writer

    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 256, (90, 160, 3), dtype=np.uint8) for _ in range(25)]
    first = tmp_path / "first.mp4"
    for k in range(20):
        out = first if k == 0 else tmp_path / f"again{k}.mp4"
        leftovers = np.full(1 << 22, k, dtype=np.uint8)  # memory the encoder may be given next
        del leftovers
        w = Mp4Writer(out, 160, 90, Fraction(10), n_frames=len(frames))
        for f in frames:
            w.add(f)
        w.close()
        assert len(decode(out)[0]) == len(frames)
        if k:
            assert mp4_difference(first, out) is None, f"encode {k}"
            out.unlink()
