"""Find ``percscore.lark`` and build the (cached) lark parser.

The grammar lives at the repository's top level (``grammar/percscore.lark``); a built
wheel carries it as package data ``percscore/_grammar/percscore.lark`` (see
pyproject.toml's force-include).  Package data is looked for first, so an installed wheel
never depends on a source checkout.
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import lark

GRAMMAR_NAME = "percscore.lark"


def grammar_text() -> str:
    """The grammar's source text (package data first, else the repository's file)."""
    try:
        res = resources.files("percscore").joinpath("_grammar", GRAMMAR_NAME)
        if res.is_file():
            return res.read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError, NotADirectoryError):
        pass
    repo = Path(__file__).resolve().parents[2] / "grammar" / GRAMMAR_NAME
    return repo.read_text(encoding="utf-8")


def grammar_origin() -> str:
    """Where the grammar was found: "package" or "repository" (for tests and --version)."""
    res = resources.files("percscore").joinpath("_grammar", GRAMMAR_NAME)
    return "package" if res.is_file() else "repository"


@functools.lru_cache(maxsize=1)
def parser() -> lark.Lark:
    """The LALR parser with a contextual lexer and source positions on every node."""
    return lark.Lark(grammar_text(), parser="lalr", lexer="contextual", propagate_positions=True,
                     maybe_placeholders=True)
