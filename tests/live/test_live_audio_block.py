"""The samples the audio callback hands to the device: aligned, looped, silent outside."""

from __future__ import annotations

import numpy as np

from percscore.live.audio import audio_block


def _ramp(n):
    x = np.arange(1, n + 1, dtype=np.float32)
    return np.stack([x, -x], axis=1)


def test_one_pass_with_silence_before_and_after():
    s = _ramp(10)
    out = audio_block(s, -3, 16, None, 1)
    assert out.dtype == np.float32 and out.shape == (16, 2)
    assert (out[:3] == 0).all()
    assert (out[3:13] == s).all()
    assert (out[13:] == 0).all()


def test_passes_repeat_every_period_and_stop():
    s = _ramp(4)
    out = audio_block(s, 0, 20, 6, 2)  # period 6: 4 samples + 2 of gap
    col = out[:, 0]
    assert list(col[:12]) == [1, 2, 3, 4, 0, 0, 1, 2, 3, 4, 0, 0]
    assert (col[12:] == 0).all()  # only two passes


def test_endless_loop_and_block_boundaries_join():
    s = _ramp(5)
    whole = audio_block(s, -2, 40, 7, 0)
    pieces = np.concatenate([audio_block(s, k, 8, 7, 0) for k in range(-2, 38, 8)])
    assert (whole == pieces).all()  # consecutive callbacks give a seamless stream
    assert list(whole[2 + 7 * 4: 2 + 7 * 4 + 5, 0]) == [1, 2, 3, 4, 5]  # fifth pass still plays
