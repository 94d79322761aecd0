"""The MuJoCo scene: an upper-body percussionist, two mallets and the timpani set.

The model is built with MuJoCo's model-editing API, ``mujoco.MjSpec`` (:func:`build_spec`;
no model files to drift out of sync with the constants) and compiled by
:func:`build_scene`: segment sizes and masses come from :mod:`anthropometry_constants`
scaled by the score's performer height and mass, the drums from
:func:`percscore.instrument.place_drums`.  :func:`build_xml` gives MuJoCo's MJCF of it.

Frames: lab frame of ``percscore.types`` (performer at the origin facing +y, x to the
performer's right, z up).  In the reference posture (all joints 0) the arms hang with
the thumbs forward, every arm body frame parallel to the lab frame, so each hinge axis
below is a lab direction.  Collision: only mallet geoms collide, and only with the drums
(contype/conaffinity bits), so the arms never snag on each other or on the kettles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from percscore import instrument
from percscore.physics import anthropometry_constants as A
from percscore.physics import model_constants as C
from percscore.types import GeomInfo, Timeline

# MuJoCo geom type -> GeomInfo.kind
_KINDS = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane", int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule", int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder", int(mujoco.mjtGeom.mjGEOM_BOX): "box",
}
SKIN = "0.87 0.72 0.60 1"
CLOTH = "0.20 0.24 0.32 1"


@dataclass(frozen=True)
class HandIndex:
    """Indices of one arm in the compiled model.

    qpos/dof : (7,) addresses of the arm joints (ARM_JOINTS order); act : (7,) actuators;
    fulcrum_qpos/fulcrum_dof : the passive mallet pivot; head_geom : felt ball;
    mallet_geoms : geoms of the mallet; wrist_body/elbow_body/hand_body : bodies whose
    origins are those joint centres; head_body : the mallet body (the ball is its geom).
    """

    hand: str
    qpos: np.ndarray
    dof: np.ndarray
    act: np.ndarray
    fulcrum_qpos: int
    fulcrum_dof: int
    head_geom: int
    mallet_geoms: tuple[int, ...]
    shoulder_body: int
    elbow_body: int
    wrist_body: int
    mallet_body: int
    lower: np.ndarray
    upper: np.ndarray


@dataclass(frozen=True)
class Scene:
    """A compiled scene. ``geoms`` describes every geom id 0..ngeom-1 in order."""

    model: mujoco.MjModel
    xml: str
    placements: tuple[instrument.DrumPlacement, ...]
    hands: dict[str, HandIndex]
    trunk_qpos: np.ndarray
    trunk_dof: np.ndarray
    trunk_act: np.ndarray
    trunk_lower: np.ndarray
    trunk_upper: np.ndarray
    geoms: tuple[GeomInfo, ...]
    geom_drum: dict[int, tuple[str, str]]   # geom id -> (drum id, surface)
    height_m: float
    mass_kg: float
    grip: str
    seat_m: float | None = None   # the stool's height (``performer seat``), None standing


_LIMITED = mujoco.mjtLimited.mjLIMITED_TRUE
_HINGE = mujoco.mjtJoint.mjJNT_HINGE
_CAPSULE, _SPHERE = mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE
_CYLINDER, _ELLIPSOID = mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_ELLIPSOID
_PLANE = mujoco.mjtGeom.mjGEOM_PLANE


def _d(x, digits: int = 6):
    """``x`` (a number or a sequence) to ``digits`` significant digits.  The model's
    numbers carry the precision of the MJCF text it was first written as (6 digits, 4-5
    for some drawn sizes), so it is the same model bit for bit as the one the kinematic
    reference and the goldens were recorded with (docs/decisions/0110-model-from-mjspec.md:
    full precision moves peak forces by ~1e-5 of their value and impact times not at all)."""
    if isinstance(x, (int, float, np.floating, np.integer)):
        return float(f"{float(x):.{digits}g}")
    return [float(f"{float(v):.{digits}g}") for v in x]


def _rgba(text: str) -> list[float]:
    return [float(x) for x in text.split()]


def _solimp(v: tuple[float, ...]) -> list[float]:
    """(d0, dwidth, width) with MuJoCo's default midpoint 0.5 and power 2, as MJCF reads
    a three-number solimp."""
    return [*_d(v), 0.5, 2.0]


def _segment_inertial(body: mujoco.MjsBody, mass: float, length: float, com: float, gyr: float) -> None:
    """A limb segment's mass, centre of mass (``com`` of its length below the proximal
    joint) and inertia (radius of gyration ``gyr`` of its length about the transverse
    axes, LONGITUDINAL_GYRATION_RATIO of that about the long one)."""
    it = mass * (gyr * length) ** 2
    il = mass * (gyr * A.LONGITUDINAL_GYRATION_RATIO * length) ** 2
    body.explicitinertial = True
    body.ipos = _d([0.0, 0.0, -com * length])
    body.mass = _d(mass)
    body.inertia = _d([it, it, il])


def _joint(body: mujoco.MjsBody, name: str, axis: tuple[float, float, float], rng: tuple[float, float], *,
           armature: float = 0.002, damping: float = 0.05) -> mujoco.MjsJoint:
    """A limited hinge at the body's origin; ``rng`` in degrees."""
    j = body.add_joint(name=name, type=_HINGE, axis=_d(axis), limited=_LIMITED,
                       range=_d([math.radians(rng[0]), math.radians(rng[1])]), armature=armature)
    j.damping[0] = damping
    return j


def _capsule(body: mujoco.MjsBody, name: str, a, b, radius: float, rgba: str) -> mujoco.MjsGeom:
    """A capsule from ``a`` to ``b``; ``radius`` as given (see :func:`_d`)."""
    return body.add_geom(name=name, type=_CAPSULE, fromto=_d([*a, *b]), size=[radius, 0.0, 0.0], rgba=_rgba(rgba))


def shaft_direction() -> np.ndarray:
    """Unit vector of the mallet shaft in the hand frame (butt -> head)."""
    b = math.radians(C.MALLET_HAND_ANGLE_DEG)
    return np.array([0.0, math.sin(b), -math.cos(b)])


def _add_arm(thorax: mujoco.MjsBody, hand: str, H: float, M: float, grip: str) -> None:
    s = 1.0 if hand == "R" else -1.0   # mirror: right arm at +x
    lua, lfa, lh = A.UPPER_ARM_LENGTH * H, A.FOREARM_LENGTH * H, A.HAND_LENGTH * H
    lim = C.JOINT_LIMITS_DEG
    # Axes (see module docstring): flexion about +x moves a hanging segment forward;
    # abduction about -y (right) / +y (left) lifts it outwards; internal rotation about
    # +z (right) / -z (left); pronation likewise about the forearm's long axis; wrist
    # flexion towards the palm (palm faces the body midline) about +y (right) / -y (left);
    # radial deviation (towards the thumb, forward) about +x.
    sd = shaft_direction()
    grip_pt = np.array([0.0, 0.0, -A.GRIP_POINT * lh])
    butt = -C.MALLET_GRIP_FROM_BUTT_M * sd
    head = (C.MALLET_SHAFT_LENGTH_M - C.MALLET_GRIP_FROM_BUTT_M) * sd
    # Fulcrum axis: the mallet rocks between thumb and index in the plane that is vertical
    # in the grip's playing posture — about the palm normal (x) for French (palm
    # vertical), about the axis normal to shaft and palm normal for German (palm down).
    fax = np.array([1.0, 0.0, 0.0]) if grip == "french" else np.cross([1.0, 0.0, 0.0], sd)
    fax = fax / np.linalg.norm(fax)
    # Mallet inertia about the fulcrum sets the pivot spring for FULCRUM_FREQ_HZ.
    lh_ = C.MALLET_SHAFT_LENGTH_M - C.MALLET_GRIP_FROM_BUTT_M
    i_f = (C.MALLET_HEAD_MASS_KG * lh_ ** 2
           + C.MALLET_SHAFT_MASS_KG * (C.MALLET_SHAFT_LENGTH_M ** 2 / 12 + (C.MALLET_SHAFT_LENGTH_M / 2 - C.MALLET_GRIP_FROM_BUTT_M) ** 2))
    w = 2 * math.pi * C.FULCRUM_FREQ_HZ
    k_f, c_f = i_f * w * w, 2 * C.FULCRUM_DAMPING_RATIO * i_f * w
    fl = math.radians(C.FULCRUM_LIMIT_DEG)

    upper = thorax.add_body(name=f"{hand}_upper", pos=_d([s * A.SHOULDER_WIDTH * H / 2, 0.0, (A.SHOULDER_HEIGHT - A.HIP_HEIGHT) * H]),
                            gravcomp=1.0)
    _joint(upper, f"{hand}_sh_flex", (1, 0, 0), lim["sh_flex"])
    _joint(upper, f"{hand}_sh_abd", (0, -s, 0), lim["sh_abd"])
    _joint(upper, f"{hand}_sh_rot", (0, 0, s), lim["sh_rot"])
    _segment_inertial(upper, A.UPPER_ARM_MASS * M, lua, A.UPPER_ARM_COM, A.UPPER_ARM_GYRATION)
    _capsule(upper, f"{hand}_upper_g", (0, 0, 0), (0, 0, -lua), _d(A.UPPER_ARM_RADIUS * H, 5), CLOTH)

    fore = upper.add_body(name=f"{hand}_fore", pos=_d([0.0, 0.0, -lua]), gravcomp=1.0)
    _joint(fore, f"{hand}_elbow", (1, 0, 0), lim["elbow"])
    _joint(fore, f"{hand}_pro_sup", (0, 0, s), lim["pro_sup"])
    _segment_inertial(fore, A.FOREARM_MASS * M, lfa, A.FOREARM_COM, A.FOREARM_GYRATION)
    _capsule(fore, f"{hand}_fore_g", (0, 0, 0), (0, 0, -lfa), _d(A.FOREARM_RADIUS * H, 5), SKIN)

    hnd = fore.add_body(name=f"{hand}_hand", pos=_d([0.0, 0.0, -lfa]), gravcomp=1.0)
    _joint(hnd, f"{hand}_wr_flex", (0, s, 0), lim["wr_flex"])
    _joint(hnd, f"{hand}_wr_dev", (1, 0, 0), lim["wr_dev"])
    _segment_inertial(hnd, A.HAND_MASS * M, lh, A.HAND_COM, A.HAND_GYRATION)
    _capsule(hnd, f"{hand}_hand_g", (0, 0, 0), (0, 0, -lh * 0.8), _d(A.HAND_RADIUS * H * 1.6, 5), SKIN)

    # The mallet's mass and inertia come from its two geoms (given masses, MuJoCo's
    # inertia of a capsule and of a sphere).
    mallet = hnd.add_body(name=f"{hand}_mallet", pos=_d(grip_pt), gravcomp=1.0)
    fj = mallet.add_joint(name=f"{hand}_fulcrum", type=_HINGE, axis=_d(fax), limited=_LIMITED, range=_d([-fl, fl]))
    fj.stiffness[0] = _d(k_f)
    fj.damping[0] = _d(c_f)
    felt = dict(contype=2, conaffinity=1, margin=0.0, gap=C.NEAR_MARGIN_M, friction=[C.FELT_FRICTION, 0.005, 0.0001])
    g = _capsule(mallet, f"{hand}_shaft", butt, head, C.MALLET_SHAFT_RADIUS_M, "0.55 0.38 0.20 1")
    g.mass = C.MALLET_SHAFT_MASS_KG
    for k, v in felt.items():
        setattr(g, k, v)
    mallet.add_geom(name=f"{hand}_head", type=_SPHERE, pos=_d(head), size=[C.MALLET_HEAD_RADIUS_M, 0.0, 0.0],
                    mass=C.MALLET_HEAD_MASS_KG, rgba=_rgba("0.93 0.91 0.85 1"), **felt)


def _add_drum(world: mujoco.MjsBody, p: instrument.DrumPlacement) -> None:
    cx, cy, cz = p.center
    R = p.radius_m
    did = p.drum.id
    hoop_r = instrument.HOOP_WIDTH_M / 2
    hoop_ring = R + hoop_r
    hoop_z = cz + instrument.HOOP_HEIGHT_ABOVE_HEAD_M - hoop_r
    n = C.HOOP_SEGMENTS
    half = math.pi * hoop_ring / n   # half chord length, so neighbours just touch
    # gap: contacts closer than NEAR_MARGIN_M are reported (to switch to the fine step) but
    # not enforced (MuJoCo >= 3.3: margin inflates the geom, gap only widens detection).
    common = dict(contype=1, conaffinity=2, priority=1, condim=3, margin=0.0, gap=C.NEAR_MARGIN_M)
    metal = [0.2, 0.005, 0.0001]
    world.add_geom(name=f"drum_{did}_membrane", type=_CYLINDER, pos=_d([cx, cy, cz - C.MEMBRANE_THICKNESS_M / 2]),
                   size=_d([R, C.MEMBRANE_THICKNESS_M / 2, 0.0]), rgba=_rgba("0.95 0.93 0.86 1"),
                   solref=_d(C.MEMBRANE_SOLREF), solimp=_solimp(C.MEMBRANE_SOLIMP),
                   friction=[C.FELT_FRICTION, 0.005, 0.0001], **common)
    for k in range(n):
        a = 2 * math.pi * (k + 0.5) / n
        px, py = cx + hoop_ring * math.cos(a), cy + hoop_ring * math.sin(a)
        tx, ty = -math.sin(a), math.cos(a)
        g = _capsule(world, f"drum_{did}_hoop{k:02d}", (px - tx * half, py - ty * half, hoop_z),
                     (px + tx * half, py + ty * half, hoop_z), _d(hoop_r, 5), "0.78 0.78 0.80 1")
        for key, v in dict(solref=_d(C.HOOP_SOLREF), solimp=_solimp(C.HOOP_SOLIMP), friction=metal, **common).items():
            setattr(g, key, v)
    depth = C.BOWL_DEPTH_FRACTION * R
    top = cz - C.BOWL_RIM_DROP_M
    wall_h = 0.55 * depth   # the ellipsoid below (semi-axis 0.45 depth) stays under the lip
    bowl = dict(rgba=_rgba("0.72 0.45 0.22 1"), solref=_d(C.BOWL_SOLREF), solimp=_solimp(C.HOOP_SOLIMP),
                friction=metal, **common)
    world.add_geom(name=f"drum_{did}_bowlwall", type=_CYLINDER, pos=_d([cx, cy, top - wall_h / 2]),
                   size=_d([R * 0.99, wall_h / 2, 0.0]), **bowl)
    world.add_geom(name=f"drum_{did}_bowlbottom", type=_ELLIPSOID, pos=_d([cx, cy, top - wall_h]),
                   size=_d([R * 0.99, R * 0.99, depth - wall_h]), **bowl)


def pelvis_height(timeline: Timeline) -> float:
    """Height (m) of the fixed pelvis (the hip joints): a standing player's hip height, or
    for a seated one (``performer seat``) the stool's height plus the hip's height above it."""
    H = float(timeline.performer_height_m)
    if timeline.performer_seat_m is None:
        return A.HIP_HEIGHT * H
    return float(timeline.performer_seat_m) + A.SEATED_HIP_ABOVE_SEAT * H


def build_spec(timeline: Timeline, placements: tuple[instrument.DrumPlacement, ...]) -> mujoco.MjSpec:
    """The scene as a ``mujoco.MjSpec`` (uncompiled): the body, the mallets, the drums at
    ``placements``, the servos (unit gains: :func:`build_scene` sets them), the options."""
    H, M = float(timeline.performer_height_m), float(timeline.performer_mass_kg)
    spec = mujoco.MjSpec()
    spec.modelname = "percussionist"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = C.COARSE_TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_WARMSTART)
    # Nothing collides unless it says so: the mallets and the drums (and the floor) do.
    spec.default.geom.contype = 0
    spec.default.geom.conaffinity = 0
    spec.default.geom.condim = 3
    world = spec.worldbody
    world.add_geom(name="floor", type=_PLANE, size=[3.0, 3.0, 0.1], rgba=_rgba("0.35 0.33 0.31 1"),
                   contype=1, conaffinity=2)

    trunk_len = (A.SHOULDER_HEIGHT - A.HIP_HEIGHT) * H
    head_z = (A.CHIN_HEIGHT - A.HIP_HEIGHT) * H + A.HEAD_RADIUS * H
    m_trunk, m_head = A.TRUNK_MASS * M, A.HEAD_NECK_MASS * M
    com_z = (m_trunk * A.TRUNK_COM * trunk_len + m_head * head_z) / (m_trunk + m_head)
    gyr = A.TRUNK_GYRATION * trunk_len
    it = (m_trunk + m_head) * gyr ** 2
    k = H / 1.75   # the pelvis and trunk drawing's sizes below are for a 1.75 m player
    pelvis = world.add_body(name="pelvis", pos=_d([0.0, 0.0, pelvis_height(timeline)]))
    _capsule(pelvis, "pelvis_g", (-0.09 * k, 0, 0), (0.09 * k, 0, 0), _d(0.07 * k, 4), CLOTH)
    thorax = pelvis.add_body(name="thorax", gravcomp=1.0)
    tl = C.TRUNK_LIMITS_DEG
    for n, ax in zip(C.TRUNK_JOINTS, ((-1, 0, 0), (0, 1, 0), (0, 0, 1))):
        _joint(thorax, n, ax, tl[n], armature=0.05, damping=C.TRUNK_DAMPING_NMS_PER_RAD)
    thorax.explicitinertial = True
    thorax.ipos = _d([0.0, 0.0, com_z])
    thorax.mass = _d(m_trunk + m_head)
    thorax.inertia = _d([it, it, it * 0.4])
    _capsule(thorax, "trunk_g", (0, 0, 0.06 * k), (0, 0, trunk_len - 0.09 * k), _d(0.12 * k, 4), CLOTH)
    _capsule(thorax, "shoulders_g", (-A.SHOULDER_WIDTH * H / 2, 0, trunk_len), (A.SHOULDER_WIDTH * H / 2, 0, trunk_len),
             _d(0.045 * k, 4), CLOTH)
    thorax.add_geom(name="head_g", type=_SPHERE, pos=_d([0.0, 0.0, head_z]), size=[_d(A.HEAD_RADIUS * H, 4), 0.0, 0.0],
                    rgba=_rgba(SKIN))
    for h in ("R", "L"):
        _add_arm(thorax, h, H, M, timeline.grip)
    for p in placements:
        _add_drum(world, p)
    _add_actuators(spec)
    return spec


def build_xml(timeline: Timeline, placements: tuple[instrument.DrumPlacement, ...]) -> str:
    """The scene's MJCF text (MuJoCo's own writer, from :func:`build_spec`)."""
    return build_spec(timeline, placements).to_xml()


def _add_actuators(spec: mujoco.MjSpec) -> None:
    # One position servo per joint, ctrl the target angle: force = k_s (ctrl - q) - k_d q̇,
    # clipped to the human torque limit.  Placeholder unit gains; build_scene sets k_s, k_d
    # from the joint inertia.
    joints = [(j, C.TORQUE_LIMIT_NM["trunk"]) for j in C.TRUNK_JOINTS]
    joints += [(f"{h}_{j}", C.TORQUE_LIMIT_NM[_joint_group(j)]) for h in ("R", "L") for j in C.ARM_JOINTS]
    for name, lim in joints:
        spec.add_actuator(name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gainprm=[1.0] + [0.0] * 9, biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                          biasprm=[0.0, -1.0, -0.1] + [0.0] * 7, forcelimited=_LIMITED, forcerange=_d([-lim, lim]))


def _joint_group(j: str) -> str:
    if j.startswith("sh_"):
        return "shoulder"
    if j == "elbow":
        return "elbow"
    if j == "pro_sup":
        return "forearm"
    return "wrist"


def _group_of(name: str) -> str:
    if name == "floor":
        return "floor"
    if name.startswith("drum_"):
        return "hoop" if "_hoop" in name else ("bowl" if "_bowl" in name else "drum")
    if name.endswith(("_shaft", "_head")):
        return "mallet"
    return "body"


def build_scene(timeline: Timeline) -> Scene:
    """Compile the scene for a timeline (drums, grip, performer size)."""
    placements = instrument.place_drums(timeline.drums, timeline.setup)
    spec = build_spec(timeline, placements)
    m = spec.compile()
    xml = spec.to_xml()

    def jid(name: str) -> int:
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

    def bid(name: str) -> int:
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)

    def gid(name: str) -> int:
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)

    hands = {}
    for h in ("R", "L"):
        j = [jid(f"{h}_{n}") for n in C.ARM_JOINTS]
        fj = jid(f"{h}_fulcrum")
        hands[h] = HandIndex(
            hand=h,
            qpos=np.array([m.jnt_qposadr[i] for i in j]), dof=np.array([m.jnt_dofadr[i] for i in j]),
            act=np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{h}_{n}_servo") for n in C.ARM_JOINTS]),
            fulcrum_qpos=int(m.jnt_qposadr[fj]), fulcrum_dof=int(m.jnt_dofadr[fj]),
            head_geom=gid(f"{h}_head"), mallet_geoms=(gid(f"{h}_shaft"), gid(f"{h}_head")),
            shoulder_body=bid(f"{h}_upper"), elbow_body=bid(f"{h}_fore"), wrist_body=bid(f"{h}_hand"),
            mallet_body=bid(f"{h}_mallet"),
            lower=np.array([m.jnt_range[i][0] for i in j]), upper=np.array([m.jnt_range[i][1] for i in j]),
        )
    tj = [jid(n) for n in C.TRUNK_JOINTS]
    trunk_qpos = np.array([m.jnt_qposadr[i] for i in tj])
    trunk_dof = np.array([m.jnt_dofadr[i] for i in tj])
    trunk_act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{n}_servo") for n in C.TRUNK_JOINTS])

    geoms, geom_drum = [], {}
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        group = _group_of(name)
        geoms.append(GeomInfo(name=name, kind=_KINDS[int(m.geom_type[g])],
                              size=tuple(float(x) for x in m.geom_size[g]),
                              rgba=tuple(float(x) for x in m.geom_rgba[g]), group=group))
        if name.startswith("drum_"):
            drum_id, rest = name[5:].rsplit("_", 1)
            surface = "membrane" if rest == "membrane" else ("hoop" if rest.startswith("hoop") else "bowl")
            geom_drum[g] = (drum_id, surface)

    _set_servo_gains(m, hands, trunk_dof, trunk_act)
    return Scene(model=m, xml=xml, placements=placements, hands=hands, trunk_qpos=trunk_qpos,
                 trunk_dof=trunk_dof, trunk_act=trunk_act,
                 trunk_lower=np.array([m.jnt_range[i][0] for i in tj]),
                 trunk_upper=np.array([m.jnt_range[i][1] for i in tj]),
                 geoms=tuple(geoms), geom_drum=geom_drum, height_m=float(timeline.performer_height_m),
                 mass_kg=float(timeline.performer_mass_kg), grip=timeline.grip,
                 seat_m=None if timeline.performer_seat_m is None else float(timeline.performer_seat_m))


# A typical playing posture (arm forward, elbow bent) at which the servo inertias are read.
PLAY_POSTURE_DEG = {"sh_flex": 30.0, "sh_abd": 15.0, "sh_rot": 10.0, "elbow": 70.0, "pro_sup": 0.0,
                    "wr_flex": 0.0, "wr_dev": 0.0}


def _set_servo_gains(m: mujoco.MjModel, hands: dict[str, HandIndex], trunk_dof: np.ndarray,
                     trunk_act: np.ndarray) -> None:
    """k_s = I w^2, k_d = 2 zeta I w per joint, I = joint-space inertia diagonal at the
    playing posture (so the servos of light distal joints are not over-stiff)."""
    d = mujoco.MjData(m)
    for h in hands.values():
        d.qpos[h.qpos] = np.radians([PLAY_POSTURE_DEG[j] for j in C.ARM_JOINTS])
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    servos = [(dof, act, "trunk") for dof, act in zip(trunk_dof, trunk_act)]
    for h in hands.values():
        servos += [(h.dof[k], h.act[k], _joint_group(j)) for k, j in enumerate(C.ARM_JOINTS)]
    for dof, a, group in servos:
        inertia = M[dof, dof]
        w = 2 * math.pi * C.SERVO_FREQ_HZ[group]
        kp, kd = inertia * w * w, 2 * C.SERVO_DAMPING_RATIO * inertia * w
        m.actuator_gainprm[a, 0] = kp
        m.actuator_biasprm[a, :3] = (0.0, -kp, -kd)


# ===== mallet kinds and dead strokes: the felt's contact --------------------------------


def mallet_inertial(kind: str) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """The mallet body's (mass kg, ipos (3,), iquat (4,), inertia (3,)) with the head of
    mallet kind ``kind``, in the mallet body's frame (that of the built model).

    The head's mass follows the kind's effective felt mass (model_constants.MALLET_KIND_FELT)
    in proportion: head = MALLET_HEAD_MASS_KG x m_kind / m_general (the shaft is the same
    stick; the effective mass is about half the mallet's, so its ratio is the head's).
    Compiled by MuJoCo from the same two geoms as the built mallet (a one-body spec)."""
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="mallet")
    sd = shaft_direction()
    butt = -C.MALLET_GRIP_FROM_BUTT_M * sd
    head = (C.MALLET_SHAFT_LENGTH_M - C.MALLET_GRIP_FROM_BUTT_M) * sd
    g = _capsule(body, "shaft", butt, head, C.MALLET_SHAFT_RADIUS_M, "1 1 1 1")
    g.mass = C.MALLET_SHAFT_MASS_KG
    m_head = C.MALLET_HEAD_MASS_KG
    if kind != "general":
        m_head = _d(C.MALLET_HEAD_MASS_KG * C.MALLET_KIND_FELT[kind][1] / C.MALLET_KIND_FELT["general"][1])
    body.add_geom(name="head", type=_SPHERE, pos=_d(head), size=[C.MALLET_HEAD_RADIUS_M, 0.0, 0.0], mass=m_head)
    m = spec.compile()
    return float(m.body_mass[1]), m.body_ipos[1].copy(), m.body_iquat[1].copy(), m.body_inertia[1].copy()


def membrane_solref(kind: str, dead: bool = False) -> tuple[float, float]:
    """MuJoCo solref (timeconst s, dampratio) of the felt's contact with a membrane for
    mallet kind ``kind`` (a dead stroke's hold: ``dead``).

    MuJoCo's contact spring is k = 1 / (d^2 tc^2 zeta^2) and its damper b = 2 / (d tc)
    (per unit effective mass): the contact's half period is pi d tc zeta and zeta its
    damping ratio.  So zeta scales with the felt's loss (zeta = MEMBRANE_SOLREF's 0.15 x
    alpha_kind / alpha_general) and tc so that the contact time scales as the kind's felt
    contact time (tc zeta = that of general x t_kind / t_general).  A dead stroke keeps the
    kind's spring (tc zeta) with DEAD_DAMPRATIO."""
    tc0, z0 = C.MEMBRANE_SOLREF
    t0, _, a0 = C.MALLET_KIND_FELT["general"]
    tk, _, ak = C.MALLET_KIND_FELT[kind]
    z = z0 * ak / a0
    spring = tc0 * z0 * tk / t0   # tc zeta of this kind
    if dead:
        z = C.DEAD_DAMPRATIO
    return (_d(spring / z), _d(z)) if (kind != "general" or dead) else (tc0, z0)
