"""Farthest-point sampling of batched point clouds (the centres of a PointNet++ level).

Two implementations give the same kind of result, picked by the tensor's device:

- CPU: ``fpsample``'s bucket FPS ("QuickFPS", a KD-tree over buckets of points), one batch
  element at a time. It is exact FPS, but in fpsample 1.0.2 ``start_idx`` indexes the
  library's internal KD-ordered copy of the cloud, so the first sample is a deterministic
  function of the cloud rather than point 0 (see :func:`farthest_point_sample`).
- any other device (CUDA): :func:`_fps_torch`, ``k`` vectorised min-distance updates over
  the whole batch, starting at point 0.

:func:`farthest_point_sample_reference` is the slow, obvious version the tests compare to.
"""

from __future__ import annotations

import math

import fpsample
import numpy as np
import torch
from torch import Tensor

# Bucket FPS's KD-tree height h (buckets of 2**h points). fpsample's docs: h=3 for small
# clouds, 5-7 medium, 9 large. Measured on this 2-core CPU (20k -> 1024: h=6 is 4.7 ms,
# h=3 7.2 ms, h=9 10 ms; 1k -> 256: h=3 best), the best h is about log2(N) - 8.
_FPS_HEIGHT_OFFSET = 8
_FPS_MIN_HEIGHT = 3
_FPS_MAX_HEIGHT = 9
# Below this many points the bucket tree is pointless (and needs 2**h <= N): use torch.
_FPS_MIN_POINTS_FOR_BUCKETS = 16


def _use_fpsample(t: Tensor) -> bool:
    return t.device.type == "cpu"


def _check_k(xyz: Tensor, k: int) -> None:
    if xyz.dim() != 3 or xyz.shape[-1] != 3:
        raise ValueError(f"farthest_point_sample: xyz must be (B, N, 3), got {tuple(xyz.shape)}")
    n = xyz.shape[1]
    if k < 1 or k > n:
        raise ValueError(
            f"farthest_point_sample: cannot pick k={k} distinct points from a cloud of N={n}; "
            "ask for 1 <= k <= N (PointNet2Backbone uses min(num_centers, N))"
        )


def _bucket_height(n: int) -> int:
    """KD-tree height for fpsample's bucket FPS on a cloud of ``n`` points (2**h <= n)."""
    h = round(math.log2(n)) - _FPS_HEIGHT_OFFSET
    return max(1, min(max(_FPS_MIN_HEIGHT, min(h, _FPS_MAX_HEIGHT)), int(math.floor(math.log2(n)))))


def _fps_torch(xyz: Tensor, k: int) -> Tensor:
    """Iterative FPS over the whole batch on ``xyz``'s device; first sample is point 0.

    Args:
        xyz: (B, N, 3) float, metres, any frame.
        k: number of samples, 1 <= k <= N.
    Returns:
        (B, k) int64 indices into N, in selection order, distinct within each row (a
        chosen point is never chosen again, even among duplicate points); ties go to the
        lowest index.
    """
    _check_k(xyz, k)
    b, n, _ = xyz.shape
    xyz = xyz.detach()
    out = torch.zeros(b, k, dtype=torch.long, device=xyz.device)
    # Squared distance of every point to its nearest chosen sample; -1 marks chosen points.
    min_d2 = torch.full((b, n), float("inf"), dtype=xyz.dtype, device=xyz.device)
    cur = torch.zeros(b, 1, dtype=torch.long, device=xyz.device)
    for i in range(k):
        out[:, i : i + 1] = cur
        centre = torch.gather(xyz, 1, cur.unsqueeze(-1).expand(b, 1, 3))  # (B, 1, 3)
        d2 = ((xyz - centre) ** 2).sum(-1)  # (B, N)
        torch.minimum(min_d2, d2, out=min_d2)
        min_d2.scatter_(1, cur, -1.0)
        cur = min_d2.argmax(dim=1, keepdim=True)
    return out


def _fps_bucket_cpu(xyz: Tensor, k: int) -> Tensor:
    """fpsample's bucket FPS, one batch element at a time (CPU tensors only).

    Same contract as :func:`_fps_torch` except the first sample, which fpsample chooses
    (deterministically, from the cloud). A row whose result repeats an index (bucket FPS
    does on clouds with duplicate points) is redone with :func:`_fps_torch`.
    """
    _check_k(xyz, k)
    b, n, _ = xyz.shape
    if n < _FPS_MIN_POINTS_FOR_BUCKETS:
        return _fps_torch(xyz, k)
    pts = xyz.detach().to(torch.float32).numpy()
    h = _bucket_height(n)
    rows = []
    for i in range(b):
        idx = fpsample.bucket_fps_kdline_sampling(pts[i], k, h=h, start_idx=0).astype(np.int64)
        if np.unique(idx).size != k:
            idx = _fps_torch(xyz[i : i + 1], k)[0].numpy()
        rows.append(idx)
    return torch.from_numpy(np.stack(rows))


def farthest_point_sample(xyz: Tensor, k: int) -> Tensor:
    """Farthest-point sampling: ``k`` well-spread points of each cloud.

    Args:
        xyz: (B, N, 3) float, metres, any frame; CPU or CUDA.
        k: number of samples, 1 <= k <= N (``ValueError`` otherwise; k == N returns a
            permutation of all points).
    Returns:
        (B, k) int64 indices into N on ``xyz``'s device, in selection order, distinct per
        row. Deterministic: the same cloud gives the same indices. Exact greedy FPS; the
        first sample is point 0 on non-CPU devices, and on CPU the point fpsample's bucket
        FPS starts from (fpsample 1.0.2 maps ``start_idx`` through its KD ordering), so CPU
        and CUDA runs pick equally spread but not identical centres.
    """
    _check_k(xyz, k)
    if _use_fpsample(xyz):
        return _fps_bucket_cpu(xyz, k)
    return _fps_torch(xyz, k)


def farthest_point_sample_reference(xyz: Tensor, k: int, start: Tensor | None = None) -> Tensor:
    """Slow, obvious FPS (python loops) that the tests compare the fast versions to.

    Args:
        xyz: (B, N, 3) float, metres.
        k: number of samples, 1 <= k <= N.
        start: (B,) int64 first index per cloud; default all 0.
    Returns:
        (B, k) int64 on ``xyz``'s device: each next sample is the not-yet-chosen point with
        the largest squared distance to its nearest chosen sample (lowest index on ties).
    """
    _check_k(xyz, k)
    b, n, _ = xyz.shape
    rows = []
    for i in range(b):
        pts = xyz[i].detach().cpu()
        chosen = [0 if start is None else int(start[i])]
        nearest = torch.full((n,), float("inf"), dtype=pts.dtype)
        while len(chosen) < k:
            nearest = torch.minimum(nearest, ((pts - pts[chosen[-1]]) ** 2).sum(-1))
            taken, values = set(chosen), nearest.tolist()
            best, best_d = -1, -1.0
            for j in range(n):
                if j not in taken and values[j] > best_d:
                    best, best_d = j, values[j]
            chosen.append(best)
        rows.append(chosen)
    return torch.tensor(rows, dtype=torch.long, device=xyz.device)
