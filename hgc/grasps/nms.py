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

    All pairs are compared at once (K x K booleans): call it on the top few thousand grasps.
    """
    order = np.argsort(-np.asarray(scores), kind="stable")
    p, q, t = positions[order], quaternions[order], np.asarray(types)[order]
    near = np.linalg.norm(p[:, None] - p[None], axis=-1) < distance
    near &= t[:, None] == t[None]
    near &= np.abs(q @ q.T) > np.cos(angle / 2.0)  # same test as rotation_angle_between < angle
    suppressed = np.zeros(len(order), dtype=bool)
    keep = []
    for i in range(len(order)):
        if suppressed[i]:
            continue
        keep.append(i)
        suppressed |= near[i]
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
