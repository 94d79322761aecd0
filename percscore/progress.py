"""Progress reporting for long stages.

Stages accept ``progress: ProgressFn | None`` and call it with a fraction in [0, 1]
(monotonic, ending at 1.0).  They never print.  The CLI turns the calls into a rich
progress bar on a terminal, and into sparse plain lines otherwise (logs, CI).
"""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, Iterator

ProgressFn = Callable[[float], None]


@contextlib.contextmanager
def stage_bars(enabled: bool = True) -> Iterator[Callable[[str], ProgressFn]]:
    """Yield ``bar(label) -> ProgressFn``; each call opens a new bar for one stage."""
    if not enabled:
        yield lambda label: (lambda f: None)
        return
    if sys.stderr.isatty():
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn("{task.description:<10}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                      TimeElapsedColumn(), transient=False) as prog:
            def bar(label: str) -> ProgressFn:
                task = prog.add_task(label, total=1.0)
                return lambda f: prog.update(task, completed=max(0.0, min(1.0, f)))

            yield bar
    else:
        def bar(label: str) -> ProgressFn:
            last = [-1]

            def fn(f: float) -> None:
                step = int(max(0.0, min(1.0, f)) * 4)  # 0, 25, 50, 75, 100 %
                if step > last[0]:
                    last[0] = step
                    print(f"{label}: {step * 25}%", file=sys.stderr, flush=True)

            return fn

        yield bar
