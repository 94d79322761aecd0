"""A saved trajectory or performance (.npz) that is something else is named for what it is:
``FILE: error: ...``, a hint that says which command writes the right file, exit 1, no
traceback (numpy's own message for a non-archive is about pickles)."""

from __future__ import annotations

import zipfile

import pytest

from percscore.cli.main import main

SHORT = """tempo 120
meter 4/4
drum A 29in F2
mf
mode legato
drum A
R4 L R L |
"""


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("saved")
    score = d / "s.pscore"
    score.write_text(SHORT)
    assert main(["trajectory", str(score), "-o", str(d / "traj.npz")]) == 0
    assert main(["simulate", str(score), "-o", str(d / "perf.npz")]) == 0
    return d


@pytest.mark.parametrize("command", [["plot", "{f}", "-o", "{d}/p.png"], ["analyze", "{f}"]])
def test_a_trajectory_reader_names_what_it_was_given(saved, capsys, command):
    d = saved
    (d / "text.npz").write_text(SHORT)
    with zipfile.ZipFile(d / "other.npz", "w") as z:
        z.writestr("a.npy", b"not an array")
    cases = [
        ("text.npz", "not a readable percscore trajectory: not an .npz archive"),
        ("missing.npz", "no such trajectory file"),
        ("perf.npz", "a saved performance, not a trajectory"),
        ("other.npz", "not a readable percscore trajectory (it has no 't' array)"),
    ]
    for name, message in cases:
        f = d / name
        rc = main([a.format(f=f, d=d) for a in command])
        err = capsys.readouterr().err
        assert rc == 1, name
        assert err.startswith(f"{f}: error: {message}"), err
        assert "percscore trajectory FILE -o traj.npz" in err and "pickle" not in err and "Traceback" not in err
    assert main([a.format(f=d / "traj.npz", d=d) for a in command]) == 0


def test_a_performance_reader_given_a_trajectory_says_so(saved, capsys):
    rc = main(["video", str(saved / "traj.npz"), "-o", str(saved / "v.mp4")])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.startswith(f"{saved / 'traj.npz'}: error: a saved trajectory, not a performance")
    assert "'percscore plot' and 'percscore analyze' read it" in err and "percscore simulate FILE -o perf.npz" in err
    assert not (saved / "v.mp4").exists()
