"""A camera input to ranked grasps in one call: the files read (``hgc.io.camera_input``), the cloud
in the table frame (``hgc.perception.camera_cloud``), the objects (``hgc.perception.objects``) and
the evaluation's selection on them (``hgc.selection.cloud_selection``). ``hgc predict`` writes
what this returns; ``benchmarks.predict_capture`` times it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hgc.geometry.pinhole import Intrinsics
from hgc.hand import Hand
from hgc.io.camera_input import (
    AUTO_POSE,
    CameraInput,
    parse_intrinsics,
    read_camera_pose,
    read_color,
    read_depth,
    read_mask,
)
from hgc.perception.camera_cloud import CameraCloud, camera_cloud, parse_workspace
from hgc.perception.objects import cloud_labels
from hgc.selection.cloud_selection import CloudView, Selection, select_on_cloud
from hgc.selection.tiling import TiledPredictor


@dataclass(frozen=True)
class CameraGrasps:
    """What one camera input gave.

    depth: (H, W) float m. intrinsics: of it. color: (H, W, 3) uint8 or None. cloud: the
    sampled cloud, its pixels and the pose used. labels: (P,) int the object of each cloud
    point (-1 = none). source: where the labels came from. left_out: the clusters that are not
    objects on the table (``hgc.perception.objects.leave_out_non_objects``'s rows). selection:
    the ranked candidates, the picks and what the checks refused. seconds: per stage. tiles: the
    crops HGC-Net saw the workspace in (``hgc.selection.tiling``).
    """

    depth: np.ndarray
    intrinsics: Intrinsics
    color: np.ndarray | None
    cloud: CameraCloud
    labels: np.ndarray
    source: str
    left_out: list[dict]
    selection: Selection
    seconds: dict[str, float]
    tiles: int = 1


@dataclass(frozen=True)
class CameraFrames:
    """A camera input's files read and checked: depth (H, W) float m, its intrinsics, the given
    camera -> table pose (None: found from the depth), colour (H, W, 3) uint8 or None, the
    workspace mask (H, W) bool or None, the workspace rectangle (x0, y0, x1, y1) m or None."""

    depth: np.ndarray
    intrinsics: Intrinsics
    camera_pose: np.ndarray | None
    color: np.ndarray | None
    mask: np.ndarray | None
    workspace: tuple[float, float, float, float] | None


def read_camera(camera: CameraInput) -> CameraFrames:
    """Read and check every file of ``camera`` (before any model is loaded: a bad file stops at once).

    Raises: CameraInputError naming the input to change.
    """
    depth = read_depth(camera.depth, camera.depth_scale)
    return CameraFrames(
        depth, parse_intrinsics(camera.intrinsics, depth.shape[1], depth.shape[0]),
        None if str(camera.camera_pose) == AUTO_POSE else read_camera_pose(camera.camera_pose),
        read_color(camera.color, depth.shape) if camera.color else None,
        read_mask(camera.workspace_mask, depth.shape) if camera.workspace_mask else None,
        parse_workspace(camera.workspace) if camera.workspace else None)


def grasps_from_camera(cfg, camera: CameraInput, predictor, scorer, hand: Hand, seed: int = 0,
                       frames: CameraFrames | None = None) -> CameraGrasps:
    """The evaluation's selection on what ``camera`` saw.

    Args: cfg: the full config (``scenes`` shapes the cloud, ``segmentation`` the objects,
        ``selection`` the grasps). predictor, scorer: ``hgc.selection.methods.evaluation_predictor``
        / ``evaluation_scorer`` (loaded once by the caller, as a robot's process keeps them).
        seed: the point sample, the plane fit, the clusters' cuts and the sampler.
        frames: ``camera``'s files already read (:func:`read_camera`); None: read here.
    Raises: CameraInputError naming the input to change.
    """
    t0 = time.perf_counter()
    f = read_camera(camera) if frames is None else frames
    cc = camera_cloud(f.depth, f.intrinsics, f.camera_pose, cfg.scenes, seed, camera.centre, f.workspace, f.mask)
    t1 = time.perf_counter()
    labels, source, left_out = cloud_labels(cfg.segmentation, cc.points, cc.pixels, f.depth.shape, camera.segmentation,
                                            seed, camera.max_height, f.color, cc.context)
    t2 = time.perf_counter()
    tiled = TiledPredictor(predictor, cfg.scenes.crop_extent, cfg.scenes.points_per_view, seed) \
        if predictor is not None else None
    chosen = select_on_cloud(CloudView(cc.points, labels, cc.camera_pose, f"predict-{seed}"), tiled, scorer,
                             hand, cfg, obstacles=cc.context)  # no hand through a wall beyond the workspace
    t3 = time.perf_counter()
    return CameraGrasps(f.depth, f.intrinsics, f.color, cc, labels, source, left_out, chosen,
                        {"cloud": t1 - t0, "objects": t2 - t1, "selection": t3 - t2}, tiled.tiles if tiled else 0)
