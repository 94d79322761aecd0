"""Syntax highlighting of the .pscore notation, without tree-sitter.

The editor asks :func:`highlight_line` for the styled spans of one source line.  A line is
scanned with regular expressions that mirror the terminals of ``grammar/percscore.lark``;
a stroke token such as ``>R8c@A!ff`` is split into its fields (mode, hand, duration,
location, drum, dynamic) so each gets its own style.  Notation is whitespace-insensitive,
but tokens never span lines (strings and comments end at the newline), so a per-line scan
sees every token whole; the only context kept is "the previous keyword", which tells a
tempo value (``tempo 80``) from a duration-only stroke (``8``).

The scanner never fails: text it does not recognise is left unstyled (or marked
``invalid`` when it cannot be any token), because the composer is in the middle of typing.
"""

from __future__ import annotations

import re
from typing import NamedTuple

#: Highlight names, mapped to styles by the editor's theme (see ``editor.py``).
STYLE_NAMES: tuple[str, ...] = (
    "comment", "string", "keyword", "directive", "value", "name", "barline", "bracket",
    "rest", "mode", "hand.R", "hand.L", "duration", "location", "drum", "dynamic", "invalid",
)
#: Names the editor adds on top, where the checker reported a problem.
PROBLEM_NAMES: tuple[str, ...] = ("problem.error", "problem.warning")

# Header keywords and the ones that open a block (grammar: header, include, pattern_def,
# repeat, tuplet, roll).  Highlighted as "keyword".
KEYWORDS = frozenset({
    "title", "composer", "meter", "tempo", "seed", "performer", "setup", "library", "include",
    "pattern", "repeat", "tuplet", "triplet", "roll", "height", "mass",
})
# Directives that change defaults from here on (grammar: directive), and their helper words.
DIRECTIVES = frozenset({
    "mode", "location", "dynamic", "drum", "grip", "sticking",
    "accel", "rit", "cresc", "dim", "to", "over", "at", "bars", "bar", "beats", "beat",
    "linear", "exp",
})
DYNAMIC_WORDS = frozenset({"pp", "p", "mp", "mf", "f", "ff"})

# Keywords after which the next token is a number-like value, not a stroke: ``tempo 80``,
# ``seed 7``, ``repeat 4``, ``accel 80 to 120 over 4 bars``, ``roll R2 at 32``.
_VALUE_AFTER = frozenset({"tempo", "meter", "seed", "repeat", "tuplet", "over", "to", "at",
                          "accel", "rit", "height", "mass"})

# ``mode staccato``, ``location rim``, ``grip german``: the argument takes the style of what
# it sets, so a directive reads like the stroke fields it stands for.
_ARG_STYLE = {"mode": "mode", "location": "location", "dynamic": "dynamic", "grip": "mode",
              "setup": "value"}

# A stroke: [mode][hand][duration][location][@drum][!dynamic] (grammar terminal STROKE).
_STROKE = re.compile(
    r"(?P<mode>[~\-^>.*])?(?P<hand>[RL])?(?P<dur>[0-9]+\.*)?(?P<loc>[a-z])?"
    r"(?P<drum>@[A-Za-z_][A-Za-z0-9_]*)?(?P<dyn>![A-Za-z]+)?\Z"
)
_REST = re.compile(r"z[0-9]*\.*\Z")
_NUMBERISH = re.compile(r"([0-9]+\.*=)?[0-9]+(\.[0-9]+)?(in|/s|/[0-9]+|:[0-9]+)?\Z")
_SIZE = re.compile(r"[0-9]+in\Z")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_#]*(-[A-Za-z0-9_]+)*\Z")
# One lexical piece of a line: a string, a comment (to the end of the line), a brace, a
# barline, or a run of anything else up to whitespace/brace/bar/quote/comment.
_PIECE = re.compile(r'"[^"\n]*"?|#.*|[{}]|\||[^\s{}|"#]+')


class Span(NamedTuple):
    """A styled span of one line: ``[start, end)`` in characters (not bytes), and a name."""

    start: int
    end: int
    name: str


def _stroke_spans(tok: str, at: int) -> list[Span] | None:
    m = _STROKE.match(tok)
    if not m or not (m.group("mode") or m.group("hand") or m.group("dur")):
        return None
    out = []
    for group in ("mode", "hand", "dur", "loc", "drum", "dyn"):
        if m.group(group):
            name = {"dur": "duration", "loc": "location", "dyn": "dynamic"}.get(group, group)
            if group == "hand":
                name = f"hand.{m.group('hand')}"
            out.append(Span(at + m.start(group), at + m.end(group), name))
    return out


def highlight_line(line: str) -> list[Span]:
    """Styled spans of one line of a .pscore score, in order, non-overlapping."""
    spans: list[Span] = []
    after: str | None = None  # the keyword just before, for context
    drum_state = ""  # where we are in ``drum A`` (a change) or ``drum A 29in F2`` (a declaration)
    for m in _PIECE.finditer(line):
        tok, a, b = m.group(), m.start(), m.end()
        if tok.startswith("#"):
            spans.append(Span(a, b, "comment"))
            break
        if tok.startswith('"'):
            spans.append(Span(a, b, "string"))
        elif tok in "{}":
            spans.append(Span(a, b, "bracket"))
        elif tok == "|":
            spans.append(Span(a, b, "barline"))
        elif drum_state == "name" and _WORD.match(tok):
            spans.append(Span(a, b, "drum"))
            drum_state = "size"
            continue
        elif drum_state == "size" and _SIZE.match(tok):
            spans.append(Span(a, b, "value"))
            drum_state = "pitch"
            continue
        elif drum_state == "pitch" and _WORD.match(tok):
            spans.append(Span(a, b, "value"))
            drum_state = ""
            continue
        elif tok in KEYWORDS:
            spans.append(Span(a, b, "keyword"))
        elif tok in DIRECTIVES:
            spans.append(Span(a, b, "directive"))
            if tok == "drum":
                drum_state = "name"
                after = tok
                continue
        elif after == "sticking" and tok in ("R", "L"):
            spans.append(Span(a, b, f"hand.{tok}"))
        elif after in _ARG_STYLE and _WORD.match(tok):
            spans.append(Span(a, b, _ARG_STYLE[after]))
        elif after in _VALUE_AFTER and _NUMBERISH.match(tok):
            spans.append(Span(a, b, "value"))
        elif tok in DYNAMIC_WORDS:
            spans.append(Span(a, b, "dynamic"))
        elif _REST.match(tok):
            spans.append(Span(a, b, "rest"))
        elif (parts := _stroke_spans(tok, a)) is not None:
            spans.extend(parts)
        elif _NUMBERISH.match(tok):
            spans.append(Span(a, b, "value"))
        elif _WORD.match(tok):
            spans.append(Span(a, b, "name"))
        else:
            spans.append(Span(a, b, "invalid"))
        drum_state = ""
        after = tok
    return spans
