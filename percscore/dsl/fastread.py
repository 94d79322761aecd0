"""A fast reader for well-formed scores: the same AST as the lark parser, ~10x sooner.

lark's LALR parser with its inline transformer costs ~30 µs a token, which is most of
the time of compiling a long written-out score.  This reader is a hand-written
recursive descent over the same grammar (grammar/percscore.lark) that lexes exactly as
lark's contextual lexer does (the same terminal regexes, taken from the built lark
parser, tried in lark's priority order in each parser state) and builds the same nodes
with the same spans as ``parser._Builder``.

It only ever *accepts*: at the first thing it is not sure of — a syntax error, a rare
construct written oddly, two tokens written together where a keyword or number could run
on — it gives up (returns None) and ``parse_text`` parses the file with lark, which
reports every problem with its recovery and messages.  Mistakes inside a stroke or a
rest (``R5``, ``z.``: the usual typo in a long score) it reports itself, through the
builder's own code, so a typo does not cost a lark parse of the whole file.  Its output
for any input is lark's own result (items and diagnostics) or nothing;
tests/dsl/test_fastread.py holds it to that on the examples, on generated scores and on
random token soup.
"""

from __future__ import annotations

import functools
import re
from fractions import Fraction
from typing import Callable

from percscore.dsl import ast
from percscore.dsl.constants import LOCATION_LETTERS, MODE_SYMBOLS, NOTE_VALUES
from lark import Token

from percscore.dsl.parser import _CONTEXT, _STROKE_RE, _Builder, _Context, _parser, note_value_q
from percscore.dsl.report import Reporter
from percscore.types import DYNAMICS

# Whitespace and comments (lark's %ignore WS and COMMENT).
_SKIP = re.compile(r"(?:[ \t\f\r\n]+|#[^\n]*)*")
# What may directly follow a token without changing how lark splits the text: the end,
# whitespace, a comment, or a one-character punctuation token.
_END_OK = frozenset(" \t\f\r\n#|{}")
_BLANK = frozenset(" \t\f\r\n#")  # what starts a separator
# Keywords that start an item (the string terminals lark accepts where an item may begin;
# there a WORD equal to one of them is that keyword, any other word is a WORD).
_ITEM_KEYWORDS = frozenset((
    "title", "composer", "meter", "tempo", "drum", "seed", "performer", "setup", "library",
    "include", "mode", "location", "dynamic", "grip", "sticking", "roll", "repeat", "tuplet",
    "triplet", "pattern"))
_DIRECTIVES = frozenset(("mode", "location", "dynamic", "grip", "sticking"))


_BUILDER = _Builder()  # for the mistakes: its messages, reported as the lark parse would


class _GiveUp(Exception):
    """Not sure this reads as lark would read it: let lark parse the file."""


@functools.lru_cache(maxsize=1)
def _terminals() -> dict[str, Callable]:
    """The grammar's regex terminals as compiled ``match`` methods (from lark itself)."""
    out = {}
    for t in _parser().terminals:
        if type(t.pattern).__name__ == "PatternRE" and not t.pattern.flags:
            out[t.name] = re.compile(t.pattern.to_regexp()).match
    return out


_NOTE_CACHE: dict[tuple[str, str], Fraction | None] = {}


def _note_value(digits: str, dots: str) -> Fraction | None:
    """``parser.note_value_q`` for a valid note value; _GiveUp where it would report."""
    key = (digits, dots)
    if key in _NOTE_CACHE:
        return _NOTE_CACHE[key]
    rep = Reporter()
    v = note_value_q(digits, dots, ast.Span("", 1, 1), rep, "")
    if rep.diagnostics:
        raise _GiveUp()
    _NOTE_CACHE[key] = v
    return v


@functools.lru_cache(maxsize=4096)
def _stroke_fields(text: str) -> tuple | None:
    """(mode, hand, duration_q, location, drum, dynamic) of a stroke token, as
    ``_Builder.parse_stroke`` makes them; None where it would report a mistake."""
    m = _STROKE_RE.match(text)
    if not m:
        return None
    mode = MODE_SYMBOLS[m.group("mode")] if m.group("mode") else None
    try:
        dur = _note_value(m.group("digits"), m.group("dots"))
    except _GiveUp:
        return None
    loc = None
    if m.group("loc"):
        if m.group("loc") not in LOCATION_LETTERS:
            return None
        loc = LOCATION_LETTERS[m.group("loc")]
    dyn = m.group("dyn")
    if dyn is not None and dyn not in DYNAMICS:
        return None
    return (mode, m.group("hand"), dur, loc, m.group("drum"), dyn)


class _Reader:
    def __init__(self, text: str, file: str) -> None:
        self.text = text
        self.n = len(text)
        self.file = file
        self.pos = 0
        self.line = 1
        self.line_start = 0  # offset of the current line's first character
        t = _terminals()
        self.STROKE, self.REST, self.WORD = t["STROKE"], t["REST"], t["WORD"]
        self.RAMP, self.HAIRPIN, self.t = t["RAMP"], t["HAIRPIN"], t
        self.skip()

    # --- lexing -------------------------------------------------------------------------
    def skip(self) -> None:
        text, pos = self.text, self.pos
        e = _SKIP.match(text, pos).end()
        if e != pos:
            k = text.count("\n", pos, e)
            if k:
                self.line += k
                self.line_start = text.rindex("\n", pos, e) + 1
            self.pos = e

    def take(self, end: int) -> tuple[str, ast.Span]:
        """The token from pos to end (checked to end cleanly), its span; skip after it."""
        text, pos = self.text, self.pos
        if end < self.n and text[end] not in _END_OK:
            raise _GiveUp()
        col = pos - self.line_start + 1
        sp = ast.Span(self.file, self.line, col, col + end - pos)
        self.pos = end
        self.skip()
        return text[pos:end], sp

    def expect(self, name: str) -> tuple[str, ast.Span]:
        m = self.t[name](self.text, self.pos)
        if m is None or m.end() == self.pos:
            raise _GiveUp()
        return self.take(m.end())

    def literal(self, word: str) -> ast.Span:
        """A string terminal where no WORD is expected (lark matches it as a prefix)."""
        if not self.text.startswith(word, self.pos):
            raise _GiveUp()
        return self.take(self.pos + len(word))[1]

    def punct(self, ch: str) -> None:
        if self.pos >= self.n or self.text[self.pos] != ch:
            raise _GiveUp()
        self.pos += 1
        self.skip()

    def try_terminal(self, name: str) -> tuple[str, ast.Span] | None:
        m = self.t[name](self.text, self.pos)
        if m is None or m.end() == self.pos:
            return None
        return self.take(m.end())

    def token(self, kind: str, value: str, pos: int, line: int, col: int) -> Token:
        """The lark Token the builder would have been given (to report a mistake)."""
        return Token(kind, value, pos, line, col, line, col + len(value), pos + len(value))

    def rspan(self, first: ast.Span, last: ast.Span) -> ast.Span:
        """``_Builder.rspan``: from the first token to the last one on the same line."""
        if last.line == first.line:
            return ast.Span(self.file, first.line, first.col, last.end_col)
        return first

    # --- items --------------------------------------------------------------------------
    def items(self, in_block: bool) -> tuple:
        """Items up to the end (top level) or the closing brace (in a block).

        Strokes, rests and bar lines (nearly every token of a long score) are handled
        inline with the position and line in locals; their nodes are made without the
        frozen dataclasses' per-field setattr (``_node``), which is what they would hold.
        """
        out: list = []
        append = out.append
        text, n, file = self.text, self.n, self.file
        STROKE, REST, SKIP = self.STROKE, self.REST, _SKIP.match
        Span, StrokeTok = ast.Span, ast.StrokeTok
        new, setattr_ = object.__new__, object.__setattr__
        end_ok, blank = _END_OK, _BLANK
        pos, line, line_start = self.pos, self.line, self.line_start
        while True:
            if pos >= n:
                if in_block:
                    raise _GiveUp()
                self.pos = pos
                return tuple(out)
            c = text[pos]
            if c == "|" or c == "}":
                e = pos + 1
                if c == "}":
                    if not in_block:
                        raise _GiveUp()
                else:
                    col = pos - line_start + 1
                    sp = new(Span)
                    setattr_(sp, "__dict__", {"file": file, "line": line, "col": col, "end_col": col + 1})
                    bar = new(ast.BarLine)
                    setattr_(bar, "__dict__", {"span": sp})
                    append(bar)
            else:
                m = STROKE(text, pos)
                if m is None:
                    m = REST(text, pos)
                    if m is None:  # anything else: the general path
                        self.pos, self.line, self.line_start = pos, line, line_start
                        append(self.other())
                        pos, line, line_start = self.pos, self.line, self.line_start
                        continue
                e = m.end()
                if e < n and text[e] not in end_ok:
                    raise _GiveUp()
                tok = text[pos:e]
                col = pos - line_start + 1
                sp = new(Span)
                setattr_(sp, "__dict__", {"file": file, "line": line, "col": col, "end_col": col + e - pos})
                if c == "z":
                    d = tok[1:]
                    digits = d.rstrip(".")
                    try:
                        value = _note_value(digits, d[len(digits):])
                    except _GiveUp:  # a mistake: the builder reports it
                        append(_BUILDER.rest([self.token("REST", tok, pos, line, col)]))
                    else:
                        rest = new(ast.Rest)
                        setattr_(rest, "__dict__", {"duration_q": value, "span": sp})
                        append(rest)
                else:
                    f = _stroke_fields(tok)
                    if f is None:  # a mistake: the builder reports it
                        append(_BUILDER.parse_stroke(self.token("STROKE", tok, pos, line, col)))
                    else:
                        st = new(StrokeTok)
                        setattr_(st, "__dict__", {"mode": f[0], "hand": f[1], "duration_q": f[2], "location": f[3],
                                                  "drum": f[4], "dynamic": f[5], "text": tok, "span": sp})
                        append(st)
            # Skip what follows: most often one space before the next token.
            if e < n and text[e] == " " and (e + 1 >= n or text[e + 1] not in blank):
                pos = e + 1
            else:
                pos = SKIP(text, e).end()
                if pos != e:
                    k = text.count("\n", e, pos)
                    if k:
                        line += k
                        line_start = text.rindex("\n", e, pos) + 1
            if c == "}":
                self.pos, self.line, self.line_start = pos, line, line_start
                return tuple(out)

    def other(self):
        """An item that is not a stroke, a rest or a bar line."""
        text, pos = self.text, self.pos
        m = self.RAMP(text, pos)
        if m is not None:
            return self.tempo_ramp(self.take(m.end()))
        m = self.HAIRPIN(text, pos)
        if m is not None:
            return self.dyn_ramp(self.take(m.end()))
        m = self.WORD(text, pos)
        if m is None:
            raise _GiveUp()
        word, sp = self.take(m.end())
        if word in _ITEM_KEYWORDS:
            return self.statement(word, sp)
        return ast.Word(word, sp)

    def block(self) -> tuple:
        self.punct("{")
        return self.items(in_block=True)

    def statement(self, kw: str, ksp: ast.Span):
        if kw in _DIRECTIVES:
            v, vsp = self.expect("WORD")
            return ast.Directive(kw, v, self.rspan(ksp, vsp), vsp)
        if kw == "drum":
            name, nsp = self.expect("WORD")
            size = self.try_terminal("SIZE")  # priority 4: tried before anything else
            if size is None:
                return ast.Directive("drum", name, self.rspan(ksp, nsp), nsp)
            pitch, psp = self.expect("PITCH")
            return ast.DrumDecl(name, int(size[0][:-2]), pitch, self.rspan(ksp, psp), size[1], psp)
        if kw in ("title", "composer"):
            s, ssp = self.expect("STRING")
            node = ast.Title if kw == "title" else ast.Composer
            return node(s[1:-1], self.rspan(ksp, ssp))
        if kw in ("library", "include"):
            s, ssp = self.expect("STRING")
            return (ast.Library if kw == "library" else ast.Include)(s[1:-1], ssp)
        if kw == "meter":
            s, ssp = self.expect("METER")
            num, den = (int(x) for x in s.split("/"))
            return ast.Meter(num, den, ssp)
        if kw == "tempo":
            tok, tsp = self.expect("TEMPO")
            return ast.Tempo(self.tempo_spec(tok, tsp), self.rspan(ksp, tsp))
        if kw == "seed":
            s, ssp = self.expect("COUNT")
            return ast.Seed(int(s), ssp)
        if kw == "setup":
            s, ssp = self.expect("WORD")
            return ast.Setup(s, ssp)
        if kw == "performer":
            fields = {"height": None, "mass": None, "seat": None}
            key = self.expect("PERF_KEY")
            while True:
                fields[key[0]] = float(self.expect("NUMBER")[0])
                key = self.try_terminal("PERF_KEY")
                if key is None:
                    return ast.Performer(fields["height"], fields["mass"], ksp, fields["seat"])
        if kw == "roll":
            start, line = self.pos, self.line
            tok, ssp = self.expect("STROKE")
            f = _stroke_fields(tok)
            if f is None:  # a mistake: the builder reports it
                stroke = _BUILDER.parse_stroke(self.token("STROKE", tok, start, line, ssp.col))
            else:
                stroke = ast.StrokeTok(f[0], f[1], f[2], f[3], f[4], f[5], tok, ssp)
            last = ssp
            per_note = per_second = None
            m = self.WORD(self.text, self.pos)
            if m is not None and m.group() == "at":  # "at" is a keyword here
                self.take(m.end())
                s, last = self.expect("SPEED")
                if s.endswith("/s"):
                    per_second = float(s[:-2])
                elif "." in s or int(s) not in NOTE_VALUES:
                    raise _GiveUp()
                else:
                    per_note = int(s)
            return ast.Roll(stroke, per_note, per_second, self.rspan(ksp, last))
        if kw == "repeat":
            s, ssp = self.expect("COUNT")
            return ast.Repeat(int(s), self.block(), self.rspan(ksp, ssp), ssp)
        if kw == "triplet":
            return ast.Tuplet(3, 2, self.block(), ksp)
        if kw == "tuplet":
            s, ssp = self.expect("RATIO")
            a, n = (int(x) for x in s.split(":"))
            if a < 1 or n < 1:
                raise _GiveUp()
            return ast.Tuplet(a, n, self.block(), self.rspan(ksp, ssp))
        if kw == "pattern":
            s, ssp = self.expect("WORD")
            return ast.PatternDef(s, self.block(), self.rspan(ksp, ssp))
        raise _GiveUp()  # pragma: no cover - every item keyword is handled above

    def tempo_spec(self, tok: str, sp: ast.Span) -> ast.TempoSpec:
        """``_Builder.parse_tempo`` for a valid tempo."""
        bpm = tok
        unit = Fraction(1)
        if "=" in tok:
            u, bpm = tok.split("=")
            digits = u.rstrip(".")
            v = _note_value(digits, u[len(digits):])
            unit = v if v is not None else Fraction(1)
        return ast.TempoSpec(float(bpm), unit, sp)

    def tempo_ramp(self, kind: tuple[str, ast.Span]) -> ast.TempoRamp:
        start = None
        m = self.t["TEMPO"](self.text, self.pos)  # priority 2, before the keyword "to"
        if m is not None and m.end() > self.pos:
            start = self.tempo_spec(*self.take(m.end()))
        self.literal("to")
        target = self.tempo_spec(*self.expect("TEMPO"))
        self.literal("over")
        amount, asp = self.expect("NUMBER")
        unit, usp = self.expect("UNIT")
        last = usp
        curve = self.try_terminal("CURVE")  # priority 2, before the next item
        if curve is not None:
            last = curve[1]
        return ast.TempoRamp(kind[0], start, target, float(amount), "bars" if unit.startswith("bar") else "beats",
                             curve[0] if curve is not None else "linear", self.rspan(kind[1], last), asp)

    def dyn_ramp(self, kind: tuple[str, ast.Span]) -> ast.DynamicRamp:
        target, tsp = self.expect("WORD")
        if target == "to":  # the optional keyword (a WORD equal to it is the keyword)
            target, tsp = self.expect("WORD")
        self.literal("over")
        amount, asp = self.expect("NUMBER")
        unit, usp = self.expect("UNIT")
        return ast.DynamicRamp(kind[0], target, float(amount), "bars" if unit.startswith("bar") else "beats",
                               self.rspan(kind[1], usp), tsp, asp)


def read(text: str, file: str, rep: Reporter) -> tuple | None:
    """The items of a file exactly as lark + ``_Builder`` make them, or None when the text
    has anything this reader does not vouch for (lark then parses it).

    Token mistakes (``R5``, ``z.``, ``R4!fff``) are reported to ``rep`` by the builder's
    own code, as during a lark parse; after None the caller takes them back
    (``Reporter.mark``/``rollback``).
    """
    token = _CONTEXT.set(_Context(file, rep))
    try:
        return _Reader(text, file).items(in_block=False)
    except (_GiveUp, RecursionError):
        return None
    finally:
        _CONTEXT.reset(token)
