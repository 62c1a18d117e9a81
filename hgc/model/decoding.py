"""Network outputs -> grasps: per-(point, type) poses, scores, and the ranked, NMS-ed set."""

from __future__ import annotations

import numpy as np
import torch

from hgc.grasps.encoding import BINS, DEPTH, GraspCodec
from hgc.grasps.grasp_set import GraspSet
from hgc.grasps.nms import pose_nms
from hgc.model.losses import quaternion_to_matrix


def graspable_scores(outputs: dict[str, torch.Tensor]) -> torch.Tensor:
    """(..., 5, 2) logits -> (..., 5) probability of the graspable class."""
    return torch.softmax(outputs["graspable"], dim=-1)[..., 1]


def _bin_and_residual(outputs: dict[str, torch.Tensor], name: str) -> tuple[np.ndarray, np.ndarray]:
    """Most likely bin (P,) and its residual (P,) of the rows in ``outputs[name_bin]`` (P, count)."""
    b = outputs[f"{name}_bin"].argmax(dim=-1)
    r = outputs[f"{name}_res"].gather(-1, b[..., None])[..., 0]
    return b.cpu().numpy(), r.float().cpu().numpy()


def decode_rows(rows: dict[str, torch.Tensor], codec: GraspCodec):
    """Decode P output rows (each field (P, width), one (point, type) per row).

    Returns: rotation (P, 3, 3), depth (P,) m, joints_normalized (P, 20) or None.
    """
    if "quaternion" in rows:
        R = quaternion_to_matrix(rows["quaternion"].double()).cpu().numpy()
    else:
        decoded = [_bin_and_residual(rows, spec.name) for spec in BINS[:3]]
        R = codec.decode_rotation_bins(np.stack([b for b, _ in decoded], 1), np.stack([r for _, r in decoded], 1))
    depth = DEPTH.decode(*_bin_and_residual(rows, "depth"))
    joints = rows["joints"].double().cpu().numpy() if "joints" in rows else None
    return R, depth, joints


def decode_grasps(outputs: dict[str, torch.Tensor], points: np.ndarray, codec: GraspCodec, min_score: float,
                  max_candidates: int, nms_distance: float, nms_angle: float) -> GraspSet:
    """The grasps of one cloud, best first, after pose-NMS.

    Args:
        outputs: HGC-Net outputs of one cloud, each (N, 5, width).
        points: (N, 3) float m, world: the cloud the outputs belong to.
        min_score: probability a (point, type) needs to be decoded; max_candidates: at most
            this many best-scored pairs are decoded and passed to NMS.
        nms_distance: m; nms_angle: rad.
    """
    scores = graspable_scores(outputs)  # (N, 5)
    flat = scores.reshape(-1)
    k = min(max_candidates, int((flat >= min_score).sum()))
    if k == 0:
        return GraspSet.empty()
    top = torch.topk(flat, k).indices
    n, c = top // scores.shape[1], top % scores.shape[1]
    rows = {name: v[n, c] for name, v in outputs.items()}
    R, depth, joints = decode_rows(rows, codec)
    n_np, c_np = n.cpu().numpy(), c.cpu().numpy()
    positions, quats, joints = codec.decode(np.asarray(points, float)[n_np], c_np, R, depth, joints)
    s = flat[top].float().cpu().numpy().astype(float)
    keep = pose_nms(positions, quats, s, c_np, nms_distance, nms_angle)
    return GraspSet(positions[keep], quats[keep], joints[keep], c_np[keep].astype(np.int64), s[keep],
                    n_np[keep].astype(np.int64))
