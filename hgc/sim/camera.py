"""Simulated depth cameras: intrinsics, poses, depth images and back-projected point clouds.

Frames:
  * World frame = table frame: origin at the centre of the table top, z up, metres.
  * A camera pose is a 4x4 camera->world transform of the OpenCV optical frame:
    x to the right of the image, y down the image, z forward along the optical axis.
    (MuJoCo cameras look along their -z with y up; :class:`DepthRenderer` converts.)
  * Pixels: ``(u, v)`` = (column, row) from the top-left pixel, whose centre is (0, 0);
    a camera point ``(x, y, z)`` projects to ``u = fx * x / z + cx``, ``v = fy * y / z + cy``.
  * Depth images hold z-depth in metres (distance along the optical axis, not along the
    ray), 0 where nothing is hit; geom-id images hold MuJoCo geom ids, -1 where nothing.

Rendering backends (``backend=``): ``"gl"`` renders with MuJoCo's offscreen OpenGL renderer
(EGL or OSMesa, chosen by ``MUJOCO_GL`` before mujoco is first imported; ``import hgc`` sets
``egl``), ``"raycast"`` casts one ray per pixel with ``mj_multiRay`` (:mod:`hgc.sim.raycast`,
no GL), ``"auto"`` tries GL once per process and falls back to ray casting with one warning.
The model needs no camera of its own: the GL backend places its own free camera.

Both backends agree to float32 precision on surfaces (GL draws spheres and cylinders as
tessellated meshes, so silhouette pixels of those can differ). Where two visible geoms
share a surface, e.g. an object's visual mesh (group 1) and its exact collision parts
(group 3), the geom id on that surface is either one (GL z-fighting): map geom ids to
bodies with ``model.geom_bodyid``, or pass ``geom_groups=(0, 3)`` to see one geom per surface.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Iterable

import mujoco
import numpy as np

from hgc.geometry.pinhole import Intrinsics
from hgc.sim.raycast import geomgroup_mask, raycast_depth

BACKENDS = ("auto", "gl", "raycast")
DEFAULT_GEOM_GROUPS = (0, 1, 2, 3)  # table (0), object visual meshes (1), collision parts (3), and group 2
PARALLEL_EPS = 1e-9  # |forward x up| below this: the view is along ``up``, another up vector is used
FAR_FRACTION = 0.9999  # GL depth at or beyond this share of the far plane is background
INTRINSICS_TOL = 1e-9  # px, how far fx may differ from fy for the GL backend (square pixels)

_gl_state = {"ok": None, "warned": False}  # auto backend: None = untried, then True / False
_gl_lock = threading.Lock()


# --------------------------------------------------------------------------- poses


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera pose at ``eye`` looking at ``target``, image up roughly along ``up``.

    Args:
        eye: (3,) float, camera centre, world frame, metres.
        target: (3,) float, point on the optical axis, world frame, metres.
        up: (3,) float, world direction that appears upward in the image (image y is -up).
    Returns:
        (4, 4) float64 camera->world pose (OpenCV optical frame).
    """
    eye = np.asarray(eye, dtype=float)
    z = np.asarray(target, dtype=float) - eye
    if np.linalg.norm(z) < PARALLEL_EPS:
        raise ValueError("look_at: eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < PARALLEL_EPS:  # looking straight along up: pick a stable substitute
        x = np.cross(z, np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose


def sample_camera_poses(rng: np.random.Generator, n: int, distance_range, elevation_range_deg,
                        target=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Random cameras on a spherical band around ``target``, each looking at it.

    Azimuth is uniform in [0, 2 pi), elevation (degrees above the table plane) and distance
    (metres from ``target``) uniform in their [low, high] ranges.

    Args:
        rng: seeded generator; the same state gives the same poses.
        n: number of poses.
        distance_range: (2,) float, metres (``scenes.camera_distance``).
        elevation_range_deg: (2,) float, degrees (``scenes.camera_elevation``).
        target: (3,) float, world frame, metres (the table centre by default; scenes pass
            ``SettledScene.target``, the centre of the objects' region).
    Returns:
        (n, 4, 4) float64 camera->world poses.
    """
    (d0, d1), (e0, e1) = distance_range, elevation_range_deg
    if not (0 < d0 <= d1 and -90 <= e0 <= e1 <= 90):
        raise ValueError(f"sample_camera_poses: bad ranges distance={distance_range} elevation={elevation_range_deg}; "
                         "see scenes.camera_distance and scenes.camera_elevation")
    azimuth = rng.uniform(0.0, 2 * np.pi, n)
    elevation = np.deg2rad(rng.uniform(e0, e1, n))
    distance = rng.uniform(d0, d1, n)
    target = np.asarray(target, dtype=float)
    offset = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                       np.sin(elevation)], axis=1) * distance[:, None]
    return np.stack([look_at(target + o, target) for o in offset]) if n else np.zeros((0, 4, 4))


# --------------------------------------------------------------------------- depth images -> points


def add_depth_noise(depth: np.ndarray, rng: np.random.Generator, sigma: float) -> np.ndarray:
    """Gaussian noise of std ``sigma`` (m) on the valid (> 0) pixels; invalid pixels stay 0.

    Args:
        depth: (H, W) float, metres. Not modified.
        sigma: metres (``scenes.depth_noise``); 0 returns a float32 copy.
    Returns:
        (H, W) float32 noisy depth; a noisy value is kept above 0 so it stays valid.
    """
    out = np.array(depth, dtype=np.float32)
    if sigma < 0:
        raise ValueError(f"depth noise sigma {sigma} < 0; see scenes.depth_noise")
    valid = out > 0
    if sigma > 0 and valid.any():
        noisy = out[valid] + rng.normal(0.0, sigma, int(valid.sum())).astype(np.float32)
        out[valid] = np.maximum(noisy, np.finfo(np.float32).tiny)
    return out


# --------------------------------------------------------------------------- rendering


class DepthRenderer:
    """Depth and geom-id images of one model at one image size; reuse it for many views.

    The GL backend makes its OpenGL context once (about 0.1-0.2 s) and uploads the model's
    meshes; use one renderer per thread. ``model.vis`` (offscreen size, multisampling) is
    set only while the context is made and then restored.

    Args:
        model: the MuJoCo model (needs no camera).
        intrinsics: image size and pinhole parameters; GL needs square pixels (fx == fy), "auto" ray casts otherwise.
        backend: "gl", "raycast" or "auto" (GL if it works in this process, else ray casting).
        geom_groups: geom groups that can be seen (0..5); others are invisible to both backends.
    """

    def __init__(self, model: mujoco.MjModel, intrinsics: Intrinsics, backend: str = "auto",
                 geom_groups: Iterable[int] = DEFAULT_GEOM_GROUPS):
        if backend not in BACKENDS:
            raise ValueError(f"renderer backend {backend!r} is not one of {', '.join(BACKENDS)}; see scenes.renderer")
        self.model = model
        self.intrinsics = intrinsics
        self.geom_groups = tuple(int(g) for g in geom_groups)
        self._mask = geomgroup_mask(self.geom_groups)
        self._gl: mujoco.Renderer | None = None
        self.backend = "raycast"
        if backend == "gl":
            self._gl = self._make_gl()
            self.backend = "gl"
        elif backend == "auto" and abs(intrinsics.fx - intrinsics.fy) <= INTRINSICS_TOL:  # else: ray casting
            with _gl_lock:
                if _gl_state["ok"] is not False:
                    try:
                        self._gl = self._make_gl()
                        self.backend = "gl"
                        _gl_state["ok"] = True
                    except Exception as e:  # any GL failure: no display, missing libraries, ...
                        _gl_state["ok"] = False
                        _warn_fallback(e)

    def _make_gl(self) -> mujoco.Renderer:
        k = self.intrinsics
        if abs(k.fx - k.fy) > INTRINSICS_TOL:
            raise ValueError(f"GL depth needs square pixels, got fx={k.fx} fy={k.fy}; use backend='raycast'")
        g, q = self.model.vis.global_, self.model.vis.quality
        saved = (g.offwidth, g.offheight, q.offsamples)
        g.offwidth, g.offheight = max(g.offwidth, k.width), max(g.offheight, k.height)
        q.offsamples = 0  # no multisampling: blended edge pixels would carry mixed segmentation colours
        try:
            r = mujoco.Renderer(self.model, height=k.height, width=k.width)
        finally:
            g.offwidth, g.offheight, q.offsamples = saved
        self._option = mujoco.MjvOption()
        self._option.flags[:] = 0  # no joints, tendons, contacts, ...: geoms only
        self._option.flags[mujoco.mjtVisFlag.mjVIS_STATIC] = 1  # geoms of the world body (the table)
        self._option.geomgroup[:] = self._mask
        self._option.sitegroup[:] = 0
        self._option.flexgroup[:] = 0
        self._option.skingroup[:] = 0
        for flag in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX", "mjRND_FOG", "mjRND_HAZE"):
            r.scene.flags[getattr(mujoco.mjtRndFlag, flag)] = 0
        self._free = mujoco.MjvCamera()
        self._free.type = mujoco.mjtCamera.mjCAMERA_FREE
        return r

    def render(self, data: mujoco.MjData, camera_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Render one view; ``data`` must hold current geom poses (after ``mj_forward``).

        Args:
            camera_pose: (4, 4) float, camera->world, OpenCV optical frame, metres.
        Returns:
            depth: (H, W) float32 z-depth, metres, 0 where nothing is hit.
            geom_id: (H, W) int32 geom ids, -1 where nothing is hit.
        """
        pose = np.asarray(camera_pose, dtype=np.float64)
        if pose.shape != (4, 4) or not np.isfinite(pose).all():
            raise ValueError(f"camera_pose: expected a finite (4, 4) pose, got shape {pose.shape}")
        if self._gl is None:
            return raycast_depth(self.model, data, pose, self.intrinsics, self.geom_groups)
        return self._render_gl(data, pose)

    def _render_gl(self, data: mujoco.MjData, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, k = self._gl, self.intrinsics
        r.update_scene(data, camera=self._free, scene_option=self._option)
        near, far = r.scene.camera[0].frustum_near, r.scene.camera[0].frustum_far
        for cam in r.scene.camera:  # both eyes of the (unused) stereo pair: mono rendering averages them
            cam.pos[:] = pose[:3, 3]
            cam.forward[:] = pose[:3, 2]  # optical z
            cam.up[:] = -pose[:3, 1]  # image up = -optical y
            cam.frustum_near, cam.frustum_far = near, far
            cam.frustum_top = near * (k.cy + 0.5) / k.fy
            cam.frustum_bottom = -near * (k.height - 0.5 - k.cy) / k.fy
            cam.frustum_center = near * ((k.width - 1) / 2.0 - k.cx) / k.fx
            cam.frustum_width = 0.0  # 0: width from the viewport's aspect ratio (square pixels)
            cam.orthographic = 0
        r.enable_depth_rendering()
        depth = r.render()
        r.enable_segmentation_rendering()
        seg = r.render()
        r.disable_segmentation_rendering()
        hit = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (depth < FAR_FRACTION * far)
        depth = np.where(hit, depth, 0.0).astype(np.float32)
        return depth, np.where(hit, seg[..., 0], -1).astype(np.int32)

    def close(self) -> None:
        if self._gl is not None:
            self._gl.close()
            self._gl = None

    def __enter__(self) -> DepthRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _warn_fallback(error: Exception) -> None:
    if not _gl_state["warned"]:
        _gl_state["warned"] = True
        warnings.warn(f"OpenGL depth rendering failed ({type(error).__name__}: {error}); using ray casting for the "
                      "rest of this process. Set MUJOCO_GL (egl or osmesa) before mujoco is imported, or "
                      "scenes.renderer=raycast to silence this.", RuntimeWarning, stacklevel=3)


def render_depth(model: mujoco.MjModel, data: mujoco.MjData, camera_pose: np.ndarray, intrinsics: Intrinsics,
                 backend: str = "auto",
                 geom_groups: Iterable[int] = DEFAULT_GEOM_GROUPS) -> tuple[np.ndarray, np.ndarray]:
    """One depth and geom-id image (see :class:`DepthRenderer`, which is cheaper for many views).

    Args:
        camera_pose: (4, 4) float, camera->world, OpenCV optical frame, metres.
        intrinsics: image size and pinhole parameters.
        backend: "gl", "raycast" or "auto".
        geom_groups: geom groups that can be seen; the defaults see groups 0-3.
    Returns:
        depth: (H, W) float32 z-depth, metres, 0 where nothing is hit.
        geom_id: (H, W) int32, -1 where nothing is hit.
    """
    with DepthRenderer(model, intrinsics, backend, geom_groups) as r:
        return r.render(data, camera_pose)
