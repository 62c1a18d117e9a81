"""FCL collision model of a hand at any configuration.

Every link is a union of convex primitives (capsules, boxes), so FCL's primitive tests
(GJK/EPA) report overlap also when a link lies entirely inside a convex object part —
the case a surface-only mesh-vs-mesh test misses.
"""

from __future__ import annotations

import fcl
import numpy as np

from hgc.hand.description import HandDescription
from hgc.hand.kinematics import geom_poses


def _shape(kind: str, size) -> fcl.CollisionGeometry:
    if kind == "capsule":
        radius, half = size
        return fcl.Capsule(float(radius), float(2 * half))  # FCL takes the full length
    if kind == "box":
        return fcl.Box(*(2.0 * float(s) for s in size))  # FCL takes full side lengths
    raise ValueError(f"unsupported hand geom kind {kind!r}")


class HandCollider:
    """Reusable FCL objects for one hand; move them with :meth:`set_configuration`."""

    def __init__(self, desc: HandDescription) -> None:
        self.desc = desc
        self.geoms = [g for lk in desc.links for g in lk.geoms]
        self.objects = [fcl.CollisionObject(_shape(g.kind, g.size), fcl.Transform()) for g in self.geoms]
        self.names = [g.name for g in self.geoms]

    def place(self, geom_poses: np.ndarray) -> list[fcl.CollisionObject]:
        """Move every geom. geom_poses: (G, 4, 4) float geom -> world (``Hand.geom_poses``)."""
        for obj, T in zip(self.objects, geom_poses, strict=True):
            obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        return self.objects

    def set_configuration(self, palm_pose: np.ndarray, joints: np.ndarray) -> list[fcl.CollisionObject]:
        """Place every geom for one hand configuration.

        Args:
            palm_pose: (4, 4) float, palm -> world (m). joints: (J,) float radians.
        Returns:
            the hand's collision objects, in geom order (the same objects, moved).
        """
        return self.place(geom_poses(self.desc, palm_pose[None], np.asarray(joints)[None])[0])

    def hits(self, others: fcl.DynamicAABBTreeCollisionManager) -> bool:
        """True if any placed hand geom overlaps (or is contained in) anything in ``others``."""
        for obj in self.objects:
            data = fcl.CollisionData(request=fcl.CollisionRequest())
            others.collide(obj, data, fcl.defaultCollisionCallback)
            if data.result.is_collision:
                return True
        return False

    def collides(self, palm_pose: np.ndarray, joints: np.ndarray, others: list[fcl.CollisionObject]) -> bool:
        """True if the hand at this configuration overlaps any of ``others``."""
        self.set_configuration(palm_pose, joints)
        return self.hits(make_manager(others))

    def colliding_geoms(self, palm_pose: np.ndarray, joints: np.ndarray,
                        others: list[fcl.CollisionObject]) -> list[str]:
        """Names of the hand geoms that overlap any of ``others`` (slower; for diagnostics)."""
        hand = self.set_configuration(palm_pose, joints)
        hits = []
        for name, obj in zip(self.names, hand, strict=True):
            for other in others:
                if fcl.collide(obj, other, fcl.CollisionRequest(), fcl.CollisionResult()):
                    hits.append(name)
                    break
        return hits


def make_manager(objects: list[fcl.CollisionObject]) -> fcl.DynamicAABBTreeCollisionManager:
    """A broad-phase manager over fixed collision objects (build once, query many times)."""
    manager = fcl.DynamicAABBTreeCollisionManager()
    manager.registerObjects(list(objects))
    manager.setup()
    return manager
