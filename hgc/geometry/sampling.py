"""Point sampling on meshes and point sets."""

from __future__ import annotations

import numpy as np
import trimesh


def farthest_point_indices(points: np.ndarray, k: int, start: int = 0) -> np.ndarray:
    """Greedy farthest-point sampling.

    Args:
        points: (N, 3) float, any frame.
        k: number of points to keep (clipped to N).
        start: index of the first point (the result is deterministic given it).
    Returns:
        (k,) int indices into ``points``, in selection order.
    """
    points = np.asarray(points, dtype=float)
    n = len(points)
    k = min(int(k), n)
    out = np.empty(k, dtype=int)
    dist = np.full(n, np.inf)
    cur = int(start)
    for i in range(k):
        out[i] = cur
        dist = np.minimum(dist, np.einsum("ij,ij->i", points - points[cur], points - points[cur]))
        cur = int(np.argmax(dist))
    return out


def farthest_point_indices_reference(points: np.ndarray, k: int, start: int = 0) -> np.ndarray:
    """Slow, obvious farthest-point sampling (the tests compare the fast one to it)."""
    chosen = [int(start)]
    for _ in range(min(k, len(points)) - 1):
        best, best_d = -1, -1.0
        for j, p in enumerate(points):
            d = min(float(np.sum((p - points[c]) ** 2)) for c in chosen)
            if d > best_d:
                best, best_d = j, d
        chosen.append(best)
    return np.array(chosen, dtype=int)


OVERSAMPLE = 20  # dense samples per kept point before farthest-point thinning


def even_surface_points(mesh: trimesh.Trimesh, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` evenly spread surface points with outward unit normals.

    Dense area-weighted samples, thinned by farthest-point sampling.

    Args:
        mesh: watertight triangle mesh (its frame is the output frame).
    Returns:
        points: (count, 3) float, m. normals: (count, 3) float, unit, outward (face normals).
    """
    n_dense = max(count * OVERSAMPLE, 1000)
    areas = mesh.area_faces
    faces = rng.choice(len(areas), size=n_dense, p=areas / areas.sum())
    tri = mesh.triangles[faces]  # (n, 3, 3)
    u, v = rng.random((2, n_dense))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    dense = tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
    keep = farthest_point_indices(dense, count, start=int(rng.integers(n_dense)))
    return dense[keep], mesh.face_normals[faces[keep]]
