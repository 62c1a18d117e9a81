"""Point-wise labels of an observed cloud from the scene objects' labelled surface points.

Rule (paper, section IV-B, with one documented change):
- an observed point on object i takes the labels of the nearest surface point of the same
  object if it lies within ``radius`` (KD-tree; paper: r = 5 mm) and that surface point
  is labelled (grasps were tried on it, ``ObjectLabels.labelled``);
- an object point with no labelled surface point within ``radius`` carries **no label**
  (``labelled`` False: the loss ignores it). The paper marks such points negative; with
  512 points per object the 5 mm balls cover only part of the surface, and not every
  point gets trials, so a negative there would often be wrong;
- table points: a seeded share ``table_rate`` (paper: gamma = 0.05) is labelled negative,
  the rest carry no label.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from hgc.hand.grasp_types import NUM_TYPES
from hgc.labels.scene_grasps import ObjectLabels


@dataclass(frozen=True)
class PointLabels:
    """Per observed point (N of them), world frame; NaN where not graspable.

    graspable: (N, 5) bool. positions: (N, 5, 3) float32 m. quaternions: (N, 5, 4) float32.
    joints: (N, 5, 20) float32 rad. scores: (N, 5) float32. labelled: (N,) bool.
    """

    graspable: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    joints: np.ndarray
    scores: np.ndarray
    labelled: np.ndarray


def _unlabelled(n: int) -> tuple[np.ndarray, ...]:
    """Label arrays for n points with nothing labelled (graspable False, NaN poses)."""
    return (np.zeros((n, NUM_TYPES), dtype=bool), np.full((n, NUM_TYPES, 3), np.nan, dtype=np.float32),
            np.full((n, NUM_TYPES, 4), np.nan, dtype=np.float32), np.full((n, NUM_TYPES, 20), np.nan, dtype=np.float32),
            np.full((n, NUM_TYPES), np.nan, dtype=np.float32), np.zeros(n, dtype=bool))


def unlabelled(n: int) -> PointLabels:
    """Labels of ``n`` points of which none is labelled (an evaluation scene's views)."""
    return PointLabels(*_unlabelled(n))


def broadcast_labels(points: np.ndarray, object_index: np.ndarray, objects: list[ObjectLabels], radius: float,
                     table_rate: float, rng: np.random.Generator) -> PointLabels:
    """Labels for observed points.

    Args:
        points: (N, 3) float, world frame, m.
        object_index: (N,) int, index into ``objects`` or -1 for the table.
        objects: labels of the scene objects, in scene order.
        radius: m, KD-tree query radius.
        table_rate: share of table points labelled negative.
    """
    g, pos, quat, joints, scores, labelled = _unlabelled(len(points))
    for i, ob in enumerate(objects):
        mine = np.flatnonzero(object_index == i)
        if len(mine) == 0 or len(ob.points) == 0:
            continue
        dist, nearest = cKDTree(ob.points).query(points[mine], k=1, distance_upper_bound=radius)
        hit = np.isfinite(dist)
        hit[hit] = ob.labelled[nearest[hit]]
        dst, src = mine[hit], nearest[hit]
        labelled[dst] = True
        g[dst] = ob.graspable[src]
        pos[dst] = ob.position[src]
        quat[dst] = ob.quaternion[src]
        joints[dst] = ob.joints[src]
        scores[dst] = ob.score[src]
    table = np.flatnonzero(object_index < 0)
    labelled[table[rng.random(len(table)) < table_rate]] = True
    return PointLabels(g, pos, quat, joints, scores, labelled)


def broadcast_labels_reference(points, object_index, objects, radius, table_rate, rng) -> PointLabels:
    """Slow, obvious version (brute-force nearest point) that the tests compare against."""
    g, pos, quat, joints, scores, labelled = _unlabelled(len(points))
    for n in range(len(points)):
        i = int(object_index[n])
        if i < 0 or len(objects[i].points) == 0:
            continue
        d = np.linalg.norm(objects[i].points - points[n], axis=1)
        j = int(np.argmin(d))
        if d[j] <= radius and objects[i].labelled[j]:
            labelled[n] = True
            ob = objects[i]
            g[n], pos[n], quat[n], joints[n], scores[n] = ob.graspable[j], ob.position[j], ob.quaternion[j], \
                ob.joints[j], ob.score[j]
    table = np.flatnonzero(object_index < 0)
    labelled[table[rng.random(len(table)) < table_rate]] = True
    return PointLabels(g, pos, quat, joints, scores, labelled)
