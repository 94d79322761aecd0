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
the (K × blocks) matrix of block-start states — BLAS does the work.  A pulse, cut at
block edges into segments, adds inside its block the forced response during the segment
(a short convolution with the bank's impulse response for that impact) and the free
ringing from the state at the segment's end up to the block's end (one more product,
for all segments of the bank together), and that state, carried to the block's end,
to the next block-start state.  Modes are grouped by decay so that the fast-dying groups
are evaluated only in the blocks where they are still above −100 dB (SILENCE_REL) of
the bank's loudest state.  The output is added, times a gain per channel, into the
caller's bus (``add_bank``): no signal of the piece's length is allocated here.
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
# Blocks whose states are held at once (256 × 1024 samples: 22 s at 12 kHz): bounds the
# per-block arrays (states, amplitudes, products) of a long piece.
CHUNK_BLOCKS = 256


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
    """Per-bank constants, modes in ``order`` (sorted by T60, so each decay group is a
    contiguous range of them):

    * E (K, B+1): p^0 … p^B (bank order), and its real and imaginary parts Er, Ei, for the forced parts;
    * pB (K,): p^B, the step from one block start to the next (bank order);
    * order (K,): bank index of each sorted mode; bounds (G+1,): group g is sorted modes
      bounds[g] … bounds[g+1] − 1;
    * powers (CHUNK_BLOCKS + 1, K): (p^B)^m, m = 0 … CHUNK_BLOCKS (sorted modes);
    * At (2K, B) float32: rows 2k, 2k+1 = Re p^(b+1), −Im p^(b+1) of sorted mode k — the
      layout of a complex array seen as floats, so that a block's states (complex, sorted)
      viewed as float32 times At give Re Σ c p^(b+1) z, and a run of groups is a slice.
    """

    E: np.ndarray
    Er: np.ndarray
    Ei: np.ndarray
    pB: np.ndarray
    order: np.ndarray
    bounds: np.ndarray
    At: np.ndarray
    powers: np.ndarray


@functools.lru_cache(maxsize=64)
def _tables(freq_bytes: bytes, t60_bytes: bytes, sample_rate: float) -> _Tables:
    freq_hz = np.frombuffer(freq_bytes, dtype=np.float64)
    t60_s = np.frombuffer(t60_bytes, dtype=np.float64)
    B = BLOCK
    alpha = (-math.log(1000.0) / t60_s + 2j * np.pi * freq_hz) / sample_rate
    E = np.exp(alpha[:, None] * np.arange(B + 1)[None, :])
    order = np.argsort(t60_s, kind="stable")
    sizes = [len(g) for g in np.array_split(order, min(N_DECAY_GROUPS, len(order)))]
    bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    E1 = E[order, 1:]
    At = np.empty((2 * len(order), B), dtype=np.float32)
    At[0::2] = E1.real
    At[1::2] = -E1.imag
    pB = E[:, B].copy()
    powers = np.empty((CHUNK_BLOCKS + 1, len(pB)), dtype=np.complex128)  # (p^B)^m, m = 0 … CHUNK_BLOCKS
    powers[0] = 1.0
    powers[1:] = pB[order]
    np.cumprod(powers[1:], axis=0, out=powers[1:])
    return _Tables(E=E, Er=np.ascontiguousarray(E.real), Ei=np.ascontiguousarray(E.imag), pB=pB,
                   order=order, bounds=bounds, At=At, powers=powers)


def padded_length(n_samples: int) -> int:
    """Rows an output of ``add_bank`` for n_samples needs: whole blocks."""
    return max(1, -(-n_samples // BLOCK)) * BLOCK


def render_bank(freq_hz: np.ndarray, t60_s: np.ndarray, out_gain: np.ndarray, excitations: list[Excitation],
                n_samples: int, sample_rate: float) -> np.ndarray:
    """Mono output (n_samples,) float64 of the bank (K modes) driven by ``excitations``.

    ``out_gain`` (K,) real: the pickup c_k of each mode (its radiation weight).
    """
    out = np.zeros((padded_length(n_samples), 1))
    add_bank(out, (1.0,), freq_hz, t60_s, out_gain, excitations, n_samples, sample_rate)
    return out[:n_samples, 0]


def add_bank(out: np.ndarray, channel_gains: tuple[float, ...], freq_hz: np.ndarray, t60_s: np.ndarray,
             out_gain: np.ndarray, excitations: list[Excitation], n_samples: int, sample_rate: float) -> None:
    """Add the bank's output (see ``render_bank``) times ``channel_gains[ch]`` to
    ``out[:, ch]``, in place.

    ``out`` (M, C) float32 or float64 with M ≥ ``padded_length(n_samples)``, C or Fortran
    order (channel-major: each channel's adds are contiguous): the caller's mix bus, so
    that no per-bank signal of the whole length is allocated.  The bank is
    rendered over whole blocks (the rows past n_samples receive its ringing too).
    """
    K = len(freq_hz)
    B = BLOCK
    nb = max(1, -(-n_samples // B))
    if out.shape[0] < nb * B or out.ndim != 2 or out.shape[1] != len(channel_gains):
        raise ValueError(f"output bus of shape {out.shape} for {n_samples} samples and {len(channel_gains)} channels")
    if K == 0 or not excitations:
        return
    gains = [float(g) for g in channel_gains]
    tab = _tables(freq_hz.tobytes(), t60_s.tobytes(), float(sample_rate))
    E, Er, Ei = tab.E, tab.Er, tab.Ei
    # Cut every pulse at block boundaries into segments (pos, block, offset, length,
    # excitation, offset in its pulse); a contact is ~50 samples, a block 1024, so most
    # pulses are one segment.
    segs: list[tuple[int, int, int, int, int, int]] = []
    used: list[Excitation] = []
    for ex in excitations:
        if ex.start >= nb * B or not np.count_nonzero(ex.gains):
            continue
        pos, off, n_pulse = ex.start, 0, len(ex.pulse)
        while off < n_pulse and pos < nb * B:
            j, o = divmod(pos, B)
            L = min(n_pulse - off, B - o)
            segs.append((pos, j, o, L, len(used), off))
            pos += L
            off += L
        used.append(ex)
    if not segs:
        return
    _, blk_s, o_s, L_s, ex_s, _ = (np.array(v, dtype=np.int64) for v in zip(*segs))
    Lmax = int(L_s.max())
    seg_m = np.zeros((len(segs), Lmax))  # segment samples, zero-padded
    rev_m = np.zeros((len(segs), Lmax))  # the same, reversed
    for r, (_, _, _, L, e, off) in enumerate(segs):
        seg = np.asarray(used[e].pulse[off: off + L], dtype=np.float64)
        seg_m[r, :L] = seg
        rev_m[r, :L] = seg[::-1]
    G = np.array([ex.gains for ex in used])[ex_s]  # (segments, K) complex
    CG = out_gain * G
    # During a segment: the segment convolved with the impulse response
    # h[d] = Re Σ_k c_k g_k p_k^d, d < L.  The sum over the current sample counts it in
    # full; the trapezoid rule counts it half (−½ h[0] u[n]), which makes the response
    # during the contact independent of the sample rate (the state after the pulse is
    # unaffected: the pulse vanishes at both ends, where the two rules agree).
    H = CG.real @ Er[:, :Lmax] - CG.imag @ Ei[:, :Lmax]  # (segments, Lmax)
    forced = np.empty((len(segs), Lmax))
    for r, L in enumerate(L_s.tolist()):
        forced[r, :L] = np.convolve(seg_m[r, :L], H[r, :L])[:L]
    forced -= 0.5 * H[:, :1] * seg_m
    # State after a segment's last sample: ζ_k = g_k Σ_s p_k^(L−1−s) seg[s].
    zeta = G * (rev_m @ Er[:, :Lmax].T + 1j * (rev_m @ Ei[:, :Lmax].T))  # (segments, K)
    # The rest of the segment's block rings freely from ζ: Re Σ c p^(t−L+1) ζ at offset t
    # from the segment's start — for all segments at once, as one product with the float32
    # table (as the blocks below) of the states moved back to the segment's start,
    # ζ p^−L (|p^−L| ≤ 10^(3·L/(T60·fs)): a few units at most for a contact).
    back = 1.0 / E[:, L_s].T  # p^−L (segments, K); L ≤ B − o ≤ B, inside the table
    W = np.ascontiguousarray((out_gain * zeta * back)[:, tab.order]).view(np.float64).astype(np.float32)
    contrib = W @ tab.At  # (segments, B): offset t → Re Σ c p^(t+1−L) ζ
    inside = np.arange(Lmax)[None, :] < L_s[:, None]
    contrib[:, :Lmax] = np.where(inside, forced, contrib[:, :Lmax])
    # Each segment's contribution runs from its start to its block's end: summed per
    # touched block (bincount: segments of one block overlap), then added to the bus.
    blocks, slot = np.unique(blk_s, return_inverse=True)
    valid = np.arange(B)[None, :] < (B - o_s)[:, None]
    idx = (slot[:, None] * B + o_s[:, None] + np.arange(B)[None, :])[valid]
    buf = np.bincount(idx, weights=contrib[valid], minlength=len(blocks) * B).reshape(len(blocks), B)
    Y = [_blocks_view(out[: nb * B, ch], B) for ch in range(len(gains))]  # per channel (nb, B)
    for Yc, g in zip(Y, gains):
        Yc[blocks] += buf if g == 1.0 else g * buf
    # ... and the state at the block's end, B − o − L samples after the segment's last one.
    d = (zeta * E[:, B - o_s - L_s].T)[:, tab.order]  # modes sorted by T60 from here on
    drive: dict[int, np.ndarray] = {}  # block j → state gained within block j, at its end (K,)
    for r, j in enumerate(blk_s.tolist()):
        drive[j] = drive[j] + d[r] if j in drive else d[r]

    # Block-start states, chunk by chunk (CHUNK_BLOCKS blocks: the per-block arrays of a
    # long piece stay small).  Between pulses a state only decays, so every state is
    # (p^B)^m times a reference state (the start, the block after each pulse, each chunk's
    # start) and the loudest state is a reference state.
    order = tab.order
    c_sorted = out_gain[order]
    refs = _reference_states(drive, tab.pB[order], tab.powers, nb)
    ceiling = max((float((np.abs(z) * np.abs(c_sorted)).max()) for _, z in refs), default=0.0)
    if ceiling <= 0:
        return
    threshold = SILENCE_REL * ceiling
    k = 0  # the latest reference state at or before the chunk's start
    for c0 in range(0, nb, CHUNK_BLOCKS):
        c1 = min(nb, c0 + CHUNK_BLOCKS)
        S = np.empty((c1 - c0, len(order)), dtype=np.complex128)  # sorted modes
        while k + 1 < len(refs) and refs[k + 1][0] <= c0:
            k += 1
        for i in range(k, len(refs)):
            r, z = refs[i]
            if r >= c1:
                break
            end = min(c1, refs[i + 1][0]) if i + 1 < len(refs) else c1
            np.multiply(tab.powers[: end - r][max(0, c0 - r):], z, out=S[max(r, c0) - c0: end - c0])
        _add_blocks([Yc[c0:c1] for Yc in Y], S, c_sorted, threshold, tab, gains)


def _blocks_view(x: np.ndarray, B: int) -> np.ndarray:
    """x (nb·B,), any stride, seen as (nb, B) without a copy (raises if that is impossible:
    the writes must reach the caller's bus)."""
    v = x.view()
    v.shape = (len(x) // B, B)
    return v


def _add_blocks(Y: list[np.ndarray], S: np.ndarray, c_sorted: np.ndarray, threshold: float, tab: "_Tables",
                gains: list[float]) -> None:
    """Add the free response of blocks with start states S (blocks, K, modes sorted by
    T60) to Y[ch] (blocks, B), times gains[ch].

    Decay groups: a group is evaluated only in the blocks where one of its modes is
    within SILENCE_REL of the loudest state (``threshold``).  Blocks with the same run of
    live groups (usually: all groups from the fastest-decaying live one on) share one product.
    """
    bounds = tab.bounds
    G = len(bounds) - 1
    amp = np.abs(S) * np.abs(c_sorted)
    alive = np.stack([amp[:, bounds[g]: bounds[g + 1]].max(axis=1) > threshold for g in range(G)], axis=1)
    if not alive.any():
        return
    # Re(Σ c p^(b+1) z) as one real product of [Re W, Im W] interleaved (a complex array
    # seen as floats) with the table's [Re p^(b+1); −Im p^(b+1)] rows, in float32: its
    # rounding (~1e-7 relative) lies below the 24-bit floor.
    W = (S * c_sorted).view(np.float64).astype(np.float32)  # (blocks, 2K)
    for (g0, g1), blocks in _group_runs(alive).items():
        a, b = 2 * int(bounds[g0]), 2 * int(bounds[g1])
        r0, r1 = blocks[0], blocks[-1] + 1
        rows: slice | np.ndarray = slice(r0, r1) if len(blocks) == r1 - r0 else np.asarray(blocks)
        R = W[rows, a:b] @ tab.At[a:b]  # (blocks, B)
        for Yc, g in zip(Y, gains):
            Yc[rows] += R if g == 1.0 else R * np.float32(g)


def _reference_states(drive: dict[int, np.ndarray], pB: np.ndarray, powers: np.ndarray,
                      nb: int) -> list[tuple[int, np.ndarray]]:
    """[(block r, state at its start)], r ascending: block 0 (state 0), the block after
    each driven block, and every CHUNK_BLOCKS-th block; between two references the state
    at block r + m is powers[m] · z_r (m ≤ CHUNK_BLOCKS), S[j+1] = p^B S[j] + drive[j]."""
    K = len(pB)
    marks = sorted(set(range(0, nb, CHUNK_BLOCKS)) | {j + 1 for j in drive if j + 1 < nb})
    refs: list[tuple[int, np.ndarray]] = [(0, np.zeros(K, dtype=np.complex128))]
    pending = sorted(drive)
    i = 0
    for r in marks[1:]:
        r0, z0 = refs[-1]
        if i < len(pending) and pending[i] == r - 1:  # r follows a driven block
            z = pB * (powers[r - 1 - r0] * z0) + drive[pending[i]]
            i += 1
        else:  # a chunk's start
            z = powers[r - r0] * z0
        refs.append((r, z))
    return refs


def _group_runs(alive: np.ndarray) -> dict[tuple[int, int], list[int]]:
    """Blocks by each run [g0, g1) of consecutive live groups in them: alive (nb, G) bool
    → {(g0, g1): [block, …]}, blocks ascending."""
    nb, G = alive.shape
    d = np.diff(np.concatenate([np.zeros((nb, 1), np.int8), alive.astype(np.int8), np.zeros((nb, 1), np.int8)], axis=1), axis=1)
    starts_b, starts_g = np.nonzero(d == 1)
    _, ends_g = np.nonzero(d == -1)  # row-major: the k-th start and the k-th end are one run
    out: dict[tuple[int, int], list[int]] = {}
    for blk, g0, g1 in zip(starts_b.tolist(), starts_g.tolist(), ends_g.tolist()):
        out.setdefault((g0, g1), []).append(blk)
    return out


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
