"""The Pure Data patch in docs/live.md really receives ``percscore play`` (when Pd is installed).

The patch is cut out of the document, its port changed to a free one, and run headless
(``pd -nogui -noaudio``); its [print impact] lines must list every stroke in order with
the arguments that were sent.
"""

from __future__ import annotations

import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .live_helpers import make_performance

DOC = Path(__file__).resolve().parents[2] / "docs" / "live.md"


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _pd_patch() -> str:
    text = DOC.read_text(encoding="utf-8")
    m = re.search(r"```\n(#N canvas.*?)```", text, re.S)
    assert m, "docs/live.md has no Pd patch"
    return m.group(1)


def test_doc_patch_is_a_pd_patch_with_the_documented_unpack():
    patch = _pd_patch()
    assert "netreceive -u -b 9000" in patch and "oscparse" in patch
    assert "unpack s s f f f f f f" in patch  # 8 arguments, as in the message table


@pytest.mark.skipif(shutil.which("pd") is None, reason="Pure Data (pd) is not installed")
def test_pure_data_receives_every_impact(tmp_path):
    port = _free_udp_port()
    patch = tmp_path / "percscore.pd"
    patch.write_text(_pd_patch().replace("netreceive -u -b 9000", f"netreceive -u -b {port}"))
    perf = make_performance([0.05 + 0.08 * k for k in range(6)], stray=(4,))
    perf_path = tmp_path / "perf.npz"
    perf.save(perf_path)
    pd = subprocess.Popen(["pd", "-nogui", "-noaudio", "-nomidi", "-stderr", "-open", str(patch)],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        time.sleep(1.5)  # Pd opens the patch and its socket
        r = subprocess.run([sys.executable, "-m", "percscore", "play", str(perf_path), "--osc",
                            f"127.0.0.1:{port}", "--no-audio", "-q"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        time.sleep(0.5)
    finally:
        pd.terminate()
        out, _ = pd.communicate(timeout=10)
    impacts = [ln.split()[1:] for ln in out.splitlines() if ln.startswith("impact:")]
    assert [int(f[2]) for f in impacts] == [0, 1, 2, 3, -1, 5]
    assert [f[1] for f in impacts] == ["R", "L", "R", "L", "R", "L"]
    assert all(f[0] == "D1" for f in impacts)
    assert float(impacts[0][4]) == pytest.approx(perf.impacts[0].normal_velocity_mps, rel=1e-5)
    assert "error" not in out.lower()
    assert any(ln.startswith("start: live test") for ln in out.splitlines())
