"""A robot's depth camera as input: the depth image, its intrinsics and where the camera is.

Conventions (the same as the data stages' views, ``hgc.sim.camera``):

- **depth**: z-depth along the optical axis, 0 (or NaN) = no reading. A ``.npy`` holds
  metres unless ``depth_scale`` says otherwise; a 16-bit ``.png`` holds sensor units,
  millimetres by default (``depth_scale`` 0.001, as most RGB-D drivers write them).
- **intrinsics**: ``fx,fy,cx,cy`` in pixels of that image (OpenCV's pinhole model).
- **camera pose**: camera -> table frame, a JSON file with either ``{"camera_to_table":
  4x4 rows}`` (a bare 4x4 list also works) or ``{"position": [x, y, z], "quaternion_wxyz":
  [w, x, y, z]}``, metres. The camera's axes are OpenCV's: x right, y down, z forward.
  The table frame: origin at the table top's centre, z up, what the model was trained in.

Every check fails with one line that names the input and what to change.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hgc.geometry import make_pose, quat_to_matrix
from hgc.geometry.pinhole import Intrinsics

PNG_DEPTH_SCALE = 0.001  # m per unit of a 16-bit PNG depth image, unless told (millimetres)
NPY_DEPTH_SCALE = 1.0  # m per unit of a .npy depth image, unless told (metres)
ROTATION_TOL = 1e-3  # |R^T R - I| (max entry) beyond this: not a rotation
MAX_DEPTH = 10.0  # m; a median valid depth beyond this is a unit error (millimetres read as metres)
MIN_DEPTH = 0.02  # m; a median valid depth below this is a unit error (the scale applied twice)
AUTO_POSE = "auto"  # camera_pose "auto": the table frame found from the depth
MAX_OBJECT_HEIGHT = 0.35  # m: a cluster taller than the tallest household object here is not one (a robot, a wall)


class CameraInputError(ValueError):
    """A bad depth image, intrinsics or camera pose; the message names what to change."""


def _read_array(path: str | Path, option: str, what: str) -> tuple[np.ndarray, str]:
    """(the values, "npy" or the PNG's mode) of the ``.npy`` or ``.png`` file given as ``option``;
    ``what`` names what the option wants, for the error."""
    path = Path(path)
    if not path.is_file():
        raise CameraInputError(f"{option} {path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        try:
            return np.load(path, allow_pickle=False), "npy"
        except (ValueError, OSError):
            raise CameraInputError(f"{option} {path}: not a readable .npy array; give {what}") from None
    if suffix == ".png":
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as im:
                return np.asarray(im), im.mode
        except (UnidentifiedImageError, OSError):
            raise CameraInputError(f"{option} {path}: not a readable PNG image; give {what}") from None
    raise CameraInputError(f"{option} {path}: use {what}")


def read_depth(path: str | Path, depth_scale: float | None = None) -> np.ndarray:
    """(H, W) float64 depth in metres from a ``.npy`` or ``.png`` file; invalid pixels 0.

    Args: depth_scale: m per stored unit (None: :data:`PNG_DEPTH_SCALE` for PNG,
        :data:`NPY_DEPTH_SCALE` for .npy).
    """
    raw, mode = _read_array(path, "--depth", "a 16-bit .png or a .npy depth image")
    if mode == "npy":
        scale = NPY_DEPTH_SCALE if depth_scale is None else depth_scale
    else:
        if raw.dtype == np.uint8:
            raise CameraInputError(f"--depth {path}: an 8-bit PNG holds no depth; write the sensor's 16-bit depth "
                                   "(uint16, e.g. millimetres) or a float .npy in metres")
        scale = PNG_DEPTH_SCALE if depth_scale is None else depth_scale
    if not scale > 0:
        raise CameraInputError(f"--depth-scale {scale}: must be > 0 (metres per stored unit, e.g. 0.001 for mm)")
    if raw.ndim == 3 and raw.shape[2] == 1:
        raw = raw[..., 0]
    if raw.ndim != 2:
        raise CameraInputError(f"--depth {path}: shape {raw.shape}; a depth image is (H, W), one value per pixel")
    depth = raw.astype(np.float64) * scale
    depth[~np.isfinite(depth) | (depth < 0)] = 0.0
    check_units(depth, scale)
    return depth


def read_segmentation(path: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) int64 object labels of a depth image's pixels from a ``.png`` (8- or 16-bit, one
    channel) or ``.npy`` integer image: 0 = no object (table, background), 1, 2, ... one per object.

    Args: shape: (H, W) of the depth image the labels belong to.
    """
    raw, mode = _read_array(path, "--segmentation", "a .png or .npy image of object ids (0 = no object)")
    if mode not in ("npy", "L", "I", "I;16", "I;16B", "P"):
        raise CameraInputError(f"--segmentation {path}: a {mode} PNG; write one channel of object "
                               "ids (8- or 16-bit, 0 = no object)")
    if raw.shape != tuple(shape):
        raise CameraInputError(f"--segmentation {path}: shape {raw.shape}, but the depth image is {tuple(shape)}")
    if not np.issubdtype(raw.dtype, np.integer) or raw.min(initial=0) < 0:
        raise CameraInputError(f"--segmentation {path}: {raw.dtype} values; give non-negative integer object ids")
    return raw.astype(np.int64)


def read_color(path: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """(H, W, 3) uint8 colour image registered to the depth image (same pixels), from a ``.png``,
    ``.jpg`` or ``.npy``. Args: shape: (H, W) of the depth image."""
    path = Path(path)
    if path.suffix.lower() in (".jpg", ".jpeg"):
        if not path.is_file():
            raise CameraInputError(f"--color {path}: no such file")
        from PIL import Image

        with Image.open(path) as im:
            raw = np.asarray(im.convert("RGB"))
    else:
        raw, _ = _read_array(path, "--color", "a .png, .jpg or .npy colour image")
    if raw.ndim == 2:
        raw = np.repeat(raw[..., None], 3, axis=2)
    if raw.shape[:2] != tuple(shape) or raw.shape[2] < 3:
        raise CameraInputError(f"--color {path}: shape {raw.shape}, but the depth image is {tuple(shape)}: give the "
                               "colour image registered to the depth (the same pixels)")
    return np.ascontiguousarray(raw[..., :3]).astype(np.uint8)


def read_mask(path: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) bool pixels of the workspace from a ``.png`` or ``.npy`` image over the depth's pixels
    (non-zero = inside, graspnet's workspace masks are one). Args: shape: (H, W) of the depth image."""
    raw, _ = _read_array(path, "--workspace-mask", "a .png or .npy image (non-zero = inside the workspace)")
    if raw.ndim == 3:
        raw = raw[..., :3].max(axis=2)
    if raw.shape != tuple(shape):
        raise CameraInputError(f"--workspace-mask {path}: shape {raw.shape}, but the depth image is {tuple(shape)}")
    mask = raw > 0
    if not mask.any():
        raise CameraInputError(f"--workspace-mask {path}: no pixel is inside (all zero)")
    return mask


def check_units(depth: np.ndarray, depth_scale: float | None = None) -> None:
    """Refuse a depth image whose median valid value (m) is off by a factor of ~1000.

    Args: depth_scale: the scale the image was read with (the message then names the right one).
    """
    valid = np.isfinite(depth) & (depth > 0)
    if not valid.any():
        return
    median = float(np.median(depth[valid]))
    for off, factor, what in ((median > MAX_DEPTH, 0.001, "millimetres read as metres"),
                              (median < MIN_DEPTH, 1000.0, "metres scaled again")):
        if off:
            fix = (f"pass --depth-scale {depth_scale * factor:g} (now {depth_scale:g})" if depth_scale is not None
                   else f"give the depth in metres (multiply it by {factor:g})")
            raise CameraInputError(f"depth: median {median:.4g} m looks like {what}; {fix}")


def check_depth(depth: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """The depth image as (H, W) float64 metres, checked against the intrinsics and for units."""
    depth = np.asarray(depth, dtype=np.float64)
    if depth.ndim != 2:
        raise CameraInputError(f"depth: shape {depth.shape}; a depth image is (H, W)")
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise CameraInputError(f"depth: shape {depth.shape}, but the intrinsics are for "
                               f"{intrinsics.height} x {intrinsics.width} images")
    valid = np.isfinite(depth) & (depth > 0)
    if not valid.any():
        raise CameraInputError("depth: no valid pixels (every value is 0, negative or NaN)")
    check_units(depth)
    return np.where(valid, depth, 0.0)


def parse_intrinsics(text: str, width: int, height: int) -> Intrinsics:
    """``"fx,fy,cx,cy"`` (pixels), a JSON file holding ``fx``, ``fy``, ``cx``, ``cy``, or a text file
    of those four numbers (commas or spaces, as ``hgc predict --from-view`` writes ``intrinsics.txt``)
    or of the 3 x 3 camera matrix K (nine numbers, row by row), for an image ``width`` x ``height``."""
    if not str(text).lower().endswith(".json") and Path(str(text)).is_file():
        path = Path(text)
        try:
            values = [float(v) for v in path.read_text().replace(",", " ").split()]
        except (UnicodeDecodeError, ValueError):
            values = []
        if len(values) == 9:  # K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]
            values = [values[0], values[4], values[2], values[5]]
        if len(values) != 4:
            raise CameraInputError(f"--intrinsics {path}: give a file of four numbers fx fy cx cy (pixels), of the "
                                   "3 x 3 matrix K, or a JSON object with fx, fy, cx, cy")
        text = ",".join(str(v) for v in values)
    if str(text).lower().endswith(".json"):
        path = Path(text)
        try:
            data = json.loads(path.read_text())
            text = ",".join(str(float(data[k])) for k in ("fx", "fy", "cx", "cy"))
        except FileNotFoundError:
            raise CameraInputError(f"--intrinsics {path}: no such file") from None
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            raise CameraInputError(f"--intrinsics {path}: give a JSON object with fx, fy, cx, cy (pixels)") from None
    try:
        fx, fy, cx, cy = (float(v) for v in str(text).split(","))
    except ValueError:
        raise CameraInputError(f"--intrinsics {text}: give four numbers fx,fy,cx,cy in pixels, "
                               "e.g. 615.3,615.3,319.5,239.5") from None
    if not (fx > 0 and fy > 0):
        raise CameraInputError(f"--intrinsics {text}: focal lengths fx, fy must be > 0 pixels")
    if not (0 <= cx < width and 0 <= cy < height):
        raise CameraInputError(f"--intrinsics {text}: the principal point ({cx:g}, {cy:g}) lies outside the "
                               f"{width} x {height} depth image; are fx,fy,cx,cy in this image's pixels?")
    return Intrinsics(int(width), int(height), fx, fy, cx, cy)


def check_pose(pose, name: str = "--camera-pose") -> np.ndarray:
    """(4, 4) float64 camera -> table, checked: a rotation (orthonormal, det +1) and a last row 0 0 0 1."""
    try:
        T = np.asarray(pose, dtype=np.float64)
    except (TypeError, ValueError):
        raise CameraInputError(f"{name}: not a 4x4 matrix of numbers") from None
    if T.shape != (4, 4):
        raise CameraInputError(f"{name}: shape {T.shape}; give the 4x4 camera -> table matrix")
    if not np.isfinite(T).all():
        raise CameraInputError(f"{name}: holds NaN or inf")
    if not np.allclose(T[3], [0, 0, 0, 1], atol=ROTATION_TOL):
        raise CameraInputError(f"{name}: last row {T[3].tolist()}, must be 0 0 0 1")
    R = T[:3, :3]
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > ROTATION_TOL or np.linalg.det(R) < 0:
        raise CameraInputError(f"{name}: the upper-left 3x3 is not a rotation (|R^T R - I| = {err:.3g}, "
                               f"det {np.linalg.det(R):.3g}); give an orthonormal, right-handed rotation")
    return T


def read_camera_pose(path: str | Path) -> np.ndarray:
    """(4, 4) camera -> table from a JSON file (the forms in the module docstring), checked."""
    path = Path(path)
    if not path.is_file():
        raise CameraInputError(f"--camera-pose {path}: no such file")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise CameraInputError(f"--camera-pose {path}: not JSON ({e.msg} at line {e.lineno})") from None
    if isinstance(data, dict) and "camera_to_table" in data:
        return check_pose(data["camera_to_table"], f"--camera-pose {path}")
    if isinstance(data, dict) and {"position", "quaternion_wxyz"} <= set(data):
        q = np.asarray(data["quaternion_wxyz"], dtype=float)
        if q.shape != (4,) or not abs(np.linalg.norm(q) - 1) < ROTATION_TOL:
            raise CameraInputError(f"--camera-pose {path}: quaternion_wxyz must be 4 numbers of norm 1")
        return check_pose(make_pose(quat_to_matrix(q), np.asarray(data["position"], dtype=float)),
                          f"--camera-pose {path}")
    if isinstance(data, list):
        return check_pose(data, f"--camera-pose {path}")
    raise CameraInputError(f"--camera-pose {path}: give {{\"camera_to_table\": 4x4}} or "
                           "{\"position\": [x, y, z], \"quaternion_wxyz\": [w, x, y, z]}")


def write_camera_pose(path: str | Path, pose: np.ndarray) -> Path:
    """Write a camera -> table pose in the ``camera_to_table`` form."""
    path = Path(path)
    path.write_text(json.dumps({"camera_to_table": check_pose(pose).tolist()}, indent=1) + "\n")
    return path


@dataclass(frozen=True)
class CameraInput:
    """What a robot's camera gives: the files and how to read them (``hgc.io.camera_input``).

    depth: the depth image. intrinsics: "fx,fy,cx,cy" or a JSON file. camera_pose: a JSON file
    (camera -> table) or "auto" (found from the depth). color: the registered colour image, or
    None. depth_scale: m per stored unit (None: the format's default). workspace: "x0,y0,x1,y1" m in
    the table frame (None: the crop square around ``centre``, or with no centre the whole table in
    the workspace cube, ``scenes.workspace``). workspace_mask: an image over the
    depth's pixels (non-zero = inside). segmentation: object ids per pixel (None: clusters).
    max_height: m, clusters taller than this are left out (a robot's base, a wall).
    """

    depth: str | Path
    intrinsics: str
    camera_pose: str | Path = AUTO_POSE
    color: str | Path | None = None
    depth_scale: float | None = None
    centre: tuple[float, float] | None = None
    workspace: str | None = None
    workspace_mask: str | Path | None = None
    segmentation: str | Path | None = None
    max_height: float = MAX_OBJECT_HEIGHT
