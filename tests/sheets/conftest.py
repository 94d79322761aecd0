"""Fixtures for the sheets tests: small Timelines built in code.

``make_timeline`` turns a compact list of strokes into a valid Timeline with consistent
musical time (offset_q / written_q), bars and tempo points, so the sheet stage can be
tested on its own.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import pytest

from percscore.instrument import pitch_frequency
from percscore.types import Bar, Drum, Stroke, TempoPoint, Timeline, dynamic_intensity

DRUMS = (
    Drum(id="29", size_in=29, pitch="G2", frequency_hz=pitch_frequency("G2")),
    Drum(id="26", size_in=26, pitch="C3", frequency_hz=pitch_frequency("C3")),
)


def make_timeline(
    notes: Sequence[dict],
    *,
    meter: tuple[int, int] = (4, 4),
    bpm: float = 96.0,
    tempo: Sequence[tuple[float, float]] = (),
    title: str = "Test exercise",
    drums: Sequence[Drum] = DRUMS,
    pickup_beats: float | None = None,
) -> Timeline:
    """notes: dicts with ``q`` (written quarters) and optional ``at`` (offset, default: after
    the previous note), ``drum``, ``hand``, ``mode``, ``location``, ``dynamic``, ``intensity``,
    ``roll`` (a roll of that many strokes), ``tuplet``.  ``tempo``: (beat, bpm) points at
    which the tempo steps (constant in between)."""
    pts = sorted(tempo) or [(0.0, bpm)]
    if pts[0][0] > 0:
        pts = [(0.0, bpm)] + list(pts)

    def time_at(beat: float) -> float:
        t, prev_b, prev_bpm = 0.0, 0.0, pts[0][1]
        for b, v in pts:
            if b > beat:
                break
            t += (b - prev_b) * 60.0 / prev_bpm
            prev_b, prev_bpm = b, v
        return t + (beat - prev_b) * 60.0 / prev_bpm

    def bpm_at(beat: float) -> float:
        cur = pts[0][1]
        for b, v in pts:
            if b <= beat:
                cur = v
        return cur

    strokes: list[Stroke] = []
    pos = Fraction(0)
    roll_id = 0
    bar_q = Fraction(meter[0] * 4, meter[1])
    pick_q = Fraction(pickup_beats).limit_denominator(64) * Fraction(4, meter[1]) if pickup_beats else Fraction(0)
    hand_next = "R"
    for spec in notes:
        wq = Fraction(spec["q"]).limit_denominator(64)
        if "at" in spec:
            pos = Fraction(spec["at"]).limit_denominator(64)
        dyn = spec.get("dynamic", "mf")
        inten = spec.get("intensity", dynamic_intensity(dyn))
        n_strokes = spec.get("roll", 1)
        rid = None
        if n_strokes > 1:
            rid = roll_id
            roll_id += 1
        for k in range(n_strokes):
            off = pos + wq * k / n_strokes
            hand = spec.get("hand", hand_next) if n_strokes == 1 else ("R" if k % 2 == 0 else "L")
            hand_next = "L" if hand == "R" else "R"
            rel = off - pick_q
            bar = 1 + (int(rel // bar_q) + (1 if pick_q else 0) if rel >= 0 else 0)
            beat_in_bar = (rel % bar_q if rel >= 0 else off) / Fraction(4, meter[1]) + 1
            strokes.append(Stroke(
                index=len(strokes), time_s=time_at(float(off)), bar=bar, beat=float(beat_in_bar),
                hand=hand, grip="french", mode=spec.get("mode", "legato"),
                location=spec.get("location", "one-third"), drum=spec.get("drum", "29"),
                dynamic=dyn, intensity=inten,
                duration_s=time_at(float(pos + wq)) - time_at(float(off)) if n_strokes == 1
                else time_at(float(off + wq / n_strokes)) - time_at(float(off)),
                tempo_bpm=bpm_at(float(off)), roll=n_strokes > 1, offset_q=float(off),
                written_q=float(wq), tuplet=spec.get("tuplet"), roll_id=rid,
                line=1 + len(strokes), col=1,
            ))
        pos += wq
    total = pos
    bars = []
    b_pos, num = Fraction(0), 1
    if pick_q:
        bars.append(Bar(number=0, time_s=0.0, beats=float(pick_q / Fraction(4, meter[1])), meter=meter))
        b_pos = pick_q
    while b_pos < total:
        bars.append(Bar(number=num, time_s=time_at(float(b_pos)), beats=float(meter[0]), meter=meter))
        b_pos += bar_q
        num += 1
    tpts = tuple(TempoPoint(time_s=time_at(b), beat=b, bpm=v) for b, v in pts)
    return Timeline(
        title=title, composer="Test Composer", grip="french", seed=0, meter=meter, tempo_bpm=pts[0][1],
        drums=tuple(drums), strokes=tuple(strokes), duration_s=time_at(float(total)),
        bars=tuple(bars), tempo=tpts, source="test.pscore",
    )


@pytest.fixture
def rich_timeline() -> Timeline:
    """Two bars of 4/4 with every mode, location, both hands, a triplet, a roll, a
    crescendo and a tempo change."""
    return make_timeline([
        {"q": 1, "mode": "legato", "dynamic": "p"},
        {"q": 1, "mode": "legato", "drum": "26"},
        {"q": 1, "mode": "tenuto", "location": "center"},
        {"q": 1, "mode": "accent", "location": "rim", "drum": "26"},
        {"q": Fraction(1, 3), "mode": "staccato", "tuplet": (3, 2), "dynamic": "p", "intensity": 0.2},
        {"q": Fraction(1, 3), "mode": "staccato", "tuplet": (3, 2), "dynamic": "mp", "intensity": 0.3},
        {"q": Fraction(1, 3), "mode": "staccato", "tuplet": (3, 2), "dynamic": "mp", "intensity": 0.45},
        {"q": 1, "mode": "vertical-accent", "dynamic": "mf", "intensity": 0.6, "drum": "26"},
        {"q": 2, "roll": 8, "dynamic": "f"},
    ], tempo=[(0.0, 96.0), (4.0, 120.0)])
