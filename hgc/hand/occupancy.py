"""Which points lie inside the hand: exact tests against the hand's convex primitives.

Every link of the hand is a union of capsules and boxes (``hgc.hand.description.Geom``),
so "inside the hand" is "inside one of its geoms", exact for points. Used to measure the
interpenetration of a grasp (object voxels inside the hand) and to test a grasp against
an observed point cloud.
"""

from __future__ import annotations

import numpy as np

from hgc.hand.description import HandDescription


def _geom_arrays(desc: HandDescription) -> tuple[np.ndarray, np.ndarray]:
    """(G,) bool is-capsule and (G, 3) sizes: capsules (radius, half length, 0), boxes half extents."""
    geoms = [g for lk in desc.links for g in lk.geoms]
    capsule = np.array([g.kind == "capsule" for g in geoms])
    size = np.zeros((len(geoms), 3))
    for i, g in enumerate(geoms):
        size[i, : len(g.size)] = g.size
    return capsule, size


def points_in_hand(desc: HandDescription, geom_poses: np.ndarray, points: np.ndarray,
                   inflate: float = 0.0) -> np.ndarray:
    """Which points lie inside (or within ``inflate`` of) any geom of one hand configuration.

    Args:
        desc: the hand. geom_poses: (G, 4, 4) float, geom -> world (``Hand.geom_poses`` of one
            configuration). points: (P, 3) float, world. inflate: m added to every geom.
    Returns:
        (P,) bool.
    """
    capsule, size = _geom_arrays(desc)
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    inside = np.zeros(len(pts), dtype=bool)
    if len(pts) == 0:
        return inside
    R, t = geom_poses[:, :3, :3], geom_poses[:, :3, 3]
    # Cull by each geom's bounding sphere first: a hand configuration spans ~20 cm, a cloud ~1 m.
    reach = np.where(capsule, size[:, 0] + size[:, 1], np.linalg.norm(size, axis=1)) + inflate
    for g in range(len(size)):
        near = np.flatnonzero(np.sum((pts - t[g]) ** 2, axis=1) <= reach[g] ** 2)
        if len(near) == 0:
            continue
        local = (pts[near] - t[g]) @ R[g]  # world -> geom frame
        if capsule[g]:
            r, half = size[g, 0], size[g, 1]
            z = np.clip(local[:, 2], -half, half)
            hit = local[:, 0] ** 2 + local[:, 1] ** 2 + (local[:, 2] - z) ** 2 <= (r + inflate) ** 2
        else:
            hit = np.all(np.abs(local) <= size[g] + inflate, axis=1)
        inside[near[hit]] = True
    return inside


def points_in_hand_reference(desc: HandDescription, geom_poses: np.ndarray, points: np.ndarray,
                             inflate: float = 0.0) -> np.ndarray:
    """Slow, obvious :func:`points_in_hand`: every point against every geom by its distance."""
    geoms = [g for lk in desc.links for g in lk.geoms]
    out = np.zeros(len(points), dtype=bool)
    for i, p in enumerate(np.asarray(points, dtype=float)):
        for g, T in zip(geoms, geom_poses, strict=True):
            q = np.linalg.inv(T) @ np.append(p, 1.0)
            if g.kind == "capsule":
                r, half = g.size
                closest = np.array([0.0, 0.0, min(max(q[2], -half), half)])
                d = np.linalg.norm(q[:3] - closest) - r
            else:
                excess = np.abs(q[:3]) - np.asarray(g.size)
                d = np.max(excess)  # <= 0 inside; > 0 outside (an upper bound of the distance is enough here)
                if d > 0:
                    d = np.linalg.norm(np.maximum(excess, 0.0))
            if d <= inflate:
                out[i] = True
                break
    return out
