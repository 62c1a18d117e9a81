"""Convex decomposition of a mesh into collision parts: CoACD, V-HACD or a single hull.

Only meshes without exact convex parts (the blob family, imported meshes, and families
whose exact parts exceed ``objects.max_convex_parts``) go through here. Every returned
part is the convex hull of what the library produced, so it is closed and convex whatever
the library's own output looks like. Both libraries run single-threaded with fixed seeds,
so the same mesh always gives the same parts.
"""

from __future__ import annotations

import numpy as np
import trimesh

from hgc.objects.shapes import MIN_PART_VOLUME, ShapeError, hull

METHODS = ("coacd", "vhacd", "hull")
# V-HACD voxel budget: 1e5 voxels decomposes a 1280-face blob in ~4 s on one core
# (the library default of 4e5 takes ~12 s for nearly the same parts).
VHACD_RESOLUTION = 100_000
# CoACD concavity threshold (its default); lower gives more, tighter parts.
COACD_THRESHOLD = 0.05
# A closed mesh whose convex hull exceeds its volume by at most this fraction is treated as
# convex: one hull part instead of a dozen slivers (box-like scans, near-convex blobs).
NEARLY_CONVEX = 0.01


class DecompositionError(RuntimeError):
    """The decomposition library failed or returned nothing usable."""


def _hulls(pieces: list[np.ndarray]) -> list[trimesh.Trimesh]:
    """Convex hulls of vertex sets ((N, 3) float, m), skipping empty or flat ones."""
    parts = []
    for v in pieces:
        if len(v) < 4:
            continue
        try:
            h = hull(v)
        except ShapeError:
            continue
        if h.volume > MIN_PART_VOLUME:
            parts.append(h)
    return parts


def _vhacd(mesh: trimesh.Trimesh, max_parts: int) -> list[np.ndarray]:
    from vhacdx import compute_vhacd

    # vhacdx takes VTK-style faces: [3, a, b, c, 3, ...]
    faces = np.column_stack([np.full(len(mesh.faces), 3), mesh.faces]).ravel().astype(np.uint32)
    out = compute_vhacd(np.asarray(mesh.vertices, dtype=np.float64), faces, maxConvexHulls=max_parts,
                        resolution=VHACD_RESOLUTION, asyncACD=False)  # async mode is not reproducible
    return [np.asarray(v, dtype=float) for v, _f in out]


def _coacd(mesh: trimesh.Trimesh, max_parts: int, seed: int) -> list[np.ndarray]:
    import coacd

    coacd.set_log_level("error")
    m = coacd.Mesh(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64))
    out = coacd.run_coacd(m, threshold=COACD_THRESHOLD, max_convex_hull=max_parts, seed=seed % (2**31))
    return [np.asarray(v, dtype=float) for v, _f in out]


def is_nearly_convex(mesh: trimesh.Trimesh) -> bool:
    """Closed and within NEARLY_CONVEX of its convex hull's volume."""
    if not mesh.is_watertight or mesh.volume <= 0:
        return False
    return bool(mesh.convex_hull.volume <= (1.0 + NEARLY_CONVEX) * mesh.volume)


def decompose(mesh: trimesh.Trimesh, method: str, max_parts: int, seed: int = 0) -> list[trimesh.Trimesh]:
    """Split a mesh into at most ``max_parts`` convex parts.

    Args:
        mesh: closed mesh, metres, any frame (parts come back in the same frame).
        method: "coacd", "vhacd" or "hull" (``objects.decomposition``).
        max_parts: upper bound on the number of parts (``objects.max_convex_parts``).
            A nearly convex closed mesh (see NEARLY_CONVEX) gets its hull as the only part.
        seed: CoACD's random seed (V-HACD and hull are deterministic without one).
    Returns:
        1..max_parts convex, watertight meshes.
    Raises:
        ValueError: unknown method (names the setting).
        DecompositionError: the library returned no usable part.
    """
    if method not in METHODS:
        raise ValueError(f"objects.decomposition: unknown method {method!r}; known: {', '.join(METHODS)}")
    if method == "hull" or max_parts == 1 or is_nearly_convex(mesh):
        return [hull(mesh.vertices)]
    try:
        pieces = _vhacd(mesh, max_parts) if method == "vhacd" else _coacd(mesh, max_parts, seed)
    except Exception as e:  # noqa: BLE001 - library errors (bad input meshes) become one error type
        raise DecompositionError(f"{method} failed: {type(e).__name__}: {e}") from e
    parts = _hulls(pieces)
    if not parts:
        raise DecompositionError(f"{method} returned no convex part with volume > {MIN_PART_VOLUME} m^3")
    if len(parts) > max_parts:  # V-HACD may exceed its budget by a part; keep the largest
        parts = sorted(parts, key=lambda p: -p.volume)[:max_parts]
    return parts


def cap_hull_vertices(part: trimesh.Trimesh, max_vertices: int) -> trimesh.Trimesh:
    """A convex part with at most ``max_vertices`` vertices (the part itself if it has fewer).

    Keeps the farthest-point subset of the hull's vertices (deterministic: it starts from
    the first vertex) and returns their hull, an inner approximation of the part. Measured
    on a 4 cm icosphere (642 vertices): 128 vertices stay within 1.0 mm of the surface
    (96% of the volume), 96 within 2.2 mm. Contact and FCL costs grow with the vertex
    count, so this keeps grasp trials fast for round objects.
    """
    if len(part.vertices) <= max_vertices:
        return part
    from hgc.geometry.sampling import farthest_point_indices

    keep = farthest_point_indices(np.asarray(part.vertices), max_vertices, start=0)
    return trimesh.convex.convex_hull(np.asarray(part.vertices)[keep])
