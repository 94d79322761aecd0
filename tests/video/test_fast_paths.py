"""The speed paths of the video stage give the pictures and files of the plain ones.

Back-face culling needs outward-wound closed solids; the encoder's pooled frames are
filled in place by the renderer (rows padded where the width needs it).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from percscore import video
from percscore.video import meshes
from percscore.video.encode import Mp4Writer

from .conftest import decode


@pytest.mark.parametrize("make", [meshes.unit_sphere, meshes.unit_cylinder, meshes.unit_cube])
def test_unit_primitives_are_closed_and_wound_outward(make):
    tri = make().reshape(-1, 3, 9)[:, :, 0:3].astype(np.float64)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (np.linalg.norm(n, axis=1) > 1e-9).all()  # no zero-area triangle left
    assert (np.einsum("ij,ij->i", n, tri.mean(axis=1)) > 0).all()  # all face away from the centre
    # Closed: every edge is shared by exactly two triangles, once in each direction.
    key = {tuple(np.round(p, 6)) for p in tri.reshape(-1, 3)}
    index = {k: i for i, k in enumerate(sorted(key))}
    ids = np.array([[index[tuple(np.round(p, 6))] for p in t] for t in tri])
    edges = [(a, b) for t in ids for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))]
    assert len(set(edges)) == len(edges)
    assert set(edges) == {(b, a) for a, b in edges}


def test_a_capsule_cap_is_the_outer_half_of_the_sphere_wound_outward():
    cap = meshes.unit_hemisphere().reshape(-1, 3, 9)[:, :, 0:3].astype(np.float64)
    sphere = {tuple(np.round(p, 6)) for p in meshes.unit_sphere()[:, 0:3].astype(np.float64)}
    assert {tuple(np.round(p, 6)) for p in cap.reshape(-1, 3)} == {p for p in sphere if p[2] >= -1e-9}
    assert (cap[:, :, 2] >= -1e-6).all()
    n = np.cross(cap[:, 1] - cap[:, 0], cap[:, 2] - cap[:, 0])
    assert (np.einsum("ij,ij->i", n, cap.mean(axis=1)) > 0).all()


def test_culled_body_looks_as_drawn_without_culling(perf):
    """The culled faces were all hidden: the same frame drawn with culling switched off
    (every face drawn) differs in no pixel but ties between touching solids."""
    with video.Renderer(video.Scene(perf), 320, 180, "front") as r:
        culled = [r.frame(t).copy() for t in (0.1, 0.6, 1.3)]
        r.cull = False
        full = [r.frame(t).copy() for t in (0.1, 0.6, 1.3)]
    for a, b in zip(culled, full):
        d = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
        assert (d > 0).sum() <= 3
    assert any(np.abs(a.astype(int) - culled[0]).max() > 30 for a in culled[1:])  # the frames do move


@pytest.mark.parametrize("width", [320, 322])  # 322 * 4 bytes: PyAV pads the rows
def test_frames_drawn_into_the_encoders_buffer_match_the_renderers(perf, tmp_path, width):
    times = [0.0, 0.4, 0.9, 1.5]
    files = []
    with video.Renderer(video.Scene(perf), width, 180, "side") as r:
        own = [r.frame(t).copy() for t in times]
        for in_place in (False, True):
            out = tmp_path / f"w{width}-{int(in_place)}.mp4"
            w = Mp4Writer(out, width, 180, Fraction(10), n_frames=len(times))
            for t, ref in zip(times, own):
                if in_place:
                    buf = w.buffer()
                    assert buf.shape == (180, width, 4)
                    r.frame(t, out=buf)
                    assert np.array_equal(buf[:, :, 0:3], ref)
                    w.push()
                else:
                    w.add(r.frame(t))
            w.close()
            files.append(out.read_bytes())
    assert files[0] == files[1]
    frames, info = decode(tmp_path / f"w{width}-1.mp4")
    assert len(frames) == len(times) and info["width"] == width
    # H.264 at CRF 20 keeps the picture: mean error of a few levels at most.
    assert all(np.abs(f.astype(int) - ref.astype(int)).mean() < 3 for f, ref in zip(frames, own))


def _rgb_of_ycbcr(luma: np.ndarray, chroma: np.ndarray) -> np.ndarray:
    """swscale's BT.709 conversion of Y' (H, W) and Cb, Cr (H, W, 2) planes (nv24) to RGB."""
    import av

    h, w = luma.shape
    f = av.VideoFrame(w, h, "nv24")
    y, uv = f.planes
    np.ndarray((h, w), np.uint8, buffer=y, strides=(y.line_size, 1))[...] = luma
    np.ndarray((h, w, 2), np.uint8, buffer=uv, strides=(uv.line_size, 2, 1))[...] = chroma
    return f.reformat(format="rgb24", src_colorspace="ITU709", dst_colorspace="ITU709").to_ndarray()


def test_the_encoders_ycbcr_frames_are_the_rgb_pictures(perf):
    """A yuv renderer draws the same pictures in BT.709 Y'CbCr: converted back to RGB by
    FFmpeg they match the RGB renderer's to within the rounding of two 8-bit conversions."""
    with video.Renderer(video.Scene(perf), 320, 180, "front") as r, \
            video.Renderer(video.Scene(perf), 320, 180, "front", ctx=r.ctx, yuv=True) as y:
        for t in (0.2, 0.9, 1.6):
            rgb = r.frame(t, out=np.empty((180, 320, 3), np.uint8)).astype(float)
            back = _rgb_of_ycbcr(*y.frame(t)).astype(float)
            mse = ((rgb - back) ** 2).mean()
            assert 10 * np.log10(255 ** 2 / mse) > 45
            assert np.abs(rgb - back).max() <= 8
    # The clear colour as the shaders would write it: FFmpeg's conversion of the background.
    import av

    from percscore.video import shaders, video_constants as C

    rgb8 = np.round(np.array(C.BACKGROUND) * 255)
    px = np.full((2, 2, 3), rgb8, np.uint8)
    ref = av.VideoFrame.from_ndarray(px, format="rgb24").reformat(format="yuv444p", dst_colorspace="ITU709").to_ndarray()
    ours = np.array(shaders.ycbcr_color(rgb8 / 255)) * 255
    assert np.abs(ours - ref[:, 0, 0]).max() <= 1  # to_ndarray gives the planes first


def test_ycbcr_fragment_wants_one_colour_output():
    from percscore.video import shaders

    with pytest.raises(ValueError, match="f_color"):
        shaders.ycbcr_fragment("#version 330\nout vec4 colour;\nvoid main() { colour = vec4(1.0); }\n")


def test_a_yuv_renderer_reads_into_padded_encoder_planes(perf, tmp_path):
    with video.Renderer(video.Scene(perf), 322, 180, "top", yuv=True) as r:
        own = [p.copy() for p in r.frame(0.7)]
        w = Mp4Writer(tmp_path / "p.mp4", 322, 180, Fraction(10), n_frames=1)
        luma, chroma = w.buffer("nv24")
        assert not luma.flags.c_contiguous or not chroma.flags.c_contiguous  # rows padded
        r.frame(0.7, out=(luma, chroma))
        assert np.array_equal(luma, own[0]) and np.array_equal(chroma, own[1])
        w.push()
        w.close()
    frames, _ = decode(tmp_path / "p.mp4")
    assert len(frames) == 1


def test_an_mp4_drawn_in_ycbcr_decodes_to_the_rgb_pictures(perf, tmp_path):
    out = tmp_path / "v.mp4"
    video.render_video(perf, out, width=320, height=180, fps=10, camera="side")
    frames, info = decode(out)
    assert info["pix_fmt"] == "yuv420p" and len(frames) == video.video_frame_count(perf, 10)
    with video.Renderer(video.Scene(perf), 320, 180, "side") as r:
        for k in (3, 11, 17):
            ref = r.frame(k / 10).astype(float)
            mse = ((frames[k].astype(float) - ref) ** 2).mean()
            assert 10 * np.log10(255 ** 2 / mse) > 30  # H.264 at CRF 20 plus 4:2:0 chroma
            assert np.abs(frames[k].astype(float) - ref).mean() < 2.5
