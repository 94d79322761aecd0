"""Anthropometric tables for the virtual percussionist (fractions of body height / mass).

Source: D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed., 2009,
Table 4.1 (segment mass fractions, centre of mass and radii of gyration as fractions of
segment length) and Fig. 4.1 (segment lengths as fractions of body height H); the arm
values are the ones DESIGN.md §3 quotes.  Everything the model builder needs is here so
that a different table (e.g. de Leva 1996) is a one-file change.
"""

from __future__ import annotations

# --- heights of landmarks above the floor, fraction of H (Winter Fig. 4.1) -------------
HIP_HEIGHT = 0.530        # greater trochanter: the fixed pelvis of a standing player
# A seated player's hip joints sit about half the thigh's depth above the seat: ~9 cm for
# a 1.75 m adult (our estimate; the seat itself is the score's `performer seat`).
SEATED_HIP_ABOVE_SEAT = 0.05
SHOULDER_HEIGHT = 0.818   # acromion / glenohumeral centre
CHIN_HEIGHT = 0.870
HEAD_TOP = 1.000

# Shoulder width (between the glenohumeral centres), fraction of H (Winter: 0.259 H).
SHOULDER_WIDTH = 0.259

# --- segment lengths, fraction of H (Winter Fig. 4.1; DESIGN.md §3) ---------------------
UPPER_ARM_LENGTH = 0.186
FOREARM_LENGTH = 0.146
HAND_LENGTH = 0.108

# --- segment masses, fraction of body mass M (Winter Table 4.1) -------------------------
UPPER_ARM_MASS = 0.028
FOREARM_MASS = 0.016
HAND_MASS = 0.006
# Trunk above the hips: thorax (0.216) + abdomen (0.139), Winter Table 4.1.
TRUNK_MASS = 0.355
HEAD_NECK_MASS = 0.081

# --- centre of mass from the proximal joint, fraction of segment length (Table 4.1) ------
UPPER_ARM_COM = 0.436
FOREARM_COM = 0.430
HAND_COM = 0.506
TRUNK_COM = 0.50          # thorax-abdomen between hip and shoulder line (Table 4.1: 0.50)

# --- radius of gyration about the centre of mass, fraction of segment length ------------
# (Winter Table 4.1, transverse axes).  The longitudinal radius is not tabulated by Winter;
# a solid cylinder of the segment's girth gives roughly a third of the transverse value,
# which is what we use (it matters only for pronation/supination and shoulder rotation).
UPPER_ARM_GYRATION = 0.322
FOREARM_GYRATION = 0.303
HAND_GYRATION = 0.297
TRUNK_GYRATION = 0.30
LONGITUDINAL_GYRATION_RATIO = 0.33

# Segment radii for drawing and for the longitudinal inertia (fraction of H): an adult
# upper arm is ~9 cm across, a forearm ~7 cm, a hand ~4 cm thick (at H = 1.75 m).
UPPER_ARM_RADIUS = 0.026
FOREARM_RADIUS = 0.020
HAND_RADIUS = 0.013
TRUNK_RADIUS = 0.085
HEAD_RADIUS = 0.060

# Where the mallet is held, from the wrist, as a fraction of hand length: the fulcrum
# between thumb and index lies near the middle of the palm (close to the hand's COM).
GRIP_POINT = 0.45
