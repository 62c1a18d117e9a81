"""FCL collision objects for library objects, built from their convex parts.

Convex parts are given to FCL as ``fcl.Convex`` (GJK/EPA on solids), so an object lying
completely inside another is reported as a collision, which mesh-vs-mesh BVH tests miss.
"""

from __future__ import annotations

import fcl
import numpy as np
import trimesh

from hgc.objects.record import ObjectRecord


def convex_geometry(part: trimesh.Trimesh) -> fcl.Convex:
    """An ``fcl.Convex`` of one convex mesh (its vertices in metres, its own frame)."""
    faces = np.column_stack([np.full(len(part.faces), 3), part.faces]).ravel().astype(np.int32)
    return fcl.Convex(np.asarray(part.vertices, dtype=np.float64), len(part.faces), faces)


def _transform(pose: np.ndarray) -> fcl.Transform:
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (4, 4):
        raise ValueError(f"pose must be a (4, 4) matrix, got shape {pose.shape}")
    return fcl.Transform(pose[:3, :3], pose[:3, 3])


def fcl_objects(record: ObjectRecord, pose: np.ndarray) -> list[fcl.CollisionObject]:
    """One collision object per convex part of ``record`` at a world pose.

    Args:
        record: a library object (parts in its object frame, metres).
        pose: (4, 4) float, object frame -> world frame, metres.
    Returns:
        ``len(record.convex_parts)`` collision objects.
    """
    tf = _transform(pose)
    return [fcl.CollisionObject(convex_geometry(p), tf) for p in record.convex_parts]


def collide(a: list[fcl.CollisionObject], b: list[fcl.CollisionObject]) -> bool:
    """Whether any object of ``a`` touches or overlaps any object of ``b``."""
    request = fcl.CollisionRequest()
    for oa in a:
        for ob in b:
            if fcl.collide(oa, ob, request, fcl.CollisionResult()) > 0:
                return True
    return False


def min_distance(a: list[fcl.CollisionObject], b: list[fcl.CollisionObject]) -> float:
    """Smallest distance (m) between the two groups; <= 0 when they collide."""
    request = fcl.DistanceRequest()
    return min(fcl.distance(oa, ob, request, fcl.DistanceResult()) for oa in a for ob in b)
