"""Score (AST) -> Timeline: includes, header, expansion and scheduling.

Three passes, each reporting every problem it can before giving up:

1. **load**: read the file (size and encoding checked first), parse it, splice each
   ``include`` in place (relative to the including file; cycles and missing files are
   errors at the include).
2. **header**: title, drums, performer, ... from the top level; patterns by name.
3. **schedule**: walk the music in order with the defaults in force, expanding repeats,
   tuplets, patterns and rolls (sizes are computed *before* expanding, so an absurd
   repeat count is an error, not a hang), integrating the tempo map exactly, checking
   each bar against the meter, and emitting strokes at absolute times.

Musical positions are exact: integer ticks of ``1/TICKS_PER_QUARTER`` quarter note
(constants.py), or a Fraction of ticks for the rare position that is not a whole tick;
only times are floats, each rounded once from an exact value.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path, PurePosixPath
from typing import Iterator

from percscore import instrument
from percscore.dsl import ast
from percscore.dsl import constants as C
from percscore.dsl.parser import parse_text, reserved_hint, reserved_name, vocabulary_of_notation
from percscore.dsl import muffling
from percscore.dsl.report import Reporter, did_you_mean, suggest
from percscore.dsl.tempo import DynamicsMap, TempoMap, Ticks, _f
from percscore.io import InputFileError, check_regular_file, read_input, starts_as_npz
from percscore.gestures import playability
from percscore.gestures.dynamics import unreachable_dynamics
from percscore.types import (
    DYNAMICS, GRIPS, LOCATIONS, MODES, Bar, Drum, Fermata, PitchChange, Stroke, TempoMark, TempoPoint, Timeline,
    Warning_,
    dynamic_intensity, intensity_dynamic,
)

SETUPS = ("low-left", "low-right")
_HEADER_ONLY = (ast.Title, ast.Composer, ast.DrumDecl, ast.Seed, ast.Performer, ast.Setup, ast.Library)


def _keywords() -> frozenset[str]:
    """The keywords a statement starts with (title, tempo, accel, roll, pattern, ...), from
    the grammar."""
    return vocabulary_of_notation().starting("item")


# ============================================================================ loading


@dataclass
class Source:
    """A file to read: ``display`` is the path as the user named it, ``real`` on disk."""

    display: str
    real: Path


def display_path(path: str | Path) -> str:
    """The path as shown in messages and stored in the Timeline: never absolute."""
    p = Path(path)
    if p.is_absolute():
        try:
            p = p.relative_to(Path.cwd())
        except ValueError:  # outside the working folder: keep it as the user wrote it
            pass
    return p.as_posix()


def decode_source(data: bytes, display: str, rep: Reporter) -> str | None:
    """Bytes -> text, or None with a positioned error for binary or non-UTF-8 data."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    bad: int | None = None
    nul = data.find(b"\x00")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        bad, text = e.start, None
    if nul >= 0 and (bad is None or nul < bad):
        bad = nul
    if bad is not None:
        prefix = data[:bad].decode("utf-8", errors="replace")
        line = prefix.count("\n") + 1
        col = bad - (data.rfind(b"\n", 0, bad) + 1) + 1
        rep.add_source(display, prefix)
        rep.error(ast.Span(display, line, col), f"this is not a text file (byte {bad} is 0x{data[bad]:02x})",
                  hint="a .pscore score is UTF-8 text")
        return None
    assert text is not None
    return text.replace("\r\n", "\n").replace("\r", "\n")


def read_source(src: Source, rep: Reporter, at: ast.Span | None = None) -> str | None:
    """Read a score file; problems become errors at ``at`` (the include) or the file.
    Only a regular file is opened, and at most MAX_FILE_BYTES + 1 bytes are read."""
    try:
        data = read_input(src.real, limit=C.MAX_FILE_BYTES, name=src.display, what="score")
    except InputFileError as e:
        if at is not None:
            rep.error(at, e.message, hint=e.hint)
        else:
            rep.error(None, e.message, hint=e.hint, file=src.display)
        return None
    return decode_source(data, src.display, rep)


@dataclass(frozen=True)
class ReadAccess:
    """Where a score's ``include`` and ``library`` files may come from.

    By default only from inside the main score's own folder tree (after following
    symbolic links), so a score from someone else cannot make percscore read, and echo in
    its error messages, a file elsewhere on the machine.  ``include_path`` adds folders
    (``--include-path``); ``allow_outside`` lifts the restriction (``--allow-outside``).
    """

    include_path: tuple[Path, ...] = ()
    allow_outside: bool = False


_ACCESS = ReadAccess()


@contextmanager
def reading_access(*, include_path: "tuple[str | Path, ...] | list[str | Path]" = (),
                   allow_outside: bool = False) -> Iterator[ReadAccess]:
    """Compile with this :class:`ReadAccess` inside the block (process-wide: the CLI sets
    it once per command; forked workers and the preview's threads see it too)."""
    global _ACCESS
    before = _ACCESS
    _ACCESS = ReadAccess(tuple(_safe_resolve(Path(p)) for p in include_path), bool(allow_outside))
    try:
        yield _ACCESS
    finally:
        _ACCESS = before


OUTSIDE_HINT = ("a score may read files only inside its own folder; to allow more, pass "
                "--include-path DIR (a folder you trust) or --allow-outside")


def outside_tree(real: Path, root: Path) -> bool:
    """Whether reading ``real`` is refused: it resolves outside ``root`` (the main
    score's folder) and every ``--include-path`` folder, and --allow-outside is not given."""
    if _ACCESS.allow_outside:
        return False
    target = _safe_resolve(real)
    return not any(target.is_relative_to(d) for d in (_safe_resolve(root), *_ACCESS.include_path))


def load(text: str, src: Source, rep: Reporter, stack: tuple[Path, ...] = (),
         names: tuple[str, ...] = (), root: Path | None = None) -> list[ast.Node] | None:
    """Parse ``text`` and splice its includes; None when it did not parse.  ``root`` is
    the main score's folder (default: ``src``'s): includes outside it are refused unless
    the :class:`ReadAccess` in force allows them."""
    root = src.real.parent if root is None else root
    score = parse_text(text, src.display, rep)
    if score is None:
        return None
    out: list[ast.Node] = []
    for item in score.items:
        if not isinstance(item, ast.Include):
            out.append(item)
            continue
        inc = item.path
        if not inc:
            rep.error(item.span, "include needs a file name", hint='write e.g. include "patterns.pscore"')
            continue
        real = (src.real.parent / inc)
        disp = display_path(PurePosixPath(Path(src.display).parent.as_posix()) / inc) if not os.path.isabs(inc) else display_path(inc)
        if outside_tree(real, root):  # before any look at the file: not even whether it exists
            rep.error(item.span, f"include {inc!r} is outside the score's folder", hint=OUTSIDE_HINT)
            continue
        try:
            key = real.resolve()
        except OSError:
            key = real
        if key in stack or key == _safe_resolve(src.real):
            chain = " -> ".join(list(names) + [src.display, disp])
            rep.error(item.span, f"include cycle: {disp} is already being read", hint=f"chain: {chain}")
            continue
        if len(stack) >= C.MAX_INCLUDE_DEPTH:
            rep.error(item.span, f"includes nested more than {C.MAX_INCLUDE_DEPTH} deep")
            continue
        sub = Source(disp, real)
        sub_text = read_source(sub, rep, at=item.span)
        if sub_text is None:
            continue
        items = load(sub_text, sub, rep, stack + (_safe_resolve(src.real),), names + (src.display,), root)
        if items is not None:
            out.extend(items)
    return out


def _irregular(real: Path, name: str) -> InputFileError | None:
    try:
        check_regular_file(real, name)
    except InputFileError as e:
        return e
    return None


def _safe_resolve(p: Path) -> Path:
    try:
        return p.resolve()
    except OSError:
        return p


# ============================================================================ header


@dataclass
class Header:
    title: str = ""
    composer: str = ""
    seed: int = C.DEFAULT_SEED
    height_m: float = C.DEFAULT_HEIGHT_M
    mass_kg: float = C.DEFAULT_MASS_KG
    seat_m: float | None = None
    setup: str = "low-left"
    library: str | None = None
    drums: list[Drum] = field(default_factory=list)
    drum_spans: dict[str, ast.Span] = field(default_factory=dict)
    default_drum: bool = False  # no drum declared: the default one is played
    reserved_drums: set[str] = field(default_factory=set)  # refused names: already reported


def _fmt_sizes() -> str:
    return ", ".join(f"{s}in" for s in instrument.DRUM_RANGES)


def read_header(items: list[ast.Node], rep: Reporter, base_dir: Path, main_display: str) -> Header:
    h = Header()
    seen: dict[type, ast.Span] = {}
    music = (ast.StrokeTok, ast.Rest, ast.BarLine, ast.Word)  # most items: not header
    for it in items:
        if type(it) in music:
            continue
        if isinstance(it, (ast.Title, ast.Composer, ast.Seed, ast.Setup, ast.Library, ast.Performer)):
            if type(it) in seen and not isinstance(it, ast.Performer):
                prev = seen[type(it)]
                rep.error(it.span, f"{type(it).__name__.lower()} is given twice",
                          hint=f"the first is at line {prev.line}")
            seen[type(it)] = it.span
        if isinstance(it, ast.Title):
            h.title = it.text
        elif isinstance(it, ast.Composer):
            h.composer = it.text
        elif isinstance(it, ast.Seed):
            if it.value < 0 or it.value >= 2 ** 32:
                rep.error(it.span, f"seed {it.value} must be between 0 and {2 ** 32 - 1}")
            else:
                h.seed = it.value
        elif isinstance(it, ast.Performer):
            for attr, value, field_, unit, rng, hint in (
                    ("height_m", it.height_m, "height", "m", C.HEIGHT_RANGE_M,
                     "height is in metres, e.g. performer height 1.80"),
                    ("mass_kg", it.mass_kg, "mass", "kg", C.MASS_RANGE_KG,
                     "mass is in kilograms, e.g. performer mass 72"),
                    ("seat_m", it.seat_m, "seat", "m", C.SEAT_RANGE_M,
                     "seat is the stool's height in metres, e.g. performer seat 0.55")):
                if value is None:
                    continue
                lo, hi = rng
                if not lo <= value <= hi:
                    rep.error(it.span, f"performer {field_} {value:g} {unit} is outside {lo:g}–{hi:g} {unit}",
                              hint=hint)
                else:
                    setattr(h, attr, value)
        elif isinstance(it, ast.Setup):
            if it.value not in SETUPS:
                rep.error(it.span, f"unknown setup '{it.value}'{did_you_mean(it.value, SETUPS)}",
                          hint="low-left: lowest drum at the player's left (American); low-right: German")
            else:
                h.setup = it.value
        elif isinstance(it, ast.Library):
            real = base_dir / it.path
            if it.path and outside_tree(real, base_dir):
                rep.error(it.span, f"library {it.path!r} is outside the score's folder", hint=OUTSIDE_HINT)
            elif not it.path or not real.exists():
                rep.error(it.span, f"gesture library not found: {it.path!r}",
                          hint="the path is relative to the score file")
            elif (problem := _irregular(real, it.path)) is not None:
                rep.error(it.span, problem.message, hint=problem.hint)
            elif not starts_as_npz(real):
                rep.error(it.span, f"{it.path!r} is not a gesture library (not an .npz archive)",
                          hint="make one with 'percscore library import' (motion capture) or 'percscore library merge'")
            else:
                # A path that opens from the working folder (relative when it can be).
                h.library = display_path(real)
        elif isinstance(it, ast.DrumDecl):
            _declare_drum(it, h, rep)
    if len(h.drums) > 4:
        fifth = [x for x in items if isinstance(x, ast.DrumDecl)][4]
        rep.error(fifth.span, f"{len(h.drums)} drums declared; a timpani set here has 1 to 4")
    if not h.title:
        h.title = Path(main_display).stem
    return h


def _declare_drum(it: ast.DrumDecl, h: Header, rep: Reporter) -> None:
    if it.id in h.drum_spans:
        rep.error(it.span, f"drum '{it.id}' is declared twice", hint=f"the first is at line {h.drum_spans[it.id].line}")
        return
    what = reserved_name(it.id)
    if what is not None:
        # Reported once, here: the strokes that name it then play the drum in force.
        rep.error(it.span, f"'{it.id}' cannot name a drum: it is {what}", hint=reserved_hint("drum", it.id))
        h.reserved_drums.add(it.id)
        return
    ok = True
    if it.size_in not in instrument.DRUM_RANGES:
        near = min(instrument.DRUM_RANGES, key=lambda s: abs(s - it.size_in))
        rep.error(it.size_span, f"there is no {it.size_in}in timpano; sizes are {_fmt_sizes()}",
                  hint=f"did you mean {near}in?")
        ok = False
    try:
        instrument.midi_number(it.pitch)
    except ValueError:
        rep.error(it.pitch_span, f"'{it.pitch}' is not a pitch", hint="write a note name and octave, e.g. F2, Bb2, F#3")
        return
    if not ok:
        return
    if not instrument.in_range(it.size_in, it.pitch):
        lo, hi = instrument.DRUM_RANGES[it.size_in]
        fits = [f"{s}in ({a}–{b})" for s, (a, b) in instrument.DRUM_RANGES.items() if instrument.in_range(s, it.pitch)]
        hint = ("a drum that reaches it: " + ", ".join(fits)) if fits else "no timpano of the set reaches that pitch"
        rep.error(it.pitch_span, f"{it.pitch} is outside the {it.size_in}in drum's range {lo}–{hi}", hint=hint)
        return
    h.drums.append(Drum(id=it.id, size_in=it.size_in, pitch=it.pitch,
                        frequency_hz=instrument.pitch_frequency(it.pitch)))
    h.drum_spans[it.id] = it.span


# ============================================================================ sizes


class _TooBig(Exception):
    """Expansion stopped (already reported)."""


class _TooDeep(Exception):
    """The sizer went deeper than MAX_WALK_DEPTH (patterns using patterns ...)."""


@dataclass
class _Sizer:
    """Counts strokes/events a node expands to, without expanding (patterns memoized)."""

    patterns: dict[str, ast.PatternDef]
    memo: dict[str, tuple[int, int]] = field(default_factory=dict)
    active: set[str] = field(default_factory=set)
    level: int = 0

    def size(self, nodes: tuple[ast.Node, ...] | list[ast.Node]) -> tuple[int, int]:
        self.level += 1
        try:
            if self.level > C.MAX_WALK_DEPTH:
                raise _TooDeep()
            strokes = events = 0
            for n in nodes:
                s, e = self.node(n)
                strokes, events = strokes + s, events + e
                if strokes > C.MAX_STROKES * 10 or events > C.MAX_EVENTS * 10:
                    return strokes, events  # already hopeless; stop counting
            return strokes, events
        finally:
            self.level -= 1

    def checked_size(self, nodes, span: ast.Span, rep: Reporter) -> tuple[int, int]:
        try:
            return self.size(nodes)
        except _TooDeep:
            self.active.clear()
            rep.error(span, f"blocks and patterns nested more than {C.MAX_WALK_DEPTH} deep",
                      hint="a pattern that uses patterns that use patterns ...: flatten it")
            raise _TooBig() from None

    def node(self, n: ast.Node) -> tuple[int, int]:
        if isinstance(n, ast.StrokeTok):
            return 1, 1
        if isinstance(n, ast.Dead):
            return 1, 1
        if isinstance(n, ast.Roll):
            # A roll's stroke count depends on tempo; bound it by its note subdivision.
            return 1, 1
        if isinstance(n, ast.GraceStroke):
            return 1 + C.GRACE_STROKES.get(n.kind, 1), 1
        if isinstance(n, ast.DoubleStop):
            return 2, 1
        if isinstance(n, ast.Repeat):
            s, e = self.size(n.body)
            c = max(0, min(n.count, C.MAX_REPEAT))
            return s * c, e * c
        if isinstance(n, ast.Tuplet):
            return self.size(n.body)
        if isinstance(n, ast.Fermata):
            return self.node(n.target)
        if isinstance(n, ast.Word) and n.name in self.patterns:
            if n.name in self.memo:
                return self.memo[n.name]
            if n.name in self.active:
                return 0, 0  # a cycle: reported by the scheduler
            self.active.add(n.name)
            r = self.size(self.patterns[n.name].body)
            self.active.discard(n.name)
            self.memo[n.name] = r
            return r
        return 0, 1


# ============================================================================ schedule


def _fmt_beats(x: Fraction) -> str:
    """3½, 2¼, 1⅓ ... or 7/5 for the rest."""
    glyphs = {Fraction(1, 2): "½", Fraction(1, 4): "¼", Fraction(3, 4): "¾", Fraction(1, 3): "⅓",
              Fraction(2, 3): "⅔", Fraction(1, 8): "⅛", Fraction(3, 8): "⅜", Fraction(5, 8): "⅝",
              Fraction(7, 8): "⅞"}
    whole = math.floor(x)
    frac = x - whole
    if frac == 0:
        return str(whole)
    if frac in glyphs:
        return (str(whole) if whole else "") + glyphs[frac]
    return f"{x.numerator}/{x.denominator}"


def _plural(x: Fraction, word: str) -> str:
    return f"{_fmt_beats(x)} {word}" + ("" if x <= 1 else "s")


@dataclass
class _State:
    mode: str = C.DEFAULT_MODE
    location: str = C.DEFAULT_LOCATION
    drum: str = ""
    grip: str = C.DEFAULT_GRIP
    duration_q: Fraction = C.DEFAULT_DURATION_Q
    next_hand: str = "R"
    # Per-hand defaults (``mode R legato``): hand -> mode / location; they win over the
    # defaults for both hands above, a stroke's own symbol wins over them.
    hand_mode: dict[str, str] = field(default_factory=dict)
    hand_location: dict[str, str] = field(default_factory=dict)


S = C.TICKS_PER_QUARTER
_ONE = Fraction(1)  # the factor outside any tuplet (compared by identity)

# A stroke emitted by the walk, before its times are known: a plain tuple (made 10⁴-10⁵
# times a compile) of
#   (q, dur_q, written_q, hand, mode, location, drum, grip, intensity, tuplet, roll_id, span)
# with q, dur_q, written_q in ticks.
_Pending = tuple


def _ticks(x: Fraction) -> Ticks:
    """Quarter notes (exact) -> ticks: an int when whole, else a Fraction of ticks."""
    n, d = x.numerator * S, x.denominator
    return n // d if n % d == 0 else Fraction(n, d)


def _ratio(x: Ticks, num: int, den: int) -> Ticks:
    """``x · num / den`` exactly, as an int whenever it is whole."""
    y = x * num
    if type(y) is int:
        return y // den if y % den == 0 else Fraction(y, den)
    r = y / den
    return r.numerator if r.denominator == 1 else r


def _quarters(x: Ticks) -> Fraction:
    """Ticks -> exact quarter notes (for messages)."""
    return Fraction(x) / S


class Scheduler:
    """Walks the music in score order; see the module docstring."""

    def __init__(self, items: list[ast.Node], header: Header, rep: Reporter) -> None:
        self.rep = rep
        self.h = header
        self.items = items
        self.patterns: dict[str, ast.PatternDef] = {}
        self.st = _State(drum=header.drums[0].id if header.drums else "")
        self.q: Ticks = 0
        self.meter = C.DEFAULT_METER
        self.bar_start: Ticks = 0
        self.bar_no = 1
        self.bar_meter = self.meter
        self.bar_len: Ticks = 4 * self.meter[0] * S // self.meter[1]
        self.bars: list[tuple[int, Ticks, Ticks, tuple[int, int]]] = []
        self.tempo = TempoMap(C.DEFAULT_TEMPO_QBPM, S)
        # Drums a stroke may name without a lookup (none when the score declares none).
        self.drum_ids = frozenset(() if header.default_drum else (d.id for d in header.drums))
        self.tick_cache: dict[int, tuple[Fraction, Ticks]] = {}  # see scaled()
        # The last stroke's written value, tuplet factor and their ticks (most strokes
        # carry the previous value forward).
        self.last_d: Fraction | None = None
        self.last_factor: Fraction | None = None
        self.last_dq: Ticks = 0
        self.dyn = DynamicsMap(dynamic_intensity(C.DEFAULT_DYNAMIC))
        self.pending: list[_Pending] = []
        self.n_rolls = 0
        self.events = 0
        self.has_barlines = False
        self.sizer = _Sizer(self.patterns)
        self.first_grip: str | None = None
        self.last_span: ast.Span | None = None
        self.pattern_stack: list[str] = []
        self.depth = 0
        # Grace strokes and double stops: pending index -> what the timeline adds to it.
        self.marks: dict[int, dict] = {}
        self.n_doubles = 0
        self.reserved_patterns: set[str] = set()  # refused names: already reported
        self.quiet_bar = False  # this bar used a refused pattern: its length is not checked
        # Fermatas: (start, end ticks, held/written factor, stroke index or None, span).
        self.fermatas: list[tuple[Ticks, Ticks, Fraction, int | None, ast.Span]] = []
        # The tempo (quarter bpm, written spec) in force before the last accel/rit, for `a tempo`.
        self.before_ramp: tuple[float, Fraction] | None = None
        # Tempos as written: (ticks, bpm in its unit, unit in quarters).
        self.tempo_marks: list[tuple[Ticks, float, Fraction]] = []
        # Retunings and glissandi: (kind, q, length, drum, from_pitch, pitch, span, on a roll) in score
        # order; the pitch in force per drum; where each drum's last glissando ends; the
        # note a glissando written next would bend, or None.
        self.changes: list[tuple] = []
        self.pitch_now: dict[str, str] = {d.id: d.pitch for d in header.drums}
        self.gliss_until: dict[str, Ticks] = {}
        self.gliss_anchor: tuple[Ticks, str, bool] | None = None  # (onset, drum, a roll?)
        self.tech = muffling.Marks()  # damp / dead / mallets, see muffling.py

    # --- helpers ---------------------------------------------------------------------
    # bar_len: the length of the bar being filled (ticks), kept with bar_meter.

    @property
    def beat_q(self) -> Fraction:
        return Fraction(4, self.meter[1])

    def span_q(self, amount: float, unit: str, span: ast.Span) -> Ticks | None:
        """``amount`` bars or beats of the meter in force, in ticks."""
        if not (amount > 0) or not math.isfinite(amount):
            self.rep.error(span, f"the span must be more than 0 {unit}")
            return None
        a = Fraction(amount).limit_denominator(1000)
        return _ticks(a * (Fraction(4 * self.meter[0], self.meter[1]) if unit == "bars" else self.beat_q))

    def check_bpm(self, spec: ast.TempoSpec) -> float | None:
        q = spec.quarter_bpm
        if not (C.MIN_BPM <= q <= C.MAX_BPM):
            extra = "" if spec.unit_q == 1 else f" (= {q:g} quarter notes per minute)"
            self.rep.error(spec.span, f"tempo {spec.bpm:g}{extra} is outside {C.MIN_BPM:g}–{C.MAX_BPM:g} beats per minute",
                           hint="write e.g. tempo 80; for very fast strokes use a roll")
            return None
        return q

    # --- the walk --------------------------------------------------------------------
    def run(self) -> None:
        # Patterns are known by name before the walk: define-before-use is not required.
        for it in self.items:
            if isinstance(it, ast.PatternDef):
                self._define(it)
        self.has_barlines = self._any_barline(self.items)
        self.walk(self.items, top=True, factor=_ONE, tuplet=None)
        self.finish_bars()

    def _define(self, it: ast.PatternDef) -> None:
        if it.name in self.patterns:
            self.rep.error(it.span, f"pattern '{it.name}' is defined twice",
                           hint=f"the first is at line {self.patterns[it.name].span.line}")
        elif (what := reserved_name(it.name)) is not None:
            # Reported once, here: a use of the word keeps its own meaning.
            self.rep.error(it.span, f"'{it.name}' cannot name a pattern: it is {what}",
                           hint=reserved_hint("pattern", it.name))
            self.reserved_patterns.add(it.name)
        elif any(vocabulary_of_notation().patterns[t].fullmatch(it.name) for t in ("STROKE", "REST")):
            self.rep.error(it.span, f"'{it.name}' cannot name a pattern: it reads as a stroke or a rest",
                           hint="choose a name such as groove or fill1")
        else:
            self.patterns[it.name] = it

    def _any_barline(self, nodes) -> bool:
        for n in nodes:
            if isinstance(n, ast.BarLine):
                return True
            body = getattr(n, "body", None)
            if body is not None and self._any_barline(body):
                return True
        return False

    def walk(self, nodes, *, top: bool, factor: Fraction, tuplet: tuple[int, int] | None,
             at: ast.Span | None = None) -> None:
        self.depth += 1
        if self.depth > C.MAX_WALK_DEPTH:
            self.rep.error(at, f"blocks and patterns nested more than {C.MAX_WALK_DEPTH} deep",
                           hint="a pattern that uses patterns that use patterns ...: flatten it")
            raise _TooBig()
        try:
            self._walk(nodes, top=top, factor=factor, tuplet=tuplet)
        finally:
            self.depth -= 1

    def _walk(self, nodes, *, top: bool, factor: Fraction, tuplet: tuple[int, int] | None) -> None:
        stroke, Stroke_ = self.stroke, ast.StrokeTok
        for n in nodes:
            self.events += 1
            if self.events > C.MAX_EVENTS:
                raise _TooBig()
            if type(n) is Stroke_:  # by far the most common node: no dispatch
                stroke(n, factor, tuplet)
            else:
                self.node(n, top=top, factor=factor, tuplet=tuplet)

    def node(self, n: ast.Node, *, top: bool, factor: Fraction, tuplet) -> None:
        rep, st = self.rep, self.st
        if isinstance(n, _HEADER_ONLY):
            if not top:
                rep.error(n.span, f"'{type(n).__name__.lower()}' belongs in the header, not inside a block")
            return
        if isinstance(n, ast.PatternDef):
            if not top:
                rep.error(n.span, "patterns are defined at the top level, not inside a block")
            return
        if isinstance(n, ast.Include):  # top-level includes were spliced in by load()
            rep.error(n.span, "include belongs at the top level, not inside a block",
                      hint="include the file at the top and use its patterns inside the block")
            return
        if isinstance(n, ast.Gliss):
            self.gliss(n)
            return
        self.gliss_anchor = None  # a glissando bends only the note right before it
        if isinstance(n, ast.StrokeTok):
            self.stroke(n, factor, tuplet)
        elif isinstance(n, ast.Muta):
            self.muta(n)
        elif isinstance(n, ast.Rest):
            d = n.duration_q if n.duration_q is not None else st.duration_q
            st.duration_q = d
            self.q += self.scaled(d, factor)
            self.last_span = n.span
            self.auto_bars()
        elif isinstance(n, ast.BarLine):
            self.barline(n)
        elif isinstance(n, ast.Roll):
            self.roll(n, factor, tuplet)
        elif isinstance(n, ast.Repeat):
            self.repeat(n, factor, tuplet)
        elif isinstance(n, ast.Tuplet):
            self.walk(n.body, top=False, factor=factor * Fraction(n.normal, n.actual), tuplet=(n.actual, n.normal),
                      at=n.span)
            self.q = self.whole(self.q)
        elif isinstance(n, ast.Word):
            self.word(n, factor, tuplet)
        elif isinstance(n, ast.Directive):
            self.directive(n)
        elif isinstance(n, ast.Meter):
            self.set_meter(n)
        elif isinstance(n, ast.Tempo):
            bpm = self.check_bpm(n.spec)
            if bpm is not None:
                self.tempo.set(self.q, bpm)
                self.tempo_marks.append((self.q, n.spec.bpm, n.spec.unit_q))
        elif isinstance(n, ast.TempoRamp):
            self.tempo_ramp(n)
        elif isinstance(n, ast.DynamicRamp):
            self.dyn_ramp(n)
        elif isinstance(n, ast.Damp):
            muffling.damp(self, n)
        elif isinstance(n, ast.Dead):
            muffling.dead(self, n, factor, tuplet)
        elif isinstance(n, ast.GraceStroke):
            self.grace_stroke(n, factor, tuplet)
        elif isinstance(n, ast.DoubleStop):
            self.double_stop(n, factor, tuplet)
        elif isinstance(n, ast.Fermata):
            self.fermata(n, factor, tuplet)
        elif isinstance(n, ast.ATempo):
            self.a_tempo(n)
        elif isinstance(n, ast.HandDirective):
            self.hand_directive(n)

    # ===== fermata, a tempo, per-hand defaults
    def fermata(self, n: ast.Fermata, factor: Fraction, tuplet) -> None:
        q0, k = self.q, len(self.pending)
        if isinstance(n.target, ast.StrokeTok):
            self.stroke(n.target, factor, tuplet)
        else:
            self.node(n.target, top=False, factor=factor, tuplet=tuplet)
        q1 = self.q
        written = q1 - q0
        hold = C.FERMATA_HOLD
        if n.hold_amount is not None:
            assert n.hold_unit is not None and n.hold_span is not None
            held = self.span_q(n.hold_amount, n.hold_unit, n.hold_span)
            if held is None:
                return
            if held < written:
                self.rep.error(n.hold_span, f"a fermata of {n.hold_amount:g} {n.hold_unit} is shorter than the "
                               f"{_plural(_quarters(written) / self.beat_q, 'beat')} written",
                               hint="a fermata holds a note longer than written: give more beats, or drop 'hold'")
                return
            hold = Fraction(held) / Fraction(written)
        if hold > C.MAX_FERMATA_HOLD:
            self.rep.error(n.hold_span or n.span, f"a fermata of {float(hold):g} times the written value is more than "
                           f"{C.MAX_FERMATA_HOLD} times", hint="write a longer note or rests instead")
            return
        self.fermatas.append((q0, q1, hold, k if len(self.pending) > k else None, n.span))

    def a_tempo(self, n: ast.ATempo) -> None:
        if self.before_ramp is None:
            self.rep.error(n.span, "'a tempo' has no accel or rit before it to return from",
                           hint="a tempo returns to the tempo before the last accel/rit; to change the tempo "
                                "at once, write e.g. tempo 80")
            return
        bpm, unit = self.before_ramp
        self.tempo.set(self.q, bpm)
        self.tempo_marks.append((self.q, bpm / float(unit), unit))

    def hand_directive(self, n: ast.HandDirective) -> None:
        v, sp = n.value, n.value_span
        if n.kind == "mode":
            if v in MODES:
                self.st.hand_mode[n.hand] = v
            else:
                self.rep.error(sp, f"unknown playing mode '{v}'{did_you_mean(v, MODES)}",
                               hint=f"write mode {n.hand} MODE, with one of " + ", ".join(MODES))
        else:
            v2 = C.LOCATION_LETTERS.get(v, v)
            if v2 in LOCATIONS:
                self.st.hand_location[n.hand] = v2
            else:
                self.rep.error(sp, f"unknown location '{v}'{did_you_mean(v, LOCATIONS)}",
                               hint=f"write location {n.hand} LOCATION, with one-third (o), center (c) or rim (r)")

    def scaled(self, d: Fraction, factor: Fraction) -> Ticks:
        """A written duration (quarters) under a tuplet factor, in ticks."""
        # Note values are a few shared Fraction objects: remember their ticks by identity
        # (hashing a Fraction costs more than converting it; the entry keeps d alive, so
        # its id is not reused).
        hit = self.tick_cache.get(id(d))
        if hit is not None and hit[0] is d:
            t = hit[1]
        else:
            t = _ticks(d)
            self.tick_cache[id(d)] = (d, t)
        return t if factor is _ONE else _ratio(t, factor.numerator, factor.denominator)

    @staticmethod
    def whole(x: Ticks) -> Ticks:
        """A Fraction of ticks that has become whole again (a tuplet ended) -> int."""
        return x if type(x) is int or x.denominator != 1 else x.numerator

    def stroke(self, n: ast.StrokeTok, factor: Fraction, tuplet) -> None:
        st = self.st
        if self.reserved_patterns and n.text in self.reserved_patterns:
            self.quiet_bar = True  # `R` after a refused `pattern R`: the bar is not counted
        d = n.duration_q
        if d is None:
            d = st.duration_q
        else:
            st.duration_q = d
        hand = n.hand or st.next_hand
        st.next_hand = "L" if hand == "R" else "R"
        drum = n.drum
        if not drum:
            drum = st.drum
        elif drum not in self.drum_ids:
            drum = self.resolve_drum(drum, n.span)
        if self.first_grip is None:
            self.first_grip = st.grip
        q = self.q
        if d is self.last_d and factor is self.last_factor:  # the same value as the last stroke
            dq = self.last_dq
        else:
            dq = self.scaled(d, factor)
            self.last_d, self.last_factor, self.last_dq = d, factor, dq
        self.pending.append((q, dq, dq, hand, n.mode or st.hand_mode.get(hand) or st.mode,
                             n.location or st.hand_location.get(hand) or st.location, drum, st.grip,
                             dynamic_intensity(n.dynamic) if n.dynamic else self.dyn.at(q), tuplet, None,
                             n.span))
        self.q = q + dq
        self.last_span = n.span
        self.gliss_anchor = (q, drum, False)
        if len(self.pending) > C.MAX_STROKES:
            self.check_strokes(n.span)
        if not self.has_barlines:
            self.auto_bars()

    # ===== grace notes and double stops
    def grace_stroke(self, n: ast.GraceStroke, factor: Fraction, tuplet) -> None:
        """The main stroke, preceded in the pending list by its grace strokes: the other
        hand's last, a drag's first by the main hand (hand to hand), all at the main
        stroke's musical position (a grace note takes no written time), low and soft."""
        k = len(self.pending)
        self.stroke(n.stroke, factor, tuplet)
        main = self.pending[k]
        q, hand, location, drum, grip, intensity = main[0], main[3], main[5], main[6], main[7], main[8]
        other = "L" if hand == "R" else "R"
        grace_mode = "legato" if self.st.mode in ("accent", "vertical-accent") else self.st.mode
        soft = max(0.0, intensity - C.GRACE_DYNAMIC_STEPS / (len(DYNAMICS) - 1))
        count = C.GRACE_STROKES[n.kind]
        graces = []
        for j in range(count):  # the earliest first; the last is the other hand's
            g_hand = other if (count - j) % 2 == 1 else hand
            graces.append((q, 0, 0, g_hand, grace_mode, location, drum, grip, soft, tuplet, None, n.span))
            self.marks[k + j] = {"grace": n.kind, "lead_s": (count - j) * C.GRACE_LEAD_S}
        self.pending[k:k] = graces
        self.last_span = n.span
        if len(self.pending) > C.MAX_STROKES:
            self.check_strokes(n.span)

    def double_stop(self, n: ast.DoubleStop, factor: Fraction, tuplet) -> None:
        """Two strokes at one instant, one per hand, on two drums."""
        a, b = n.first, n.second
        st = self.st
        hand_a = a.hand or (("L" if b.hand == "R" else "R") if b.hand else st.next_hand)
        hand_b = b.hand or ("L" if hand_a == "R" else "R")
        if hand_b == hand_a:
            self.rep.error(b.span, f"a double stop needs both hands: both strokes of '{a.text}+{b.text}' are hand {hand_a}",
                           hint=f"give one stroke to hand {'L' if hand_a == 'R' else 'R'}, e.g. R4@A+L@B")
        drum_a, drum_b = a.drum or st.drum, b.drum or st.drum  # an unknown name: stroke() reports it
        if drum_a == drum_b:
            self.rep.error(n.span, f"both strokes of this double stop are on drum {drum_a!r}",
                           hint="a double stop strikes two drums, e.g. R4@A+L@B; for one louder stroke write "
                                "an accent (>R4)" if len(self.h.drums) > 1 else
                                "a double stop strikes two drums: declare a second one, e.g. drum B 26in C3, "
                                "and write R4@A+L@B")
        if b.duration_q is not None and a.duration_q is not None and b.duration_q != a.duration_q:
            self.rep.error(b.span, "the two strokes of a double stop sound together: write the note value once",
                           hint="write it on the first stroke, e.g. R4@A+L@B")
        d = a.duration_q if a.duration_q is not None else (b.duration_q if b.duration_q is not None else st.duration_q)
        st.duration_q = d
        k = len(self.pending)
        q = self.q
        self.stroke(dataclasses.replace(a, hand=hand_a, duration_q=d), factor, tuplet)
        self.q = q
        self.stroke(dataclasses.replace(b, hand=hand_b, duration_q=d), factor, tuplet)
        st.next_hand = "L" if hand_a == "R" else "R"
        self.marks[k] = self.marks[k + 1] = {"double_id": self.n_doubles}
        self.n_doubles += 1
        self.last_span = n.span

    def intensity(self, dynamic: str | None, q: Ticks) -> float:
        """A stroke's own ``!dyn`` wins over the dynamics in force (steps and hairpins)."""
        return dynamic_intensity(dynamic) if dynamic else self.dyn.at(q)

    def check_strokes(self, span: ast.Span) -> None:
        if len(self.pending) > C.MAX_STROKES:
            self.rep.error(span, f"the score expands to more than {C.MAX_STROKES} strokes",
                           hint="lower a repeat count or a roll speed")
            raise _TooBig()

    def roll(self, n: ast.Roll, factor: Fraction, tuplet) -> None:
        st = self.st
        s = n.stroke
        d = s.duration_q if s.duration_q is not None else st.duration_q
        st.duration_q = d
        written = self.scaled(d, factor)
        hand = s.hand or st.next_hand
        drum = self.resolve_drum(s.drum, s.span) if s.drum else st.drum
        if self.first_grip is None:
            self.first_grip = st.grip
        rid = self.n_rolls
        self.n_rolls += 1
        if n.per_second is not None:
            if not C.MIN_ROLL_RATE <= n.per_second <= C.MAX_ROLL_RATE:
                self.rep.error(n.span, f"roll speed {n.per_second:g}/s is outside {C.MIN_ROLL_RATE:g}–{C.MAX_ROLL_RATE:g} strokes per second")
                count = 1
            else:
                secs = self.tempo.time_at(self.q + written) - self.tempo.time_at(self.q)
                count = max(1, round(secs * n.per_second))
        else:
            note = n.per_note or C.DEFAULT_ROLL_NOTE
            count = max(1, round(Fraction(written) / (Fraction(4 * S, note) * factor)))
        if len(self.pending) + count > C.MAX_STROKES:
            self.rep.error(n.span, f"this roll makes the score more than {C.MAX_STROKES} strokes")
            raise _TooBig()
        sub = _ratio(written, 1, count)
        for k in range(count):
            qk = self.q + _ratio(written, k, count)
            self.pending.append((qk, sub, written, hand, s.mode or st.hand_mode.get(hand) or st.mode,
                                 s.location or st.hand_location.get(hand) or st.location, drum,
                                 st.grip, self.intensity(s.dynamic, qk), tuplet, rid, s.span))
            hand = "L" if hand == "R" else "R"
        st.next_hand = hand
        q0 = self.q
        self.q = self.whole(self.q + written)
        self.last_span = n.span
        self.auto_bars()
        self.gliss_anchor = (q0, drum, True)

    def repeat(self, n: ast.Repeat, factor: Fraction, tuplet) -> None:
        if n.count < 1:
            self.rep.error(n.count_span, f"repeat count {n.count} must be at least 1")
            return
        if n.count > C.MAX_REPEAT:
            self.rep.error(n.count_span, f"repeat count {n.count} is more than {C.MAX_REPEAT}",
                           hint=f"a score is limited to {C.MAX_STROKES} strokes")
            return
        s, e = self.sizer.checked_size(n.body, n.span, self.rep)
        if len(self.pending) + s * n.count > C.MAX_STROKES or self.events + e * n.count > C.MAX_EVENTS:
            self.rep.error(n.count_span, f"repeat {n.count} expands to {s * n.count} strokes; the limit is {C.MAX_STROKES}",
                           hint="lower the repeat count")
            raise _TooBig()
        for _ in range(n.count):
            self.walk(n.body, top=False, factor=factor, tuplet=tuplet, at=n.span)

    def word(self, n: ast.Word, factor: Fraction, tuplet) -> None:
        if n.name in self.reserved_patterns:
            self.quiet_bar = True  # its bar cannot be counted: not a second error
        if n.name in DYNAMICS:
            self.dyn.set(self.q, dynamic_intensity(n.name))
            return
        if n.name in self.patterns:
            if n.name in self.pattern_stack:
                self.rep.error(n.span, f"pattern '{n.name}' uses itself",
                               hint="chain: " + " -> ".join(self.pattern_stack + [n.name]))
                raise _TooBig()
            if len(self.pattern_stack) >= C.MAX_PATTERN_DEPTH:
                self.rep.error(n.span, f"patterns nested more than {C.MAX_PATTERN_DEPTH} deep")
                raise _TooBig()
            s, e = self.sizer.checked_size(self.patterns[n.name].body, n.span, self.rep)
            if len(self.pending) + s > C.MAX_STROKES:
                self.rep.error(n.span, f"pattern '{n.name}' expands to {s} strokes; the limit is {C.MAX_STROKES}")
                raise _TooBig()
            self.pattern_stack.append(n.name)
            self.walk(self.patterns[n.name].body, top=False, factor=factor, tuplet=tuplet, at=n.span)
            self.pattern_stack.pop()
            return
        name = n.name
        if name in self.reserved_patterns:
            return  # its declaration was refused, with an error there
        for kind, words in (("a playing mode", MODES), ("a location", LOCATIONS), ("a grip", GRIPS)):
            if name in words:
                directive = {"a playing mode": "mode", "a location": "location", "a grip": "grip"}[kind]
                self.rep.error(n.span, f"'{name}' is {kind}, not a stroke",
                               hint=f"to play {name} strokes, write: {directive} {name}")
                return
        if name[:1] in ("R", "L") and len(name) > 1 and (name[1].isdigit() or name[1] in "ocr"):
            self.rep.error(n.span, f"'{name}' is not a stroke",
                           hint="a stroke is [mode][hand][note value][location][@drum][!dynamic], e.g. >R8c")
            return
        choices = list(self.patterns) + list(DYNAMICS) + sorted(_keywords()) + list(MODES)
        s = suggest(name, choices)
        msg = f"unknown name '{name}'" + (f"; did you mean '{s}'?" if s else "")
        hint = None
        if s in MODES:
            hint = f"to play {s} strokes, write: mode {s}"
        elif not s:
            hint = "a bare word is a dynamic (pp p mp mf f ff) or a pattern's name"
        self.rep.error(n.span, msg, hint=hint)

    def resolve_drum(self, name: str, span: ast.Span) -> str:
        ids = [d.id for d in self.h.drums]
        if name in ids and not self.h.default_drum:
            return name
        if name in self.h.reserved_drums:
            return self.st.drum  # its declaration was refused, with an error there
        if self.h.default_drum:
            self.rep.error(span, f"unknown drum '{name}': the score declares no drums",
                           hint=f"declare it in the header, e.g. drum {name} 29in F2 (without drums a score "
                                "plays one 29in drum tuned to F2)")
        else:
            self.rep.error(span, f"unknown drum '{name}'{did_you_mean(name, ids)}",
                           hint="declared drums: " + ", ".join(ids))
        return self.st.drum

    def directive(self, n: ast.Directive) -> None:
        rep, st, v = self.rep, self.st, n.value
        sp = n.value_span
        if n.kind == "mode":
            if v in MODES:
                st.mode = v
                st.hand_mode.clear()  # both hands again
            else:
                rep.error(sp, f"unknown playing mode '{v}'{did_you_mean(v, MODES)}", hint="modes are " + ", ".join(MODES))
        elif n.kind == "location":
            v2 = C.LOCATION_LETTERS.get(v, v)
            if v2 in LOCATIONS:
                st.location = v2
                st.hand_location.clear()  # both hands again
            else:
                rep.error(sp, f"unknown location '{v}'{did_you_mean(v, LOCATIONS)}",
                          hint="locations are one-third (o), center (c) and rim (r)")
        elif n.kind == "dynamic":
            if v in DYNAMICS:
                self.dyn.set(self.q, dynamic_intensity(v))
            else:
                rep.error(sp, f"unknown dynamic '{v}'{did_you_mean(v, DYNAMICS)}", hint="dynamics are " + " ".join(DYNAMICS))
        elif n.kind == "drum":
            st.drum = self.resolve_drum(v, sp)
        elif n.kind == "grip":
            if v in GRIPS:
                st.grip = v
            else:
                rep.error(sp, f"unknown grip '{v}'{did_you_mean(v, GRIPS)}", hint="grips are french and german")
        elif n.kind == "mallets":
            muffling.mallets(self, n)
        elif n.kind == "sticking":
            if v in ("R", "L"):
                st.next_hand = v
            else:
                rep.error(sp, f"sticking takes a hand, R or L, not '{v}'",
                          hint="sticking L: the next stroke without a hand is played by the left hand")

    # ===== retuning (muta) and pedal glissando
    def new_pitch(self, drum: str, pitch: str, span: ast.Span, what: str) -> bool:
        """Whether ``pitch`` is a pitch that ``drum`` reaches (TAB 4.1); else an error."""
        try:
            instrument.midi_number(pitch)
        except ValueError:
            self.rep.error(span, f"'{pitch}' is not a pitch", hint="write a note name and octave, e.g. F2, Bb2, F#3")
            return False
        d = next(x for x in self.h.drums if x.id == drum)
        if not instrument.in_range(d.size_in, pitch):
            lo, hi = instrument.DRUM_RANGES[d.size_in]
            others = [f"'{x.id}' ({x.size_in}in, {instrument.DRUM_RANGES[x.size_in][0]}–{instrument.DRUM_RANGES[x.size_in][1]})"
                      for x in self.h.drums if x.id != drum and instrument.in_range(x.size_in, pitch)]
            hint = (f"{what} another drum: " + ", ".join(others)) if others else (
                "sizes that reach it: " + (", ".join(f"{s}in" for s in instrument.DRUM_RANGES
                                                    if instrument.in_range(s, pitch)) or "none"))
            self.rep.error(span, f"{pitch} is outside the range of the {d.size_in}in drum '{drum}' ({lo}–{hi})", hint=hint)
            return False
        return True

    def busy(self, drum: str, q: Ticks, span: ast.Span, what: str) -> bool:
        end = self.gliss_until.get(drum)
        if end is not None and q < end:
            self.rep.error(span, f"{what} while drum '{drum}' is still in a glissando",
                           hint=f"the glissando ends {_plural(_quarters(end - q) / self.beat_q, 'beat')} later")
            return True
        return False

    def muta(self, n: ast.Muta) -> None:
        if n.drum not in {d.id for d in self.h.drums} or self.h.default_drum:
            self.resolve_drum(n.drum, n.drum_span)  # reports it
            return
        if not self.new_pitch(n.drum, n.pitch, n.pitch_span, "retune") or self.busy(n.drum, self.q, n.span, "a retuning"):
            return
        old = self.pitch_now[n.drum]
        if instrument.midi_number(old) == instrument.midi_number(n.pitch):
            self.rep.warning(n.pitch_span, f"drum '{n.drum}' is already tuned to {old}", hint="remove this muta")
            return
        self.changes.append(("muta", self.q, 0, n.drum, old, n.pitch, n.span, False))
        self.pitch_now[n.drum] = n.pitch

    def gliss(self, n: ast.Gliss) -> None:
        anchor, self.gliss_anchor = self.gliss_anchor, None
        if anchor is None:
            self.rep.error(n.span, "a glissando must come right after the stroke or roll it bends",
                           hint="write it after the note, e.g. roll R1 gliss to C3 over 4 beats")
            return
        q0, drum, rolled = anchor
        length = self.span_q(n.amount, n.unit, n.amount_span)
        if length is None or not self.new_pitch(drum, n.pitch, n.pitch_span, "gliss on") \
                or self.busy(drum, q0, n.span, "a glissando"):
            return
        old = self.pitch_now[drum]
        if instrument.midi_number(old) == instrument.midi_number(n.pitch):
            self.rep.error(n.pitch_span, f"a glissando to {n.pitch} on drum '{drum}', which is already tuned to {old}",
                           hint="glide to another pitch, or remove it")
            return
        self.changes.append(("gliss", q0, length, drum, old, n.pitch, n.span, rolled))
        self.pitch_now[drum] = n.pitch
        self.gliss_until[drum] = q0 + length

    def set_meter(self, n: ast.Meter) -> None:
        if not (1 <= n.num <= 32) or n.den not in (1, 2, 4, 8, 16, 32):
            self.rep.error(n.span, f"'{n.num}/{n.den}' is not a meter",
                           hint="the top is 1–32 beats, the bottom a note value: 4/4, 3/4, 6/8")
            return
        if self.q != self.bar_start:
            self.rep.error(n.span, "a meter change must come at the start of a bar", hint="put it right after a '|'")
            return
        self.meter = (n.num, n.den)
        self.bar_meter = self.meter
        self.bar_len = 4 * n.num * S // n.den

    def tempo_ramp(self, n: ast.TempoRamp) -> None:
        if n.start is not None:
            b0 = self.check_bpm(n.start)
        else:
            b0 = self.tempo.bpm_at(self.q)
        b1 = self.check_bpm(n.target)
        length = self.span_q(n.amount, n.unit, n.amount_span)
        if b0 is None or b1 is None or length is None:
            return
        if n.kind == "accel" and not b1 > b0:
            self.rep.error(n.target.span, f"accel to {n.target.bpm:g} does not speed up from {b0:g}",
                           hint="use rit to slow down")
            return
        if n.kind == "rit" and not b1 < b0:
            self.rep.error(n.target.span, f"rit to {n.target.bpm:g} does not slow down from {b0:g}",
                           hint="use accel to speed up")
            return
        before = self.tempo.bpm_at(self.q)
        unit = self.tempo_marks[-1][2] if self.tempo_marks else Fraction(1)
        self.before_ramp = (before, unit)
        self.tempo.ramp(self.q, b0, b1, length, n.curve)
        if self.tempo_marks and n.target.unit_q != self.tempo_marks[-1][2]:
            self.tempo_marks.append((self.q, b0 / float(n.target.unit_q), n.target.unit_q))

    def dyn_ramp(self, n: ast.DynamicRamp) -> None:
        if n.target not in DYNAMICS:
            self.rep.error(n.target_span, f"unknown dynamic '{n.target}'{did_you_mean(n.target, DYNAMICS)}",
                           hint="dynamics are " + " ".join(DYNAMICS))
            return
        length = self.span_q(n.amount, n.unit, n.amount_span)
        if length is None:
            return
        now, target = self.dyn.at(self.q), dynamic_intensity(n.target)
        if n.kind == "cresc" and not target > now:
            self.rep.error(n.target_span, f"cresc to {n.target} is not louder than {intensity_dynamic(now)}", hint="use dim to get softer")
            return
        if n.kind == "dim" and not target < now:
            self.rep.error(n.target_span, f"dim to {n.target} is not softer than {intensity_dynamic(now)}", hint="use cresc to get louder")
            return
        self.dyn.ramp(self.q, target, length)

    # --- bars ------------------------------------------------------------------------
    def auto_bars(self) -> None:
        if self.has_barlines:
            return
        while self.q >= self.bar_start + self.bar_len:
            self.close_bar(self.bar_start + self.bar_len)

    def close_bar(self, end: Ticks) -> None:
        self.bars.append((self.bar_no, self.bar_start, end - self.bar_start, self.bar_meter))
        self.bar_no += 1
        self.bar_start = end
        self.bar_meter = self.meter
        self.bar_len = 4 * self.meter[0] * S // self.meter[1]

    def barline(self, n: ast.BarLine) -> None:
        length = self.q - self.bar_start
        if self.quiet_bar:
            self.quiet_bar = False
        elif length == 0:
            self.rep.error(n.span, f"bar {self.bar_no} is empty", hint="remove the extra '|' or fill the bar with a rest")
        elif length != self.bar_len:
            n_, d_ = self.bar_meter
            beat = Fraction(4, d_)
            self.rep.error(n.span, f"bar {self.bar_no} has {_plural(_quarters(length) / beat, 'beat')} but the meter {n_}/{d_} needs {n_}",
                           hint=("add " if length < self.bar_len else "remove ") + _plural(_quarters(abs(self.bar_len - length)) / beat, "beat"))
        self.close_bar(self.q)

    def finish_bars(self) -> None:
        length = self.q - self.bar_start
        if length == 0:
            return
        if self.has_barlines and length != self.bar_len and self.last_span is not None and not self.quiet_bar:
            n_, d_ = self.bar_meter
            beat = Fraction(4, d_)
            self.rep.error(self.last_span, f"the last bar (bar {self.bar_no}) has {_plural(_quarters(length) / beat, 'beat')} but the meter {n_}/{d_} needs {n_}",
                           hint="complete it, e.g. with a rest such as z4, and end it with '|'")
        self.close_bar(self.q)


# ============================================================================ timeline


def _intensity_dynamic(intensity: float) -> str:
    """``types.intensity_dynamic`` without numpy (same rounding): the nearest marking."""
    return DYNAMICS[int(round(min(max(float(intensity), 0.0), 1.0) * (len(DYNAMICS) - 1)))]




# ===== grace notes and double stops


def _grace_and_double(marks: dict[int, dict], strokes: list[Stroke], spans: list[ast.Span],
                      rep: Reporter) -> set[int]:
    """Put each grace stroke its lead before its main stroke and mark it (``grace``), mark
    the double stops (``double_id``); report a grace stroke before the score's start or
    whose hand is still busy.  Returns the busy grace strokes."""
    for k, m in marks.items():
        s = strokes[k]
        if "grace" in m:
            strokes[k] = dataclasses.replace(s, time_s=s.time_s - m["lead_s"], duration_s=m["lead_s"],
                                             grace=m["grace"])
        else:
            strokes[k] = dataclasses.replace(s, double_id=m["double_id"])
    busy: set[int] = set()
    last: dict[str, int] = {}
    for k, s in enumerate(strokes):
        if s.grace is not None:
            kind = s.grace
            lead = marks[k]["lead_s"]
            if s.time_s < 0:
                rep.error(spans[k], f"this {kind}'s grace stroke would sound {lead * 1000:.0f} ms before the score begins",
                          hint="begin the score with a rest, e.g. z8, so the grace stroke has time before the beat")
            prev = last.get(s.hand)
            if prev is not None and strokes[prev].time_s > s.time_s - playability.MIN_IOI_S:
                p = strokes[prev]
                gap = (s.time_s - p.time_s) * 1000
                when = f"{gap:.0f} ms after" if gap > 0 else f"{-gap:.0f} ms before" if gap < 0 else "with"
                other = "L" if s.hand == "R" else "R"
                own = lead > C.GRACE_LEAD_S * 1.5  # a drag's first grace: the main hand's own
                swap = other if own else s.hand
                rep.error(spans[k], f"hand {s.hand} is busy for this {kind}'s grace stroke: it would strike "
                                    f"{lead * 1000:.0f} ms before the main stroke (bar {s.bar}), {when} its own "
                                    f"stroke at line {p.line}, column {p.col} (one hand needs "
                                    f"{playability.MIN_IOI_S * 1000:.0f} ms between strokes)",
                          hint=f"give the {kind} to hand {swap} ({kind} {swap}...), or leave hand {s.hand} free "
                               "before it")
                busy.add(k)
        last[s.hand] = k
    return busy


def build_timeline(items: list[ast.Node], rep: Reporter, *, main_display: str, base_dir: Path) -> Timeline | None:
    header = read_header(items, rep, base_dir, main_display)
    if not header.drums and not any(isinstance(i, ast.DrumDecl) for i in items):
        did, size, pitch = C.DEFAULT_DRUM
        header.drums.append(Drum(id=did, size_in=size, pitch=pitch, frequency_hz=instrument.pitch_frequency(pitch)))
        header.default_drum = True
    sch = Scheduler(items, header, rep)
    # The first tempo written before any music sets the timeline's nominal tempo.
    try:
        sch.run()
    except _TooBig:
        return None
    if rep.errors:
        return None
    if not sch.pending:
        rep.error(ast.Span(main_display, 1, 1), "the score has no strokes",
                  hint="write at least one stroke, e.g. R4 (right hand, quarter note)")
        return None
    tm = sch.tempo
    cur = tm.cursor(sch.q)  # every position below is at most sch.q, visited in order
    shift, fermatas = _fermata_shift(sch, tm)
    # Bars and their times.
    bars = tuple(Bar(number=no, time_s=tm.time_at(start) + shift(start), beats=_f(length * m[1], 4 * S), meter=m)
                 for no, start, length, m in sch.bars)
    strokes: list[Stroke] = []
    spans: list[ast.Span] = []
    sbars = sch.bars
    nbars = len(sbars)
    bi = 0
    no, start, _, m = sbars[0]
    next_start = sbars[1][1] if nbars > 1 else None  # where the next bar starts
    beat_den = 4 * S  # beat = 1 + (q - start)·m[1] / (4·S)
    stroke_times = cur.stroke
    marking: dict[float, str] = {}  # intensity -> nearest dynamic (few distinct values)
    for k, (q, dur, written, hand, mode, location, drum, grip, intensity, tuplet, roll_id, span) in enumerate(sch.pending):
        if next_start is not None and next_start <= q:
            while bi + 1 < nbars and sbars[bi + 1][1] <= q:
                bi += 1
            no, start, _, m = sbars[bi]
            next_start = sbars[bi + 1][1] if bi + 1 < nbars else None
        t0, bpm, t1 = stroke_times(q, q + dur)
        if fermatas:
            t0, t1 = t0 + shift(q), t1 + shift(q + dur)
        dynamic = marking.get(intensity)
        if dynamic is None:
            dynamic = marking[intensity] = _intensity_dynamic(intensity)
        if type(q) is int and type(start) is int and type(written) is int:  # whole ticks: int / int
            beat, offset_q, written_q = (beat_den + (q - start) * m[1]) / beat_den, q / S, written / S
        else:
            beat, offset_q, written_q = _f(beat_den + (q - start) * m[1], beat_den), _f(q, S), _f(written, S)
        strokes.append(Stroke(
            index=k, time_s=t0, bar=no, beat=beat, hand=hand, grip=grip, mode=mode, location=location,
            drum=drum, dynamic=dynamic, intensity=float(intensity), duration_s=t1 - t0, tempo_bpm=bpm,
            roll=roll_id is not None, offset_q=offset_q, written_q=written_q, tuplet=tuplet,
            roll_id=roll_id, line=span.line, col=span.col, file=span.file))
        spans.append(span)
    drums = tuple(header.drums)
    busy = _grace_and_double(sch.marks, strokes, spans, rep) if sch.marks else set()
    # Reach and same-hand rate: the planner's own rule, so check and compile refuse what
    # the planner would (warnings and errors, in source order).
    refused = set()
    for f in playability.assess(strokes, drums, header.setup):
        if f.stroke in busy and f.rule == "rate":
            continue  # said better by the busy grace hand's own error
        rep.diag(spans[f.stroke], f.message, hint=f.hint, severity=f.severity, topic=f.rule)
        if f.severity == "error":
            refused.add(f.stroke)
    # A marking the hand cannot reach at this tempo (the gesture stage plays it softer);
    # a stroke the rule above refuses is not played at all, and a busy grace hand's stroke
    # already has its error, so neither gets such a warning.
    for i, message, hint in unreachable_dynamics(strokes):
        if i not in refused and i not in busy:
            rep.diag(spans[i], message, hint=hint, severity="warning", topic="unreachable-dynamic")
    muffles, mallet_changes = muffling.finish(sch, strokes, spans, rep, tm, shift)
    pitch_changes = _pitch_changes(sch, tm, strokes, drums, rep, shift)
    tempo_pts = tuple(TempoPoint(time_s=t + shift(q * S), beat=q, bpm=b) for t, q, b in tm.points(sch.q))
    marks: tuple[TempoMark, ...] = ()
    if any(unit != 1 for _, _, unit in sch.tempo_marks):  # the written beat unit matters only then
        marks = tuple(TempoMark(offset_q=_f(q, S), time_s=tm.time_at(q) + shift(q), bpm=float(bpm),
                                unit_q=float(unit)) for q, bpm, unit in sch.tempo_marks)
    warnings = tuple(Warning_(file=d.file, line=d.line, col=d.col, message=d.message) for d in rep.warnings)
    return Timeline(
        title=header.title, composer=header.composer, grip=sch.first_grip or sch.st.grip, seed=header.seed,
        meter=sch.bars[0][3] if sch.bars else sch.meter, tempo_bpm=tm.bpm_at(0), drums=drums,
        strokes=tuple(strokes), duration_s=tm.time_at(sch.q) + shift(sch.q), bars=bars, tempo=tempo_pts, warnings=warnings,
        performer_height_m=header.height_m, performer_mass_kg=header.mass_kg,
        performer_seat_m=header.seat_m, setup=header.setup,
        library=header.library, source=main_display, fermatas=fermatas, tempo_marks=marks,
        pitch_changes=pitch_changes, muffles=muffles, mallets=mallet_changes)


# ===== fermata


def _fermata_shift(sch: Scheduler, tm: TempoMap):
    """(shift, fermatas): ``shift(q)`` is how much later than the tempo map a position
    ``q`` (ticks) sounds — the sum of what every fermata ending at or before it holds over
    its written length — and the timeline's :class:`Fermata` records."""
    if not sch.fermatas:
        return (lambda q: 0.0), ()
    rows = []
    for q0, q1, hold, k, span in sch.fermatas:
        written_s = tm.time_at(q1) - tm.time_at(q0)
        rows.append((q1, q0, written_s, written_s * float(hold), k, span))
    rows.sort(key=lambda r: r[0])
    ends = [r[0] for r in rows]
    cum = [0.0]
    for r in rows:
        cum.append(cum[-1] + (r[3] - r[2]))

    def shift(q) -> float:
        return cum[bisect.bisect_right(ends, q)]

    out = tuple(Fermata(offset_q=_f(q0, S), written_q=_f(q1 - q0, S), time_s=tm.time_at(q0) + shift(q0),
                        written_s=w, held_s=h, stroke=k, line=sp.line, col=sp.col)
                for q1, q0, w, h, k, sp in sorted(rows, key=lambda r: r[1]))
    return shift, out


# ===== retuning (muta) and pedal glissando


def _pitch_changes(sch: Scheduler, tm: TempoMap, strokes: list[Stroke], drums: tuple[Drum, ...],
                   rep: Reporter, shift=lambda q: 0.0) -> tuple[PitchChange, ...]:
    """The scheduler's retunings and glissandi at their times, with the player's checks:
    a retuning needs the drum unplayed for ``instrument.pedal_change_s`` and its ring
    ``RING_AUDIBLE_DB`` down (else the change is heard as a slide); a glissando's pedal
    moves at most PEDAL_MAX_SEMITONES_PER_S."""
    out = []
    by_drum: dict[str, list[Stroke]] = {d.id: [] for d in drums}
    for s in strokes:
        by_drum[s.drum].append(s)
    for kind, q, length, drum, old, new, span, rolled in sch.changes:
        t0, t1 = tm.time_at(q) + shift(q), tm.time_at(q + length) + shift(q + length)  # after any fermata's hold
        f_old, f_new = instrument.pitch_frequency(old), instrument.pitch_frequency(new)
        semis = instrument.midi_number(new) - instrument.midi_number(old)
        oq, lq = _f(q, S), _f(length, S)
        if kind == "muta":
            before = [s for s in by_drum[drum] if s.offset_q < oq - 1e-9]
            after = [s for s in by_drum[drum] if s.offset_q >= oq - 1e-9]
            if after:
                free_from = before[-1].time_s + before[-1].duration_s if before else 0.0
                free = after[0].time_s - free_from
                need = instrument.pedal_change_s(semis)
                if free < need:
                    rep.diag(span, f"drum '{drum}' is free for {free:.2f} s around this muta ({old} to {new}), "
                                      f"and a pedal change of {abs(semis)} semitones needs about {need:.2f} s",
                                hint=f"leave a longer rest on '{drum}' before its next stroke (bar {after[0].bar}), "
                                     "or retune another drum", severity="warning", topic="muta-time")
            if before:
                last = before[-1]
                fallen = 60.0 * (t0 - last.time_s) / instrument.principal_t60_s(f_old)
                if fallen < instrument.RING_AUDIBLE_DB:
                    rep.diag(span, f"drum '{drum}' still rings at this muta: its stroke of bar {last.bar} has fallen "
                                      f"only {fallen:.0f} dB (of {instrument.RING_AUDIBLE_DB:.0f}), so the retuning "
                                      "is heard as a slide",
                             hint="damp the drum before the change, or move the muta later in the rest",
                             severity="warning", topic="muta-ring")
        else:
            speed = abs(semis) / (t1 - t0) if t1 > t0 else math.inf
            if speed > instrument.PEDAL_MAX_SEMITONES_PER_S:
                need = abs(semis) / instrument.PEDAL_MAX_SEMITONES_PER_S
                rep.diag(span, f"this glissando ({old} to {new}) moves the pedal {speed:.1f} semitones a second, "
                                  f"faster than a foot sweeps it ({instrument.PEDAL_MAX_SEMITONES_PER_S:g} a second)",
                         hint=f"spread it over at least {need:.2f} s", severity="warning", topic="gliss-speed")
            # a struck (not rolled) note: its principal falls 60 dB in T60 — a slide after
            # that is not heard
            t60 = instrument.principal_t60_s(min(f_old, f_new))
            if not rolled and t1 - t0 > t60:
                rep.diag(span, f"the stroke has died away ({t60:.1f} s to fall 60 dB) before this "
                               f"{t1 - t0:.1f} s glissando ends",
                         hint="roll the note (roll R1 gliss to ...), or glide over a shorter span",
                         severity="warning", topic="gliss-ring")
        out.append(PitchChange(kind=kind, drum=drum, time_s=t0, end_s=t1, offset_q=oq, length_q=lq,
                               from_pitch=old, pitch=new, from_frequency_hz=f_old, frequency_hz=f_new,
                               line=span.line, col=span.col, file=span.file))
    return tuple(sorted(out, key=lambda c: (c.time_s, c.drum)))
