"""Mallet-tip height per hand over time with the impacts marked (like the thesis's FIG 6.2b
and 6.5b), drawn with matplotlib's Agg backend.  Deterministic: no dates or software
versions in the file's metadata, so the same trajectory gives the same bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from percscore.instrument import HEAD_HEIGHT_M
from percscore.io import atomic_path
from percscore.types import TipTrajectory

HAND_COLOURS = {"R": "#1f5fa8", "L": "#c2452d"}
_NO_DATES = {".png": {"Software": None}, ".svg": {"Date": None, "Creator": None},
             ".pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}}


def plot_heights(traj: TipTrajectory, path: str | Path, *, title: str = "", t0: float | None = None,
                 t1: float | None = None, labels: dict[int, str] | None = None) -> None:
    """Write the figure to ``path`` (.png, .svg or .pdf, atomically).

    ``labels``: optional text per stroke index, drawn above its impact (e.g. the mode).
    """
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in _NO_DATES:
        from percscore.errors import PercscoreError

        raise PercscoreError(f"{path}: the plot is written as .png, .svg or .pdf")
    t = traj.t
    lo = t[0] if t0 is None else t0
    hi = t[-1] if t1 is None else t1
    m = (t >= lo) & (t <= hi)
    fig = Figure(figsize=(10, 3.6), dpi=110)
    ax = fig.add_subplot(1, 1, 1)
    for h, hand in enumerate(traj.hands):
        ax.plot(t[m], traj.tip[h, m, 2], color=HAND_COLOURS.get(hand, "k"), lw=1.2, label=f"{hand} hand")
        sel = (np.asarray(traj.impact_hand) == h) & (traj.impact_t >= lo) & (traj.impact_t <= hi)
        ax.plot(traj.impact_t[sel], traj.impact_point[sel, 2], "o", ms=4, color=HAND_COLOURS.get(hand, "k"))
        if labels:
            for k in np.flatnonzero(sel):
                text = labels.get(int(traj.impact_stroke[k]))
                if text:
                    ax.annotate(text, (traj.impact_t[k], traj.impact_point[k, 2]), xytext=(0, -12),
                                textcoords="offset points", ha="center", fontsize=6,
                                color=HAND_COLOURS.get(hand, "k"))
    ax.axhline(HEAD_HEIGHT_M, color="0.6", lw=0.8, ls="--", label="drum head")
    ax.set_xlim(lo, hi)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("mallet-tip height (m)")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8, ncols=3)
    ax.grid(alpha=0.25)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=suffix[1:], metadata=_NO_DATES[suffix])
