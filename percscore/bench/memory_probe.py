"""Peak memory of one render, measured in a fresh process.

    python -m percscore.bench.memory_probe SECONDS [WxH]
    python -m percscore.bench.memory_probe [--estimate SHORT LONG] [WxH]

The first form renders the bench exercise of SECONDS (scenarios.exercise) to MP4 with
sound at WxH (default 1280x720) through ``percscore render``'s code path and prints one JSON line
``{"seconds": ..., "peak_rss_mb": ..., "process_peak_rss_mb": ..., "tree_peak_mb": ...,
"tree_children_max": ..., "stage_peak_mb": {"compile+plan": ..., "physics": ..., "sound": ...,
"video": ...}}`` (each stage's own peak; null where the peak cannot be reset).
``peak_rss_mb`` is the larger of this process's own peak and ``tree_peak_mb``, the most it
and its live worker processes (the physics segments') held at once, sampled by a watcher
process (:class:`_TreeSampler`); ``tree_children_max`` is the most worker processes seen
alive at once (the physics stage forks them for a piece of two segments or more, where
the machine has two CPUs or more).  A fresh process, so nothing else the bench did
(other stages, caches) is in the figure.  :func:`probe` runs it.

The second (also with no SECONDS) runs only the memory part of ``percscore bench``: two
such probes (30 s and 90 s unless given) and the 10-minute extrapolation, printed as one JSON line with the
same keys as the bench's ``memory_*`` figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path


def probe(seconds: float, *, width: int = 1280, height: int = 720, timeout_s: float = 1800.0) -> dict:
    """Peak RSS (MiB) of a fresh process rendering a ``seconds``-long exercise to MP4:
    ``{"seconds", "peak_rss_mb", "stage_peak_mb"}`` (see :func:`_main`).

    Raises subprocess.CalledProcessError (with the child's stderr) if the render fails."""
    r = subprocess.run([sys.executable, "-m", "percscore.bench.memory_probe", f"{seconds:g}", f"{width}x{height}"],
                       capture_output=True, text=True, timeout=timeout_s, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


class _TreeSampler:
    """The largest memory the render's process tree held at once: this process's resident
    set plus the private memory of its live children (the physics stage's forked segment
    workers share the parent's pages copy-on-write; what each adds is its private part,
    smaps_rollup's Private_Clean + Private_Dirty), sampled every PERIOD_S.

    The sampling runs in a watcher process (``python -m percscore.bench.memory_probe
    --watch PID``), not in a thread of this one: the physics stage forks its segment
    workers only from a single-threaded process (``simulation._can_fork``), so a sampling
    thread made the probed render simulate its segments in threads, in one process, which
    no ``percscore render`` does (docs/decisions/0240-the-memory-probe-watches-from-outside.md).
    Linux only (elsewhere ``peak_mb`` stays None)."""

    PERIOD_S = 0.02

    def __init__(self) -> None:
        import os

        self.peak_mb: float | None = None
        self.children_max: int | None = None   # the most children seen alive at once
        self._proc = None
        if Path("/proc/self/smaps_rollup").exists():
            # Popen forks and execs at once (no thread is left in this process)
            self._proc = subprocess.Popen([sys.executable, "-m", "percscore.bench.memory_probe", "--watch",
                                           str(os.getpid())], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          text=True)

    def stop(self) -> float | None:
        """End the watch (its stdin closed) and read its peak (MiB)."""
        if self._proc is None:
            return self.peak_mb
        out, _ = self._proc.communicate(input="", timeout=60)
        self._proc = None
        try:
            doc = json.loads(out.strip().splitlines()[-1])
            self.peak_mb, self.children_max = float(doc["peak_mb"]), int(doc["children_max"])
        except (ValueError, IndexError, KeyError, TypeError):
            self.peak_mb = None
        return self.peak_mb


def _kib(path: str, keys: tuple[str, ...]) -> int:
    """The sum of ``keys``' values (kB) in a /proc file of ``key: value kB`` lines; 0 if gone."""
    total = 0
    try:
        with open(path) as f:
            for line in f:
                k, _, v = line.partition(":")
                if k in keys:
                    total += int(v.split()[0])
    except (OSError, ValueError):
        return 0
    return total


def _children(pid: int) -> list[int]:
    import os

    out: list[int] = []
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return out
    for tid in tids:
        try:
            out += [int(c) for c in Path(f"/proc/{pid}/task/{tid}/children").read_text().split()]
        except (OSError, ValueError):
            pass
    return out


def _watch(pid: int) -> int:
    """The watcher: sample ``pid``'s resident set plus its other children's private memory
    every PERIOD_S until stdin closes, then print ``{"peak_mb", "children_max"}``."""
    import os
    import select

    me, peak, most = os.getpid(), 0.0, 0
    while True:
        kib = _kib(f"/proc/{pid}/status", ("VmRSS",))
        kids = [c for c in _children(pid) if c != me]
        for c in kids:
            kib += _kib(f"/proc/{c}/smaps_rollup", ("Private_Clean", "Private_Dirty"))
        peak, most = max(peak, kib / 1024.0), max(most, len(kids))
        ready, _, _ = select.select([sys.stdin], [], [], _TreeSampler.PERIOD_S)
        if ready and not sys.stdin.read(1):
            break
    print(json.dumps({"peak_mb": peak, "children_max": most}), flush=True)
    return 0


class _StagePeaks:
    """The peak RSS of each stage of ``render_one``, read from the ``bar(label)`` calls
    that open each stage's progress report ("physics", "sound", "video"): at each call the
    peak so far belongs to the stage before it, and the peak is reset (Linux
    clear_refs), so the next reading covers only the next stage.  The first stage is
    "compile+plan" (before the physics bar opens)."""

    def __init__(self) -> None:
        from percscore.bench.measure import reset_peak_rss

        self.peaks: dict[str, float] = {}
        self.label = "compile+plan"
        self.ok = reset_peak_rss()

    def bar(self, label: str):
        self.close()
        self.label = label
        return None  # no progress report

    def close(self) -> None:
        from percscore.bench.measure import peak_rss_mb, reset_peak_rss

        if self.ok:
            self.peaks[self.label] = max(self.peaks.get(self.label, 0.0), peak_rss_mb())
            self.ok = reset_peak_rss()


def _parser():
    import argparse

    from percscore.cli.argtypes import video_size

    p = argparse.ArgumentParser(
        prog="python -m percscore.bench.memory_probe",
        description="Peak memory (MiB) of one render of the bench exercise in this fresh process, "
                    "or (--estimate) the bench's 10-minute extrapolation from two such renders.")
    p.add_argument("seconds", nargs="?", type=float, help="length of the exercise to render (s)")
    p.add_argument("size", nargs="?", type=video_size, default=(1280, 720), metavar="WxH",
                   help="video frame size (default 1280x720, the render's default)")
    p.add_argument("--estimate", nargs=2, type=float, metavar=("SHORT", "LONG"),
                   help="probe SHORT and LONG seconds in two fresh processes and extrapolate to 10 minutes")
    p.add_argument("--watch", type=int, metavar="PID", help=argparse.SUPPRESS)   # the probe's own sampler
    return p


def _main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    if args.watch is not None:
        return _watch(args.watch)
    if args.estimate is not None or args.seconds is None:
        from percscore.bench import FULL, memory_10min_estimate

        short, long = args.estimate if args.estimate is not None else (FULL.memory_short_s, FULL.memory_long_s)
        w, h = args.size
        print(json.dumps(memory_10min_estimate(short, long, width=w, height=h), sort_keys=True))
        return 0
    from percscore.bench import scenarios
    from percscore.bench.measure import peak_rss_mb
    from percscore.cli.commands.render import Job, render_one
    from percscore.errors import PercscoreError

    seconds, (width, height) = args.seconds, args.size
    with tempfile.TemporaryDirectory(prefix="percscore-memprobe-") as tmp:
        score = Path(tmp) / "probe.pscore"
        score.write_text(scenarios.exercise(seconds), encoding="utf-8")
        job = Job(score=str(score), output=str(Path(tmp) / "probe.mp4"), audio=None, impacts=None, perf=None,
                  midi=None, control="hybrid", rate=48000, room="dry", size=(width, height), fps=30, camera="front")
        stages = _StagePeaks()
        tree = _TreeSampler()
        try:
            render_one(job, stages.bar)
        except PercscoreError as e:
            print(e.format(), file=sys.stderr)
            return 1
        finally:
            tree_mb = tree.stop()
        stages.close()
    # the peak counts the physics workers' private memory too (sampled), where it is larger
    peak = max([peak_rss_mb(), *stages.peaks.values(), tree_mb or 0.0])
    print(json.dumps({"seconds": seconds, "peak_rss_mb": peak, "process_peak_rss_mb": max([peak_rss_mb(), *stages.peaks.values()]),
                      "tree_peak_mb": tree_mb, "tree_children_max": tree.children_max, "stage_peak_mb": stages.peaks if stages.ok else None}))
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
