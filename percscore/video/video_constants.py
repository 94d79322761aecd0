"""Numbers that shape the picture and the encoded file, each with the reason it has.

Colours are linear-ish sRGB triples in [0, 1] (the shaders do no gamma correction: the
scene is lit softly enough that working directly in display values looks right).
"""

from __future__ import annotations

# --- time ------------------------------------------------------------------------------

# Mallet-tip trails show the last second of motion ("the last second or so"); at
# 60-120 bpm that is one to two beat-to-beat gestures, so one full unit is always visible.
TRAIL_S = 1.0
# Trails are drawn from the performance's own 250 Hz samples, every TRAIL_STRIDE-th one:
# 125 points per second keep the fastest downstroke (~6 m/s, DESIGN.md §3) to < 5 cm per
# segment, i.e. a smooth curve at 720p, at half the vertex work.
TRAIL_STRIDE = 2
# Screen-space trail width in pixels at 720 rows (scaled with the frame height).
TRAIL_WIDTH_PX = 4.0

# An impact marker appears at contact and fades out linearly over this time.  1.5 s keeps
# the last few strokes of a 120 bpm passage visible together, so the one-third / center /
# rim pattern of the thesis's location study (FIG 6.6) can be read off the membrane.
MARKER_FADE_S = 1.5
# Filled disc radius (m).  A felt mallet head is 35-40 mm across (DESIGN.md §3); a 30 mm
# disc peeks out around a head resting on the spot.
MARKER_RADIUS_M = 0.030
# An outline ring grows from the disc radius to this multiple while it fades, so a new
# impact is noticed even where the mallet covers its point.
MARKER_RING_GROWTH = 2.2
MARKER_RING_WIDTH_M = 0.006
# Markers float this far above the surface they mark, so the depth test keeps them in
# front of the membrane without z-fighting (24-bit depth, near plane 5 cm).
MARKER_LIFT_M = 0.002

# The orbit camera goes once around the scene in this time (s).
ORBIT_PERIOD_S = 24.0

# Stand-in legs under a floating upper body (scene.Scene._find_hip): drawn when the
# lowest body solid ends more than LEGS_MIN_GAP_M above the floor.  Thigh radius and hip
# spacing of a 1.75 m adult (Winter: hip width ~0.19 H).
LEGS_MIN_GAP_M = 0.3
LEG_RADIUS_M = 0.07
HIP_HALF_WIDTH_M = 0.09
LEG_COLOR_BODY = (0.20, 0.21, 0.25)
# A seated player (Timeline.performer_seat_m) gets thighs along the seat, splayed so the
# knees pass beside the kettle (a timpanist sits with the drum between the knees), shins
# to the floor and a stool.  Thigh length 0.245 H (Winter, *Biomechanics and Motor Control
# of Human Movement*, segment lengths).
THIGH_LENGTH_FRACTION = 0.245
SEATED_THIGH_SPLAY_DEG = 45.0
STOOL_SEAT_RADIUS_M = 0.17
STOOL_SEAT_THICKNESS_M = 0.04
STOOL_POST_RADIUS_M = 0.025
STOOL_COLOR = (0.12, 0.12, 0.13)

# The pedals (Performance.pedal): a footboard on the floor at each kettle's foot, on the
# player's side, hinged at its heel end.  Board 0.30 x 0.11 m (a foot is 0.152 H = 0.27 m
# long, Winter; the board a little longer), 2.5 cm thick, its hinge PEDAL_INSET_M inside
# the head's rim as seen from above (the pedal sits under the bowl's front).  It tilts
# PEDAL_TRAVEL_DEG from toe up (heel down: the lowest pitch) to flat (toe down: the
# highest): the ankle's working range with the heel resting, dorsiflexion ~20 deg to
# plantarflexion ~10-15 deg of a standing foot, rounded to 30 deg.
PEDAL_LENGTH_M = 0.30
PEDAL_HALF_WIDTH_M = 0.055
PEDAL_HALF_THICKNESS_M = 0.0125
PEDAL_INSET_M = 0.10
PEDAL_TRAVEL_DEG = 30.0
PEDAL_COLOR = (0.30, 0.30, 0.32)
# The stand-in foot goes onto the pedal of the nearest side's drum being worked, from
# FOOT_SET_S before the pedal moves until FOOT_SET_S after (half of the retuning's 0.5 s
# to set the foot and check the pitch, instrument.PEDAL_SETTLE_S), eased in and out; it
# rests on the board's toe half.
FOOT_SET_S = 0.25
FOOT_ON_BOARD = 0.7

# --- camera ----------------------------------------------------------------------------

FOV_Y_DEG = 34.0
NEAR_M = 0.05
FAR_M = 40.0
# Where the performer's upper body is (m, lab frame): the performer stands at the origin,
# chest at roughly 0.72 H for H = 1.75 m.
PERFORMER_CHEST = (0.0, 0.0, 1.15)
# Distances of the presets from their look-at point (m).  3.6 m frames a 1.75 m performer
# and a four-drum arc (about 2.4 m wide) at FOV_Y_DEG with a 16:9 frame.
FRONT_DISTANCE_M = 3.6
FRONT_ELEVATION_DEG = 16.0
SIDE_DISTANCE_M = 3.4
SIDE_ELEVATION_DEG = 12.0
TOP_HEIGHT_M = 2.5       # above the heads
TOP_BACKOFF_M = -0.15    # eye a little beyond the drums' centre: the performer's head stays out of frame
ORBIT_DISTANCE_M = 3.6
ORBIT_ELEVATION_DEG = 20.0

# --- colours ---------------------------------------------------------------------------

BACKGROUND = (0.86, 0.88, 0.91)
FLOOR_COLOR = (0.72, 0.73, 0.75)
FLOOR_GRID_COLOR = (0.63, 0.64, 0.67)
FLOOR_GRID_M = 0.5
FLOOR_HALF_M = 6.0
MEMBRANE_COLOR = (0.72, 0.69, 0.62)   # calfskin / Mylar heads are off-white
BOWL_COLOR = (0.78, 0.50, 0.30)       # copper kettles
HOOP_COLOR = (0.72, 0.73, 0.76)       # chromed counterhoops
LEG_COLOR = (0.25, 0.25, 0.27)
SHADOW_ALPHA = 0.28

# Sky and ground tints of the hemisphere ambient, and the two directional lights (toward
# the light, lab frame; need not be unit).  A key from above-front-left, a weak fill from
# the right: soft, no black sides.
SKY_COLOR = (0.62, 0.64, 0.68)
GROUND_COLOR = (0.36, 0.34, 0.32)
KEY_DIR = (-0.45, 0.65, 1.0)
KEY_STRENGTH = 0.62
FILL_DIR = (0.7, -0.2, 0.45)
FILL_STRENGTH = 0.22
SPECULAR = 0.25
SHININESS = 40.0

# One colour per hand for the trails: right = orange, left = blue (a colour-blind-safe
# pair from the Okabe-Ito palette).
HAND_COLORS = {"R": (0.90, 0.60, 0.00), "L": (0.00, 0.45, 0.70)}

# Impact markers by location class (Okabe-Ito: bluish green, vermillion, reddish purple)
# and a grey for stray hits that realise no scored stroke.
LOCATION_COLORS = {
    "one-third": (0.00, 0.62, 0.45),
    "center": (0.84, 0.37, 0.00),
    "rim": (0.80, 0.47, 0.65),
}
STRAY_COLOR = (0.45, 0.45, 0.45)
# A damping hand's touch (``damp``, a dead stroke's mallet laid back on the head): the
# Okabe-Ito palette's black, far from the stray grey and every marker colour.
DAMP_COLOR = (0.0, 0.0, 0.0)
# ... or by playing mode.
MODE_COLORS = {
    "legato": (0.34, 0.71, 0.91),
    "tenuto": (0.94, 0.89, 0.26),
    "accent": (0.84, 0.37, 0.00),
    "vertical-accent": (0.80, 0.47, 0.65),
    "staccato": (0.00, 0.62, 0.45),
    "piston": (0.35, 0.35, 0.35),
}

# Stills are antialiased with 4x multisampling (a single frame can afford it); video
# frames are not, since on a software rasteriser it multiplies the per-pixel cost.
STILL_SAMPLES = 4

# --- overlay ---------------------------------------------------------------------------

# Font sizes in pixels at 720 rows (scaled with the frame height; PIL's bundled font).
TITLE_PX = 30
TEXT_PX = 22
LEGEND_PX = 18
PANEL_MARGIN_PX = 16
PANEL_PAD_PX = 10
PANEL_RGBA = (255, 255, 255, 170)
TEXT_RGBA = (25, 25, 30, 255)

# --- encoding --------------------------------------------------------------------------

# libx264 "veryfast" is ~2x faster than "medium" for a few percent more bits.  Keyframe
# every 2 s lets players seek.  CRF 24 without the macroblock tree (X264_PARAMS) gives at
# least the PSNR that CRF 20 gave with it, on two 720p examples against their rendered
# frames (41.05 vs 40.84 dB, 41.04 vs 40.92 dB), for files 24-28 % larger.
X264_PRESET = "veryfast"
X264_CRF = "24"
# Sub-pixel motion refinement at its cheapest (x264's "superfast" level, one step below
# veryfast's 2): on a real 720p exercise it cuts x264's CPU time by a quarter (9.2 -> 6.7
# ms per frame) for the same luma PSNR (47.22 dB against the rendered frames) and a 6.6 %
# larger file; the scene's motion is a few small solids over a still background.
# mbtree=0: x264's macroblock tree (its lookahead's estimate of how much each block is
# referenced) is not repeatable on CPUs with AVX-512: it reads memory it never wrote, so
# the same frames gave different files depending on what an earlier allocation had left
# there (25 noisy 160x90 frames: 6 of 100 encodes differed, with psy=0 80 of 80; 0 of 150
# with mbtree=0, 0 of 100 with x264's asm limited to AVX2; 320x180 likewise, 1280x720
# not seen).  Without it x264 spends bits by CRF alone (see X264_CRF).
X264_PARAMS = "subme=1:mbtree=0"
# x264's threads: one.  x264's output depends on how many frame threads encode it (its
# decisions see fewer finished frames with more threads), so 0 (x264's choice, ~1.5 per
# core) gave different MP4 bytes on machines with different core counts; and even a fixed
# number is not repeatable on a loaded machine: the same 60 frames (160x90) encoded 80
# times beside three busy processes gave 2 different files with 3 frame threads, 5 with 3
# sliced threads, none with 1 -- that was the macroblock tree (X264_PARAMS): without it 3
# frame or sliced threads gave 0 of 59 (with it 30 of 59).  The bytes still depend on the
# count, and 3 threads were no faster on two cores (180, 161 vs 185, 188 fps on a 720p
# example: the renderer has the other core).  One thread encodes a 720p frame in
# ~6.7 ms of CPU (see X264_PARAMS), beside the renderer, which draws meanwhile: a 720p
# render_video went 109 -> 100 fps (180 frames, best of 3) from 3 threads to 1.
X264_THREADS = 1
GOP_S = 2.0
AAC_BITRATE = 192_000
AAC_FRAME = 1024  # samples per AAC frame
# AAC frames the audio thread may encode ahead of the muxer (~11 s at 48 kHz, ~0.3 MB of
# packets at AAC_BITRATE): enough that the muxer never waits for it.
AAC_FRAMES_AHEAD = 512
# A GIF is assembled in memory (one byte per pixel per frame after quantisation): refuse
# more than this many pixels in all (~250 MB; e.g. 480x270 at 15 fps for two minutes).
GIF_MAX_PIXELS = 250_000_000
