"""The gesture panel: mallet-tip height of each hand over the visible bars, in braille.

Each character cell of a braille plot is a 2 × 4 grid of dots, so a plot ``w`` characters
wide and ``h`` rows high resolves ``2w`` instants and ``4h`` heights.  The curve is
sampled from the compiled :class:`~percscore.types.TipTrajectory` (``tip[h, :, 2]`` over
``t``, metres), with consecutive samples joined by vertical runs of dots so fast
downstrokes stay visible; the y-range is the whole score's, so scrolling does not rescale
the plot.  Scheduled impacts (``impact_t`` / ``impact_hand``) colour their column.
"""

from __future__ import annotations

import numpy as np
from rich.style import Style
from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from percscore.types import TipTrajectory

# Braille dot bits by (column, row) in the 2 × 4 cell (Unicode U+2800 block layout).
_DOT = ((0x01, 0x02, 0x04, 0x40), (0x08, 0x10, 0x20, 0x80))
_BRAILLE0 = 0x2800

HAND_STYLE = {"R": Style(color="#61afef"), "L": Style(color="#e06c75")}
IMPACT_STYLE = Style(color="#ffd75f", bold=True)
LABEL = 4


def braille_plot(values: np.ndarray, lo: float, hi: float, rows: int,
                 marks: np.ndarray | None = None) -> list[list[tuple[str, bool]]]:
    """Plot ``values`` (2·W,) between ``lo`` and ``hi`` as ``rows`` lines of W braille cells.

    Returns ``rows`` lists of ``(char, marked)``; a cell is marked when any of its two dot
    columns has ``marks`` true (``marks``: (2·W,) bool).  Row 0 is the top.
    """
    n = len(values)
    w = n // 2
    dots_h = rows * 4
    span = hi - lo if hi > lo else 1.0
    # dot row index from the top: 0 = highest
    y = np.clip(np.round((hi - values) / span * (dots_h - 1)), 0, dots_h - 1).astype(int)
    cells = np.zeros((rows, w), dtype=np.int32)
    for j in range(2 * w):
        # join to the previous sample so steep downstrokes stay continuous
        a, b = (min(y[j - 1], y[j]), max(y[j - 1], y[j])) if j > 0 else (y[j], y[j])
        for yy in range(a, b + 1):
            cells[yy // 4, j // 2] |= _DOT[j % 2][yy % 4]
    marked = np.zeros(w, dtype=bool)
    if marks is not None:
        marked = marks[: 2 * w].reshape(w, 2).any(axis=1)
    return [[(chr(_BRAILLE0 + int(cells[r, c])), bool(marked[c])) for c in range(w)] for r in range(rows)]


class GesturePanel(Widget):
    """Braille plots of tip height, R above L, over the span the timeline shows."""

    DEFAULT_CSS = """
    GesturePanel { height: 2; }
    """

    trajectory: reactive[TipTrajectory | None] = reactive(None, always_update=True)  # arrays: no ==
    span: reactive[tuple[float, float] | None] = reactive(None)
    message: reactive[str] = reactive("gestures: waiting for the first compile")
    stale: reactive[bool] = reactive(False)
    rows_per_hand: reactive[int] = reactive(1)

    def render(self) -> Text:
        traj = self.trajectory
        if traj is None or len(traj.t) < 2:
            return Text(self.message, style="italic dim", no_wrap=True, overflow="ellipsis")
        width = max(2, self.size.width - LABEL)
        t0, t1 = self.span or (float(traj.t[0]), float(traj.t[-1]))
        ts = t0 + (np.arange(2 * width) + 0.5) / (2 * width) * (t1 - t0)
        z = traj.tip[:, :, 2]
        lo, hi = float(z.min()), float(z.max())
        dt = (t1 - t0) / (2 * width)
        out = Text(no_wrap=True, overflow="crop")
        rows = max(1, self.rows_per_hand)
        for h, hand in enumerate(traj.hands):
            values = np.interp(ts, traj.t, z[h])
            imp = traj.impact_t[traj.impact_hand == h]
            marks = np.zeros(2 * width, dtype=bool)
            idx = np.floor((imp - t0) / dt).astype(int) if dt > 0 else np.zeros(0, int)
            marks[idx[(idx >= 0) & (idx < 2 * width)]] = True
            plot = braille_plot(values, lo, hi, rows, marks)
            for r, line in enumerate(plot):
                # the hand, and with room the height scale (m) at the top and bottom rows
                label = f"{hand}{hi:.1f}" if r == 0 and rows > 1 else hand if r == 0 else ""
                if r == rows - 1 and rows > 1:
                    label = f" {lo:.1f}"
                out.append(label.ljust(LABEL)[:LABEL], style=HAND_STYLE.get(hand))
                for ch, m in line:
                    out.append(ch, style=IMPACT_STYLE if m else HAND_STYLE.get(hand))
                if not (h == len(traj.hands) - 1 and r == rows - 1):
                    out.append("\n")
        if self.stale:
            out.stylize("dim")
        return out
