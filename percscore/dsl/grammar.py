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


def build_parser(transformer: lark.Transformer | None = None) -> lark.Lark:
    """An LALR parser with a contextual lexer.

    With ``transformer`` it runs inline (lark calls it at each reduction, no tree is built:
    about twice as fast, which matters for a file of 10⁵ tokens); without, it returns a
    parse tree with source positions on every node (for debugging the grammar).
    """
    return lark.Lark(grammar_text(), parser="lalr", lexer="contextual", maybe_placeholders=True,
                     propagate_positions=transformer is None, transformer=transformer)


@functools.lru_cache(maxsize=1)
def parser() -> lark.Lark:
    """The cached tree-building parser (see :func:`build_parser`)."""
    return build_parser()
