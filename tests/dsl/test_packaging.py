"""The grammar is found from a source checkout and from a built wheel."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import percscore
from percscore.dsl import grammar

ROOT = Path(__file__).resolve().parents[2]


def test_grammar_found_in_the_checkout():
    if Path(percscore.__file__).resolve().parent != ROOT / "percscore":
        pytest.skip("percscore is not imported from this checkout")
    assert grammar.grammar_origin() == "repository"
    assert grammar.grammar_text() == (ROOT / "grammar" / "percscore.lark").read_text(encoding="utf-8")


def test_parser_is_cached():
    assert grammar.parser() is grammar.parser()


@pytest.mark.slow
def test_wheel_carries_the_grammar_and_the_loader_finds_it(tmp_path):
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(ROOT), "-w", str(tmp_path / "dist")]
    if importlib.util.find_spec("hatchling") is not None:
        cmd.insert(4, "--no-build-isolation")  # no download needed
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        pytest.fail(f"building the wheel failed:\n{r.stdout}\n{r.stderr}")
    (whl,) = (tmp_path / "dist").glob("percscore-*.whl")
    with zipfile.ZipFile(whl) as z:
        names = z.namelist()
        assert "percscore/_grammar/percscore.lark" in names
        assert z.read("percscore/_grammar/percscore.lark").decode() == (ROOT / "grammar" / "percscore.lark").read_text(encoding="utf-8")
        z.extractall(tmp_path / "site")
    # Import percscore from the unpacked wheel only (not from this checkout): the grammar
    # must come from the package data, and a score must compile with it.
    probe = (
        "import percscore, pathlib, sys\n"
        "from percscore.dsl import grammar, compile_file\n"
        "assert pathlib.Path(percscore.__file__).resolve().is_relative_to(pathlib.Path(sys.argv[1]).resolve()), percscore.__file__\n"
        "print(grammar.grammar_origin())\n"
        "print(len(compile_file(sys.argv[2]).strokes))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    r = subprocess.run([sys.executable, "-c", probe, str(tmp_path / "site"), str(ROOT / "examples" / "validation-legato.pscore")],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["package", "13"]
