"""PointNet++ backbone (Qi et al. 2017): set abstraction, global abstraction, feature
propagation, and the 3-level HGC-Net backbone built from them.

All tensors are channel-last: points (B, N, 3) in metres, features (B, N, C). The same
code runs on CPU and CUDA; :mod:`hgc.model.sampling` and :mod:`hgc.model.grouping` pick
their paths by device. Two exact algebraic shortcuts keep the CPU forward fast, each with
an obvious ``forward_reference`` beside it that the tests compare to:

- set abstraction: the first linear layer of the grouped input
  ``[(p_j - c) / r, f_j]`` is ``W_x p_j / r + W_f f_j - W_x c / r``, so it is evaluated once
  per point and per centre and then gathered, instead of once per (centre, neighbour);
- feature propagation: interpolation is linear with weights summing to 1, so the first
  layer's coarse half is applied at the coarse points before interpolating.

Normalization is :class:`ViewNorm`: batch normalization whose training statistics are
taken per view (over a view's points), so a view's output does not depend on the other
views of its batch and a batch split over processes (torch.distributed) trains exactly
like one process. In eval mode it is folded into the preceding linear layer on the fly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hgc.model.grouping import ball_query_multi, gather_points, interpolate, three_nn_weights
from hgc.model.sampling import farthest_point_sample

# `width` multiplies every MLP width; no layer gets narrower than this.
MIN_LAYER_WIDTH = 8


@dataclass(frozen=True)
class SALevel:
    """One set-abstraction level: centres, and per scale a radius (m), neighbours, MLP."""

    num_centers: int
    radii: tuple[float, ...]
    num_neighbours: tuple[int, ...]
    mlps: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class BackboneLayout:
    """Level tables: SA levels fine to coarse, the global MLP, FP MLPs coarse to fine."""

    sa: tuple[SALevel, ...]
    global_mlp: tuple[int, ...]
    # fp[i] propagates onto the (len(sa) - 1 - i)-th SA level's points; the last onto the
    # input points. Output widths 256, 256, 128, 128 (HGC-Net).
    fp: tuple[tuple[int, ...], ...]


_FP_MLPS = ((256, 256), (256, 256), (128, 128), (128, 128))

# Multi-scale grouping, radii for table-top clutter clouds in metres (objects 3-25 cm).
MSG_LAYOUT = BackboneLayout(
    sa=(
        SALevel(1024, (0.02, 0.05), (16, 32), ((32, 32, 64), (32, 32, 64))),
        SALevel(256, (0.05, 0.1), (16, 32), ((64, 64, 128), (64, 64, 128))),
        SALevel(64, (0.1, 0.2), (16, 32), ((128, 128, 256), (128, 128, 256))),
    ),
    global_mlp=(256, 512),
    fp=_FP_MLPS,
)

# Single-scale grouping, as in the paper's public code.
SSG_LAYOUT = BackboneLayout(
    sa=(
        SALevel(1024, (0.1,), (32,), ((32, 32, 64),)),
        SALevel(256, (0.2,), (64,), ((64, 64, 128),)),
        SALevel(64, (0.4,), (128,), ((128, 128, 256),)),
    ),
    global_mlp=(256, 512),
    fp=_FP_MLPS,
)

LAYOUTS = {"msg": MSG_LAYOUT, "ssg": SSG_LAYOUT}


class ViewNorm(nn.BatchNorm1d):
    """Batch normalization with per-view statistics in training; running statistics in eval.

    Training: x (B, ..., C) is normalized by each view's own mean and variance over all of
    its points (dims 1..-2), then scaled and shifted; the running mean / variance track the
    views' average statistics (used in eval, where :class:`SharedMLP` folds them in). The
    update is linear in the batch's statistics, so averaging the running buffers of
    data-parallel processes (``hgc.train.distributed.average_buffers``) gives exactly the
    one-process buffers.
    """

    def forward(self, x: Tensor) -> Tensor:
        if not self.training:
            shape = x.shape
            return F.batch_norm(x.reshape(-1, shape[-1]), self.running_mean, self.running_var, self.weight,
                                self.bias, False, 0.0, self.eps).reshape(shape)
        # One fused batch_norm call per view (1.3x the cost of one call over the whole
        # batch; per-view statistics by hand cost 4x). With momentum 1 the call writes the
        # view's mean and unbiased variance into the buffers it is given, at no extra cost.
        # unbind (not indexing): its backward is one stack, not a zero-filled copy per view.
        C = x.shape[-1]
        stats = torch.zeros(2, x.shape[0], C, dtype=x.dtype, device=x.device)
        views = [F.batch_norm(v.reshape(-1, C), stats[0, i], stats[1, i], self.weight, self.bias, True, 1.0, self.eps)
                 for i, v in enumerate(x.unbind(0))]
        with torch.no_grad():  # running statistics: one linear update per batch with the views' mean
            self.running_mean.lerp_(stats[0].mean(dim=0), self.momentum)
            self.running_var.lerp_(stats[1].mean(dim=0), self.momentum)
            self.num_batches_tracked += 1
        return torch.stack(views).reshape(x.shape)


class SharedMLP(nn.Module):
    """Per-point MLP over the last axis: (Linear without bias, ViewNorm, ReLU) per layer.

    Args:
        in_channels: input width C_in.
        widths: output width of each layer.
    """

    def __init__(self, in_channels: int, widths: Sequence[int]):
        super().__init__()
        if not widths:
            raise ValueError("SharedMLP: widths must name at least one layer")
        sizes = [in_channels, *widths]
        self.linears = nn.ModuleList(nn.Linear(a, b, bias=False) for a, b in zip(sizes[:-1], sizes[1:], strict=True))
        self.norms = nn.ModuleList(ViewNorm(b) for b in widths)
        self.out_channels = int(widths[-1])

    def effective(self, i: int) -> tuple[Tensor, Tensor | None]:
        """Layer ``i``'s (weight (C_out, C_in), bias (C_out,) or None) before :meth:`activate`.

        Training: the raw weight, no bias (BatchNorm follows). Eval: BatchNorm folded in.
        """
        w = self.linears[i].weight
        if self.training:
            return w, None
        bn = self.norms[i]
        scale = bn.weight * torch.rsqrt(bn.running_var + bn.eps)
        return w * scale.unsqueeze(1), bn.bias - bn.running_mean * scale

    def activate(self, i: int, pre: Tensor) -> Tensor:
        """BatchNorm (training only; folded otherwise) and ReLU of layer ``i``: (..., C) -> (..., C)."""
        if self.training:
            return torch.relu_(self.norms[i](pre))  # in place: no backward here needs the norm's output
        return torch.relu_(pre)

    def forward(self, x: Tensor, start: int = 0) -> Tensor:
        """(..., C_in) -> (..., widths[-1]); ``start`` > 0 skips the first layers (x is then
        the activation of layer ``start - 1``)."""
        for i in range(start, len(self.linears)):
            w, b = self.effective(i)
            x = self.activate(i, F.linear(x, w, b))
        return x

    def forward_from_pre(self, pre: Tensor) -> Tensor:
        """Finish the MLP from layer 0's pre-activation ``F.linear(x, *effective(0))``."""
        return self.forward(self.activate(0, pre), start=1)


def max_pool(x: Tensor, dim: int, keepdim: bool = False) -> Tensor:
    """Maximum over ``dim``. ``amax`` when no gradient is needed (10x faster forward);
    otherwise ``max`` with indices, whose backward is a scatter (2.5x faster on CPU than
    ``amax``'s, which compares every element with the maximum)."""
    if torch.is_grad_enabled() and x.requires_grad:
        return x.max(dim=dim, keepdim=keepdim).values
    return x.amax(dim=dim, keepdim=keepdim)


def _check_points(name: str, xyz: Tensor, feats: Tensor | None, in_channels: int) -> None:
    if xyz.dim() != 3 or xyz.shape[-1] != 3:
        raise ValueError(f"{name}: xyz must be (B, N, 3), got {tuple(xyz.shape)}")
    c = 0 if feats is None else feats.shape[-1]
    if c != in_channels or (feats is not None and feats.shape[:2] != xyz.shape[:2]):
        got = None if feats is None else tuple(feats.shape)
        raise ValueError(f"{name}: feats must be (B, N, {in_channels}) (in_channels), got {got}")


class SetAbstraction(nn.Module):
    """Multi-scale grouping set abstraction (one radius = single scale).

    Args:
        num_centers: centres M picked by FPS (min(M, N) on smaller clouds).
        radii: ball radius per scale, metres.
        num_neighbours: neighbours per centre per scale.
        mlps: shared MLP widths per scale; scale s outputs ``mlps[s][-1]`` channels.
        in_channels: width C of the input features (0: none).
    """

    def __init__(self, num_centers: int, radii: Sequence[float], num_neighbours: Sequence[int],
                 mlps: Sequence[Sequence[int]], in_channels: int):  # fmt: skip
        super().__init__()
        if not len(radii) == len(num_neighbours) == len(mlps) >= 1:
            raise ValueError("SetAbstraction: radii, num_neighbours and mlps need one entry per scale")
        self.num_centers = int(num_centers)
        self.radii = tuple(float(r) for r in radii)
        self.num_neighbours = tuple(int(k) for k in num_neighbours)
        self.in_channels = int(in_channels)
        self.mlps = nn.ModuleList(SharedMLP(3 + in_channels, widths) for widths in mlps)
        self.out_channels = sum(m.out_channels for m in self.mlps)

    @torch.no_grad()
    def _centres(self, xyz: Tensor) -> Tensor:
        return gather_points(xyz, farthest_point_sample(xyz, min(self.num_centers, xyz.shape[1])))

    def forward(self, xyz: Tensor, feats: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """Args: xyz (B, N, 3) float metres; feats (B, N, in_channels) or None.

        Returns: new_xyz (B, M, 3) metres (points of ``xyz``), new_feats (B, M, out_channels).
        """
        _check_points("SetAbstraction", xyz, feats, self.in_channels)
        n = xyz.shape[1]
        new_xyz = self._centres(xyz)
        # Subtracted from all coordinates before the precomputed first layer: cancels out
        # exactly, but keeps W_x p / r small (less float32 cancellation) far from the origin.
        origin = xyz.detach().mean(dim=1, keepdim=True)
        groups = ball_query_multi(xyz, new_xyz, self.radii, self.num_neighbours)  # (B, M, k) each
        out = []
        for r, k, mlp, idx in zip(self.radii, self.num_neighbours, self.mlps, groups, strict=True):
            w, b = mlp.effective(0)
            if feats is not None and n < idx.shape[1] * k:
                w_xyz, w_feat = w[:, :3], w[:, 3:]
                per_point = F.linear((xyz - origin) / r, w_xyz) + F.linear(feats, w_feat)  # (B, N, C1)
                per_centre = F.linear((new_xyz - origin) / r, w_xyz)  # (B, M, C1)
                if b is not None:
                    per_centre = per_centre - b
                pre = gather_points(per_point, idx) - per_centre.unsqueeze(2)
            else:
                pre = F.linear(self._grouped(xyz, new_xyz, feats, idx, r), w, b)
            out.append(max_pool(mlp.forward_from_pre(pre), dim=2))
        return new_xyz, torch.cat(out, dim=-1)

    @staticmethod
    def _grouped(xyz: Tensor, new_xyz: Tensor, feats: Tensor | None, idx: Tensor, r: float) -> Tensor:
        """Grouped MLP input (B, M, k, 3 + C): neighbour offsets / r, neighbour features."""
        rel = (gather_points(xyz, idx) - new_xyz.unsqueeze(2)) / r
        return rel if feats is None else torch.cat([rel, gather_points(feats, idx)], dim=-1)

    def forward_reference(self, xyz: Tensor, feats: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """Obvious version of :meth:`forward` (group, concatenate, MLP, max-pool), same output."""
        new_xyz = self._centres(xyz)
        groups = ball_query_multi(xyz, new_xyz, self.radii, self.num_neighbours)
        out = []
        for r, mlp, idx in zip(self.radii, self.mlps, groups, strict=True):
            grouped = self._grouped(xyz, new_xyz, feats, idx, r)
            out.append(max_pool(mlp(grouped), dim=2))
        return new_xyz, torch.cat(out, dim=-1)


class GlobalAbstraction(nn.Module):
    """All points as one group: MLP over [xyz - centroid, feats], max-pool.

    Args:
        in_channels: feature width C.
        widths: MLP widths; outputs ``widths[-1]`` channels.
    """

    def __init__(self, in_channels: int, widths: Sequence[int]):
        super().__init__()
        self.in_channels = int(in_channels)
        self.mlp = SharedMLP(3 + in_channels, widths)
        self.out_channels = self.mlp.out_channels

    def forward(self, xyz: Tensor, feats: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """Args: xyz (B, N, 3) metres; feats (B, N, C) or None.

        Returns: centroid (B, 1, 3) metres (mean of ``xyz``), global feature (B, 1, out_channels).
        """
        _check_points("GlobalAbstraction", xyz, feats, self.in_channels)
        centroid = xyz.mean(dim=1, keepdim=True)
        x = xyz - centroid
        if feats is not None:
            x = torch.cat([x, feats], dim=-1)
        return centroid, max_pool(self.mlp(x), dim=1, keepdim=True)


class FeaturePropagation(nn.Module):
    """Interpolate coarse features onto fine points, concatenate skip features, MLP.

    Args:
        coarse_channels: width of the coarse features.
        skip_channels: width of the fine level's own (skip) features (0: none).
        widths: MLP widths; outputs ``widths[-1]`` channels.
    """

    def __init__(self, coarse_channels: int, skip_channels: int, widths: Sequence[int]):
        super().__init__()
        self.coarse_channels, self.skip_channels = int(coarse_channels), int(skip_channels)
        self.mlp = SharedMLP(coarse_channels + skip_channels, widths)
        self.out_channels = self.mlp.out_channels

    @staticmethod
    def _interpolate(xyz_fine: Tensor, xyz_coarse: Tensor, feats_coarse: Tensor) -> Tensor:
        b, n = xyz_fine.shape[:2]
        if xyz_coarse.shape[1] == 1:  # a single coarse point: broadcast
            return feats_coarse.expand(b, n, feats_coarse.shape[-1])
        return interpolate(feats_coarse, *three_nn_weights(xyz_fine, xyz_coarse))

    def forward(self, xyz_fine: Tensor, xyz_coarse: Tensor, feats_coarse: Tensor, feats_fine: Tensor | None = None):
        """xyz_fine (B, N, 3) metres, xyz_coarse (B, M, 3) metres same frame, feats_coarse
        (B, M, coarse_channels), feats_fine (B, N, skip_channels) or None -> (B, N, out_channels)."""
        _check_points("FeaturePropagation", xyz_fine, feats_fine, self.skip_channels)
        w, b = self.mlp.effective(0)
        c = self.coarse_channels
        pre = self._interpolate(xyz_fine, xyz_coarse, F.linear(feats_coarse, w[:, :c]))
        if feats_fine is not None:
            pre = pre + F.linear(feats_fine, w[:, c:], b)
        elif b is not None:
            pre = pre + b
        return self.mlp.forward_from_pre(pre)

    def forward_reference(self, xyz_fine, xyz_coarse, feats_coarse, feats_fine=None) -> Tensor:
        """Obvious version of :meth:`forward` (interpolate, concatenate, MLP), same output."""
        x = self._interpolate(xyz_fine, xyz_coarse, feats_coarse)
        if feats_fine is not None:
            x = torch.cat([x, feats_fine], dim=-1)
        return self.mlp(x)


class PointNet2Backbone(nn.Module):
    """3 set-abstraction levels, a global level and 4 feature-propagation levels.

    Args:
        grouping: "msg" (multi-scale, :data:`MSG_LAYOUT`) or "ssg" (:data:`SSG_LAYOUT`).
        in_channels: width of per-point input features (0: coordinates only).
        width: multiplies every MLP width (rounded, at least :data:`MIN_LAYER_WIDTH`).

    The last FP level's skip input is [xyz (world frame, metres), input features], so the
    per-point output sees each point's own position. ``out_channels`` is the output width.
    """

    def __init__(self, grouping: str = "msg", in_channels: int = 0, width: float = 1.0):
        super().__init__()
        if grouping not in LAYOUTS:
            raise ValueError(f"PointNet2Backbone: grouping must be one of {sorted(LAYOUTS)}, got {grouping!r}")
        layout = LAYOUTS[grouping]

        def scaled(widths: Sequence[int]) -> list[int]:
            return [max(MIN_LAYER_WIDTH, round(c * width)) for c in widths]

        self.grouping, self.in_channels = grouping, int(in_channels)
        self.sa = nn.ModuleList()
        channels = [self.in_channels]
        for level in layout.sa:
            sa = SetAbstraction(
                level.num_centers, level.radii, level.num_neighbours, [scaled(m) for m in level.mlps], channels[-1]
            )
            self.sa.append(sa)
            channels.append(sa.out_channels)
        self.global_level = GlobalAbstraction(channels[-1], scaled(layout.global_mlp))
        self.fp = nn.ModuleList()
        coarse = self.global_level.out_channels
        skips = [*channels[:0:-1], 3 + self.in_channels]  # SA3, SA2, SA1, input level
        for skip, widths in zip(skips, layout.fp, strict=True):
            self.fp.append(FeaturePropagation(coarse, skip, scaled(widths)))
            coarse = self.fp[-1].out_channels
        self.out_channels = coarse

    def forward(self, xyz: Tensor, feats: Tensor | None = None) -> Tensor:
        """Args: xyz (B, N, 3) float32 metres (world frame); feats (B, N, in_channels) or None.

        Returns: (B, N, out_channels) per-point features.
        """
        _check_points("PointNet2Backbone", xyz, feats, self.in_channels)
        # Input level's skip features: [xyz, input features].
        levels = [(xyz, xyz if feats is None else torch.cat([xyz, feats], dim=-1))]
        x = feats
        for sa in self.sa:
            new_xyz, x = sa(levels[-1][0], x)
            levels.append((new_xyz, x))
        coarse_xyz, x = self.global_level(*levels[-1])
        for fp, (level_xyz, skip) in zip(self.fp, reversed(levels), strict=True):
            x = fp(level_xyz, coarse_xyz, x, skip)
            coarse_xyz = level_xyz
        return x
