"""A modal filter bank rendered block-wise with matrix products.

Each mode k is a damped complex exponential, a one-pole filter on the complex state

    z_k[n] = p_k z_k[n−1] + g_k,i · u_i[n],     p_k = exp((−ln(1000) / T60_k + 2πi f_k) / fs)

driven by every impact i's force pulse u_i scaled by that impact's (complex) gain g_k,i
for the mode (its shape at the contact point; complex for a degenerate pair, see
``modes.excitation_gains``); the heard signal is y[n] = Σ_k c_k Re z_k[n].
Every impact adds its own term — two close impacts stay two impacts.

Rendering: time is cut into blocks of B samples.  Inside a block without forcing, every
sample is a pure function of the state at the block's start, y[jB + b] = Re Σ_k c_k p_k^(b+1)
z_k[jB − 1], so the whole signal is one matrix product of a (B × K) table of p^(b+1) with
the (K × blocks) matrix of block-start states — BLAS does the work.  Blocks that a pulse
touches get the pulse's forced part added (a short convolution with the bank's
impulse response for that impact) and their end state updated.  Modes are grouped by
decay so that the fast-dying groups are evaluated only in the blocks where they are
still above −120 dB of the drum's loudest state.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

BLOCK = 1024
# Groups of modes by decay, and how far below the loudest state a group is dropped.
N_DECAY_GROUPS = 8
SILENCE_REL = 1e-5  # −100 dB: 24-bit audio at ≈ −12 dBFS peaks puts this near −112 dBFS


@dataclass(frozen=True)
class Excitation:
    """One impact's drive on the bank: pulse samples (N) from sample ``start``, and the
    per-mode gains ``gains`` (K,)."""

    start: int
    pulse: np.ndarray
    gains: np.ndarray


def poles(freq_hz: np.ndarray, t60_s: np.ndarray, sample_rate: float) -> np.ndarray:
    """Complex poles (K,) of the modes: |p|^(T60·fs) = 10^-3 (−60 dB), arg p = 2π f / fs."""
    return np.exp((-math.log(1000.0) / t60_s + 2j * np.pi * freq_hz) / sample_rate)


@dataclass(frozen=True)
class _Tables:
    """Per-bank constants: E (K, B+1) = p^0 … p^B, its real and imaginary parts, p^B, the decay groups
    (index arrays) and, per group, the float32 table At (2Kg, B) = [Re p^(b+1); −Im p^(b+1)]."""

    E: np.ndarray
    Er: np.ndarray
    Ei: np.ndarray
    pB: np.ndarray
    groups: tuple[np.ndarray, ...]
    At: tuple[np.ndarray, ...]


@functools.lru_cache(maxsize=64)
def _tables(freq_bytes: bytes, t60_bytes: bytes, sample_rate: float) -> _Tables:
    freq_hz = np.frombuffer(freq_bytes, dtype=np.float64)
    t60_s = np.frombuffer(t60_bytes, dtype=np.float64)
    B = BLOCK
    alpha = (-math.log(1000.0) / t60_s + 2j * np.pi * freq_hz) / sample_rate
    E = np.exp(alpha[:, None] * np.arange(B + 1)[None, :])
    E1 = E[:, 1:]
    order = np.argsort(t60_s, kind="stable")
    groups = tuple(np.array_split(order, min(N_DECAY_GROUPS, len(order))))
    At = tuple(np.concatenate([E1[g].real, -E1[g].imag]).astype(np.float32) for g in groups)
    return _Tables(E=E, Er=np.ascontiguousarray(E.real), Ei=np.ascontiguousarray(E.imag), pB=E[:, B].copy(),
                   groups=groups, At=At)


def render_bank(freq_hz: np.ndarray, t60_s: np.ndarray, out_gain: np.ndarray, excitations: list[Excitation],
                n_samples: int, sample_rate: float) -> np.ndarray:
    """Mono output (n_samples,) of the bank (K modes) driven by ``excitations``.

    ``out_gain`` (K,) real: the pickup c_k of each mode (its radiation weight).
    """
    K = len(freq_hz)
    B = BLOCK
    nb = max(1, -(-n_samples // B))
    y = np.zeros(nb * B)
    if K == 0 or not excitations:
        return y[:n_samples]
    tab = _tables(freq_hz.tobytes(), t60_s.tobytes(), float(sample_rate))
    E, Er, Ei, pB = tab.E, tab.Er, tab.Ei, tab.pB
    c = out_gain.astype(np.complex128)
    drive = np.zeros((K, nb), dtype=np.complex128)  # state gained within block j, at its end

    for ex in excitations:
        pulse = np.asarray(ex.pulse, dtype=np.float64)
        if ex.start >= nb * B or not np.any(ex.gains):
            continue
        cg = out_gain * ex.gains
        pos = ex.start
        off = 0
        while off < len(pulse) and pos < nb * B:
            j, o = divmod(pos, B)
            seg = pulse[off: off + (B - o)]
            L = len(seg)
            # Forced output inside the block: seg convolved with the impulse response
            # h[d] = Re Σ_k c_k g_k p_k^d for d < B − o.
            h = cg.real @ Er[:, : B - o] - cg.imag @ Ei[:, : B - o]  # Re Σ c g p^d (c real, g complex)
            # The sum over the current sample counts it in full; the trapezoid rule counts
            # it half (−½ h[0] u[n]), which makes the response during the contact
            # independent of the sample rate (the state after the pulse is unaffected:
            # the pulse vanishes at both ends, where the two rules agree).
            forced = np.convolve(seg, h)[: B - o]
            forced[:L] -= 0.5 * h[0] * seg
            y[j * B + o: (j + 1) * B] += forced
            # State at the block's end: Σ_s g_k p_k^(B−1−o−s) seg[s].
            drive[:, j] += ex.gains * (E[:, B - o - L: B - o] @ seg[::-1])
            pos += L
            off += L

    # Block-start states S[:, j] = z[jB − 1], propagated block to block.
    S = np.empty((K, nb), dtype=np.complex128)
    z = np.zeros(K, dtype=np.complex128)
    for j in range(nb):
        S[:, j] = z
        z = pB * z + drive[:, j]

    amp = np.abs(S) * np.abs(c)[:, None]  # (K, nb)
    ceiling = float(amp.max()) if amp.size else 0.0
    if ceiling <= 0:
        return y[:n_samples]
    Yt = np.zeros((nb, B))  # row j = block j, so the signal is Yt.ravel()
    for group, At in zip(tab.groups, tab.At):
        alive = amp[group].max(axis=0) > SILENCE_REL * ceiling
        if not alive.any():
            continue
        # Re(Σ c p^(b+1) z) as one real product [Re W, Im W] @ [Re T; −Im T], in float32:
        # its rounding (~1e-7 relative) lies below the 24-bit floor
        W = c[group, None] * S[group]
        Wt = np.ascontiguousarray(np.concatenate([W.real, W.imag]).T, dtype=np.float32)  # (nb, 2Kg)
        for a, b in _runs(alive):
            Yt[a:b] += Wt[a:b] @ At
    y += Yt.reshape(-1)
    return y[:n_samples]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in a 1-D boolean mask."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def render_bank_lfilter(freq_hz: np.ndarray, t60_s: np.ndarray, out_gain: np.ndarray,
                        excitations: list[Excitation], n_samples: int, sample_rate: float) -> np.ndarray:
    """The same bank with one ``scipy.signal.lfilter`` per mode over the whole signal.

    The straightforward reference: used by tests (the block renderer must agree with it)
    and by the benchmark (the bare cost of the same filter bank in scipy).
    """
    from scipy.signal import lfilter

    K = len(freq_hz)
    p = poles(freq_hz, t60_s, sample_rate)
    y = np.zeros(n_samples)
    for k in range(K):
        ur, ui = np.zeros(n_samples), np.zeros(n_samples)  # the input times Re g, Im g
        for ex in excitations:
            if ex.gains[k] == 0 or ex.start >= n_samples:
                continue
            seg = ex.pulse[: n_samples - ex.start]
            ur[ex.start: ex.start + len(seg)] += ex.gains[k].real * seg
            ui[ex.start: ex.start + len(seg)] += ex.gains[k].imag * seg
        if not (ur.any() or ui.any()):
            continue
        # z = u / (1 − p q⁻¹) with real u; Re(g z) = Re g · Re z − Im g · Im z, where
        # Re z = u (1 − Re p q⁻¹) / den, Im z = u (Im p q⁻¹) / den, den = 1 − 2 Re p q⁻¹ + |p|² q⁻².
        a = [1.0, -2 * p[k].real, abs(p[k]) ** 2]
        y += out_gain[k] * lfilter([1.0, -p[k].real], a, ur)
        y -= out_gain[k] * lfilter([0.0, p[k].imag], a, ui)
        y -= 0.5 * out_gain[k] * ur  # trapezoid rule, as in render_bank
    return y
