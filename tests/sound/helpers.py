"""Building Performances from Hertz-contact pulses, and measuring rendered audio."""

from __future__ import annotations

import math

import numpy as np

from percscore.instrument import pitch_frequency, place_drums
from percscore.sound.excitation import hertz_impact
from percscore.types import Drum, Impact, Performance, Timeline

DRUM_SET = (("d32", 32, "D2"), ("d29", 29, "G2"), ("d26", 26, "C3"), ("d23", 23, "F3"))


def drums(spec=DRUM_SET) -> tuple[Drum, ...]:
    return tuple(Drum(id=i, size_in=s, pitch=p, frequency_hz=pitch_frequency(p)) for i, s, p in spec)


def beating_theta(drum_set: tuple[Drum, ...], drum_id: str) -> float:
    """Azimuth of the normal beating line of a drum (from its centre toward the performer)."""
    place = next(p for p in place_drums(drum_set) if p.drum.id == drum_id)
    cx, cy, _ = place.center
    return math.atan2(-cy, -cx)


def performance(drum_set: tuple[Drum, ...], impacts: list[Impact], *, duration_s: float | None = None,
                seed: int = 7) -> Performance:
    """A Performance carrying only what the sound stage reads (no body frames)."""
    impacts = sorted(impacts, key=lambda i: i.time_s)
    dur = duration_s if duration_s is not None else (max(i.time_s for i in impacts) + 0.5 if impacts else 1.0)
    tl = Timeline(title="t", composer="", grip="french", seed=seed, meter=(4, 4), tempo_bpm=120.0,
                  drums=drum_set, strokes=(), duration_s=dur)
    H = 2
    return Performance(
        timeline=tl, control="hybrid", t=np.zeros(0), geoms=(), geom_pos=np.zeros((0, 0, 3)),
        geom_mat=np.zeros((0, 0, 3, 3)), hands=("R", "L"), tip=np.zeros((H, 0, 3)),
        tip_target=np.zeros((H, 0, 3)), wrist=np.zeros((H, 0, 3)), elbow=np.zeros((H, 0, 3)),
        impacts=tuple(impacts),
    )


def stroke(drum_set, drum_id: str, t: float, speed: float = 3.0, r_over_R: float = 2 / 3,
           surface: str = "membrane", dtheta: float = 0.0) -> Impact:
    return hertz_impact(drum=drum_id, time_s=t, speed_mps=speed, r_over_R=r_over_R,
                        theta_rad=beating_theta(drum_set, drum_id) + dtheta, surface=surface)


def spectrum(x: np.ndarray, rate: int, *, pad: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude spectrum (Hann window, zero-padded ``pad``×) and its frequencies (Hz)."""
    w = np.hanning(len(x))
    nfft = 1 << int(math.ceil(math.log2(len(x) * pad)))
    X = np.abs(np.fft.rfft(x * w, nfft))
    return np.fft.rfftfreq(nfft, 1.0 / rate), X


def peak_near(freqs: np.ndarray, mag: np.ndarray, f: float, rel: float = 0.04) -> tuple[float, float]:
    """Strongest peak within ±rel of ``f``: (frequency by parabolic interpolation on the
    log magnitude, magnitude)."""
    lo, hi = np.searchsorted(freqs, [f * (1 - rel), f * (1 + rel)])
    k = lo + int(np.argmax(mag[lo:hi]))
    a, b, c = np.log(mag[k - 1: k + 2] + 1e-300)
    d = 0.5 * (a - c) / (a - 2 * b + c)
    return float(freqs[k] + d * (freqs[1] - freqs[0])), float(mag[k])


def cents(f: float, ref: float) -> float:
    return 1200.0 * math.log2(f / ref)


def centroid(x: np.ndarray, rate: int) -> float:
    f, m = spectrum(x, rate, pad=1)
    p = m ** 2
    return float((f * p).sum() / p.sum())


def prominence_db(freqs: np.ndarray, mag: np.ndarray, f: float, rel: float = 0.03) -> float:
    """How far the spectrum at ``f`` stands above the median of the band ±rel around it (dB)."""
    lo, hi = np.searchsorted(freqs, [f * (1 - rel), f * (1 + rel)])
    k = int(np.argmin(abs(freqs - f)))
    return float(20 * np.log10(mag[k - 1: k + 2].max() / np.median(mag[lo:hi])))


def own_contribution(full: np.ndarray, without: np.ndarray, t_s: float, rate: int) -> np.ndarray:
    """|render − λ·render without one impact|, summed over channels, up to t_s + 0.5 s.

    λ is fitted (least squares) before the impact, where the impact contributes nothing,
    so a uniform level change of either render (the peak-safe rescale) cancels out."""
    n = min(len(full), len(without), int((t_s + 0.5) * rate))
    a, b = full[:n].sum(axis=1), without[:n].sum(axis=1)
    pre = slice(0, max(0, int((t_s - 0.002) * rate)))
    den = float(np.dot(b[pre], b[pre]))
    lam = float(np.dot(a[pre], b[pre])) / den if den > 0 else 1.0
    return np.abs(a - lam * b)
