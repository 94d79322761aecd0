"""The gesture commands end to end: trajectory, plot, analyze, library import/info,
and the plan goldens (the compiled document's ``units``) of every example."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from percscore import pipeline
from percscore.cli.main import main
from percscore.io import canonical_json

from .gesture_helpers import EXAMPLES, ROOT

GOLDENS = ROOT / "tests" / "gestures" / "goldens"
LEGATO = str(ROOT / "examples" / "validation-legato.pscore")


def test_trajectory_command_writes_the_documented_arrays(tmp_path, capsys):
    out = tmp_path / "t.npz"
    assert main(["trajectory", LEGATO, "-o", str(out)]) == 0
    with np.load(out) as z:
        T = len(z["t"])
        assert z["tip"].shape == (2, T, 3) and z["vel"].shape == (2, T, 3)
        assert [str(h) for h in z["hands"]] == ["R", "L"]
        assert len(z["impact_t"]) == 13 and set(map(str, z["impact_hand"])) == {"R", "L"}
        assert np.allclose(np.diff(z["t"]), 1 / 250)
    first = out.read_bytes()
    assert main(["trajectory", LEGATO, "-o", str(out)]) == 0
    assert out.read_bytes() == first  # deterministic
    assert "13 impacts" in capsys.readouterr().err


def test_plot_is_deterministic_and_dateless(tmp_path):
    a, b, s = tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.svg"
    assert main(["plot", LEGATO, "-o", str(a)]) == 0
    assert main(["plot", LEGATO, "-o", str(b)]) == 0
    assert a.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and a.read_bytes() == b.read_bytes()
    assert main(["plot", LEGATO, "-o", str(s), "--from", "1", "--to", "5"]) == 0
    text = s.read_text()
    assert "<dc:date>" not in text and "legato" in text


def test_analyze_json_on_the_bundled_library(capsys):
    assert main(["analyze", "--json", "--repeats", "3"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["grip_accuracy"] >= 0.97
    assert set(r["mode_accuracy"]) == {"french", "german"} and min(r["mode_accuracy"].values()) >= 0.9
    assert {"svm_grips", "svm_modes_french", "svm_modes_german", "knn_grips"} <= set(r["confusion"])
    # the German grip holds TAB 4.3's mean height; the French one is §1's (lower)
    assert r["stats"]["german"]["M"] == pytest.approx(0.9, abs=0.05)
    assert r["stats"]["french"]["M"] > r["stats"]["german"]["M"]
    assert main(["analyze", "--repeats", "2"]) == 0
    text = capsys.readouterr().out
    assert "TAB 4.5" in text and "TAB 4.9" in text and "vertical-accent" in text


def test_analyze_a_trajectory(tmp_path, capsys):
    out = tmp_path / "t.npz"
    assert main(["trajectory", str(ROOT / "examples" / "validation-staccato.pscore"), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["analyze", str(out), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert set(r["stats"]) == {"R", "L"}
    modes = [d["mode"] for d in r["strokes"]]
    assert len(modes) == 11 and modes.count("staccato") >= 10


def test_library_import_and_info(tmp_path, capsys):
    from .test_mocap import known_take, write_c3d

    r_pos, _ = known_take("german", "tenuto", "R", 8, 9)
    path = tmp_path / "german_tenuto_rim.c3d"
    write_c3d(path, {"RTIP": r_pos})
    lib = tmp_path / "m.lib"
    assert main(["library", "import", str(path), "-o", str(lib)]) == 0
    assert "1 takes, 6 units" in capsys.readouterr().err
    assert main(["library", "info", str(lib), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["counts"] == {"german/tenuto/rim/R": 6} and info["rate_hz"] == 250
    assert main(["library", "info"]) == 0
    assert "576 units" in capsys.readouterr().out
    # a one-label library still analyses: statistics, no recognition to run
    assert main(["analyze", str(lib), "--json", "--repeats", "2"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["grip_accuracy"] is None and r["mode_accuracy"] == {} and set(r["stats"]) == {"german"}


def test_bad_input_is_a_positioned_error(tmp_path, capsys):
    score = tmp_path / "jump.pscore"
    score.write_text('title "jump"\ngrip french\ntempo 240\nmeter 4/4\ndrum low 32in D2\ndrum high 23in A3\n'
                     "R16@low R16@high" + " R" * 14 + " |\n")
    assert main(["trajectory", str(score), "-o", str(tmp_path / "x.npz")]) == 1
    err = capsys.readouterr().err
    assert f"{score}:7:9: error: hand R must move" in err and "Traceback" not in err
    assert "R16@low R16@high" in err and "\n            ^" in err  # the source line and a caret
    assert not (tmp_path / "x.npz").exists()
    assert main(["library", "info", str(tmp_path / "nope.lib")]) == 1
    assert "cannot open gesture library" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["library", "info", "{f}"], ["analyze", "{f}"],
                                     ["trajectory", "{score}", "-o", "{d}/t.npz", "--library", "{f}"]])
def test_a_library_that_is_not_one_is_named_so(tmp_path, capsys, command):
    score = tmp_path / "s.pscore"
    score.write_text("mf\nR4 L R L |\n")
    f = tmp_path / "notes.lib"
    f.write_text("R4 L R L |\n")   # text, not an archive: numpy would read it as a pickle
    assert main([a.format(f=f, score=score, d=tmp_path) for a in command]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{f}: error: cannot read gesture library: not an .npz archive"), err
    assert "percscore library import" in err and "pickle" not in err and "Traceback" not in err
    assert not (tmp_path / "t.npz").exists()


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_plan_golden(path, update_goldens):
    """The compiled document's units (chosen unit and span per stroke) are pinned."""
    old = os.getcwd()
    os.chdir(ROOT)
    try:
        tl = pipeline.compile_file(path.relative_to(ROOT))
        plan, _ = pipeline.plan(tl)
    finally:
        os.chdir(old)
    text = canonical_json(pipeline.compiled_document(tl, plan)["units"])
    golden = GOLDENS / f"{path.stem}.units.json"
    if update_goldens:
        GOLDENS.mkdir(exist_ok=True)
        golden.write_text(text, encoding="utf-8")
        return
    assert golden.exists(), f"no plan golden for {path.name}; run pytest tests/gestures --update-goldens"
    assert text == golden.read_text(encoding="utf-8")
