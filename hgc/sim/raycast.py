"""Depth images by ray casting (``mujoco.mj_multiRay``): exact, no OpenGL needed.

One ray per pixel centre leaves the camera centre; MuJoCo returns the distance along the
unit ray to the nearest geom of the selected groups, which is turned into z-depth (along
the optical axis) by multiplying with the cosine of the ray's angle to the axis.

Frames follow :mod:`hgc.sim.camera`: camera poses are 4x4 camera->world transforms of the
OpenCV optical frame (x right, y down, z forward), the world frame is the table frame.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache

import mujoco
import numpy as np

from hgc.geometry.pinhole import Intrinsics

NUM_GEOM_GROUPS = 6  # mjNGROUP: geom groups 0..5 exist in MuJoCo
MAX_RANGE = 100.0  # m, geoms farther than this from the camera are not seen (far beyond any scene)


def geomgroup_mask(groups: Iterable[int]) -> np.ndarray:
    """The (6,) uint8 include-mask MuJoCo expects (``mjvOption.geomgroup``) for ``groups``.

    Raises:
        ValueError: a group outside 0..5.
    """
    mask = np.zeros(NUM_GEOM_GROUPS, dtype=np.uint8)
    for g in groups:
        if not 0 <= int(g) < NUM_GEOM_GROUPS:
            raise ValueError(f"geom_groups: group {g} is outside 0..{NUM_GEOM_GROUPS - 1}")
        mask[int(g)] = 1
    return mask


@lru_cache(maxsize=8)
def pixel_rays(intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Unit ray directions through every pixel centre, in the camera (optical) frame.

    Returns:
        dirs: (H*W, 3) float64 unit vectors, row-major pixel order (index = v * W + u).
        cos_axis: (H*W,) float64, z component of each direction (distance -> z-depth factor).
    """
    k = intrinsics
    v, u = np.mgrid[0:k.height, 0:k.width]
    d = np.stack([(u.ravel() - k.cx) / k.fx, (v.ravel() - k.cy) / k.fy, np.ones(u.size)], axis=1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d.flags.writeable = False
    cos_axis = d[:, 2].copy()
    cos_axis.flags.writeable = False
    return d, cos_axis


def raycast_depth(model: mujoco.MjModel, data: mujoco.MjData, camera_pose: np.ndarray, intrinsics: Intrinsics,
                  geom_groups: Iterable[int] = (0, 1, 2, 3)) -> tuple[np.ndarray, np.ndarray]:
    """Depth and geom-id images by casting one ray per pixel.

    ``data`` must hold current geom poses (call ``mj_forward`` or ``mj_kinematics`` after
    setting ``qpos``). Geoms of static and moving bodies in ``geom_groups`` are hit;
    MuJoCo skips geoms whose rgba alpha is 0.

    Args:
        camera_pose: (4, 4) float, camera->world, OpenCV optical frame, metres.
        intrinsics: pinhole model of the image.
        geom_groups: geom groups that can be seen (0..5).
    Returns:
        depth: (H, W) float32, metres along the optical axis, 0 where no geom is hit.
        geom_id: (H, W) int32, id of the geom hit, -1 where none.
    """
    pose = np.asarray(camera_pose, dtype=np.float64)
    if pose.shape != (4, 4):
        raise ValueError(f"camera_pose: expected shape (4, 4), got {pose.shape}")
    mask = geomgroup_mask(geom_groups)
    dirs_cam, cos_axis = pixel_rays(intrinsics)
    dirs = np.ascontiguousarray(dirs_cam @ pose[:3, :3].T)
    n = len(dirs)
    geom = np.empty(n, dtype=np.int32)
    dist = np.empty(n, dtype=np.float64)
    # flg_static=1: static geoms (the table) count; bodyexclude=-1: no body is skipped
    mujoco.mj_multiRay(model, data, np.ascontiguousarray(pose[:3, 3]), dirs.ravel(), mask, 1, -1, geom, dist,
                       None, n, MAX_RANGE)
    hit = (dist >= 0) & (geom >= 0)
    depth = np.where(hit, dist * cos_axis, 0.0).astype(np.float32)
    geom = np.where(hit, geom, -1).astype(np.int32)
    shape = (intrinsics.height, intrinsics.width)
    return depth.reshape(shape), geom.reshape(shape)
