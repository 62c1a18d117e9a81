"""Grasps against the observed cloud: is the hand's starting pose free of observed points?

The execution starts each grasp from a pre-grasp: the open hand (the type's initial
preset) ``APPROACH_DISTANCE`` back along the approach axis (``hgc.sim.execution``). A hand
that starts inside something has collided before it moved. This check uses only what a
robot sees, the single-view cloud: a grasp passes if no cloud point lies within
``clearance`` of the open hand's geoms at the pre-grasp pose. Points hidden from the camera
are not seen, so the check can pass a grasp that collides; it never uses the scene model.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hgc.grasps.grasp_set import GraspSet
from hgc.hand import Hand
from hgc.hand.occupancy import points_in_hand_tree
from hgc.sim.execution import APPROACH_DISTANCE, pregrasp_pose


def pregrasp_free(hand: Hand, grasps: GraspSet, points: np.ndarray, clearance: float = 0.0,
                  distance: float = APPROACH_DISTANCE, tree: cKDTree | None = None) -> np.ndarray:
    """Which grasps' open hand at the pre-grasp pose holds no cloud point.

    Args:
        grasps: K grasps (world frame). points: (N, 3) float, the observed cloud (world).
        clearance: m added around every hand geom. distance: m, pre-grasp offset along -approach.
        tree: a KD-tree of ``points`` when the caller has one.
    Returns: (K,) bool.
    """
    k = len(grasps)
    free = np.ones(k, dtype=bool)
    if k == 0 or len(points) == 0:
        return free
    tree = tree if tree is not None else cKDTree(points)
    start = pregrasp_pose(grasps.palm_poses(), distance)
    geoms = hand.geom_poses(start, hand.init_joints(grasps.types))
    for i in range(k):
        free[i] = len(points_in_hand_tree(hand.description, geoms[i], points, tree, clearance)) == 0
    return free
