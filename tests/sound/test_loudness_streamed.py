"""The listening file's loudness is pyloudnorm's BS.1770 measurement, streamed.

``listen.integrated_lufs`` filters a chunk at a time with the K-weighting filters' state
carried over, so a 10-minute file is measured without pyloudnorm's two float64 copies of
it; the number must be pyloudnorm's, bit for bit, wherever the chunks fall."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pyloudnorm
import pytest
import soundfile as sf

from percscore.cli.main import main
from percscore.sound import listen
from percscore.types import Audio


def _pyloudnorm(samples: np.ndarray, rate: int) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(pyloudnorm.Meter(rate).integrated_loudness(np.asarray(samples, dtype=np.float64)))


def _bursts(rate: int, seconds: float, seed: int) -> np.ndarray:
    """Noise bursts of falling level between silences: the gates decide which blocks count."""
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    x = np.zeros((n, 2), dtype=np.float32)
    for k, a in enumerate(range(0, n - rate // 2, rate)):
        x[a:a + rate // 2] = rng.standard_normal((rate // 2, 2)) * 0.3 * 10 ** (-k / 2)
    return x


@pytest.mark.parametrize("rate, seconds, chunk", [(48000, 6.3, 1000), (44100, 4.05, 4096), (48000, 6.3, 1 << 18)])
def test_the_streamed_loudness_is_pyloudnorms(rate, seconds, chunk):
    x = _bursts(rate, seconds, seed=rate)
    assert listen.integrated_lufs(Audio(samples=x, sample_rate=rate), chunk=chunk) == _pyloudnorm(x, rate)


def test_silence_and_too_short_are_minus_infinity():
    assert listen.integrated_lufs(Audio(samples=np.zeros((96000, 2), np.float32), sample_rate=48000)) == -math.inf
    assert listen.integrated_lufs(Audio(samples=np.ones((1000, 2), np.float32) * 0.1, sample_rate=48000)) == -math.inf


def test_a_rendered_file_reads_its_target_by_both_measures(tmp_path):
    """``percscore synth``'s WAV of a short score reads its −23 LUFS target (within 1 LU: the
    true peak may lower the gain), and pyloudnorm reads that file exactly as the streamed
    measurement does."""
    score = tmp_path / "s.pscore"
    score.write_text("tempo 96\nmeter 4/4\ndrum A 29in F2\nmf R8 L R L f R4 L | p R8 L R L R2 |\n")
    perf = tmp_path / "p.npz"
    assert main(["simulate", str(score), "-o", str(perf), "-q"]) == 0
    wav = tmp_path / "s.wav"
    assert main(["synth", str(perf), "-o", str(wav), "--quiet"]) == 0
    y, rate = sf.read(wav, dtype="float32")
    streamed = listen.integrated_lufs(Audio(samples=y, sample_rate=rate), chunk=5000)
    assert streamed == _pyloudnorm(y, rate)
    assert abs(streamed - listen.DEFAULT_LUFS) <= 1.0
