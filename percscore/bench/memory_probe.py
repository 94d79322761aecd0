"""Peak memory of one render, measured in a fresh process.

    python -m percscore.bench.memory_probe SECONDS [WxH]
    python -m percscore.bench.memory_probe [--estimate SHORT LONG] [WxH]

The first form renders the bench exercise of SECONDS (scenarios.exercise) to MP4 with
sound at WxH (default 1280x720) through ``percscore render``'s code path and prints one JSON line
``{"seconds": ..., "peak_rss_mb": ..., "process_peak_rss_mb": ..., "tree_peak_mb": ...,
"stage_peak_mb": {"compile+plan": ..., "physics": ..., "sound": ..., "video": ...}}`` (each
stage's own peak; null where the peak cannot be reset).  ``peak_rss_mb`` is the larger of
this process's own peak and ``tree_peak_mb``, the most it and its live worker processes
(the physics segments') held at once, sampled (:class:`_TreeSampler`).  A fresh process, so nothing else the bench did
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
    smaps_rollup's Private_Clean + Private_Dirty), sampled every PERIOD_S in a thread.
    Linux only (elsewhere ``peak_mb`` stays None)."""

    PERIOD_S = 0.02

    def __init__(self) -> None:
        import threading

        self.peak_mb: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        if Path("/proc/self/smaps_rollup").exists():
            self._thread.start()

    @staticmethod
    def _kib(path: str, keys: tuple[str, ...]) -> int:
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

    def _children(self) -> list[str]:
        import os

        out = []
        for tid in os.listdir("/proc/self/task"):
            try:
                out += Path(f"/proc/self/task/{tid}/children").read_text().split()
            except OSError:
                pass
        return out

    def _run(self) -> None:
        while not self._stop.is_set():
            kib = self._kib("/proc/self/status", ("VmRSS",))
            for pid in self._children():
                kib += self._kib(f"/proc/{pid}/smaps_rollup", ("Private_Clean", "Private_Dirty"))
            mb = kib / 1024.0
            self.peak_mb = mb if self.peak_mb is None else max(self.peak_mb, mb)
            self._stop.wait(self.PERIOD_S)

    def stop(self) -> float | None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        return self.peak_mb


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
    return p


def _main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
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
                      "tree_peak_mb": tree_mb, "stage_peak_mb": stages.peaks if stages.ok else None}))
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
