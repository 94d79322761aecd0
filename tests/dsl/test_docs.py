"""Every notation example in docs/notation.md and docs/techniques.md compiles, and every
construct is documented."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from percscore import dsl

ROOT = Path(__file__).resolve().parents[2]
# The notation reference is two pages: the core, and the techniques (flams, muta, damp, ...).
DOC = "\n".join((ROOT / "docs" / page).read_text(encoding="utf-8")
                for page in ("notation.md", "techniques.md"))
BLOCKS = re.findall(r"```pscore\n(.*?)```", DOC, re.S)


def test_the_doc_has_examples():
    assert len(BLOCKS) >= 10


@pytest.mark.parametrize("k", range(len(BLOCKS)))
def test_doc_example_compiles(k):
    t = dsl.compile_text(BLOCKS[k], "doc.pscore", base_dir=ROOT / "examples")
    assert t.strokes


def test_every_grammar_keyword_is_documented():
    grammar = (ROOT / "grammar" / "percscore.lark").read_text(encoding="utf-8")
    keywords = set(re.findall(r'"([a-z]+)"', grammar))
    keywords |= {w for alt in re.findall(r"/\(([a-z|]+)\)\(\?!", grammar) for w in alt.split("|")}
    missing = sorted(k for k in keywords if f"`{k}" not in DOC and f" {k} " not in DOC)
    assert not missing, f"undocumented keywords: {missing}"
