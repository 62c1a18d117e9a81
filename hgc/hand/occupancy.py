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


def _inside(local: np.ndarray, capsule: np.ndarray, size: np.ndarray, inflate: float) -> np.ndarray:
    """Points in their geom's frame inside that geom (grown by ``inflate``).

    Args (broadcastable): local (..., 3) m. capsule (...) bool. size (..., 3) as ``_geom_arrays``.
    Returns: (...) bool.
    """
    z = np.clip(local[..., 2], -size[..., 1], size[..., 1])
    in_capsule = local[..., 0] ** 2 + local[..., 1] ** 2 + (local[..., 2] - z) ** 2 <= (size[..., 0] + inflate) ** 2
    in_box = np.all(np.abs(local) <= size + inflate, axis=-1)
    return np.where(capsule, in_capsule, in_box)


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
    if len(pts) == 0:
        return np.zeros(0, dtype=bool)
    R, t = geom_poses[:, :3, :3], geom_poses[:, :3, 3]
    local = (pts[None] - t[:, None]) @ R  # all geoms at once: world -> geom frame, (G, P, 3)
    return _inside(local, capsule[:, None], size[:, None], inflate).any(axis=0)


def points_in_hand_tree(desc: HandDescription, geom_poses: np.ndarray, points: np.ndarray, tree,
                        inflate: float = 0.0) -> np.ndarray:
    """:func:`points_in_hand` through a KD-tree of ``points``: only the points within each geom's
    bounding sphere are tested (a hand covers a few percent of a scene's cloud).

    Args: tree: ``scipy.spatial.cKDTree(points)``. Returns: (K,) int, indices of the points inside.
    """
    capsule, size = _geom_arrays(desc)
    reach = np.where(capsule, size[:, 0] + size[:, 1], np.linalg.norm(size, axis=1)) + inflate
    t = geom_poses[:, :3, 3]
    near = tree.query_ball_point(t, reach)
    counts = np.array([len(n) for n in near])
    if counts.sum() == 0:
        return np.zeros(0, dtype=int)
    g = np.repeat(np.arange(len(size)), counts)
    idx = np.concatenate([np.asarray(n, dtype=int) for n in near])
    local = np.einsum("nk,nkj->nj", np.asarray(points)[idx] - t[g], geom_poses[g, :3, :3])  # world -> geom frame
    return np.unique(idx[_inside(local, capsule[g], size[g], inflate)])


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
