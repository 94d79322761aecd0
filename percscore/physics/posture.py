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
  ~0.19 m above the head (0.37 m standing), the forearm levels off (-15 deg against -58),
  the wrist sits 7-9 cm above the head and the shaft meets the head nearly flat: it
  strikes the counterhoop.  So a seated French player holds the elbows at the height a
  standing player of the same size holds them (the standing target's height above the
  floor), raising the upper arm forward instead of letting the elbow sink; no higher than
  SEATED_ELBOW_BELOW_SHOULDER_MIN below the shoulder.  The forearm, hand and mallet then
  hang from the standing height above the heads and the shaft rises from the felt at
  11-22 deg at the impacts (standing: 11 deg): docs/decisions/0190-seated-french-player.md.
"""

from __future__ import annotations

import math

import numpy as np

from percscore.physics import anthropometry_constants as A
from percscore.physics.model import Scene

# Highest seated French elbow target, in upper-arm lengths below the shoulder (the sine of
# the upper arm's angle below horizontal): -0.2 = 11.5 deg below horizontal, the elbow
# 6.5 cm under the shoulder of a 1.75 m player — an arm raised forward, not lifted to the
# shoulder's level.  It binds on stools up to ~0.62 m.  Measured on 0.50 and 0.55 m
# stools (decision 0190): -0.1 to -0.4 all put every stroke of four French examples on
# the membrane; -0.4 let the test score's center strokes strike the hoop twice at 0.50 m;
# the tip RMS falls from ~5.3 (-0.1) to ~4.2 mm (-0.4): -0.2 keeps the margin to the hoop.
SEATED_ELBOW_BELOW_SHOULDER_MIN = -0.2


# Preferred arm angles of a seated French player whose elbow target is at its highest
# (deg, ARM_JOINTS order: sh_flex, sh_abd, sh_rot, elbow, then the forearm and wrist as
# the French standing preference).  The shoulder and elbow angles are those the kinematic
# layer itself reaches with the elbow at that target and the felt on the head's one-third
# spot (measured on 0.50-0.62 m stools, mixed-modes-6.4a and validation-staccato: sh_flex
# 44-46, sh_abd 34-39, sh_rot 69-74, elbow 41-49 deg), so the posture term no longer pulls
# the upper arm down against the elbow target (the standing preference, 25 / 15 / 10 / 80,
# held the elbow 0.16 m under it and the wrist 7 cm above the head between strokes, where
# the mallet's butt end then dragged over a big drum's hoop; decision 0190).
SEATED_FRENCH_ARM_DEG = (45.0, 35.0, 70.0, 45.0)


def shoulder_drop_m(scene: Scene) -> float:
    """How much lower (m) the shoulders sit than a standing player's: 0 standing."""
    if scene.seat_m is None:
        return 0.0
    H = scene.height_m
    return A.HIP_HEIGHT * H - (float(scene.seat_m) + A.SEATED_HIP_ABOVE_SEAT * H)


def _rise(scene: Scene, upper_arm_m: float, z: float) -> float:
    """The seated French elbow target's z (upper-arm lengths), or ``z`` when the player
    stands, is German, or sits so high that the shoulders do not drop."""
    drop = shoulder_drop_m(scene)
    if scene.grip != "french" or drop <= 0.0:
        return z
    # the standing target's height above the floor is z + drop in upper-arm lengths
    return max(z, min(z + drop / upper_arm_m, SEATED_ELBOW_BELOW_SHOULDER_MIN))


def elbow_offsets(scene: Scene, upper_arm_m: float, standing: tuple[float, float, float]) -> np.ndarray:
    """Each elbow's target relative to its shoulder (2, 3) m, rows R then L (lab frame),
    for the standing offset ``standing`` (x out to the side, y forward, z up, in upper-arm
    lengths ``upper_arm_m``; the left arm mirrored in x).  Standing, or seated with the
    German grip: ``standing`` as given.  Seated with the French grip: z raised by the
    shoulders' drop (the elbow at the standing height above the floor), capped at
    SEATED_ELBOW_BELOW_SHOULDER_MIN, and y lengthened so the target stays as far from the
    shoulder (an upper arm's length: the target is one the elbow can reach)."""
    x, y, z = standing
    z_seated = _rise(scene, upper_arm_m, z)
    if z_seated > z:
        y = math.sqrt(max(y * y + z * z - z_seated * z_seated, 0.0))
        z = z_seated
    return upper_arm_m * np.array([[s * x, y, z] for s in (1.0, -1.0)])


def preferred_deg(scene: Scene, upper_arm_m: float, standing_elbow_z: float,
                  standing: tuple[float, ...]) -> tuple[float, ...]:
    """The arm's preferred joint angles (deg, ARM_JOINTS order) for the posture term:
    ``standing`` (the grip's standing preference) unless the elbow target is raised
    (:func:`elbow_offsets`, from ``standing_elbow_z``); then the shoulder and elbow angles
    move towards SEATED_FRENCH_ARM_DEG in proportion to how far the target rose towards
    its cap (all the way on stools up to ~0.62 m; none where the shoulders do not drop),
    so the preference changes continuously with the stool's height."""
    z_seated = _rise(scene, upper_arm_m, standing_elbow_z)
    if z_seated <= standing_elbow_z:
        return tuple(standing)
    w = (z_seated - standing_elbow_z) / (SEATED_ELBOW_BELOW_SHOULDER_MIN - standing_elbow_z)
    head = [a + w * (b - a) for a, b in zip(standing, SEATED_FRENCH_ARM_DEG)]
    return (*head, *standing[len(SEATED_FRENCH_ARM_DEG):])
