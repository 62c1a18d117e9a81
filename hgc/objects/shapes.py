"""Convex building blocks for the procedural families, and their exact union.

Every procedural object is defined as a union of convex hulls of point sets. The hulls are
the object's exact convex collision parts and their union (computed with manifold3d) is
its visual mesh, so the two never disagree. All coordinates are metres in the object's
construction frame (z up); the builder moves the origin to the centre of mass afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import trimesh
from trimesh.convex import convex_hull

# Parts thinner than this (m^3) are numerical slivers, not geometry.
MIN_PART_VOLUME = 1e-10
# Hull input points are snapped to this grid (m) and de-duplicated: near-coincident points
# (e.g. at a boxy superquadric's edges) make qhull emit zero-area facets.
HULL_GRID_DECIMALS = 6
# Neighbouring parts overlap by this much (m) so manifold fuses them; exactly touching
# solids would be kept as separate shells with an internal membrane.
FUSE_OVERLAP = 2e-4


@dataclass
class FamilyShape:
    """What a family function returns.

    Attributes:
        mesh: watertight mesh, metres, construction frame.
        parts: exact convex parts whose union is ``mesh``, or None when the shape has no
            exact decomposition (then the builder decomposes ``mesh``).
        params: the drawn shape parameters (plain floats/ints/strings), kept in meta.json.
    """

    mesh: trimesh.Trimesh
    parts: list[trimesh.Trimesh] | None
    params: dict[str, Any] = field(default_factory=dict)


class ShapeError(RuntimeError):
    """A family produced geometry that is not a valid solid (a bug, not a user error)."""


def hull(points: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of a point set.

    Args:
        points: (N, 3) float, metres, N >= 4 and not coplanar.
    Returns:
        A watertight convex mesh with outward normals.
    """
    pts = np.unique(np.round(np.asarray(points, dtype=float), HULL_GRID_DECIMALS), axis=0)
    h = convex_hull(pts)
    if not h.is_watertight or h.volume <= MIN_PART_VOLUME:
        raise ShapeError(f"degenerate convex hull of {len(points)} points (volume {h.volume:.3g} m^3)")
    return h


def union(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Exact union of solids with manifold3d; a single part is returned as a copy."""
    if len(parts) == 1:
        out = parts[0].copy()
    else:
        out = trimesh.boolean.union(parts, engine="manifold")
    if not out.is_watertight or out.volume <= 0:
        raise ShapeError(f"union of {len(parts)} parts is not a closed solid")
    if out.body_count != 1:
        raise ShapeError(f"union of {len(parts)} parts has {out.body_count} separate shells; parts must overlap")
    return out


def convex_shape(points: np.ndarray, params: dict[str, Any]) -> FamilyShape:
    """A single convex part: the hull of ``points`` ((N, 3) float, metres) is mesh and part."""
    h = hull(points)
    return FamilyShape(mesh=h, parts=[h.copy()], params=params)


def union_shape(parts: list[trimesh.Trimesh], params: dict[str, Any]) -> FamilyShape:
    """Several convex parts and their union as the mesh."""
    return FamilyShape(mesh=union(parts), parts=[p.copy() for p in parts], params=params)


def circle(n: int, radius: float, z: float = 0.0, phase: float = 0.0) -> np.ndarray:
    """(n, 3) float points of a regular n-gon of circumradius ``radius`` at height ``z``."""
    a = phase + np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(n, z)])


def revolve(r: np.ndarray, z: np.ndarray, n_sides: int) -> np.ndarray:
    """Points of a profile revolved about the z axis.

    Args:
        r: (K,) float radii, metres (0 allowed: one point on the axis).
        z: (K,) float heights, metres.
        n_sides: number of angular samples.
    Returns:
        (M, 3) float points.
    """
    rings = [circle(n_sides, ri, zi) if ri > 0 else np.array([[0.0, 0.0, zi]]) for ri, zi in zip(r, z, strict=True)]
    return np.vstack(rings)


def sector_points(r: np.ndarray, z: np.ndarray, a0: float, a1: float, n: int) -> np.ndarray:
    """A profile revolved over the angle range [a0, a1] (radians) with ``n`` >= 2 samples.

    Args:
        r, z: (K,) float profile radii and heights, metres.
    Returns:
        (K * n, 3) float points.
    """
    a = np.linspace(a0, a1, n)
    rr = np.repeat(np.asarray(r, dtype=float)[:, None], n, axis=1)
    zz = np.repeat(np.asarray(z, dtype=float)[:, None], n, axis=1)
    return np.stack([rr * np.cos(a), rr * np.sin(a), zz], axis=-1).reshape(-1, 3)


def _disc(center: np.ndarray, normal: np.ndarray, up: np.ndarray, radius: float, n: int) -> np.ndarray:
    """(n, 3) points of a circle of ``radius`` about ``center`` in the plane with ``normal``."""
    u = up - normal * float(up @ normal)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return center + radius * (np.cos(a)[:, None] * u + np.sin(a)[:, None] * v)


def tube_parts(centers: np.ndarray, radii: np.ndarray, up: np.ndarray, n_sides: int = 16,
               closed: bool = False, tips: tuple[float, float] = (0.0, 0.0),
               overlap: float = FUSE_OVERLAP) -> list[trimesh.Trimesh]:
    """Convex segments of a tube swept along a planar polyline, with mitred joints.

    Segment i is the hull of the cross-section discs at joints i and i+1; each joint's disc
    lies in the bisector plane of its two segments, so neighbours share it exactly and the
    union is a closed tube.

    Args:
        centers: (K, 3) float joint positions, metres (K >= 2; for ``closed`` the last joint
            connects back to the first).
        radii: (K,) float tube radius at each joint, metres.
        up: (3,) float unit normal of the polyline's plane (fixes the disc orientation).
        n_sides: polygon sides of each cross-section.
        closed: a ring (torus) instead of an open tube.
        tips: lengths (m) of pointed caps beyond the first and last joint (open tubes only).
        overlap: each segment reaches this far (m) past its inner joints, so neighbours fuse.
    Returns:
        K - 1 (open) or K (closed) convex meshes.
    """
    c = np.asarray(centers, dtype=float)
    k = len(c)
    up = np.asarray(up, dtype=float)
    discs = []
    for i in range(k):
        if closed:
            d_in, d_out = c[i] - c[i - 1], c[(i + 1) % k] - c[i]
        else:
            d_in = c[i] - c[i - 1] if i > 0 else c[1] - c[0]
            d_out = c[i + 1] - c[i] if i < k - 1 else c[i] - c[i - 1]
        t = d_in / np.linalg.norm(d_in) + d_out / np.linalg.norm(d_out)
        t /= np.linalg.norm(t)
        discs.append(_disc(c[i], t, up, float(radii[i]), n_sides))
    segs = range(k) if closed else range(k - 1)
    parts = []
    for i in segs:
        j = (i + 1) % k
        d = (c[j] - c[i]) / np.linalg.norm(c[j] - c[i])
        start = 0.0 if (not closed and i == 0) else overlap
        end = 0.0 if (not closed and i == k - 2) else overlap
        pts = [discs[i] - start * d, discs[j] + end * d]
        if not closed and i == 0 and tips[0] > 0:
            d = c[0] - c[1]
            pts.append((c[0] + tips[0] * d / np.linalg.norm(d))[None])
        if not closed and i == k - 2 and tips[1] > 0:
            d = c[-1] - c[-2]
            pts.append((c[-1] + tips[1] * d / np.linalg.norm(d))[None])
        parts.append(hull(np.vstack(pts)))
    return parts


def box_points(size: tuple[float, float, float], center: tuple[float, float, float] = (0.0, 0.0, 0.0)
               ) -> np.ndarray:
    """(8, 3) float corners of an axis-aligned box of full ``size`` (m) about ``center`` (m)."""
    s = np.asarray(size, dtype=float) / 2
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return corners * s + np.asarray(center, dtype=float)


def cylinder_points(radius: float, z0: float, z1: float, n_sides: int = 32) -> np.ndarray:
    """(2 n_sides, 3) float points of a z-axis cylinder of ``radius`` from z0 to z1 (m)."""
    return np.vstack([circle(n_sides, radius, z0), circle(n_sides, radius, z1)])


def axis_cylinder_points(radius: float, p0: np.ndarray, p1: np.ndarray, n_sides: int = 24) -> np.ndarray:
    """(2 n_sides, 3) float points of a cylinder of ``radius`` (m) between points p0 and p1 (m)."""
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    up = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return np.vstack([_disc(p0, d, up, radius, n_sides), _disc(p1, d, up, radius, n_sides)])


def radial_sphere(radius_fn, subdivisions: int = 3) -> trimesh.Trimesh:
    """A star-shaped closed surface: icosphere directions pushed to ``radius_fn(dirs)``.

    Args:
        radius_fn: maps (N, 3) float unit directions to (N,) float radii (m, > 0) or to
            (N, 3) float surface points (m) along those directions.
        subdivisions: icosphere level (3 gives 1280 faces).
    """
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    d = sphere.vertices / np.linalg.norm(sphere.vertices, axis=1, keepdims=True)
    out = np.asarray(radius_fn(d), dtype=float)
    verts = d * out[:, None] if out.ndim == 1 else out
    return trimesh.Trimesh(verts, sphere.faces.copy(), process=False)


def uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """One float drawn uniformly from [lo, hi] (a named helper so ranges read clearly)."""
    return float(rng.uniform(lo, hi))
