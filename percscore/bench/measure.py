"""Measuring tools: wall time, peak memory, and the machine a figure came from.

Times are wall-clock seconds from ``time.perf_counter``.  On a shared, noisy machine a
single timing says little; the benchmarks therefore report *ratios* (simulated seconds per
wall second, ours ÷ a bare loop timed right beside it) and take the best of a few repeats
for short measurements, because noise only ever makes a run slower.
"""

from __future__ import annotations

import os
import platform
import resource
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Timing:
    """Best, median and first wall time (s) over ``repeats`` runs, the CPU time (s, all
    threads of this process, ``time.process_time``, plus the worker processes it started
    and waited for during the run, e.g. the physics stage's segments) of the best run, and
    the last result.

    On a shared machine the wall time includes waiting for a core; the CPU time does not
    (but it adds up threads and workers: a run using two cores fully shows twice its wall
    time)."""

    best_s: float
    median_s: float
    repeats: int
    result: Any
    first_s: float = 0.0
    cpu_s: float = 0.0
    children_cpu_s: float = 0.0


def timed(fn: Callable[[], T], *, repeats: int = 1) -> Timing:
    """Run ``fn`` ``repeats`` times; best and median wall time."""
    runs: list[tuple[float, float, float]] = []
    result = None
    for _ in range(max(1, repeats)):
        w = _children_cpu_s()
        c = time.process_time()
        t = time.perf_counter()
        result = fn()
        wall = time.perf_counter() - t
        own, workers = time.process_time() - c, _children_cpu_s() - w
        runs.append((wall, own + workers, workers))
    first = runs[0][0]
    runs.sort()
    return Timing(best_s=runs[0][0], median_s=runs[len(runs) // 2][0], repeats=len(runs), result=result,
                  first_s=first, cpu_s=runs[0][1], children_cpu_s=runs[0][2])


def _children_cpu_s() -> float:
    """User + system CPU seconds of this process's finished (waited-for) children."""
    t = os.times()
    return t.children_user + t.children_system


def peak_rss_mb() -> float:
    """Peak resident set size of this process so far, in MiB.

    Linux: VmHWM from /proc/self/status, the high-water mark of this process's own memory
    map.  (getrusage's ru_maxrss is kept across fork + exec, so a fresh child process would
    report its parent's peak.)  Elsewhere: getrusage (KiB on Linux/BSD, bytes on macOS).
    """
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


def reset_peak_rss() -> bool:
    """Reset this process's peak resident set (VmHWM) to what is resident now, so the next
    :func:`peak_rss_mb` covers only what follows.  Linux only (writing "5" to
    /proc/self/clear_refs); False where that is not possible."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def current_rss_mb() -> float:
    """Resident set size now, in MiB (from /proc on Linux; the peak elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / (1024.0 * 1024.0)
    except (OSError, ValueError, IndexError):
        return peak_rss_mb()


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (or platform.processor())."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_info() -> dict[str, Any]:
    """Where a benchmark ran: cores, CPU, OS, and the versions of the engines involved."""
    info: dict[str, Any] = {
        "nproc": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "cpu_model": cpu_model(),
        "platform": platform.platform(terse=True),
        "python": platform.python_version(),
        # other work on the machine while the bench ran: the figures are only as quiet as this
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
    }
    for mod in ("numpy", "scipy", "mujoco", "moderngl", "av"):
        try:
            info[mod] = __import__(mod).__version__
        except (ImportError, AttributeError):
            info[mod] = None
    return info
