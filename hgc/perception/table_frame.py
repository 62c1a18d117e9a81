"""The table frame found from a camera's cloud when no camera-to-table pose is known, and the check
of a given pose against the table the cloud shows.

The frame (``docs/frames.md``'s world frame): z along the table plane's normal, up toward the
camera; the origin on the plane, in the middle of the table the camera sees (the median of the
plane's inliers: objects stand on the table, a wall or a robot beside it does not move it); x the
camera's x axis laid on the plane; y = z x x. The plane comes from
the segmentation's own RANSAC (:func:`hgc.perception.segmentation.fit_table_plane`), fitted in the
camera frame, where the table is a height field ``z_cam = a x_cam + b y_cam + c`` for any camera
that looks at it from above rather than along it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hgc.perception.segmentation import TABLE_DISTANCE, fit_table_plane

PLANE_SAMPLE = 20000  # camera points the plane is fitted on (a random subset; RANSAC needs no more)
MIN_TABLE_SHARE = 0.2  # of the fitted points within the inlier band: fewer, and the table is looked for among planes
MIN_PLANE_SHARE = 0.08  # ... each holding this share at least (a coffee table amid carpet: ~15%)
MAX_PLANES = 4  # planes fitted one after another in that search
PARALLEL_DEG = 10.0  # planes within this of the largest's orientation: floor and table (walls stand across)
MIN_TABLE_RISE = 0.15  # m nearer the camera than the largest plane: a table over the floor (not the table's
# own second band, a tray, a book)
MAX_TILT_DEG = 5.0  # a given pose whose cloud's table plane tilts more than this off z = 0 is refused
MAX_OFFSET = 0.03  # m: ... or whose plane passes more than this above or below the origin


class TableFrameError(ValueError):
    """No table plane in the cloud, or a given pose that disagrees with the one there is."""


@dataclass(frozen=True)
class TableFrame:
    """camera_pose: (4, 4) camera -> table. inliers: share of the fitted points on the plane."""

    camera_pose: np.ndarray
    inliers: float


def _plane_in_camera(points: np.ndarray, distance: float, seed: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(unit normal (3,) toward the camera, a point on the plane (3,), inlier share) of the
    camera-frame ``points`` (N, 3) m."""
    coef, height = fit_table_plane(points, distance, seed)
    a, b, c = coef
    n = np.array([a, b, -1.0])
    n /= np.linalg.norm(n)
    p0 = np.array([0.0, 0.0, c])
    if n @ (np.zeros(3) - p0) < 0:  # up = toward the camera (the optical centre)
        n = -n
    share = float(np.mean(np.abs(height) <= distance))
    return n, p0, share


def _table_among_planes(points: np.ndarray, distance: float, seed: int,
                        largest: tuple[np.ndarray, np.ndarray, float]) -> tuple[np.ndarray, np.ndarray, float]:
    """(normal, point, share) of the table: of the planes found one after another (each fit's
    inliers removed, :data:`MAX_PLANES`) that lie parallel to the largest (within
    :data:`PARALLEL_DEG`: the floor and the table; a wall stands across them) and lie at least
    :data:`MIN_TABLE_RISE` nearer the camera than the largest, the nearest (a table stands above the
    floor), counting the largest if it holds ``MIN_TABLE_SHARE``
    and the others if they hold :data:`MIN_PLANE_SHARE`. A view whose largest plane is the table
    and shows no nearer parallel one keeps the largest.

    Raises: TableFrameError when no plane holds that much.
    """
    planes, rest = [largest], points
    for k in range(1, MAX_PLANES):
        n, p0, _ = planes[-1]
        rest = rest[np.abs((rest - p0) @ n) > distance]
        if len(rest) < MIN_PLANE_SHARE * len(points):
            break
        n, p0, share = _plane_in_camera(rest, distance, seed + k)
        planes.append((n, p0, share * len(rest) / len(points)))
    ref = largest[0]
    parallel = [p for p in planes if p[2] >= MIN_PLANE_SHARE and abs(p[0] @ ref) >= np.cos(np.radians(PARALLEL_DEG))]
    if largest[2] < MIN_TABLE_SHARE and len(parallel) < 2:  # no dominant plane, and no floor-and-table pair
        raise TableFrameError(f"--camera-pose auto: the largest plane in the depth holds {largest[2]:.0%} of the "
                              f"points (a table needs {MIN_TABLE_SHARE:.0%}, or {MIN_PLANE_SHARE:.0%} above a "
                              "floor): no table in view; give --camera-pose FILE")
    far = abs(ref @ largest[1])  # the largest plane's distance from the optical centre
    above = [p for p in parallel if p is largest or far - abs(p[0] @ p[1]) >= MIN_TABLE_RISE]
    return min(above, key=lambda p: abs(p[0] @ p[1]))  # the nearest to the optical centre


def find_table_frame(camera_points: np.ndarray, distance: float = TABLE_DISTANCE, seed: int = 0) -> TableFrame:
    """The table frame of a camera's cloud.

    Args:
        camera_points: (N, 3) float m, the camera's OpenCV optical frame (x right, y down, z forward),
            valid pixels only. distance: m, the plane's inlier band. seed: RANSAC and the subset.
    Returns: the :class:`TableFrame`.
    Raises: TableFrameError when no plane holds ``MIN_TABLE_SHARE`` of the points and no two
        parallel planes hold ``MIN_PLANE_SHARE`` (:func:`_table_among_planes`).
    """
    pts = np.asarray(camera_points, dtype=float).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    sub = pts[rng.choice(len(pts), PLANE_SAMPLE, replace=False)] if len(pts) > PLANE_SAMPLE else pts
    n, p0, share = _plane_in_camera(sub, distance, seed)
    # the floor may be the largest plane (a small table amid carpet): the table is the nearest parallel one
    n, p0, share = _table_among_planes(sub, distance, seed, (n, p0, share))
    height = (sub - p0) @ n
    foot = np.median(sub[np.abs(height) <= distance], axis=0)
    origin = foot - ((foot - p0) @ n) * n  # onto the plane
    x = np.array([1.0, 0.0, 0.0]) - n[0] * n  # the camera's x laid on the plane
    if np.linalg.norm(x) < 1e-6:  # the camera's x is the normal (a camera on its side): take its y
        x = np.array([0.0, 1.0, 0.0]) - n[1] * n
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    rot = np.stack([x, y, n])  # rows: the table's axes in camera coordinates (table <- camera)
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = -rot @ origin
    return TableFrame(pose, share)


def check_table_pose(table_points: np.ndarray, distance: float = TABLE_DISTANCE, seed: int = 0,
                     max_tilt_deg: float = MAX_TILT_DEG, max_offset: float = MAX_OFFSET) -> None:
    """Refuse a given camera pose whose cloud's table plane is not z = 0 of the table frame.

    Args: table_points: (N, 3) float m, the cloud in the table frame the pose gave.
    Raises: TableFrameError naming the tilt and offset found and what to do.
    """
    pts = np.asarray(table_points, dtype=float).reshape(-1, 3)
    coef, height = fit_table_plane(pts, distance, seed)
    if np.mean(np.abs(height) <= distance) < MIN_TABLE_SHARE:
        return  # no plane dominates the cropped cloud (a pile): nothing to check against
    tilt = float(np.degrees(np.arctan(np.hypot(coef[0], coef[1]))))
    if tilt > max_tilt_deg or abs(coef[2]) > max_offset:
        raise TableFrameError(f"--camera-pose: the table in the depth lies {tilt:.1f} deg off z = 0 and "
                              f"{100 * coef[2]:+.1f} cm from it in the frame this pose gives (at most "
                              f"{max_tilt_deg:g} deg and {100 * max_offset:g} cm): fix the pose, or give "
                              "--camera-pose auto to find the table frame from the depth")
