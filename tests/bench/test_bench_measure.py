"""Measuring tools: repeats, results, memory and machine description."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from percscore.bench.measure import current_rss_mb, machine_info, peak_rss_mb, reset_peak_rss, timed


def test_timed_runs_repeats_and_keeps_result():
    calls = []
    tm = timed(lambda: calls.append(1) or len(calls), repeats=3)
    assert len(calls) == 3 and tm.result == 3 and tm.repeats == 3
    assert 0 < tm.best_s <= tm.median_s
    assert tm.first_s >= tm.best_s


def test_memory_readings_see_a_large_allocation():
    r0 = current_rss_mb()
    block = np.ones(64 * 1024 * 1024 // 8)  # 64 MiB, written, so resident
    r1 = current_rss_mb()
    assert block[-1] == 1.0
    assert r1 - r0 >= 60.0
    assert peak_rss_mb() >= r1 - 0.5  # the peak is never below what is resident now


def test_machine_info_describes_this_machine():
    info = machine_info()
    assert info["nproc"] == len(os.sched_getaffinity(0))
    assert isinstance(info["cpu_model"], str) and info["cpu_model"]
    assert info["numpy"] == np.__version__
    assert info["mujoco"]


def test_a_fresh_process_reports_its_own_peak_not_its_parents():
    import subprocess
    import sys

    block = np.ones(200 * 1024 * 1024 // 8)  # the parent now peaks above 200 MiB
    r = subprocess.run([sys.executable, "-c", "from percscore.bench.measure import peak_rss_mb; print(peak_rss_mb())"],
                       capture_output=True, text=True, timeout=60, check=True)
    assert block[0] == 1.0 and peak_rss_mb() > 200
    assert float(r.stdout) < 150  # getrusage's ru_maxrss would have said > 200


def test_cpu_time_counts_work_not_waiting():
    import time

    busy = timed(lambda: sum(i * i for i in range(300_000)))
    idle = timed(lambda: time.sleep(0.2))
    assert busy.cpu_s > 0
    assert idle.best_s >= 0.2 and idle.cpu_s < 0.1


def test_cpu_time_of_the_workers_a_run_waited_for_is_counted_apart():
    child = [sys.executable, "-c", "sum(i * i for i in range(3_000_000))"]
    tm = timed(lambda: subprocess.run(child, check=True, timeout=120))
    own = timed(lambda: sum(i * i for i in range(300_000)))
    assert tm.children_cpu_s > 0.05 and tm.cpu_s >= tm.children_cpu_s   # the child's busy loop
    assert own.children_cpu_s == 0.0 and own.cpu_s > 0


def test_resetting_the_peak_forgets_a_freed_allocation():
    if not reset_peak_rss():
        import pytest

        pytest.skip("no /proc/self/clear_refs here")
    block = np.ones(96 * 1024 * 1024 // 8)  # 96 MiB, resident
    high = peak_rss_mb()
    assert block[-1] == 1.0
    del block
    assert peak_rss_mb() >= high - 0.5  # freed, but the peak remembers it
    assert reset_peak_rss()
    assert peak_rss_mb() < high - 60.0  # after the reset, only what is resident now
