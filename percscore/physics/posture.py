"""Posture targets that depend on how the player is placed: standing or seated.

The kinematic layer (:mod:`percscore.physics.ik`) holds each elbow near a target a fixed
offset from its shoulder (``ik.ELBOW_OFFSET``, in upper-arm lengths: out to the side,
forward, well below the shoulder).  A seated player (``performer seat``) has the hips,
and so the shoulders, ``drop = HIP_HEIGHT H - (seat + SEATED_HIP_ABOVE_SEAT H)`` lower
(:func:`percscore.physics.model.pelvis_height`; 0.30 m for a 1.75 m player on a 0.54 m
stool), while the drum heads stay where they are.

* German grip: the elbows keep their offset and sink with the shoulders; the forearms
  come level and the palms face down over the heads, which is what that grip wants
  (docs/decisions/0009-seated-german-player.md).
* French grip: the mallet leaves the thumb-up hand MALLET_HAND_ANGLE_DEG forward of the
  hand's axis, so the shaft comes down onto the head steeply only while the forearm hangs
  steeply from an elbow well above the head.  Sunk with the shoulders, the elbow sits only
  ~0.19 m above the head (0.40 m standing), the forearm levels off (-15 deg against -58),
  the wrist sits 7-9 cm above the head and the shaft meets the head nearly flat: it
  strikes the counterhoop.  So a seated French player holds the elbows at the height a
  standing player of the same size holds them (the standing target's height above the
  floor), raising the upper arm forward instead of letting the elbow sink; no higher than
  SEATED_ELBOW_BELOW_SHOULDER_MIN below the shoulder.  The forearm, hand and mallet then
  hang from the standing height above the heads and the shaft meets the head at 10-17 deg
  as standing (11 deg): docs/decisions/0190-seated-french-player.md.
"""

from __future__ import annotations

import math

import numpy as np

from percscore.physics import anthropometry_constants as A
from percscore.physics.model import Scene

# Highest seated French elbow target, in upper-arm lengths below the shoulder (the sine of
# the upper arm's angle below horizontal): -0.2 = 11.5 deg below horizontal, the elbow
# 6.5 cm under the shoulder of a 1.75 m player — an arm raised forward, not lifted to the
# shoulder's level.  It binds on stools up to ~0.62 m; measured insensitive: -0.1 to -0.4
# all put every stroke of the seated French examples on the membrane (decision 0190).
SEATED_ELBOW_BELOW_SHOULDER_MIN = -0.2


def shoulder_drop_m(scene: Scene) -> float:
    """How much lower (m) the shoulders sit than a standing player's: 0 standing."""
    if scene.seat_m is None:
        return 0.0
    H = scene.height_m
    return A.HIP_HEIGHT * H - (float(scene.seat_m) + A.SEATED_HIP_ABOVE_SEAT * H)


def elbow_offsets(scene: Scene, upper_arm_m: float, standing: tuple[float, float, float]) -> np.ndarray:
    """Each elbow's target relative to its shoulder (2, 3) m, rows R then L (lab frame),
    for the standing offset ``standing`` (x out to the side, y forward, z up, in upper-arm
    lengths ``upper_arm_m``; the left arm mirrored in x).  Standing, or seated with the
    German grip: ``standing`` as given.  Seated with the French grip: z raised by the
    shoulders' drop (the elbow at the standing height above the floor), capped at
    SEATED_ELBOW_BELOW_SHOULDER_MIN, and y lengthened so the target stays as far from the
    shoulder (an upper arm's length: the target is one the elbow can reach)."""
    x, y, z = standing
    drop = shoulder_drop_m(scene)
    if scene.grip == "french" and drop > 0.0:
        # the standing target's height above the floor: z + drop in upper-arm lengths
        z_seated = min(z + drop / upper_arm_m, SEATED_ELBOW_BELOW_SHOULDER_MIN)
        if z_seated > z:
            y = math.sqrt(max(y * y + z * z - z_seated * z_seated, 0.0))
            z = z_seated
    return upper_arm_m * np.array([[s * x, y, z] for s in (1.0, -1.0)])
