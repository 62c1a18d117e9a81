"""A kinematic tree of rigid links with hinge joints and convex collision geoms.

The description is the single source of truth for a hand: the MJCF writer
(:mod:`hgc.hand.mjcf`), the numpy forward kinematics (:mod:`hgc.hand.kinematics`) and the
FCL collision model (:mod:`hgc.hand.collision`) all read it, so they agree by construction.

Frames: every link frame is given relative to its parent link frame; the root link (index
0) is the palm, whose frame is the *palm frame* of docs/frames.md. A link's joint (if any)
sits at the link origin, its axis in the link frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Geom:
    """One convex collision primitive attached to a link.

    kind: "capsule" (size = (radius, half_length), axis = local z, like MuJoCo and FCL)
          or "box" (size = half extents (x, y, z)).
    pos: (3,) metres, in the link frame. quat: (4,) [w, x, y, z], in the link frame.
    """

    kind: str
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    name: str = ""


@dataclass(frozen=True)
class Link:
    """A rigid body of the hand.

    parent: index of the parent link (-1 for the root).
    pos, quat: the link frame in the parent link frame at zero joint angle (m, [w,x,y,z]).
    joint: name of the hinge joint at the link origin, or None for a rigid link.
    axis: (3,) unit hinge axis in the link frame.
    mass: kg; the inertia is computed by MuJoCo from the geoms' shapes.
    """

    name: str
    parent: int
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    joint: str | None
    axis: tuple[float, float, float]
    mass: float
    geoms: tuple[Geom, ...]


@dataclass(frozen=True)
class Coupling:
    """joint ``follower`` = ratio * joint ``leader`` (an equality constraint in MuJoCo)."""

    follower: str
    leader: str
    ratio: float = 1.0


@dataclass(frozen=True)
class HandDescription:
    """Links (topologically ordered: a parent precedes its children), joints and actuators."""

    name: str
    links: tuple[Link, ...]
    joint_names: tuple[str, ...]  # the public joint order (the order of ``joints`` vectors)
    joint_limits: np.ndarray  # (J, 2) float, radians, in joint_names order
    actuated: tuple[str, ...]  # names of the joints that carry a position actuator
    couplings: tuple[Coupling, ...]
    actuator_kp: dict[str, float]  # N*m/rad per actuated joint
    actuator_force: dict[str, float]  # N*m, symmetric force limit per actuated joint
    fingertips: tuple[tuple[str, float], ...]  # per finger, thumb first: (distal link, tip offset along its +y, m)
    palm_center: np.ndarray  # (3,) m, palm frame: centre of the palm's inner face
    approach_axis: np.ndarray  # (3,) unit, palm frame: direction the palm faces
    # Link-name pairs whose geoms never collide with each other: links that touch by
    # construction (see ``geom_adjacent_links``) and pairs that overlap at every
    # configuration. The one list that the MJCF writer (``<contact><exclude>``) and the FCL
    # self-collision test (``HandCollider.self_collision``) both read.
    collision_exclude: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        names = [lk.name for lk in self.links]
        if len(set(names)) != len(names):
            raise ValueError(f"hand {self.name}: duplicate link names")
        for i, lk in enumerate(self.links):
            if not (-1 <= lk.parent < i):
                raise ValueError(f"hand {self.name}: link {lk.name} must come after its parent")
        joints = [lk.joint for lk in self.links if lk.joint]
        if sorted(joints) != sorted(self.joint_names):
            raise ValueError(f"hand {self.name}: joint_names do not match the links' joints")
        if np.shape(self.joint_limits) != (len(self.joint_names), 2):
            raise ValueError(f"hand {self.name}: joint_limits must be ({len(self.joint_names)}, 2)")
        for a in self.actuated:
            if a not in self.joint_names:
                raise ValueError(f"hand {self.name}: actuated joint {a} is not a joint")
        for pair in self.collision_exclude:
            if len(pair) != 2 or pair[0] == pair[1] or not set(pair) <= set(names):
                raise ValueError(f"hand {self.name}: collision_exclude entry {pair} must name two different links")

    def excluded(self, link_a: str, link_b: str) -> bool:
        """True if contacts between the two links are never checked (same link or an excluded pair)."""
        return link_a == link_b or (link_a, link_b) in self._exclude_set

    @cached_property
    def _exclude_set(self) -> frozenset[tuple[str, str]]:
        return frozenset(self.collision_exclude) | frozenset((b, a) for a, b in self.collision_exclude)

    @property
    def joint_link_index(self) -> np.ndarray:
        """(J,) int: for each joint in ``joint_names`` order, the index of its link."""
        where = {lk.joint: i for i, lk in enumerate(self.links) if lk.joint}
        return np.array([where[j] for j in self.joint_names], dtype=int)


def geom_adjacent_links(links) -> tuple[tuple[str, str], ...]:
    """(ancestor, link) name pairs for every link with geoms and its nearest ancestor with geoms.

    Such links meet at a joint and their geoms overlap there by construction. MuJoCo skips
    parent-child contacts on its own, but not a grandparent whose child in between has no
    geom (the palm and a finger's proximal link, across the geometry-free ABD base link).

    Args: links: sequence of :class:`Link`, topologically ordered.
    """
    pairs = []
    for lk in links:
        if not lk.geoms:
            continue
        p = lk.parent
        while p >= 0 and not links[p].geoms:
            p = links[p].parent
        if p >= 0:
            pairs.append((links[p].name, lk.name))
    return tuple(pairs)
