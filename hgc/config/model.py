"""The model section: HGC-Net and its decoding.

Every setting carries its meaning and range (``hgc settings model`` prints them).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from hgc.config.base import _Section


class ModelConfig(_Section):
    """HGC-Net (paper, section V): backbone size, heads and what prediction keeps."""

    # the network
    grouping: Literal["msg", "ssg"] = Field(
        "msg", description="PointNet++ grouping: msg (multi-scale, the paper's) or ssg (single-scale, the public "
        "code's)")
    width: float = Field(1.0, ge=0.1, le=4.0, description="multiplies every backbone MLP width")
    head_width: int = Field(128, ge=8, description="hidden width of the per-type heads")
    rotation: Literal["bins", "quaternion"] = Field(
        "bins", description="how the wrist orientation is predicted: bins (angle bins + residuals, the paper's) or "
        "quaternion (a quaternion trained with a geodesic loss, the ablation)")
    inplane_reference: Literal["transport", "elevation"] = Field(
        "transport", description="what the in-plane angle is measured from (hgc.grasps.encoding.inplane_reference): "
        "transport (the table's +y carried to the approach, defined at top-down; 9% of the positive labels lie "
        "within 15 deg of it) or elevation (d a / d el, older checkpoints)")
    joint_head: bool = Field(True, description="false: no joint head, the hand closes from the initial toward the "
                             "final preset (the ablation)")

    # decoding (prediction)
    min_score: float = Field(
        0.1, ge=0.0, lt=1.0, description="graspable probability a (point, type) needs to propose a grasp; not 0.5: "
        "with train.positive_weight 10 and ~0.5% positives a trained model's scores rarely pass 0.5 (top 1% of a test "
        "view: 0.14-0.63), and grasps are ranked by score anyway")
    max_candidates: int = Field(2000, ge=1, description="best-scored (point, type) pairs decoded before pose-NMS")
    top_bins: int = Field(
        1, ge=1, le=4, description="bins decoded per (point, type) for the in-plane angle and for the depth: 1 = the "
        "most likely of each (the paper's); k = the k x k best pairs, each scored by the graspable probability "
        "times the two bins' probabilities relative to the best ones (pose-NMS then merges near ones)")
    nms_distance: float = Field(0.03, ge=0.0, description="m, pose-NMS position radius (paper: 3 cm)")
    nms_angle: float = Field(30.0, ge=0.0, le=180.0, description="deg, pose-NMS orientation radius (paper: 30 deg)")
