"""Offscreen RGB rendering of a MuJoCo model for figures (EGL or OSMesa, set MUJOCO_GL)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np


def render_views(model: mujoco.MjModel, data: mujoco.MjData, lookat, distance: float,
                 views: list[tuple[float, float]], width: int = 480, height: int = 480,
                 all_groups: bool = False) -> list[np.ndarray]:
    """RGB images from a free camera orbiting ``lookat``.

    Args:
        lookat: (3,) m, world point the camera looks at.
        distance: m, camera distance from ``lookat``.
        views: (azimuth, elevation) pairs in degrees (MuJoCo's free-camera convention).
        all_groups: show every geom group, the collision parts of objects too (a model built
            without visual meshes shows its objects only so).
    Returns:
        list of (height, width, 3) uint8 images.
    """
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    out = []
    with mujoco.Renderer(model, height=height, width=width) as r:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = lookat
        cam.distance = distance
        option = mujoco.MjvOption()
        if all_groups:
            option.geomgroup[:] = 1
        for az, el in views:
            cam.azimuth, cam.elevation = az, el
            r.update_scene(data, camera=cam, scene_option=option)
            out.append(r.render().copy())
    return out


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an (H, W, 3) uint8 image as PNG, creating the folder; returns the path."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
    return path
