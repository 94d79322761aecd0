"""The timpani set: sizes, ranges, pitches, and where the drums stand.

Shared by the compiler (range checks), the gesture planner (target points), physics (the
MJCF scene), sound (pitch, pan) and video.  Lab frame as in ``percscore.types``: the
performer stands at the origin facing +y, x to the performer's right, z up.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from percscore.types import Drum

# Playable ranges per nominal size (inches), thesis TAB 4.1 / DESIGN.md §2.
DRUM_RANGES: dict[int, tuple[str, str]] = {
    23: ("D3", "A3"),
    26: ("Bb2", "F3"),
    29: ("F2", "C3"),
    32: ("D2", "A2"),
}

INCH_M = 0.0254

# Head height above the floor.  Players set timpani so the heads are about at hip height;
# the thesis's German-grip mallets rest "just above the head" at E2 = 0.8 m (TAB 4.3), so a
# head at 0.74 m leaves the resting tip ~6 cm above it.
HEAD_HEIGHT_M = 0.74

# Counterhoop: it stands a little proud of the head and is ~2 cm wide (typical timpani).
HOOP_HEIGHT_ABOVE_HEAD_M = 0.012
HOOP_WIDTH_M = 0.02

# Where the performer is: distance from the performer's feet (origin) to the nearest edge
# of the heads, in m.  A standing timpanist keeps the nearest edge ~30 cm in front.
NEAREST_EDGE_M = 0.30

# Widest angle the set may span around the performer (rad).  Four drums of 32"-23" need
# ~170 degrees with their hoops nearly touching; players keep the outer drums no further
# round than about 85 degrees from straight ahead.
MAX_ARC_SPAN_RAD = math.radians(170.0)

# Gap between neighbouring bowls along the arc (m).
BOWL_GAP_M = 0.04

# Radial position of each location class (r / R from the drum axis).  "One-third" is a
# third of the way in from the edge (the normal beating spot); "rim" is near the hoop.
LOCATION_R_OVER_R: dict[str, float] = {"one-third": 2.0 / 3.0, "center": 0.0, "rim": 0.9}
# Zones used to judge whether a simulated impact landed in its class (r / R intervals).
LOCATION_ZONES: dict[str, tuple[float, float]] = {
    "center": (0.0, 0.3),
    "one-third": (0.45, 0.82),
    "rim": (0.82, 1.0),
}
# The two mallets strike side by side: each hand's spot is this far (m) to its own side
# of the drum's beating line, so the hands never collide (players keep ~10 cm apart).
HAND_SPREAD_M = 0.05
# ...except at the center: a center stroke is meant to miss every m >= 1 mode (J_m(0) = 0),
# and 5 cm off the axis the (1,1) mode is already excited at -14 dB of a one-third stroke.
# The hands alternate, so both may aim at the axis itself.
CENTER_HAND_SPREAD_M = 0.0

_NOTE = re.compile(r"^([A-Ga-g])(#|b|x|bb)?(-?\d)$")
_SEMITONE = {"C": 0, "D": 2, "E": 4, "F": 5, "G": 7, "A": 9, "B": 11}
_ACC = {None: 0, "#": 1, "b": -1, "x": 2, "bb": -2}


def midi_number(pitch: str) -> int:
    """MIDI note number of a pitch name such as ``"Bb2"``, ``"F#3"``, ``"D2"``.

    Raises ValueError for anything else.
    """
    m = _NOTE.match(pitch.strip())
    if not m:
        raise ValueError(f"not a pitch: {pitch!r} (write e.g. G2, Bb2, F#3)")
    letter, acc, octave = m.group(1).upper(), m.group(2), int(m.group(3))
    return 12 * (octave + 1) + _SEMITONE[letter] + _ACC[acc]


def pitch_frequency(pitch: str) -> float:
    """Equal-tempered frequency (Hz) with A4 = 440 Hz."""
    return 440.0 * 2.0 ** ((midi_number(pitch) - 69) / 12.0)


def in_range(size_in: int, pitch: str) -> bool:
    lo, hi = DRUM_RANGES[size_in]
    return midi_number(lo) <= midi_number(pitch) <= midi_number(hi)


# ===== retuning (muta) and pedal glissando
# The principal (1,1) mode's ring: T60 = 3.5 s × (100 Hz / f11)^0.5 (the sound stage's
# decay law, percscore/sound/modes.py, which reads these two numbers from here).
PRINCIPAL_T60_AT_100HZ_S = 3.5
PRINCIPAL_T60_PITCH_EXPONENT = 0.5
# A drum still "rings" at a retuning until its principal has fallen this far: the level a
# damped drum falls to (the sound stage's damping target, DAMP_DB = 40 dB).
RING_AUDIBLE_DB = 40.0
# Pedal speed: a foot sweeps a drum's whole range (a perfect fifth, 7 semitones: TAB 4.1)
# in no less than about 0.6 s — 12 semitones (an octave) per second.  No measured figure was
# found; players report a pitch change "well under a second" with a tuning gauge
# (music.stackexchange.com/questions/137512); see docs/decisions/0120.
PEDAL_MAX_SEMITONES_PER_S = 12.0
# A retuning also needs the foot set on the pedal and the new pitch checked on the gauge
# or by ear: 0.5 s on top of the sweep (a tone: 0.67 s; a fifth: 1.08 s).
PEDAL_SETTLE_S = 0.5


def principal_t60_s(frequency_hz: float) -> float:
    """T60 (s) of a drum's principal (1,1) mode tuned to ``frequency_hz``."""
    return PRINCIPAL_T60_AT_100HZ_S * (100.0 / frequency_hz) ** PRINCIPAL_T60_PITCH_EXPONENT


def pedal_change_s(semitones: float) -> float:
    """Time (s) a retuning by ``semitones`` needs: the foot set and the pitch checked
    (PEDAL_SETTLE_S) plus the sweep at PEDAL_MAX_SEMITONES_PER_S."""
    return PEDAL_SETTLE_S + abs(semitones) / PEDAL_MAX_SEMITONES_PER_S


def head_radius_m(size_in: int) -> float:
    """Radius of the playing head (m): the nominal size is the head diameter."""
    return size_in * INCH_M / 2.0


@dataclass(frozen=True)
class DrumPlacement:
    """Where one drum stands. center : (3,) m, centre of the head; pan in [-1, 1]."""

    drum: Drum
    center: tuple[float, float, float]
    radius_m: float
    pan: float
    index: int


def place_drums(drums: Sequence[Drum], setup: str = "low-left") -> tuple[DrumPlacement, ...]:
    """Arrange 1–4 drums in an arc in front of the performer.

    ``"low-left"``: pitches rise from the performer's left to right (American setup);
    ``"low-right"``: the reverse (German setup).  Drums keep their declared order among
    equal pitches.  Returned in the declared order.
    """
    if not drums:
        return ()
    order = sorted(range(len(drums)), key=lambda i: (drums[i].frequency_hz, i))
    if setup == "low-right":
        order = order[::-1]
    elif setup != "low-left":
        raise ValueError(f"unknown setup {setup!r}")
    radii = [head_radius_m(drums[i].size_in) for i in order]
    # Arc radius: the centres lie on a circle around the performer.  It starts where the
    # nearest edge of the largest drum is NEAREST_EDGE_M away, and grows until the whole
    # set spans at most MAX_ARC_SPAN_RAD, so with three or four drums the outer ones stay
    # in front of the shoulders (within reach) instead of wrapping round to the sides.
    def widths_at(arc: float) -> list[float]:
        # angular width of each drum on the arc (chord = diameter + gap)
        return [2 * math.asin(min(0.99, (r + BOWL_GAP_M / 2) / arc)) for r in radii]

    arc = NEAREST_EDGE_M + max(radii)
    while sum(widths_at(arc)) > MAX_ARC_SPAN_RAD:
        arc += 0.01
    widths = widths_at(arc)
    total = sum(widths)
    angles, acc = [], -total / 2
    for w in widths:
        angles.append(acc + w / 2)
        acc += w
    out: dict[int, DrumPlacement] = {}
    for slot, (i, a) in enumerate(zip(order, angles)):
        # a = 0 is straight ahead (+y); positive a to the performer's right (+x).
        c = (arc * math.sin(a), arc * math.cos(a), HEAD_HEIGHT_M)
        pan = 0.0 if len(drums) == 1 else float(np.clip(math.sin(a) / math.sin(max(abs(x) for x in angles)), -1, 1))
        out[i] = DrumPlacement(drum=drums[i], center=c, radius_m=radii[slot], pan=pan * 0.8, index=slot)
    return tuple(out[i] for i in range(len(drums)))


def strike_point(place: DrumPlacement, location: str, hand: str) -> np.ndarray:
    """Target point (3,) m on the head for a stroke at ``location`` by ``hand``.

    The beating line runs from the drum's centre towards the performer; each hand's
    one-third and rim spot lies ``HAND_SPREAD_M`` to that hand's own side of it, on the
    circle of the location's r/R (``LOCATION_R_OVER_R``), so the spread moves a spot round
    the head, not nearer its edge.  Center strokes of both hands aim at the axis
    (``CENTER_HAND_SPREAD_M``).
    """
    cx, cy, cz = place.center
    toward = -np.array([cx, cy]) / max(1e-9, math.hypot(cx, cy))  # unit vector drum -> performer
    # Performer's right when facing the drum: the facing direction (-toward) turned 90°
    # clockwise seen from above.
    side = np.array([-toward[1], toward[0]])
    r = LOCATION_R_OVER_R[location] * place.radius_m
    spread = min(r, CENTER_HAND_SPREAD_M if location == "center" else HAND_SPREAD_M)
    s = spread if hand == "R" else -spread
    # along the beating line by as much as keeps the spot at r from the axis (offset
    # straight sideways from r on the line, a 23" head's rim spot sat at r/R 0.917, 5 mm
    # nearer the hoop than its class's 0.9, and the felt grazed the hoop)
    xy = np.array([cx, cy]) + toward * math.sqrt(r * r - s * s) + side * s
    return np.array([xy[0], xy[1], cz])


def polar_on_head(place: DrumPlacement, point: np.ndarray) -> tuple[float, float]:
    """(r/R, theta) of a lab-frame point relative to the head (theta from +x, CCW, rad)."""
    dx, dy = float(point[0]) - place.center[0], float(point[1]) - place.center[1]
    return math.hypot(dx, dy) / place.radius_m, math.atan2(dy, dx)
