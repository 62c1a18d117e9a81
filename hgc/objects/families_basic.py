"""Procedural families made of one or two convex solids, plus the irregular blob.

Each family is a function ``(rng, cfg) -> FamilyShape``; sizes are drawn from the ranges
below (metres), chosen so that every object fits a hand with ~10 cm fingers: at least one
side is at most about 9 cm. The builder rescales an object uniformly only when its
longest side falls outside ``objects.min_extent .. objects.max_extent``.
"""

from __future__ import annotations

import numpy as np

from hgc.config import ObjectsConfig
from hgc.objects.shapes import (
    FamilyShape,
    box_points,
    circle,
    convex_shape,
    cylinder_points,
    hull,
    radial_sphere,
    revolve,
    uniform,
    union_shape,
)

# Sphere-like families are icospheres of this level: 642 vertices, 1280 faces.
SPHERE_SUBDIVISIONS = 3
# Polygon sides of round cross-sections (cans, cones, capsules).
ROUND_SIDES = 32

BOX_LONG = (0.05, 0.20)  # m, longest side
BOX_MID = (0.03, 0.10)  # m, middle side (capped by the longest)
BOX_THIN = (0.03, 0.08)  # m, thinnest side (capped by the middle); thinner slabs lie flat below any grasp of this hand
CAN_RADIUS = (0.02, 0.045)  # m
CAN_HEIGHT = (0.05, 0.20)  # m
BALL_RADIUS = (0.025, 0.045)  # m: 5-9 cm balls
FRUIT_AXES = (0.025, 0.045)  # m, semi-axes of the two short axes
FRUIT_LONG = (0.03, 0.06)  # m, semi-axis along z
FRUIT_EGG = (0.7, 1.0)  # ratio of the lower to the upper half's z semi-axis (1 = ellipsoid)
CAPSULE_RADIUS = (0.015, 0.04)  # m
CAPSULE_LENGTH = (0.03, 0.15)  # m, length of the straight part
CONE_RADIUS = (0.025, 0.045)  # m, base radius
CONE_HEIGHT = (0.05, 0.15)  # m
CONE_TIP = (0.0, 0.35)  # tip radius as a fraction of the base (0 = sharp cone, > 0 frustum)
FUNNEL_MOUTH = (0.03, 0.045)  # m, mouth radius of a funnel (9 cm wide at most)
FUNNEL_SPOUT = (0.008, 0.014)  # m, spout radius
FUNNEL_SPOUT_LEN = (0.03, 0.06)  # m
SQ_AXES = (0.02, 0.06)  # m, semi-axes; the shortest is capped below
SQ_THIN_MAX = 0.045  # m, cap on the shortest semi-axis (9 cm thick at most)
SQ_EPS = (0.3, 1.0)  # shape exponents; <= 1 keeps the superquadric convex
BLOB_RADIUS = (0.022, 0.035)  # m, scale of the unit lobes
BLOB_LOBES = (2, 4)  # overlapping balls whose smooth union is the blob (inclusive range)
BLOB_LOBE_RADIUS = (0.6, 1.0)  # lobe radius, in units of BLOB_RADIUS
BLOB_LOBE_OFFSET = (0.6, 0.9)  # lobe centre distance from the origin / lobe radius (< 1: origin inside)
BLOB_SOFTMAX = 16  # p of the p-norm that blends the lobes (higher: sharper waists)
BLOB_BUMPS = 6  # smooth radial bumps and dents on top of the lobes
BLOB_AMPLITUDE = (-0.25, 0.2)  # log-radius offset of a bump (negative: dent)
BLOB_WIDTH = (0.05, 0.3)  # bump width in (1 - cos angle) units
BLOB_STRETCH = (0.8, 1.2)  # per-axis stretch factors
BLOB_THIN_MAX = 0.09  # m, the blob's shortest side is scaled down to this if larger
OVERLAP = 0.002  # m, parts of a union overlap this much so the union is robust


def box(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A cuboid, sides sorted x >= y >= z."""
    a = uniform(rng, *BOX_LONG)
    b = uniform(rng, BOX_MID[0], min(BOX_MID[1], a))
    c = uniform(rng, BOX_THIN[0], min(BOX_THIN[1], b))
    return convex_shape(box_points((a, b, c)), {"size": [a, b, c]})


def cylinder(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A can: a z-axis cylinder with a small bevel at both rims."""
    r = uniform(rng, *CAN_RADIUS)
    h = uniform(rng, *CAN_HEIGHT)
    bevel = 0.1 * r  # rims of real cans are rolled; a 10 % chamfer reads as a can
    pts = revolve(np.array([r - bevel, r, r, r - bevel]), np.array([0.0, bevel, h - bevel, h]), ROUND_SIDES)
    return convex_shape(pts, {"radius": r, "height": h})


def ball(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A sphere."""
    r = uniform(rng, *BALL_RADIUS)
    return convex_shape(radial_sphere(lambda d: np.full(len(d), r), SPHERE_SUBDIVISIONS).vertices,
                        {"radius": r})


def ellipsoid(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A fruit-like ellipsoid, optionally egg-shaped (a shorter lower half)."""
    ax, ay = uniform(rng, *FRUIT_AXES), uniform(rng, *FRUIT_AXES)
    az = uniform(rng, *FRUIT_LONG)
    egg = uniform(rng, *FRUIT_EGG)

    def surface(d: np.ndarray) -> np.ndarray:
        zscale = np.where(d[:, 2] >= 0, az, az * egg)
        return d * np.column_stack([np.full(len(d), ax), np.full(len(d), ay), zscale])

    pts = radial_sphere(surface, SPHERE_SUBDIVISIONS).vertices
    return convex_shape(pts, {"semi_axes": [ax, ay, az], "egg": egg})


def capsule(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A z-axis capsule (cylinder with hemispherical ends)."""
    r = uniform(rng, *CAPSULE_RADIUS)
    length = uniform(rng, *CAPSULE_LENGTH)
    sphere = radial_sphere(lambda d: np.full(len(d), r), SPHERE_SUBDIVISIONS - 1).vertices
    top = sphere[sphere[:, 2] >= 0] + [0.0, 0.0, length / 2]
    bottom = sphere[sphere[:, 2] <= 0] - [0.0, 0.0, length / 2]
    return convex_shape(np.vstack([top, bottom]), {"radius": r, "length": length})


def cone(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A solid cone or frustum (one part), or a funnel: a wide frustum on a spout (two parts)."""
    variant = str(rng.choice(["cone", "funnel"]))
    if variant == "cone":
        r = uniform(rng, *CONE_RADIUS)
        h = uniform(rng, *CONE_HEIGHT)
        tip = uniform(rng, *CONE_TIP) * r
        top = circle(ROUND_SIDES, tip, h) if tip > 1e-3 else np.array([[0.0, 0.0, h]])
        pts = np.vstack([circle(ROUND_SIDES, r, 0.0), top])
        return convex_shape(pts, {"variant": variant, "radius": r, "height": h, "tip_radius": tip})
    mouth = uniform(rng, *FUNNEL_MOUTH)
    spout = uniform(rng, *FUNNEL_SPOUT)
    spout_len = uniform(rng, *FUNNEL_SPOUT_LEN)
    bowl_h = uniform(rng, 0.8, 1.2) * mouth  # a funnel's cone is about as tall as it is wide
    neck = 1.4 * spout  # the cone narrows to a bit wider than the spout
    cone_part = hull(np.vstack([circle(ROUND_SIDES, neck, spout_len),
                                circle(ROUND_SIDES, mouth, spout_len + bowl_h)]))
    spout_part = hull(cylinder_points(spout, 0.0, spout_len + OVERLAP, ROUND_SIDES // 2))
    return union_shape([cone_part, spout_part], {"variant": variant, "mouth_radius": mouth,
                                                 "spout_radius": spout, "spout_length": spout_len,
                                                 "cone_height": bowl_h})


def _signed_pow(x: np.ndarray, p: float) -> np.ndarray:
    return np.sign(x) * np.abs(x) ** p


def superquadric(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A convex superquadric (exponents <= 1: from ellipsoid to rounded box)."""
    axes = np.sort([uniform(rng, *SQ_AXES) for _ in range(3)])[::-1].copy()
    axes[2] = min(axes[2], SQ_THIN_MAX)
    e1, e2 = uniform(rng, *SQ_EPS), uniform(rng, *SQ_EPS)
    # Parametric form x = a cos^e1(eta) cos^e2(w), ...; sampling a lat-long grid keeps
    # the sharp edges of boxy shapes that a radial map would round off.
    eta = np.linspace(-np.pi / 2, np.pi / 2, 17)
    w = np.linspace(-np.pi, np.pi, 32, endpoint=False)
    E, W = np.meshgrid(eta, w, indexing="ij")
    x = axes[0] * _signed_pow(np.cos(E), e1) * _signed_pow(np.cos(W), e2)
    y = axes[1] * _signed_pow(np.cos(E), e1) * _signed_pow(np.sin(W), e2)
    z = axes[2] * _signed_pow(np.sin(E), e1)
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    return convex_shape(pts, {"semi_axes": axes.tolist(), "eps1": e1, "eps2": e2})


def blob(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """An irregular potato/stone-like solid: a smooth union of 2-4 lobes with bumps and dents.

    Every lobe is a ball containing the origin, so the union is star-shaped about the origin
    and the radial map of an icosphere gives a closed, non-self-intersecting surface. Not
    convex and without exact parts: the builder decomposes it (``objects.decomposition``).
    """
    scale = uniform(rng, *BLOB_RADIUS)
    n = int(rng.integers(BLOB_LOBES[0], BLOB_LOBES[1] + 1))
    rho = rng.uniform(*BLOB_LOBE_RADIUS, n)
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    centres = dirs * (rng.uniform(*BLOB_LOBE_OFFSET, n) * rho)[:, None]
    bump_dirs = rng.normal(size=(BLOB_BUMPS, 3))
    bump_dirs /= np.linalg.norm(bump_dirs, axis=1, keepdims=True)
    amps = rng.uniform(*BLOB_AMPLITUDE, BLOB_BUMPS)
    widths = rng.uniform(*BLOB_WIDTH, BLOB_BUMPS)
    stretch = rng.uniform(*BLOB_STRETCH, 3)

    def surface(d: np.ndarray) -> np.ndarray:
        uc = d @ centres.T  # ray from the origin along d meets lobe j at distance t_j
        t = uc + np.sqrt(uc**2 - (centres**2).sum(axis=1) + rho**2)
        rad = (t**BLOB_SOFTMAX).sum(axis=1) ** (1.0 / BLOB_SOFTMAX)
        rad *= np.exp((amps * np.exp(-(1.0 - d @ bump_dirs.T) / widths)).sum(axis=1))
        return d * (scale * rad)[:, None] * stretch

    mesh = radial_sphere(surface, SPHERE_SUBDIVISIONS)
    thin = float(mesh.extents.min())
    if thin > BLOB_THIN_MAX:
        mesh.apply_scale(BLOB_THIN_MAX / thin)
    params = {"lobe_scale": scale, "lobes": n, "stretch": stretch.tolist()}
    return FamilyShape(mesh=mesh, parts=None, params=params)
