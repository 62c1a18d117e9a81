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


@dataclass(frozen=True)
class CameraGrasps:
    """What one camera input gave.

    depth: (H, W) float m. intrinsics: of it. color: (H, W, 3) uint8 or None. cloud: the
    sampled cloud, its pixels and the pose used. labels: (P,) int the object of each cloud
    point (-1 = none). source: where the labels came from. left_out: the clusters that are not
    objects on the table (``hgc.perception.objects.leave_out_non_objects``'s rows). selection:
    the ranked candidates, the picks and what the checks refused. seconds: per stage.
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


def grasps_from_camera(cfg, camera: CameraInput, predictor, scorer, hand: Hand, seed: int = 0) -> CameraGrasps:
    """The evaluation's selection on what ``camera`` saw.

    Args: cfg: the full config (``scenes`` shapes the cloud, ``evaluate`` the objects and the
        selection). predictor, scorer: ``hgc.selection.methods.evaluation_predictor`` /
        ``evaluation_scorer`` (loaded once by the caller, as a robot's process keeps them).
        seed: the point sample, the plane fit, the clusters' cuts and the sampler.
    Raises: CameraInputError naming the input to change.
    """
    t0 = time.perf_counter()
    depth = read_depth(camera.depth, camera.depth_scale)
    intr = parse_intrinsics(camera.intrinsics, depth.shape[1], depth.shape[0])
    given = None if str(camera.camera_pose) == AUTO_POSE else read_camera_pose(camera.camera_pose)
    color = read_color(camera.color, depth.shape) if camera.color else None
    mask = read_mask(camera.workspace_mask, depth.shape) if camera.workspace_mask else None
    rect = parse_workspace(camera.workspace) if camera.workspace else None
    cc = camera_cloud(depth, intr, given, cfg.scenes, seed, camera.centre, rect, mask)
    t1 = time.perf_counter()
    labels, source, left_out = cloud_labels(cfg.evaluate, cc.points, cc.pixels, depth.shape, camera.segmentation, seed,
                                            camera.max_height)
    t2 = time.perf_counter()
    chosen = select_on_cloud(CloudView(cc.points, labels, cc.camera_pose, f"predict-{seed}"), predictor, scorer,
                             hand, cfg)
    t3 = time.perf_counter()
    return CameraGrasps(depth, intr, color, cc, labels, source, left_out, chosen,
                        {"cloud": t1 - t0, "objects": t2 - t1, "selection": t3 - t2})
