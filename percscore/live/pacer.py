"""Wall-clock pacing: wait until an instant on ``time.perf_counter``'s clock.

``perf_counter`` is CLOCK_MONOTONIC on Linux: system-wide, so a receiver in another
process can compare its own ``perf_counter`` readings with the instants reported here.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from typing import Callable, Iterator

from percscore.live.constants import RT_PRIORITY, SPIN_MARGIN_S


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


@contextlib.contextmanager
def realtime_priority(enabled: bool = True) -> Iterator[str]:
    """Run the block with real-time scheduling of the calling thread, if the OS allows it.

    On a loaded machine the default time-sharing scheduler may leave a woken thread waiting
    behind other runnable work for several milliseconds; SCHED_FIFO (Linux; needs root or
    CAP_SYS_NICE / an rtprio limit) lets it run the moment its timer fires, as audio
    servers (JACK, Pd -rt, scsynth) do.  The thread sleeps between messages, so it never
    holds a core for more than SPIN_MARGIN_S at a time.  Yields a description of what was
    obtained ("SCHED_FIFO priority 10" or "normal (...)") and restores the old policy.
    """
    if not enabled:
        yield "normal (real-time scheduling not requested)"
        return
    if not hasattr(os, "sched_setscheduler"):
        yield "normal (real-time scheduling not available on this OS)"
        return
    try:
        old_policy = os.sched_getscheduler(0)
        old_param = os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
    except (OSError, AttributeError) as e:
        yield f"normal (real-time scheduling refused: {getattr(e, 'strerror', None) or e})"
        return
    try:
        yield f"SCHED_FIFO priority {RT_PRIORITY}"
    finally:
        try:
            os.sched_setscheduler(0, old_policy, old_param)
        except OSError:
            pass
