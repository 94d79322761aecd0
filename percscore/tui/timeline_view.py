"""The timeline panel: the strokes of each hand in two lanes over bars.

Layout is *musical*, not proportional: every onset (strokes struck at the same instant)
gets one cell of ``CELL`` characters, and every bar starts with a bar line, so a bar of
sixteenths and a bar of half notes are both readable at 80 columns (the gesture panel
below shows real time).  A cell shows the playing-mode symbol as it is typed in the score
(``~ - > ^ . *``) and the impact location's letter (``o c r``).  Rows::

    ruler   │1 ♩=96        │2
    R       >c  .r          ~o
    L           -o  -o
    marks   mf @A           ff

The panel keeps a horizontal window that follows the stroke under the editor's cursor
(scrolling only when that stroke would leave the view, like an editor does), and tells the
app which span of time, in whole bars, is visible so the gesture panel can show the same.
"""

from __future__ import annotations

from dataclasses import dataclass

from rich.style import Style
from rich.text import Text
from textual.message import Message
from textual.reactive import reactive
from textual.widget import Widget

from percscore.types import Stroke, Timeline

#: Mode symbols, spelled as the stroke token writes them (docs/notation.md).
MODE_SYMBOL = {"legato": "~", "tenuto": "-", "accent": ">", "vertical-accent": "^",
               "staccato": ".", "piston": "*"}
#: Location letters, the thesis's abbreviations (o = one-third, c = center, r = rim).
LOCATION_LETTER = {"one-third": "o", "center": "c", "rim": "r"}

CELL = 3  # characters per onset: symbol, location, gap
LABEL = 4  # the lane label column ("R   ")
TEMPO_JUMP_BPM = 8  # a mid-bar tempo change this large is marked where it happens
_T_EPS = 1e-6  # s; strokes closer than this are one onset (simultaneous hands)

HAND_STYLE = {"R": Style(color="#61afef", bold=True), "L": Style(color="#e06c75", bold=True)}
LOC_STYLE = {"o": Style(color="#abb2bf"), "c": Style(color="#56b6c2"), "r": Style(color="#e5c07b")}
BAR_STYLE = Style(color="#5c6370")
MARK_STYLE = Style(color="#c678dd", italic=True)
DRUM_STYLE = Style(color="#e5c07b")
TEMPO_STYLE = Style(color="#d19a66")
CURSOR_STYLE = Style(reverse=True, bold=True)


@dataclass(frozen=True)
class Column:
    """One column group of the layout: a bar line (``bar`` set) or an onset (``strokes``)."""

    x: int  # first character, from the start of the score
    width: int
    bar: int | None = None
    time_s: float = 0.0
    strokes: tuple[Stroke, ...] = ()


def layout(timeline: Timeline) -> list[Column]:
    """Columns for every bar line and onset of the score, left to right."""
    cols: list[Column] = []
    x = 0
    bar_starts = {b.number: b.time_s for b in timeline.bars}
    strokes = sorted(timeline.strokes, key=lambda s: (s.time_s, s.hand != "R", s.index))
    current_bar = None
    i = 0
    while i < len(strokes):
        s = strokes[i]
        if s.bar != current_bar:
            # bars with no stroke at all (whole rests) still get their line
            first = (current_bar + 1) if current_bar is not None else s.bar
            for n in range(first, s.bar + 1):
                cols.append(Column(x=x, width=1, bar=n, time_s=bar_starts.get(n, s.time_s)))
                x += 1
            current_bar = s.bar
        group = [s]
        while i + 1 < len(strokes) and abs(strokes[i + 1].time_s - s.time_s) < _T_EPS \
                and strokes[i + 1].bar == s.bar:
            i += 1
            group.append(strokes[i])
        cols.append(Column(x=x, width=CELL, time_s=s.time_s, strokes=tuple(group)))
        x += CELL
        i += 1
    return cols


def bar_span(timeline: Timeline, first_bar: int, last_bar: int) -> tuple[float, float]:
    """Start and end (s) of bars ``first_bar``..``last_bar`` inclusive."""
    starts = {b.number: b.time_s for b in timeline.bars}
    t0 = starts.get(first_bar, 0.0)
    t1 = starts.get(last_bar + 1, timeline.duration_s)
    if t1 <= t0:
        t1 = max(timeline.duration_s, t0 + 1e-3)
    return t0, t1


class TimelinePanel(Widget):
    """Two lanes of strokes (R above, L below) with bars, tempo, dynamics, drum changes."""

    DEFAULT_CSS = """
    TimelinePanel { height: 4; }
    """

    class Window(Message):
        """The visible span changed: whole bars from ``t0`` to ``t1`` seconds."""

        def __init__(self, t0: float, t1: float) -> None:
            super().__init__()
            self.t0 = t0
            self.t1 = t1

    timeline: reactive[Timeline | None] = reactive(None, always_update=True)
    highlight: reactive[frozenset[int]] = reactive(frozenset())
    stale: reactive[bool] = reactive(False)

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._cols: list[Column] = []
        self._start = 0  # first visible character of the layout
        self._window: tuple[float, float] | None = None

    # --- data -------------------------------------------------------------------------
    def watch_timeline(self, timeline: Timeline | None) -> None:
        self._cols = layout(timeline) if timeline else []
        self._follow()

    def watch_highlight(self, _: frozenset[int]) -> None:
        self._follow()

    def on_resize(self) -> None:
        self._follow()

    def highlighted_column(self) -> Column | None:
        for c in self._cols:
            if any(s.index in self.highlight for s in c.strokes):
                return c
        return None

    def visible_columns(self) -> list[Column]:
        width = max(1, self.size.width - LABEL)
        return [c for c in self._cols if c.x >= self._start and c.x + c.width <= self._start + width]

    def _follow(self) -> None:
        """Scroll so the highlighted onset is visible; report the visible bars' time span."""
        width = max(1, self.size.width - LABEL)
        total = self._cols[-1].x + self._cols[-1].width if self._cols else 0
        col = self.highlighted_column()
        if col is not None:
            if col.x < self._start:
                self._start = max(0, col.x - CELL)
            elif col.x + col.width > self._start + width:
                self._start = col.x + col.width - width + CELL
        self._start = max(0, min(self._start, max(0, total - width)))
        self._report_window()
        self.refresh()

    def _report_window(self) -> None:
        vis = self.visible_columns()
        tl = self.timeline
        if not vis or tl is None:
            window = None
        else:
            bars_seen = [c.bar if c.bar is not None else c.strokes[0].bar for c in vis]
            window = bar_span(tl, min(bars_seen), max(bars_seen))
        if window != self._window:
            self._window = window
            if window is not None:
                self.post_message(self.Window(*window))

    # --- drawing ----------------------------------------------------------------------
    def render(self) -> Text:
        tl = self.timeline
        if tl is None:
            return Text("no timeline yet: the score has not compiled", style="italic dim")
        width = max(1, self.size.width - LABEL)
        rows = [[" "] * width for _ in range(4)]
        styles: list[list[Style | None]] = [[None] * width for _ in range(4)]

        def put(row: int, x: int, text: str, style: Style | None, *, only_if_free: bool = False) -> None:
            x -= self._start
            if x < 0 or x + len(text) > width:
                return
            if only_if_free and any(ch != " " for ch in rows[row][x:x + len(text)]):
                return
            for k, ch in enumerate(text):
                rows[row][x + k] = ch
                styles[row][x + k] = style

        prev: dict[str, str] = {}
        last_tempo = None
        bar_x = {c.bar: c.x for c in self._cols if c.bar is not None}
        for c in self._cols:
            if c.bar is not None:
                for r in range(4):
                    put(r, c.x, "│", BAR_STYLE)
                put(0, c.x + 1, str(c.bar), BAR_STYLE)
                continue
            for s in c.strokes:
                lane = 1 if s.hand == "R" else 2
                sym = MODE_SYMBOL.get(s.mode, "?")
                loc = LOCATION_LETTER.get(s.location, "?")
                hl = s.index in self.highlight
                put(lane, c.x, sym, CURSOR_STYLE if hl else HAND_STYLE[s.hand])
                put(lane, c.x + 1, loc, CURSOR_STYLE if hl else LOC_STYLE.get(loc))
            s = c.strokes[0]
            bpm = round(s.tempo_bpm)
            # Tempo at the score's first onset, then at a bar's first onset when it has
            # moved, or mid-bar on a jump: one mark per stroke of an accelerando is noise.
            first_in_bar = c.x == bar_x.get(s.bar, -1) + 1
            if last_tempo is None or (bpm != last_tempo and first_in_bar) \
                    or abs(bpm - last_tempo) >= TEMPO_JUMP_BPM:
                # after the bar number when it starts a bar
                x = c.x + len(str(s.bar)) + 1 if first_in_bar else c.x
                put(0, x, f"♩={bpm}", TEMPO_STYLE, only_if_free=True)
                last_tempo = bpm
            marks = []
            if s.dynamic != prev.get("dyn"):
                marks.append((s.dynamic, MARK_STYLE))
            drums = sorted({x.drum for x in c.strokes})
            if len(tl.drums) > 1 and drums != prev.get("drum"):
                marks.append(("@" + "/".join(drums), DRUM_STYLE))
            x = c.x
            for text, style in marks:
                put(3, x, text, style, only_if_free=True)
                x += len(text) + 1
            prev["dyn"] = s.dynamic
            prev["drum"] = drums  # type: ignore[assignment]

        out = Text(no_wrap=True, overflow="crop")
        labels = ["bar", "R", "L", ""]
        for r in range(4):
            lab_style = HAND_STYLE.get(labels[r], BAR_STYLE)
            out.append(labels[r].ljust(LABEL), style=lab_style)
            for ch, st in zip(rows[r], styles[r]):
                out.append(ch, style=st)
            if r < 3:
                out.append("\n")
        if self.stale:
            out.stylize("dim")
        return out
