"""Fixtures for the video tests: analytic performances (tests/video/synthetic.py), small
rendered videos decoded with PyAV, and (once the simulator exists) a real performance."""

from __future__ import annotations

from pathlib import Path

import av
import numpy as np
import pytest

from .synthetic import make_audio, make_performance

from percscore import video

SMALL = (320, 180)
FPS = 30


def decode(path: Path) -> tuple[list[np.ndarray], dict]:
    """All video frames of a file as RGB arrays, plus stream facts."""
    frames = []
    with av.open(str(path)) as c:
        vs = c.streams.video[0]
        info = {"width": vs.codec_context.width, "height": vs.codec_context.height, "rate": vs.average_rate,
                "codec": vs.codec_context.name, "pix_fmt": vs.codec_context.pix_fmt,
                "video_s": float(vs.duration * vs.time_base) if vs.duration else None, "audio": None}
        if c.streams.audio:
            a = c.streams.audio[0]
            info["audio"] = {"codec": a.codec_context.name, "rate": a.rate, "channels": a.codec_context.channels,
                             "duration_s": float(a.duration * a.time_base)}
        for f in c.decode(video=0):
            frames.append(f.to_ndarray(format="rgb24"))
    return frames, info


@pytest.fixture(scope="session")
def perf():
    return make_performance()


@pytest.fixture(scope="session")
def audio(perf):
    return make_audio(perf)


@pytest.fixture(scope="session")
def top_video(perf, audio, tmp_path_factory):
    """The synthetic performance, top camera, 320x180 at 30 fps, with sound: (path, frames, info)."""
    out = tmp_path_factory.mktemp("video") / "top.mp4"
    video.render_video(perf, out, audio=audio, width=SMALL[0], height=SMALL[1], fps=FPS, camera="top")
    frames, info = decode(out)
    return out, frames, info
