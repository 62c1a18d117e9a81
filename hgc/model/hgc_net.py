"""HGC-Net: a PointNet++ backbone and one head per grasp type (paper, section V).

Every point gets, for each of the 5 grasp types, the named outputs of :class:`HeadLayout`:
graspable logits (2), the wrist pose (bins + residuals of azimuth, elevation, in-plane angle
and depth; or a quaternion + depth bins), and optionally 20 normalized joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from hgc.grasps.encoding import AZIMUTH, DEPTH, ELEVATION, INPLANE, NUM_JOINTS
from hgc.hand.grasp_types import NUM_TYPES
from hgc.model.pointnet2 import PointNet2Backbone

HEIGHT_FEATURE_SCALE = 10.0  # the per-point input feature is 10 x height above the table (m), ~[0, 2]


@dataclass(frozen=True)
class HeadLayout:
    """Names and widths of one type's output channels, in order."""

    rotation: str = "bins"  # "bins" | "quaternion"
    joint_head: bool = True

    @property
    def fields(self) -> list[tuple[str, int]]:
        out = [("graspable", 2)]
        if self.rotation == "bins":
            for spec in (AZIMUTH, ELEVATION, INPLANE):
                out += [(f"{spec.name}_bin", spec.count), (f"{spec.name}_res", spec.count)]
        else:
            out.append(("quaternion", 4))
        out += [("depth_bin", DEPTH.count), ("depth_res", DEPTH.count)]
        if self.joint_head:
            out.append(("joints", NUM_JOINTS))
        return out

    @property
    def width(self) -> int:
        return sum(w for _, w in self.fields)

    def split(self, raw: torch.Tensor) -> dict[str, torch.Tensor]:
        """(..., width) -> {name: (..., field width)}."""
        out, start = {}, 0
        for name, w in self.fields:
            out[name] = raw[..., start:start + w]
            start += w
        return out


class TypeHeads(nn.Module):
    """One hidden layer shared by the types, then each type's own output layer.

    Channel-last linear layers with LayerNorm (per point: no statistics across views, so
    data-parallel training stays exact). The five output layers are stored as one
    ``Linear(hidden, 5 * out_per_type)``; rows ``c * out_per_type ...`` belong to type ``c``.
    Measured on the 2-core CPU for 20,000 points: 29 ms, against 200 ms for five separate
    two-layer heads (grouped 1x1 convolutions).
    """

    def __init__(self, in_channels: int, hidden: int, out_per_type: int):
        super().__init__()
        self.out_per_type = out_per_type
        self.net = nn.Sequential(nn.Linear(in_channels, hidden), nn.LayerNorm(hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, NUM_TYPES * out_per_type))

    def forward(self, feats: torch.Tensor) -> torch.Tensor:
        """feats: (B, N, C) float -> (B, N, 5, out_per_type) float."""
        B, N, _ = feats.shape
        return self.net(feats).view(B, N, NUM_TYPES, self.out_per_type)


class HGCNet(nn.Module):
    """Point-wise, per-type hand grasps from a point cloud in the world (table) frame."""

    def __init__(self, grouping: str = "msg", width: float = 1.0, head_width: int = 128,
                 rotation: str = "bins", joint_head: bool = True):
        super().__init__()
        self.layout = HeadLayout(rotation, joint_head)
        self.backbone = PointNet2Backbone(grouping=grouping, in_channels=1, width=width)
        self.heads = TypeHeads(self.backbone.out_channels, head_width, self.layout.width)

    @classmethod
    def from_config(cls, model_cfg) -> HGCNet:
        """From a :class:`hgc.config.ModelConfig`."""
        return cls(model_cfg.grouping, model_cfg.width, model_cfg.head_width, model_cfg.rotation,
                   model_cfg.joint_head)

    def forward(self, points: torch.Tensor) -> dict[str, torch.Tensor]:
        """points: (B, N, 3) float m, world frame -> {field: (B, N, 5, width)} raw outputs.

        ``quaternion`` is returned unit-normalized; every other field is raw (logits,
        residuals in bin widths, normalized joints).
        """
        height = HEIGHT_FEATURE_SCALE * points[..., 2:3]
        out = self.layout.split(self.heads(self.backbone(points, height)))
        if "quaternion" in out:
            out["quaternion"] = nn.functional.normalize(out["quaternion"], dim=-1)
        return out
