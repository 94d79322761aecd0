"""Wall-clock pacing: wait until an instant on ``time.perf_counter``'s clock.

``perf_counter`` is CLOCK_MONOTONIC on Linux: system-wide, so a receiver in another
process can compare its own ``perf_counter`` readings with the instants reported here.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

from percscore.live.constants import SPIN_MARGIN_S


class Pacer:
    """Sleeps until shortly before a target instant, then spins to it.

    The coarse wait goes through ``stop.wait`` so another thread (or a signal handler)
    can end playback at once; the spin calls ``time.sleep(0)``, which releases the GIL, so
    threads of the same process (an OSC server in a test, an audio callback) keep running.
    """

    def __init__(self, *, spin_margin_s: float = SPIN_MARGIN_S, clock: Callable[[], float] = time.perf_counter,
                 stop: threading.Event | None = None) -> None:
        self.spin_margin_s = spin_margin_s
        self.clock = clock
        self.stop = stop or threading.Event()

    def wait_until(self, target: float) -> float | None:
        """Return the clock reading at or just after ``target`` (s), or None if stopped."""
        clock, margin, stop = self.clock, self.spin_margin_s, self.stop
        while True:
            now = clock()
            remaining = target - now
            if remaining <= 0.0:
                return now
            if stop.is_set():
                return None
            if remaining > margin:
                if stop.wait(remaining - margin):
                    return None
            else:
                time.sleep(0)
