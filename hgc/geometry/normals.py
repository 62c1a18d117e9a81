"""Surface normals of an observed point cloud: PCA over each point's neighbours, turned to the camera."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

NORMAL_NEIGHBOURS = 16  # points of the local plane fit (~1 cm patch at 20k points per view)


def cloud_normals(points: np.ndarray, query: np.ndarray, viewpoint: np.ndarray, k: int = NORMAL_NEIGHBOURS,
                  tree: cKDTree | None = None) -> np.ndarray:
    """Unit normals at ``query`` points: the least-variance axis of their ``k`` nearest ``points``,
    oriented toward ``viewpoint`` (a seen surface faces its camera).

    Args: points: (N, 3) float m, the cloud the neighbours come from. query: (Q, 3) float m.
        viewpoint: (3,) float m, the camera's position (same frame). tree: a KD-tree of ``points``.
    Returns: (Q, 3) float unit.
    """
    points, query = np.asarray(points, dtype=float), np.asarray(query, dtype=float)
    if len(query) == 0:
        return np.zeros((0, 3))
    tree = tree if tree is not None else cKDTree(points)
    _, nb = tree.query(query, k=min(k, len(points)))
    nb = np.asarray(nb).reshape(len(query), -1)
    patch = points[nb] - points[nb].mean(axis=1, keepdims=True)  # (Q, k, 3)
    _, vecs = np.linalg.eigh(np.einsum("qki,qkj->qij", patch, patch))
    n = vecs[:, :, 0]  # eigenvector of the smallest eigenvalue
    flip = np.sum(n * (np.asarray(viewpoint, dtype=float) - query), axis=1) < 0
    n[flip] *= -1
    return n


def cloud_normals_reference(points: np.ndarray, query: np.ndarray, viewpoint: np.ndarray,
                            k: int = NORMAL_NEIGHBOURS) -> np.ndarray:
    """Slow :func:`cloud_normals`: neighbours by sorting all distances, an SVD per point."""
    points = np.asarray(points, dtype=float)
    out = []
    for q in np.asarray(query, dtype=float):
        nb = points[np.argsort(np.linalg.norm(points - q, axis=1), kind="stable")[:k]]
        n = np.linalg.svd(nb - nb.mean(axis=0))[2][-1]
        out.append(n if np.dot(n, np.asarray(viewpoint, dtype=float) - q) >= 0 else -n)
    return np.array(out).reshape(-1, 3)
