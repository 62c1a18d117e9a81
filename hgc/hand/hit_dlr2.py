"""Geometry of the HIT-DLR-II-like five-finger hand (numbers from ../shared/REFERENCE.md).

Palm frame (docs/frames.md): fingers point along +y, the palm faces +z (fingers curl
toward +z), +x points from the little finger toward the forefinger / thumb side; the
origin sits inside the palm near the wrist.

Each finger is the same module: a 2-DoF base (ABD then IN, both at the base pivot), a
middle joint OUT 54 mm further, a distal joint TIP 25 mm after that, and a 27 mm distal
link. TIP follows OUT 1:1. Links are capsules; the palm and wrist flange are boxes.
"""

from __future__ import annotations

import numpy as np

from hgc.geometry import matrix_to_quat
from hgc.hand.description import Coupling, Geom, HandDescription, Link

FINGERS = ("thumb", "fore", "middle", "ring", "little")
JOINTS_PER_FINGER = ("abd", "in", "out", "tip")

# Link lengths along the finger (m).
PROXIMAL_LENGTH = 0.054  # base pivot -> middle joint
MIDDLE_LENGTH = 0.025  # middle joint -> distal joint
DISTAL_LENGTH = 0.027  # distal joint -> fingertip
# Capsule radii (m): a DLR-II finger is about 2 cm wide, tapering toward the tip.
PROXIMAL_RADIUS = 0.0095
MIDDLE_RADIUS = 0.0090
DISTAL_RADIUS = 0.0085
# Masses (kg) from the public model: ABD base, proximal, middle, distal; palm.
LINK_MASSES = (0.0176, 0.0232, 0.0158, 0.0137)
PALM_MASS = 0.8

# Finger base pivots in the palm frame (m).
PIVOTS = {
    "thumb": (0.0368, 0.0567, 0.0447),
    "fore": (0.0294, 0.0858, -0.0200),
    "middle": (0.0026, 0.0958, -0.0212),
    "ring": (-0.0242, 0.0906, -0.0200),
    "little": (-0.0508, 0.0716, -0.0165),
}
# Flexion-axis tilt (deg) about the finger's own long axis: the outer fingers curl
# slightly toward the middle finger, as on the real hand.
FLEX_TILT_DEG = {"fore": -5.0, "middle": 0.0, "ring": 4.4, "little": 9.6}
THUMB_ABD_AXIS = (0.550, -0.456, 0.700)
THUMB_FLEX_AXIS = (-0.814, -0.105, 0.571)

# Joint limits (rad).
FINGER_ABD_LIMIT = 0.2618
IN_LIMITS = (0.0873, 1.0471)
OUT_LIMITS = (0.0873, 1.2217)
THUMB_ABD_LIMITS = (-1.0, 1.0)
THUMB_IN_LIMITS = (-0.1, 0.8)

# Actuation: position servos, stiff enough to reach a preset in ~0.2 s, force-limited so
# that a fingertip pushes with ~10 N at most (1 N*m over ~0.1 m).
KP_FLEX = 8.0  # N*m/rad, IN and OUT
KP_ABD = 4.0  # N*m/rad
FORCE_FLEX = 1.0  # N*m
FORCE_ABD = 0.5  # N*m

PALM_HALF = (0.052, 0.050, 0.0165)  # box half extents (m)
PALM_CENTER = (-0.0107, 0.040, -0.0285)  # box centre (m); inner face at z = -0.012
FLANGE_HALF = (0.035, 0.015, 0.0165)  # wrist flange box below the palm (m)
FLANGE_CENTER = (-0.0107, -0.025, -0.0285)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _finger_frame(name: str) -> np.ndarray:
    """(3, 3) rotation whose columns are the finger's flex axis, long axis and curl direction."""
    if name == "thumb":
        flex = _unit(THUMB_FLEX_AXIS)
        abd = _unit(THUMB_ABD_AXIS)
        along = _unit(-np.cross(abd, flex))  # points away from the wrist, like the fingers
    else:
        t = np.deg2rad(FLEX_TILT_DEG[name])
        flex = np.array([np.cos(t), 0.0, -np.sin(t)])  # +x tilted about +y
        along = np.array([0.0, 1.0, 0.0])
    curl = np.cross(flex, along)
    return np.stack([flex, along, curl], axis=1)


def _capsule_along_y(length: float, radius: float, name: str) -> Geom:
    """A capsule from the link origin to ``length`` along +y (its end cap included)."""
    half = max(length - radius, 1e-4) / 2.0  # keep the rounded tip inside ``length``
    # Capsule axis is local z; rotate z onto y: -90 deg about x.
    s = np.sqrt(0.5)
    return Geom("capsule", (radius, half), (0.0, half, 0.0), (s, -s, 0.0, 0.0), name)


def _finger_links(name: str) -> list[Link]:
    R = _finger_frame(name)
    quat = tuple(float(x) for x in matrix_to_quat(R))
    base_idx_offset = 1 + 4 * FINGERS.index(name)  # link index of this finger's base
    m_base, m_prox, m_mid, m_dist = LINK_MASSES
    abd_axis = (0.0, 0.0, -1.0)  # positive ABD spreads the forefinger toward +x
    flex_axis = (1.0, 0.0, 0.0)
    return [
        # The base carries no geom: the proximal capsule's rounded end covers the knuckle.
        Link(f"{name}_base", 0, PIVOTS[name], quat, f"{name}_abd", abd_axis, m_base, ()),
        Link(f"{name}_proximal", base_idx_offset, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0),
             f"{name}_in", flex_axis, m_prox, (_capsule_along_y(PROXIMAL_LENGTH, PROXIMAL_RADIUS,
                                                                f"{name}_proximal"),)),
        Link(f"{name}_middle", base_idx_offset + 1, (0.0, PROXIMAL_LENGTH, 0.0), (1.0, 0.0, 0.0, 0.0),
             f"{name}_out", flex_axis, m_mid, (_capsule_along_y(MIDDLE_LENGTH, MIDDLE_RADIUS,
                                                              f"{name}_middle"),)),
        Link(f"{name}_distal", base_idx_offset + 2, (0.0, MIDDLE_LENGTH, 0.0), (1.0, 0.0, 0.0, 0.0),
             f"{name}_tip", flex_axis, m_dist, (_capsule_along_y(DISTAL_LENGTH, DISTAL_RADIUS,
                                                               f"{name}_distal"),)),
    ]


def _thumb_mount() -> Geom:
    """A box from the palm's inner face up to the thumb pivot (the thumb module's housing)."""
    top = np.array(PIVOTS["thumb"])
    bottom = np.array([top[0] - 0.004, top[1] - 0.012, PALM_CENTER[2] + PALM_HALF[2] - 0.004])
    axis = _unit(top - bottom)
    # Box local z along the mount axis; local x in the palm's x-z plane.
    x = _unit(np.cross([0.0, 1.0, 0.0], axis))
    y = np.cross(axis, x)
    quat = tuple(float(v) for v in matrix_to_quat(np.stack([x, y, axis], axis=1)))
    half_len = float(np.linalg.norm(top - bottom)) / 2.0
    center = tuple(float(v) for v in (top + bottom) / 2.0)
    return Geom("box", (0.013, 0.013, half_len), center, quat, "thumb_mount")


def build_hit_dlr2() -> HandDescription:
    palm = Link("palm", -1, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), None, (0.0, 0.0, 1.0), PALM_MASS, (
        Geom("box", PALM_HALF, PALM_CENTER, name="palm"),
        Geom("box", FLANGE_HALF, FLANGE_CENTER, name="wrist_flange"),
        _thumb_mount(),
    ))
    links = [palm]
    for f in FINGERS:
        links += _finger_links(f)
    joint_names = tuple(f"{f}_{j}" for f in FINGERS for j in JOINTS_PER_FINGER)
    limits = []
    for f in FINGERS:
        abd = THUMB_ABD_LIMITS if f == "thumb" else (-FINGER_ABD_LIMIT, FINGER_ABD_LIMIT)
        inn = THUMB_IN_LIMITS if f == "thumb" else IN_LIMITS
        limits += [abd, inn, OUT_LIMITS, OUT_LIMITS]
    actuated = tuple(f"{f}_{j}" for f in FINGERS for j in ("abd", "in", "out"))
    kp = {a: (KP_ABD if a.endswith("_abd") else KP_FLEX) for a in actuated}
    force = {a: (FORCE_ABD if a.endswith("_abd") else FORCE_FLEX) for a in actuated}
    inner_face_z = PALM_CENTER[2] + PALM_HALF[2]
    return HandDescription(
        name="hit_dlr2",
        links=tuple(links),
        joint_names=joint_names,
        joint_limits=np.array(limits, dtype=float),
        actuated=actuated,
        couplings=tuple(Coupling(f"{f}_tip", f"{f}_out", 1.0) for f in FINGERS),
        actuator_kp=kp,
        actuator_force=force,
        fingertips=tuple((f"{f}_distal", DISTAL_LENGTH) for f in FINGERS),
        palm_center=np.array([PALM_CENTER[0], 0.05, inner_face_z]),
        approach_axis=np.array([0.0, 0.0, 1.0]),
    )
