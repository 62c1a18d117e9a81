"""The observed cloud around a grasp, in the hand's frame: what the grasp evaluator sees.

A grasp is judged by what its hand would sweep through and close on. PointNetGPD and GPD
crop the cloud to the gripper's closing region in the gripper frame; a five-finger hand
also meets the table and the neighbours on its way in, so the crop here is a box in the
palm frame around the whole hand *and* its approach path (the open hand
``APPROACH_DISTANCE`` back along palm -z, where the execution starts).

Palm frame (docs/frames.md): +y along the fingers, +z out of the palm's inner face (the
approach). The box bounds come from the hand's link extents (REFERENCE: palm x -70..51 mm,
y -34..110, z -56..21; fingertips to y 202; thumb to z 98) plus the 5 cm approach.

Each point carries its palm-frame coordinates (scaled by ``COORD_SCALE``) and two flags a
robot can compute from its own cloud: on the target object (the view's segmentation, or a
cluster), on the table (the table plane). Per grasp, ``num_points`` of the points in the box
are drawn (with replacement when the box holds fewer; max-pooling ignores repeats).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hgc.sim.execution import APPROACH_DISTANCE

# m, palm frame: the box that holds the hand at every pose from the pre-grasp to the grasp
BOX_LO = np.array([-0.09, -0.07, -0.06 - APPROACH_DISTANCE])
BOX_HI = np.array([0.09, 0.23, 0.13])
BOX_CENTRE = (BOX_LO + BOX_HI) / 2
BOX_RADIUS = float(np.linalg.norm(BOX_HI - BOX_LO) / 2)  # m, a ball around the box's centre holds it
COORD_SCALE = 0.1  # m per unit of the evaluator's coordinates
POINT_CHANNELS = 5  # x, y, z (palm frame / COORD_SCALE), on target, on table
TABLE = -1  # object_index of table points (hgc.io.SceneStore)
# The cloud is first cut to a random subset of at most this many points: a crop keeps a random
# num_points (128) of the thousands of points a 20k-point view has in a hand box, so a random subset of
# a random subset is the same draw while the box holds >= num_points x N / CROP_CLOUD_POINTS
# points. The balls around the hand boxes hold most of a view (the box is 18 x 30 x 24 cm), so the
# crops cost in proportion to the points: 4000 instead of 20000 cut a view's crops ~4x.
CROP_CLOUD_POINTS = 4000


def _features(local: np.ndarray, owner: np.ndarray, target: int) -> np.ndarray:
    """(n, POINT_CHANNELS) float32 from palm-frame points (n, 3) m and their owners (n,) int."""
    return np.concatenate([local / COORD_SCALE, (owner == target)[:, None], (owner == TABLE)[:, None]],
                          axis=1).astype(np.float32)


def _draw(inside: np.ndarray, num_points: int, rng: np.random.Generator) -> np.ndarray:
    """``num_points`` of the sorted indices ``inside``: a subset, or all with repeats when fewer."""
    if len(inside) == 0:
        return inside
    if len(inside) >= num_points:
        return np.sort(rng.choice(inside, num_points, replace=False))
    return np.concatenate([inside, rng.choice(inside, num_points - len(inside), replace=True)])


def crop_cloud(points: np.ndarray, object_index: np.ndarray, rng: np.random.Generator
               ) -> tuple[np.ndarray, np.ndarray]:
    """(points (n, 3) float, object_index (n,)): a random subset of at most ``CROP_CLOUD_POINTS``
    of the cloud, in cloud order (the whole cloud when it is smaller)."""
    points, object_index = np.asarray(points, dtype=float), np.asarray(object_index)
    if len(points) <= CROP_CLOUD_POINTS:
        return points, object_index
    keep = np.sort(rng.choice(len(points), CROP_CLOUD_POINTS, replace=False))
    return points[keep], object_index[keep]


def _in_box(local: np.ndarray) -> np.ndarray:
    return np.all((local >= BOX_LO) & (local <= BOX_HI), axis=1)


def grasp_crops(points: np.ndarray, object_index: np.ndarray, palm_poses: np.ndarray, targets: np.ndarray,
                num_points: int, rng: np.random.Generator) -> np.ndarray:
    """The cloud in each grasp's hand box, in its palm frame.

    Args:
        points: (N, 3) float m, world frame, the observed cloud.
        object_index: (N,) int, the object each point belongs to (-1 = table).
        palm_poses: (K, 4, 4) float, palm -> world, the grasps as they would be sent.
        targets: (K,) int, the object index each grasp is meant for.
        num_points: points per crop. rng: draws the cloud's subset (``crop_cloud``), then the crops'.
    Returns: (K, num_points, POINT_CHANNELS) float32; a grasp whose box holds no point gets zeros.
    """
    palm_poses = np.asarray(palm_poses, dtype=float).reshape(-1, 4, 4)
    out = np.zeros((len(palm_poses), num_points, POINT_CHANNELS), dtype=np.float32)
    if len(palm_poses) == 0 or len(points) == 0:
        return out
    points, object_index = crop_cloud(points, object_index, rng)
    tree = cKDTree(points)
    R, t = palm_poses[:, :3, :3], palm_poses[:, :3, 3]
    centres = t + np.einsum("kij,j->ki", R, BOX_CENTRE)
    near = tree.query_ball_point(centres, BOX_RADIUS, return_sorted=True)
    for k, idx in enumerate(near):
        idx = np.asarray(idx, dtype=int)
        local = (points[idx] - t[k]) @ R[k]
        keep = _in_box(local)
        chosen = _draw(np.flatnonzero(keep), num_points, rng)
        if len(chosen):
            out[k] = _features(local[chosen], object_index[idx[chosen]], int(targets[k]))
    return out


def grasp_crops_reference(points: np.ndarray, object_index: np.ndarray, palm_poses: np.ndarray,
                          targets: np.ndarray, num_points: int, rng: np.random.Generator) -> np.ndarray:
    """:func:`grasp_crops` the slow obvious way: every point moved into every palm frame."""
    out = np.zeros((len(palm_poses), num_points, POINT_CHANNELS), dtype=np.float32)
    if len(palm_poses) == 0 or len(points) == 0:
        return out
    points, object_index = crop_cloud(points, object_index, rng)
    for k, T in enumerate(np.asarray(palm_poses, dtype=float).reshape(-1, 4, 4)):
        local = (np.linalg.inv(T) @ np.c_[points, np.ones(len(points))].T).T[:, :3]
        chosen = _draw(np.flatnonzero(_in_box(local)), num_points, rng)
        if len(chosen):
            out[k] = _features(local[chosen], np.asarray(object_index)[chosen], int(targets[k]))
    return out


def grasp_globals(palm_poses: np.ndarray, types: np.ndarray, num_types: int) -> np.ndarray:
    """(K, num_types + 3) float32 per-grasp features: the type one-hot and gravity's direction
    in the palm frame (how the hand hangs: a side grasp and a top grasp of one crop differ).

    Args: palm_poses: (K, 4, 4) palm -> world. types: (K,) int.
    """
    palm_poses = np.asarray(palm_poses, dtype=float).reshape(-1, 4, 4)
    onehot = np.eye(num_types, dtype=np.float32)[np.asarray(types, dtype=int)]
    gravity = -palm_poses[:, 2, :3]  # R^T (0, 0, -1): world -z in the palm frame
    return np.concatenate([onehot, gravity.astype(np.float32)], axis=1)
