"""The pinhole camera model: image size, focal lengths and principal point.

Below both the simulator's cameras (``hgc.sim.camera``, ``hgc.sim.raycast``) and the
reading of a robot's camera files (``hgc.io.camera_input``): pixels ``(u, v)`` = (column,
row) from the top-left pixel, whose centre is (0, 0); a point ``(x, y, z)`` in the OpenCV
camera frame (x right, y down, z forward) projects to ``u = fx * x / z + cx``,
``v = fy * y / z + cy``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of an image ``width`` x ``height`` px; focal lengths and centre in px."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float) -> Intrinsics:
        """Square pixels, centred principal point, vertical field of view ``fovy_deg`` (MuJoCo's fovy)."""
        if not 0.0 < fovy_deg < 180.0:
            raise ValueError(f"fovy: {fovy_deg} deg is outside (0, 180); see scenes.fovy")
        f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
        return cls(int(width), int(height), float(f), float(f), (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float64 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def project_points(points: np.ndarray, intrinsics: Intrinsics,
                   camera_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project world points into the image (the model above).

    Args:
        points: (K, 3) float, world frame, metres.
        camera_pose: (4, 4) float, camera->world.
    Returns:
        uv: (K, 2) float64 pixel coordinates (u = column, v = row).
        z: (K,) float64 depth along the optical axis, metres (<= 0: behind the camera).
    """
    pose = np.asarray(camera_pose, dtype=float)
    p = (np.asarray(points, dtype=float) - pose[:3, 3]) @ pose[:3, :3]
    z = p[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack([intrinsics.fx * p[:, 0] / z + intrinsics.cx, intrinsics.fy * p[:, 1] / z + intrinsics.cy], 1)
    return uv, z
