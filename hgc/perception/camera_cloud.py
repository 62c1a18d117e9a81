"""From a camera's depth image to the cloud the selection takes: the table frame (given, or found
from the depth), back-projection, the workspace the user drew, and the network's fixed-size sample.

    cloud = cloud_from_depth(depth, intrinsics, camera_pose, cfg.scenes, seed=0)
    grasps = predictor.predict(cloud)

The cloud is made by the data stages' own functions (``hgc.perception.depth_cloud``), so a view
rendered by the scenes stage and its depth image given here meet the network the same way. The
crop: the table's workspace cube (``scenes.workspace``) and either the ``scenes.crop_extent``
square (the paper's robot: 45 x 45 cm) around ``centre`` (None: the whole table the camera sees), or
the user's rectangle ``workspace`` (x0, y0, x1, y1) in the table frame, or the pixels of a mask
image (both: the rectangle's pixels in the mask); then points drawn from ``seed`` at the training
density: ``scenes.points_per_view`` per ``scenes.crop_extent`` square of table the workspace covers
(:func:`points_for_footprint`; a workspace no wider than the crop: ``points_per_view``), so a wide
table needs no setting tuned by hand (``hgc.selection.tiling`` cuts it for the network).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hgc.config import ScenesConfig
from hgc.geometry.pinhole import Intrinsics
from hgc.io.camera_input import CameraInputError, check_depth, check_pose
from hgc.perception.depth_cloud import (
    camera_points,
    crop_region,
    crop_workspace,
    preprocess_depth,
    sample_cloud,
    to_frame,
)
from hgc.perception.table_frame import TableFrameError, check_table_pose, find_table_frame

MIN_CLOUD = 256  # points left after the crop below which the view is refused (too little seen)
CHECK_SAMPLE = 20000  # points of the crop square the given pose's table plane is checked on
FOOTPRINT_CELL = 0.01  # m, the grid a workspace's area on the table is counted on
CONTEXT_POINTS = 30000  # points kept of what lies outside the workspace (a wall's or a robot's shape, not detail)
CONTEXT_ABOVE = 0.006  # m over the table plane: context points (the table itself is no structure)


@dataclass(frozen=True)
class CameraCloud:
    """points: (P, 3) float32 table frame, m. pixels: (P,) int64 flat pixel index ``v * W + u`` of
    each point. camera_pose: (4, 4) camera -> table, as given or found. pose_source: how.
    context: (M, 3) float32 table frame, what the camera saw above the table outside the
    workspace (at most :data:`CONTEXT_POINTS`): the walls and robots a cluster may be the foot of."""

    points: np.ndarray
    pixels: np.ndarray
    camera_pose: np.ndarray
    pose_source: str
    context: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))


def points_for_footprint(points: np.ndarray, points_per_view: int, crop_extent: float) -> int:
    """Points to sample from a workspace at the training density: ``points_per_view`` per
    ``crop_extent`` square of the table the cloud covers (its footprint on a :data:`FOOTPRINT_CELL`
    grid), never fewer than ``points_per_view`` (a view no wider than the crop: as the views).

    Args: points: (N, 3) m, table frame, the workspace's points.
    """
    cells = np.unique(np.floor(np.asarray(points)[:, :2] / FOOTPRINT_CELL).astype(np.int64), axis=0)
    return max(int(points_per_view), round(points_per_view * len(cells) * FOOTPRINT_CELL ** 2 / crop_extent ** 2))


def parse_workspace(text: str) -> tuple[float, float, float, float]:
    """``"x0,y0,x1,y1"`` (m, table frame) as a rectangle with x0 < x1, y0 < y1."""
    try:
        x0, y0, x1, y1 = (float(v) for v in text.split(","))
    except ValueError:
        raise CameraInputError(f"--workspace {text}: give x0,y0,x1,y1 in metres in the table frame, "
                               "e.g. -0.2,-0.2,0.25,0.2") from None
    if not (x0 < x1 and y0 < y1):
        raise CameraInputError(f"--workspace {text}: needs x0 < x1 and y0 < y1")
    return x0, y0, x1, y1


def camera_pose_from_depth(depth: np.ndarray, intrinsics: Intrinsics, seed: int = 0,
                           points: np.ndarray | None = None) -> np.ndarray:
    """(4, 4) camera -> table frame found from the depth alone (``hgc.perception.table_frame``);
    ``points``: its camera-frame points if already back-projected."""
    if points is None:
        points, _ = camera_points(check_depth(depth, intrinsics), intrinsics)
    try:
        return find_table_frame(points, seed=seed).camera_pose
    except TableFrameError as e:
        raise CameraInputError(str(e)) from None


def camera_cloud(depth: np.ndarray, intrinsics: Intrinsics, camera_pose: np.ndarray | None, scenes: ScenesConfig,
                 seed: int = 0, centre=(0.0, 0.0), workspace: tuple[float, float, float, float] | None = None,
                 mask: np.ndarray | None = None) -> CameraCloud:
    """The cloud of a depth image, cropped and sampled as the views were.

    Args:
        depth: (H, W) float m, 0 = no reading. intrinsics: of that image.
        camera_pose: (4, 4) camera -> table (OpenCV axes), or None: found from the depth; a given
            pose whose cloud's table plane lies off z = 0 is refused.
        centre: (2,) m, the crop square's centre (without ``workspace``); None: no square, the whole
            table in the workspace cube (a camera's view of a table of any size, cut into tiles
            for the network by ``hgc.selection.tiling``).
        workspace: (x0, y0, x1, y1) m, the table-frame rectangle kept instead of the square.
        mask: (H, W) bool, the pixels kept: the workspace itself, or with ``workspace`` the
            pixels of its rectangle kept.
    Raises: CameraInputError naming what to change (no valid pixels, units, a pose that is
        not a rotation or disagrees with the table, nothing seen in the workspace).
    """
    depth = preprocess_depth(check_depth(depth, intrinsics), scenes.depth_filter)
    cam, pixels = camera_points(depth, intrinsics)
    if camera_pose is None:
        pose = camera_pose_from_depth(depth, intrinsics, seed, cam)
        source = "auto: the table plane fitted in the depth"
    else:
        pose, source = check_pose(camera_pose), "given"
    pts = to_frame(cam, pose)
    if workspace is None and mask is not None:  # the pixels the user drew are the workspace
        region = np.ones(len(pts), dtype=bool)
        where = "the --workspace-mask"
    elif workspace is None and centre is None:
        region = np.ones(len(pts), dtype=bool)
        where = "the whole table"
    elif workspace is None:
        region = crop_region(pts, centre, scenes.crop_extent / 2)
        where = f"|x|, |y| <= {scenes.crop_extent / 2:g} m around {tuple(float(c) for c in centre)}"
    else:
        x0, y0, x1, y1 = workspace
        region = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
        where = f"the --workspace {x0:g},{y0:g},{x1:g},{y1:g}"
    if mask is not None:
        if mask.shape != depth.shape:
            raise CameraInputError(f"--workspace-mask: shape {mask.shape} does not match the depth's {depth.shape}")
        region &= mask.ravel()[pixels]
    if camera_pose is not None and region.sum() >= MIN_CLOUD:
        rng = np.random.default_rng(seed)
        idx = np.flatnonzero(region)
        try:
            check_table_pose(pts[rng.choice(idx, min(len(idx), CHECK_SAMPLE), replace=False)], seed=seed)
        except TableFrameError as e:
            raise CameraInputError(str(e)) from None
    keep = region & crop_workspace(pts, scenes.workspace)
    if keep.sum() < MIN_CLOUD:
        raise CameraInputError(
            f"depth: {int(keep.sum())} of {len(pts)} valid pixels fall in the table's workspace ({where}, "
            f"0 <= z <= {scenes.workspace:g} m); check --camera-pose (camera -> table frame, table top at z = 0, "
            f"OpenCV axes: x right, y down, z forward; or auto) and the workspace")
    count = points_for_footprint(pts[keep], scenes.points_per_view, scenes.crop_extent)
    outside = np.flatnonzero(~keep & (pts[:, 2] > CONTEXT_ABOVE))
    context = pts[np.sort(np.random.default_rng(seed).choice(outside, min(len(outside), CONTEXT_POINTS),
                                                              replace=False))]
    pts, pixels = sample_cloud(pts, pixels, keep, count, np.random.default_rng(seed))
    return CameraCloud(pts, pixels, pose, source, context)


def cloud_with_pixels(depth: np.ndarray, intrinsics: Intrinsics, camera_pose: np.ndarray, scenes: ScenesConfig,
                      seed: int = 0, centre=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """((scenes.points_per_view, 3) float32 table-frame cloud, (points_per_view,) int64 flat pixel
    index) of a depth image under a given pose: :func:`camera_cloud`'s points and pixels."""
    c = camera_cloud(depth, intrinsics, camera_pose, scenes, seed, centre)
    return c.points, c.pixels


def cloud_from_depth(depth: np.ndarray, intrinsics: Intrinsics, camera_pose: np.ndarray, scenes: ScenesConfig,
                     seed: int = 0, centre=(0.0, 0.0)) -> np.ndarray:
    """(scenes.points_per_view, 3) float32 table-frame cloud of a depth image under a given pose."""
    return cloud_with_pixels(depth, intrinsics, camera_pose, scenes, seed, centre)[0]
