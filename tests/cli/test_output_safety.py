"""Outputs that cannot be written are refused before any work, and nothing but a regular
file is ever replaced: ``FILE: error: cannot write here: why``, exit 1, no traceback.
A command that reads a saved performance says what it was given instead."""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

import pytest

from percscore.cli.main import main

MUSIC = "R4 L R L |\n"


@pytest.fixture
def score(tmp_path: Path) -> Path:
    p = tmp_path / "ok.pscore"
    p.write_text(MUSIC)
    return p


def run(capsys, *argv) -> tuple[int, str]:
    rc = main([str(a) for a in argv])
    return rc, capsys.readouterr().err


def test_a_folder_that_is_a_file_is_refused_before_the_simulation(capsys, score, tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    out = tmp_path / "notes.txt" / "perf.npz"
    rc, err = run(capsys, "simulate", score, "-o", out)
    assert rc == 1
    assert err.startswith(f"{out}: error: cannot write here: {tmp_path / 'notes.txt'} is a file, not a folder")
    assert "physics" not in err and "Traceback" not in err          # refused before simulating
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_a_folder_given_for_a_file_is_refused(capsys, score, tmp_path):
    rc, err = run(capsys, "compile", score, "-o", tmp_path)
    assert rc == 1 and "cannot write here: it is a folder" in err and "hint: give the name of a file" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.pscore"]


def test_a_named_pipe_is_refused_and_stays_a_pipe(capsys, score, tmp_path):
    pipe = tmp_path / "out.json"
    os.mkfifo(pipe)
    rc, err = run(capsys, "compile", score, "-o", pipe)
    assert rc == 1 and "cannot write here: it is a named pipe" in err
    assert stat.S_ISFIFO(os.stat(pipe).st_mode)                      # not renamed over


def test_every_output_option_is_checked(capsys, score, tmp_path):
    (tmp_path / "f").write_text("")
    rc, err = run(capsys, "render", score, "-o", tmp_path / "ok.wav", "--impacts", tmp_path / "f" / "i.json")
    assert rc == 1 and err.startswith(f"{tmp_path / 'f' / 'i.json'}: error: cannot write here")
    assert not (tmp_path / "ok.wav").exists()


def test_a_report_folder_that_is_a_file_is_refused(capsys, score, tmp_path):
    rc, err = run(capsys, "evaluate", score, "-o", score, "-q")
    assert rc == 1 and "cannot write here: it is a file" in err and "hint: give a folder" in err
    assert score.read_text() == MUSIC


@pytest.mark.skipif(not sys.platform.startswith("linux") or not Path("/proc/self").exists(), reason="needs /proc")
def test_a_virtual_file_system_is_refused_whatever_the_permissions_say(capsys, score):
    # /proc takes no new files, even from root (to whom every permission bit says yes)
    rc, err = run(capsys, "compile", score, "-o", "/proc/percscore-out.json")
    assert rc == 1 and "cannot write here: no file can be made in /proc" in err


def test_missing_folders_are_created_and_the_file_written(capsys, score, tmp_path):
    out = tmp_path / "new" / "deeper" / "t.json"
    rc, err = run(capsys, "compile", score, "-o", out)
    assert rc == 0, err
    assert out.read_text().startswith("{")
    assert [p.name for p in out.parent.iterdir()] == ["t.json"]      # no probe or part file left


@pytest.mark.parametrize("command", [("video",), ("synth", "-o", "out.wav")])
def test_a_score_given_for_a_saved_performance_says_so(capsys, score, tmp_path, command):
    rc, err = run(capsys, command[0], score, *[tmp_path / a if a.endswith(".wav") else a for a in command[1:]])
    assert rc == 1
    assert err.startswith(f"{score}: error: a score, not a saved performance")
    assert "percscore render FILE -o out.mp4" in err and "pickle" not in err


def test_a_file_that_is_no_archive_is_not_a_performance(capsys, tmp_path):
    bad = tmp_path / "perf.npz"
    bad.write_text("not numpy")
    rc, err = run(capsys, "video", bad)
    assert rc == 1 and "not a readable percscore performance: not an .npz archive" in err and "--perf perf.npz" in err


@pytest.mark.skipif(not hasattr(__import__("resource"), "RLIMIT_FSIZE") or not hasattr(__import__("signal"), "SIGXFSZ"),
                    reason="needs RLIMIT_FSIZE")
@pytest.mark.parametrize("command, out, why", [
    (("compile", "s.pscore"), "t.json", "File too large"),
    (("render", "s.pscore", "-q"), "t.wav", "the system refused to write it"),   # libsndfile's own error
])
def test_a_write_the_system_cuts_short_is_an_error_and_leaves_nothing(tmp_path, command, out, why):
    """A file-size limit (what a full disk or a quota looks like to the writer: the write
    fails) while the output is written: a clear error, exit 1, no half file."""
    import resource
    import signal
    import subprocess

    (tmp_path / "s.pscore").write_text(MUSIC * (50 if command[0] == "compile" else 1))

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # the write fails (EFBIG) instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))

    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("PERCSCORE_DEBUG", None)
    r = subprocess.run([sys.executable, "-m", "percscore", *command, "-o", out], cwd=tmp_path,
                       capture_output=True, text=True, env=env, preexec_fn=limit, timeout=120)
    assert r.returncode == 1, r.stderr
    assert f"{out}: error: cannot write here: {why}" in r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.pscore"]
