"""A depth image as a point cloud in the table frame: back-projection, the workspace crops and the
fixed-size sample the network takes; the same for a simulated view and a real camera's picture."""

from __future__ import annotations

import numpy as np

from hgc.geometry.pinhole import Intrinsics


def camera_points(depth: np.ndarray, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Back-project the valid (> 0) pixels of a depth image into the camera's optical frame.

    Args:
        depth: (H, W) float, z-depth in metres, 0 = invalid.
    Returns:
        points: (K, 3) float64, camera frame (OpenCV axes), metres, in row-major pixel order.
        pixel_index: (K,) int64 flat pixel index ``v * W + u`` of each point.
    """
    depth = np.asarray(depth)
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth: shape {depth.shape} does not match the intrinsics "
                         f"({intrinsics.height}, {intrinsics.width})")
    pixel_index = np.flatnonzero(depth.ravel() > 0).astype(np.int64)
    z = depth.ravel()[pixel_index].astype(np.float64)
    v, u = np.divmod(pixel_index, intrinsics.width)
    return np.stack([(u - intrinsics.cx) / intrinsics.fx * z, (v - intrinsics.cy) / intrinsics.fy * z, z],
                    axis=1), pixel_index


FLYING_JUMP = 0.02  # m: a pixel whose 3 x 3 neighbour differs by more than this lies on a depth edge


def nearest_depth_within(depth: np.ndarray, radius: int) -> np.ndarray:
    """(H, W) the smallest valid (> 0) depth within ``radius`` px of each pixel (a square
    window); inf where there is none."""
    from scipy import ndimage

    z = np.where(np.asarray(depth) > 0, depth, np.inf)
    return ndimage.minimum_filter(z, size=2 * radius + 1, mode="nearest")


def drop_edge_pixels(depth: np.ndarray, jump: float = FLYING_JUMP) -> np.ndarray:
    """(H, W) float ``depth`` m with every pixel on a depth edge set to 0 (no reading): the flying
    pixels a real sensor puts between a surface and the one behind it go, with one pixel of
    each side of the edge. A valid pixel is on an edge when a valid 3 x 3 neighbour's depth
    differs from its own by more than ``jump``."""
    from scipy import ndimage

    z = np.asarray(depth, dtype=np.float64)
    valid = z > 0
    high = ndimage.maximum_filter(np.where(valid, z, -np.inf), size=3, mode="nearest")
    low = nearest_depth_within(z, 1)
    edge = valid & ((high - z > jump) | (z - low > jump))
    out = np.array(depth, copy=True)
    out[edge] = 0
    return out


def preprocess_depth(depth: np.ndarray, depth_filter: str) -> np.ndarray:
    """The depth pre-processing a robot runs before it makes a cloud (``scenes.depth_filter``):
    ``"none"`` (as read) or ``"edges"`` (:func:`drop_edge_pixels`); the scenes stage's views and
    ``hgc predict`` both run it."""
    if depth_filter == "edges":
        return drop_edge_pixels(depth)
    if depth_filter != "none":
        raise ValueError(f"depth_filter {depth_filter!r}: use none or edges (scenes.depth_filter)")
    return depth


def to_frame(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(K, 3) float32 ``points`` (K, 3) float64 moved by the (4, 4) ``pose`` (camera -> world)."""
    pose = np.asarray(pose, dtype=float)
    return (points @ pose[:3, :3].T + pose[:3, 3]).astype(np.float32)


def depth_to_points(depth: np.ndarray, intrinsics: Intrinsics,
                    camera_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Back-project the valid (> 0) pixels of a depth image into the world frame.

    Args:
        depth: (H, W) float, z-depth in metres, 0 = invalid.
        camera_pose: (4, 4) float, camera->world.
    Returns:
        points: (K, 3) float32, world frame, metres, in row-major pixel order.
        pixel_index: (K,) int64 flat pixel index ``v * W + u`` of each point.
    """
    cam, pixel_index = camera_points(depth, intrinsics)
    return to_frame(cam, camera_pose), pixel_index


def crop_workspace(points: np.ndarray, half_extent: float, z_min: float = -0.01) -> np.ndarray:
    """Which points lie in the cube of half side ``half_extent`` centred on the table centre, above the table.

    Args:
        points: (K, 3) float, world (table) frame, metres.
        half_extent: metres (``scenes.workspace``).
        z_min: metres; points below it (under the table top, minus a tolerance for depth noise) are cut.
    Returns:
        (K,) bool mask: |x| <= h, |y| <= h and z_min <= z <= h.
    """
    p = np.asarray(points)
    return (np.abs(p[:, 0]) <= half_extent) & (np.abs(p[:, 1]) <= half_extent) & (p[:, 2] >= z_min) & \
        (p[:, 2] <= half_extent)


def crop_region(points: np.ndarray, centre, half_extent: float) -> np.ndarray:
    """Which points lie over the objects' region: the square of half side ``half_extent`` around ``centre``.

    Only x and y are tested; combine with :func:`crop_workspace` for the height crop.

    Args:
        points: (K, 3) float, world (table) frame, metres.
        centre: (2,) float, region centre (x, y), world frame, metres (``SettledScene.centre``).
        half_extent: metres (``SettledScene.crop_half_extent``: the layout's region plus
            ``scenes.crop_margin``, at most ``scenes.crop_extent / 2``; the paper's robot sees 45 x 45 cm).
    Returns:
        (K,) bool mask: |x - cx| <= h and |y - cy| <= h.
    """
    p = np.asarray(points)
    c = np.asarray(centre, dtype=float)
    if c.shape != (2,) or half_extent <= 0:
        raise ValueError(f"crop_region: centre must be (2,) and half_extent > 0, got {c.shape} and {half_extent}; "
                         "see scenes.crop_extent and scenes.crop_margin")
    return (np.abs(p[:, 0] - c[0]) <= half_extent) & (np.abs(p[:, 1] - c[1]) <= half_extent)


def sample_points(n: int, count: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``count`` points drawn uniformly from ``n`` (sorted).

    Without replacement when ``n >= count``. With fewer points, every point is taken once
    and the remaining ``count - n`` are drawn with replacement, so the cloud keeps its size
    (repeated points are exact duplicates).

    Returns:
        (count,) int64 indices into the ``n`` points.
    Raises:
        ValueError: ``n == 0`` (the camera saw nothing in the workspace).
    """
    if n <= 0:
        raise ValueError("sample_points: no points to sample from; the view sees nothing inside scenes.workspace "
                         "and scenes.crop_extent")
    if n >= count:
        idx = rng.choice(n, size=count, replace=False)
    else:
        idx = np.concatenate([np.arange(n), rng.integers(0, n, count - n)])
    return np.sort(idx).astype(np.int64)


def sample_cloud(points: np.ndarray, pixels: np.ndarray, keep: np.ndarray, count: int,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The network's fixed-size cloud: ``count`` of the kept points (:func:`sample_points`), with
    their pixels; the same draw for a simulated view and a camera's picture.

    Args: points: (K, 3) table frame. pixels: (K,) int64 flat pixel index. keep: (K,) bool, the
        workspace's points. Returns: (count, 3) points and (count,) pixels, in pixel order.
    """
    points, pixels = points[keep], pixels[keep]
    chosen = sample_points(len(points), count, rng)
    return points[chosen], pixels[chosen]
