"""Every example compiles, and its compiled JSON matches the committed golden file.

Regenerate after a deliberate change with ``pytest tests/dsl --update-goldens`` and
review the diff.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from percscore import pipeline
from percscore.cli.commands.compile import compiled_text as document_text

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
GOLDENS = ROOT / "tests" / "goldens" / "compiled"

EXAMPLE_FILES = sorted(EXAMPLES.glob("*.pscore"))


def compiled_text(path: Path) -> str:
    # Compile with the repository as the working folder, so paths in the document are
    # the repository-relative ones a user would type ("examples/...").
    old = os.getcwd()
    os.chdir(ROOT)
    try:
        tl = pipeline.compile_file(path.relative_to(ROOT))
        return document_text(tl)
    finally:
        os.chdir(old)


def test_there_are_examples():
    names = {p.stem for p in EXAMPLE_FILES}
    for required in ("validation-legato", "validation-tenuto", "validation-accent",
                     "validation-vertical-accent", "validation-staccato", "legato-rim",
                     "accel-decel-legato", "location-study"):
        assert required in names


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_example_matches_golden(path: Path, update_goldens: bool):
    text = compiled_text(path)
    golden = GOLDENS / f"{path.stem}.json"
    if update_goldens:
        golden.write_text(text, encoding="utf-8")
        return
    assert golden.exists(), f"no golden for {path.name}; run pytest --update-goldens"
    want = golden.read_text(encoding="utf-8")
    if text != want:
        got, exp = json.loads(text), json.loads(want)
        units_only = {k: v for k, v in got.items() if k != "units"} == {k: v for k, v in exp.items() if k != "units"}
        where = ("only its gesture units differ (the planner changed?)" if units_only
                 else "its timeline differs")
        pytest.fail(f"{path.name} compiles differently from its golden: {where}; if intended, "
                    "run pytest tests/dsl/test_goldens.py --update-goldens and review the diff")


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_example_has_a_teaching_header(path: Path):
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first.startswith("# ") and len(first) > 20


def test_every_golden_has_an_example():
    stems = {p.stem for p in EXAMPLE_FILES}
    orphans = [g.name for g in GOLDENS.glob("*.json") if g.stem not in stems]
    assert not orphans, f"goldens without an example: {orphans}"
