"""``percscore video``: saved performance in, files out; bad input gives positioned errors."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from .conftest import decode
from PIL import Image

from percscore.cli.main import main


@pytest.fixture(scope="module")
def saved(perf, audio, tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    perf.save(d / "perf.npz")
    sf.write(d / "take.wav", audio.samples, audio.sample_rate)
    return d


def test_video_with_sound(saved, capsys):
    out = saved / "take.mp4"
    rc = main(["video", str(saved / "perf.npz"), "--audio", str(saved / "take.wav"), "-o", str(out),
               "--size", "160x90", "--fps", "15", "--camera", "side", "-q"])
    assert rc == 0
    frames, info = decode(out)
    assert len(frames) == 30 and (info["width"], info["height"]) == (160, 90) and info["rate"] == 15
    assert abs(info["audio"]["duration_s"] - 2.0) <= 1 / 15


def test_still_and_gif(saved):
    png = saved / "frame.png"
    assert main(["video", str(saved / "perf.npz"), "--still", "0.8", "-o", str(png), "--size", "320x180", "-q"]) == 0
    assert Image.open(png).size == (320, 180)
    gif = saved / "loop.gif"
    assert main(["video", str(saved / "perf.npz"), "--gif", "-o", str(gif), "--size", "160x90", "--fps", "5",
                 "-q"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 10


def test_color_by_mode_changes_the_markers(saved):
    a, b = saved / "loc.png", saved / "mode.png"
    for out, cb in ((a, "location"), (b, "mode")):
        assert main(["video", str(saved / "perf.npz"), "--still", "0.26", "-o", str(out), "--size", "320x180",
                     "--camera", "top", "--color-by", cb, "-q"]) == 0
    assert not np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b)))


@pytest.mark.parametrize("args, message", [
    (["missing.npz", "-o", "x.mp4"], "missing.npz: error: no such performance file"),
    (["{wav}", "-o", "x.mp4"], "not a readable percscore performance"),
    (["{perf}", "-o", "x.gif"], "output must end in .mp4"),
    (["{perf}", "--still", "1", "-o", "x.mp4"], "output must end in .png"),
    (["{perf}", "--still", "30", "-o", "x.png"], "past the performance's end"),
    (["{perf}", "--audio", "nope.wav", "-o", "x.mp4"], "nope.wav: error: no such audio file"),
    (["{perf}", "--audio", "{perf}", "-o", "x.mp4"], "cannot read audio"),
])
def test_bad_input_is_an_error_not_a_traceback(saved, capsys, monkeypatch, args, message):
    monkeypatch.chdir(saved)
    args = [a.format(perf=str(saved / "perf.npz"), wav=str(saved / "take.wav")) for a in args]
    rc = main(["video", *args, "-q"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert message in err and "Traceback" not in err
    assert not (saved / "x.mp4").exists() and not (saved / "x.png").exists()


@pytest.mark.parametrize("args", [["--size", "161x90"], ["--size", "big"], ["--fps", "0"], ["--still", "-1"],
                                  ["--camera", "drone"]])
def test_bad_usage_exits_2(saved, args):
    with pytest.raises(SystemExit) as e:
        main(["video", str(saved / "perf.npz"), *args])
    assert e.value.code == 2


def test_default_output_is_named_after_the_performance(saved, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    assert main(["video", str(saved / "perf.npz"), "--still", "0.5", "--size", "160x90", "-q"]) == 0
    assert (tmp_path / "perf.png").is_file()
