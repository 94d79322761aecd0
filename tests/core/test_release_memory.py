"""pipeline.release_freed_memory gives a finished stage's freed heap back to the OS."""

import subprocess
import sys
import textwrap

import pytest

# In a fresh process: free one large array (glibc then raises its mmap threshold), make
# 150 one-MiB arrays (now from the heap), each followed by a small one that stays, free
# the big ones (holes that free() cannot hand back: live blocks sit above each of them,
# as a stage's leftovers do), and read VmRSS before and after the trim.
_SCRIPT = textwrap.dedent("""
    import numpy as np
    from percscore import pipeline

    def rss_mib():
        for line in open("/proc/self/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024

    big = np.ones(16 << 20, dtype=np.uint8); del big   # under glibc's 32 MiB cap for that
    blocks, keep = [], []
    for _ in range(150):
        blocks.append(np.ones(1 << 20, dtype=np.uint8))
        keep.append(np.ones(64 << 10, dtype=np.uint8))
    del blocks
    before = rss_mib()
    called = pipeline.release_freed_memory()
    print(called, before, rss_mib())
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc_trim and /proc are Linux's")
def test_freed_heap_goes_back_to_the_os():
    r = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True, timeout=120, check=True)
    called, before, after = r.stdout.split()
    if called != "True":
        pytest.skip("not glibc: no malloc_trim")
    assert float(before) - float(after) > 100.0   # of the 150 MiB freed into the heap
