"""Pose non-maximum suppression (paper: local maxima within 0.03 m and 30 degrees).

Grasps are visited best score first; a grasp is kept unless an already kept grasp of the
same type has its palm origin within ``distance`` and its orientation within ``angle``.
"""

from __future__ import annotations

import numpy as np

NMS_DISTANCE = 0.03  # m, palm origins closer than this are the same grasp (paper)
NMS_ANGLE = np.deg2rad(30.0)  # rad, orientations closer than this are the same grasp (paper)


def rotation_angle_between(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Geodesic angle (rad, [0, pi]) between unit quaternions; (..., 4) each, broadcast."""
    dot = np.abs(np.sum(qa * qb, axis=-1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def pose_nms(positions: np.ndarray, quaternions: np.ndarray, scores: np.ndarray, types: np.ndarray,
             distance: float = NMS_DISTANCE, angle: float = NMS_ANGLE) -> np.ndarray:
    """Indices of the kept grasps, best score first.

    Args:
        positions: (K, 3) float m. quaternions: (K, 4) float unit [w, x, y, z].
        scores: (K,) float. types: (K,) int.
    Returns: (M,) int64 indices into the inputs.

    Near pairs come from a KD-tree over the positions, then are filtered by type and angle;
    the greedy pass visits each grasp once.
    """
    from scipy.spatial import cKDTree

    order = np.argsort(-np.asarray(scores), kind="stable")
    p, q, t = np.asarray(positions, float)[order], np.asarray(quaternions, float)[order], np.asarray(types)[order]
    if len(order) == 0:
        return order.astype(np.int64)
    pairs = cKDTree(p).query_pairs(distance * (1 - 1e-12), output_type="ndarray")  # i < j, |p_i - p_j| < distance
    i, j = pairs[:, 0], pairs[:, 1]
    same = (t[i] == t[j]) & (np.abs(np.sum(q[i] * q[j], axis=1)) > np.cos(angle / 2.0))  # angle < ``angle``
    i, j = i[same], j[same]
    by_first = np.argsort(i, kind="stable")
    i, j = i[by_first], j[by_first]
    starts = np.searchsorted(i, np.arange(len(order) + 1))
    suppressed = np.zeros(len(order), dtype=bool)
    keep = []
    for k in range(len(order)):
        if suppressed[k]:
            continue
        keep.append(k)
        suppressed[j[starts[k]:starts[k + 1]]] = True  # j > k: only later (worse) grasps
    return order[np.asarray(keep, dtype=np.int64)]


def pose_nms_reference(positions, quaternions, scores, types, distance=NMS_DISTANCE, angle=NMS_ANGLE) -> np.ndarray:
    """Slow, obvious :func:`pose_nms`: one pair at a time."""
    order = sorted(range(len(scores)), key=lambda i: (-scores[i], i))
    kept: list[int] = []
    for i in order:
        same = False
        for j in kept:
            if (types[i] == types[j] and np.linalg.norm(positions[i] - positions[j]) < distance
                    and rotation_angle_between(quaternions[i], quaternions[j]) < angle):
                same = True
                break
        if not same:
            kept.append(i)
    return np.asarray(kept, dtype=np.int64)
