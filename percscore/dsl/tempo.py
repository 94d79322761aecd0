"""Tempo and dynamics as functions of musical position, integrated exactly.

Musical position ``q`` is measured in quarter notes from the start of the score and
tempo in quarter-note beats per minute, so the time of a position is

    t(q) = ∫₀^q 60 / bpm(x) dx      [s]

A tempo map is a sequence of segments, each constant or a ramp from ``b0`` to ``b1`` over
``L`` quarters.  Both ramp shapes have closed-form integrals (u = q − q0 within the
segment, r = b1/b0):

* linear:       bpm(u) = b0 + (b1 − b0)·u/L,  t(u) = 60·L/(b1 − b0) · ln(bpm(u)/b0)
* exponential:  bpm(u) = b0·r^(u/L),          t(u) = 60·L/(b0·ln r) · (1 − r^(−u/L))

(the exponential curve changes tempo by the same ratio per beat, which is how an
accelerando is heard; the linear one by the same number of bpm per beat).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from fractions import Fraction


@dataclass
class _Seg:
    q0: Fraction  # start position (quarters)
    t0: float  # time at q0 (s)
    b0: float  # bpm at q0 (quarter-note beats per minute)
    b1: float  # bpm at q0 + length
    length: Fraction | None  # None: constant until the next segment
    curve: str = "linear"

    def bpm(self, u: float) -> float:
        if self.length is None or self.b0 == self.b1:
            return self.b0
        x = min(max(u / float(self.length), 0.0), 1.0)
        if self.curve == "exp":
            return self.b0 * (self.b1 / self.b0) ** x
        return self.b0 + (self.b1 - self.b0) * x

    def elapsed(self, u: float) -> float:
        """Seconds from q0 to q0 + u (u within the segment)."""
        b0, b1 = self.b0, self.b1
        if self.length is None or b0 == b1:
            return 60.0 * u / b0
        L = float(self.length)
        if self.curve == "exp":
            r = b1 / b0
            return 60.0 * L / (b0 * math.log(r)) * (1.0 - r ** (-u / L))
        return 60.0 * L / (b1 - b0) * math.log(self.bpm(u) / b0)


class TempoMap:
    """Piecewise tempo, built in score order (positions never go backwards)."""

    def __init__(self, bpm: float) -> None:
        self.segs: list[_Seg] = [_Seg(Fraction(0), 0.0, bpm, bpm, None)]

    def _covering(self, q: Fraction) -> _Seg:
        # A finished ramp continues at its final tempo: append that constant segment.
        while True:
            s = self.segs[-1]
            if s.length is not None and q >= s.q0 + s.length:
                end = s.q0 + s.length
                self.segs.append(_Seg(end, s.t0 + s.elapsed(float(s.length)), s.b1, s.b1, None))
                continue
            return s

    def _segment_at(self, q: Fraction) -> _Seg:
        if q >= self.segs[-1].q0:
            return self._covering(q)
        # An earlier position (the stroke times, computed after the walk).
        k = bisect.bisect_right(self.segs, q, key=lambda seg: seg.q0) - 1
        return self.segs[max(k, 0)]

    def time_at(self, q: Fraction) -> float:
        s = self._segment_at(q)
        return s.t0 + s.elapsed(float(q - s.q0))

    def bpm_at(self, q: Fraction) -> float:
        s = self._segment_at(q)
        return s.bpm(float(q - s.q0))

    def _cut(self, q: Fraction) -> float:
        """Truncate the map at q (a new segment starts there); the time at q."""
        s = self._covering(q)
        t = s.t0 + s.elapsed(float(q - s.q0))
        if s.q0 == q:  # replaced by the segment the caller appends
            self.segs.pop()
        return t

    def set(self, q: Fraction, bpm: float) -> None:
        t = self._cut(q)
        self.segs.append(_Seg(q, t, bpm, bpm, None))

    def ramp(self, q: Fraction, b0: float, b1: float, length: Fraction, curve: str) -> None:
        t = self._cut(q)
        self.segs.append(_Seg(q, t, b0, b1, length, curve))

    def points(self, end_q: Fraction) -> list[tuple[float, float, float]]:
        """(time_s, quarter position, bpm) at every tempo change up to end_q."""
        self._covering(end_q)
        out: list[tuple[float, float, float]] = []
        for s in self.segs:
            if s.q0 > end_q:
                break
            if not out or out[-1][2] != s.b0 or s.length is not None:
                out.append((s.t0, float(s.q0), s.b0))
        return out


class DynamicsMap:
    """Intensity in [0, 1] as a function of position: steps and linear hairpins."""

    def __init__(self, intensity: float) -> None:
        self.q0 = Fraction(0)
        self.i0 = self.i1 = intensity
        self.length: Fraction | None = None

    def at(self, q: Fraction) -> float:
        if self.length is None or self.length == 0:
            return self.i1 if self.length is not None else self.i0
        x = min(max(float((q - self.q0) / self.length), 0.0), 1.0)
        return self.i0 + (self.i1 - self.i0) * x

    def set(self, q: Fraction, intensity: float) -> None:
        self.q0, self.i0, self.i1, self.length = q, intensity, intensity, None

    def ramp(self, q: Fraction, target: float, length: Fraction) -> None:
        start = self.at(q)
        self.q0, self.i0, self.i1, self.length = q, start, target, length
