"""The evaluation summary of a simulated performance: counts and impact timing.

Pure functions of the :class:`~percscore.types.Performance` (its timeline inside), so the
numbers shown in the preview are testable without a terminal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percscore.types import Performance


@dataclass(frozen=True)
class Summary:
    """What a composer checks after a render.

    Timing errors are simulated impact onset minus scored time, in milliseconds, over the
    impacts matched to a stroke; ``None`` when there are none.
    """

    strokes: int
    impacts: int
    matched: int
    stray: int
    missing: int
    per_hand: dict[str, tuple[int, int]]  # hand -> (scored strokes, matched impacts)
    timing_mean_ms: float | None
    timing_mean_abs_ms: float | None
    timing_max_abs_ms: float | None
    velocity_range_mps: tuple[float, float] | None
    contact_mean_ms: float | None
    control: str
    worst: str | None = None  # where the largest timing error is, "bar 3 beat 2 (L)"

    def lines(self) -> list[str]:
        def f(x: float | None, unit: str, fmt: str = ".1f") -> str:
            return "n/a" if x is None else f"{x:{fmt}} {unit}"

        out = [
            f"controller          {self.control}",
            f"scored strokes      {self.strokes}",
            f"impacts simulated   {self.impacts}  (matched {self.matched}, stray {self.stray})",
            f"strokes missed      {self.missing}",
        ]
        for hand, (n, m) in sorted(self.per_hand.items(), reverse=True):
            out.append(f"  hand {hand}            {m} of {n} strokes struck")
        out += [
            f"timing error mean   {f(self.timing_mean_ms, 'ms', '+.1f')}",
            f"timing |error| mean {f(self.timing_mean_abs_ms, 'ms')}",
            f"timing |error| max  {f(self.timing_max_abs_ms, 'ms')}" + (f"  at {self.worst}" if self.worst else ""),
            "strike speed        " + ("n/a" if self.velocity_range_mps is None else
                                      f"{self.velocity_range_mps[0]:.2f}–{self.velocity_range_mps[1]:.2f} m/s"),
            f"contact time mean   {f(self.contact_mean_ms, 'ms')}",
        ]
        return out


def summarize(perf: Performance) -> Summary:
    tl = perf.timeline
    matched = [i for i in perf.impacts if i.stroke is not None and i.score_time_s is not None]
    err = np.array([(i.time_s - i.score_time_s) * 1e3 for i in matched], dtype=float)
    vel = np.array([i.normal_velocity_mps for i in perf.impacts], dtype=float)
    contact = np.array([i.contact_ms for i in perf.impacts], dtype=float)
    worst = None
    if len(err):
        k = int(np.argmax(np.abs(err)))
        by_index = {st.index: st for st in tl.strokes}
        st = by_index.get(matched[k].stroke)
        if st is not None:
            worst = f"bar {st.bar} beat {st.beat:g} ({st.hand}, line {st.line})"
    per_hand: dict[str, tuple[int, int]] = {}
    for hand in ("R", "L"):
        n = sum(1 for s in tl.strokes if s.hand == hand)
        if n:
            per_hand[hand] = (n, len({i.stroke for i in matched if i.hand == hand}))
    return Summary(
        strokes=len(tl.strokes),
        impacts=len(perf.impacts),
        matched=len(matched),
        stray=len(perf.impacts) - len(matched),
        missing=len(perf.missing),
        per_hand=per_hand,
        timing_mean_ms=float(err.mean()) if len(err) else None,
        timing_mean_abs_ms=float(np.abs(err).mean()) if len(err) else None,
        timing_max_abs_ms=float(np.abs(err).max()) if len(err) else None,
        velocity_range_mps=(float(vel.min()), float(vel.max())) if len(vel) else None,
        contact_mean_ms=float(contact.mean()) if len(contact) else None,
        control=perf.control,
        worst=worst,
    )
