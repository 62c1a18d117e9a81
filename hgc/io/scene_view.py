"""One labelled view of a scene in memory (:class:`SceneView`), its per-point arrays' schema and
its validation: what ``hgc.io.scenes`` writes and reads back (the store's layout is there)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hgc.hand.grasp_types import NUM_TYPES

NUM_JOINTS = 20
QUAT_TOL = 1e-3  # allowed deviation of a stored quaternion's norm from 1 (float32 labels)

# per-point arrays, the schema of the Zarr group: name -> (shape after the point axis, dtype)
POINT_ARRAYS: dict[str, tuple[tuple[int, ...], type]] = {
    "points": ((3,), np.float32),
    "graspable": ((NUM_TYPES,), np.bool_),
    "positions": ((NUM_TYPES, 3), np.float32),
    "quaternions": ((NUM_TYPES, 4), np.float32),
    "joints": ((NUM_TYPES, NUM_JOINTS), np.float32),
    "scores": ((NUM_TYPES,), np.float32),
    "object_index": ((), np.int16),
    "labelled": ((), np.bool_),
}
LABEL_ARRAYS = ("positions", "quaternions", "joints", "scores")  # NaN exactly where graspable is False


@dataclass(frozen=True)
class PointLabels:
    """The label fields of a view's N points (those of :class:`SceneView`), world frame; NaN where
    not graspable.

    graspable: (N, 5) bool. positions: (N, 5, 3) float32 m. quaternions: (N, 5, 4) float32.
    joints: (N, 5, 20) float32 rad. scores: (N, 5) float32. labelled: (N,) bool.
    """

    graspable: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    joints: np.ndarray
    scores: np.ndarray
    labelled: np.ndarray


def label_arrays(n: int) -> tuple[np.ndarray, ...]:
    """:class:`PointLabels`' arrays for ``n`` points with nothing labelled (graspable False, NaN poses)."""
    return (np.zeros((n, NUM_TYPES), dtype=bool), np.full((n, NUM_TYPES, 3), np.nan, dtype=np.float32),
            np.full((n, NUM_TYPES, 4), np.nan, dtype=np.float32),
            np.full((n, NUM_TYPES, NUM_JOINTS), np.nan, dtype=np.float32),
            np.full((n, NUM_TYPES), np.nan, dtype=np.float32), np.zeros(n, dtype=bool))


def unlabelled(n: int) -> PointLabels:
    """Labels of ``n`` points of which none is labelled (an evaluation scene's views)."""
    return PointLabels(*label_arrays(n))


@dataclass(frozen=True, eq=False)
class SceneView:
    """One labelled single-view point cloud of a scene (contract: ``hgc.io.SceneStore.view``).

    All coordinates are in the world (table) frame, metres; N points.

    Attributes:
        points: (N, 3) float32.
        graspable: (N, 5) bool, per grasp type.
        positions: (N, 5, 3) float32 palm positions, NaN where not graspable.
        quaternions: (N, 5, 4) float32 palm orientations [w, x, y, z], NaN where not graspable.
        joints: (N, 5, 20) float32 joint angles, rad, NaN where not graspable.
        object_index: (N,) int16, -1 = table, else index into ``objects``.
        objects: the scene's objects as (object_id, (4, 4) float64 object->world pose).
        camera_pose: (4, 4) float64 camera->world, OpenCV optical frame.
        labelled: (N,) bool, the point carries a label (object points, sampled table negatives).
        scores: (N, 5) float32 label scores, NaN where not graspable.
        view_id: globally unique, e.g. ``train-00012-v2``.
        scene_id: the scene the view belongs to.
        view_index: view number within the scene; None when writing = order of appearance.
    """

    points: np.ndarray
    graspable: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    joints: np.ndarray
    object_index: np.ndarray
    objects: list[tuple[str, np.ndarray]]
    camera_pose: np.ndarray
    labelled: np.ndarray
    scores: np.ndarray
    view_id: str
    scene_id: str
    view_index: int | None = None


# --------------------------------------------------------------------------- validation


def _check_array(value, name: str, shape: tuple, dtype) -> np.ndarray:
    a = np.asarray(value)
    if a.dtype != np.dtype(dtype):
        raise ValueError(f"{name}: dtype {a.dtype}, expected {np.dtype(dtype)} (cast with .astype)")
    if a.shape != shape:
        raise ValueError(f"{name}: shape {a.shape}, expected {shape}")
    return a


def _check_pose(value, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (4, 4) or not np.isfinite(a).all():
        raise ValueError(f"{name}: expected a finite (4, 4) pose, got shape {a.shape}")
    return a


def validate_view(view: SceneView, name: str = "view") -> None:
    """Check shapes, dtypes and the NaN pattern of a view; ValueError names the field."""
    for f in ("view_id", "scene_id"):
        if not isinstance(getattr(view, f), str) or not getattr(view, f):
            raise ValueError(f"{name}.{f}: must be a non-empty string")
    n = len(np.asarray(view.points))
    arrays = {k: _check_array(getattr(view, k), f"{name}.{k}", (n,) + tail, dt)
              for k, (tail, dt) in POINT_ARRAYS.items()}
    if not np.isfinite(arrays["points"]).all():
        raise ValueError(f"{name}.points: must be finite")
    g = arrays["graspable"]
    for k in LABEL_ARRAYS:
        a = arrays[k].reshape(n, NUM_TYPES, -1)
        wrong = (g & ~np.isfinite(a).all(-1)) | (~g & ~np.isnan(a).all(-1))
        if wrong.any():
            raise ValueError(f"{name}.{k}: must be finite where graspable is True and NaN where False "
                             f"({int(wrong.sum())} point-types differ)")
    q = arrays["quaternions"][g]
    if len(q) and np.abs(np.linalg.norm(q, axis=-1) - 1).max() > QUAT_TOL:
        raise ValueError(f"{name}.quaternions: must be unit quaternions [w, x, y, z]")
    if not isinstance(view.objects, Sequence):
        raise ValueError(f"{name}.objects: must be a list of (object_id, 4x4 pose)")
    for j, item in enumerate(view.objects):
        if len(item) != 2 or not isinstance(item[0], str):
            raise ValueError(f"{name}.objects[{j}]: must be (object_id, 4x4 pose)")
        _check_pose(item[1], f"{name}.objects[{j}]")
    oi = arrays["object_index"]
    if len(oi) and (oi.min() < -1 or oi.max() >= len(view.objects)):
        raise ValueError(f"{name}.object_index: values must be -1 (table) or in 0..{len(view.objects) - 1}")
    if (g.any(1) & ~arrays["labelled"]).any():
        raise ValueError(f"{name}.labelled: every graspable point must be labelled")
    _check_pose(view.camera_pose, f"{name}.camera_pose")
    if view.view_index is not None and not (isinstance(view.view_index, int | np.integer) and view.view_index >= 0):
        raise ValueError(f"{name}.view_index: must be None or an integer >= 0")
