"""Procedural families that are unions of several convex parts (exact collision parts).

Part counts follow ``objects.max_convex_parts`` where the family has a free choice (wall
sectors of a mug or bowl, segments of a ring or banana), within the floors below that keep
the shape faithful. When a family still needs more parts than allowed, the builder
decomposes its mesh instead (see ``hgc.objects.build``). Sizes are metres.
"""

from __future__ import annotations

import math

import numpy as np

from hgc.config import ObjectsConfig
from hgc.objects.shapes import (
    FUSE_OVERLAP,
    FamilyShape,
    axis_cylinder_points,
    box_points,
    cylinder_points,
    hull,
    revolve,
    sector_points,
    tube_parts,
    uniform,
    union_shape,
)

OVERLAP = 0.002  # m, parts of a union overlap this much so the union is robust
ROUND_SIDES = 40  # polygon sides of outer round surfaces (mug wall, bowl)
TUBE_SIDES = 16  # polygon sides of swept tube cross-sections

BOTTLE_RADIUS = (0.025, 0.045)  # m, body radius
BOTTLE_BODY = (0.08, 0.14)  # m, straight body height
BOTTLE_SHOULDER = (0.02, 0.05)  # m, height of the shoulder curve
BOTTLE_NECK_RATIO = (0.3, 0.55)  # neck radius / body radius
BOTTLE_NECK_MIN = 0.01  # m, thinnest neck
BOTTLE_NECK_LEN = (0.02, 0.05)  # m
BOTTLE_CAP = (0.01, 0.02)  # m, cap height
SHOULDER_SAMPLES = 6  # profile points along the shoulder curve

MUG_RADIUS = (0.03, 0.045)  # m, outer radius
MUG_HEIGHT = (0.07, 0.12)  # m
MUG_WALL = (0.004, 0.007)  # m
MUG_BOTTOM = (0.006, 0.01)  # m
MUG_HANDLE_TUBE = (0.005, 0.008)  # m, handle tube radius
MUG_HANDLE_REACH = (0.022, 0.035)  # m, handle centreline distance from the wall
MUG_HANDLE_PARTS = 3  # the handle is three tube segments (a squared-off C)
WALL_SECTORS = (6, 10)  # min, max convex sectors of a hollow wall (inner cavity is this polygon)

BOWL_RADIUS = (0.055, 0.085)  # m, rim radius
BOWL_HEIGHT = (0.04, 0.07)  # m
BOWL_WALL = (0.004, 0.007)  # m
BOWL_BOTTOM = (0.005, 0.009)  # m, floor thickness
BOWL_FOOT = (0.35, 0.55)  # foot radius / rim radius
BOWL_SECTORS = (6, 12)  # min, max wall sectors
BOWL_PROFILE_SAMPLES = 6  # outer profile points from floor to rim

TORUS_MAJOR = (0.03, 0.07)  # m, ring radius (centreline)
TORUS_MINOR = (0.008, 0.018)  # m, tube radius
TORUS_MINOR_RATIO = 0.4  # tube radius <= this fraction of the ring radius
TORUS_SEGMENTS = (6, 12)  # min, max straight segments around the ring

TOOL_HANDLE_RADIUS = (0.01, 0.016)  # m
TOOL_HANDLE_LEN = (0.12, 0.19)  # m
HAMMER_HEAD = ((0.025, 0.04), (0.06, 0.11), (0.02, 0.035))  # m, head size x, y, z ranges
MALLET_HEAD_RADIUS = (0.015, 0.025)  # m
MALLET_HEAD_LEN = (0.06, 0.10)  # m
LBAR_LONG = (0.10, 0.18)  # m, long arm of an L bracket
LBAR_SHORT = (0.04, 0.09)  # m, short arm
LBAR_WIDTH = (0.015, 0.03)  # m
LBAR_THICK = (0.008, 0.02)  # m

BANANA_ARC_RADIUS = (0.08, 0.15)  # m, radius of the centreline arc
BANANA_ARC_ANGLE = (1.0, 1.7)  # rad, angle the centreline spans
BANANA_TUBE = (0.014, 0.022)  # m, thickest tube radius (mid-length)
BANANA_END_RATIO = 0.45  # tube radius at the ends / thickest radius
BANANA_SEGMENTS = (4, 8)  # min, max segments


def _clamp(v: int, lo_hi: tuple[int, int]) -> int:
    return max(lo_hi[0], min(lo_hi[1], v))


def bottle(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A bottle: revolved body with a curved shoulder, a neck and a cap (3 convex parts).

    The body's radius profile is concave (bevelled base, straight side, cosine shoulder),
    so the body is exactly one convex part; neck and cap are cylinders.
    """
    rb = uniform(rng, *BOTTLE_RADIUS)
    hb = uniform(rng, *BOTTLE_BODY)
    hs = uniform(rng, *BOTTLE_SHOULDER)
    rn = max(BOTTLE_NECK_MIN, uniform(rng, *BOTTLE_NECK_RATIO) * rb)
    hn = uniform(rng, *BOTTLE_NECK_LEN)
    hc = uniform(rng, *BOTTLE_CAP)
    rc = rn * 1.15 + 0.001  # caps are a little wider than the neck
    bevel = 0.08 * rb
    t = np.linspace(0.0, 1.0, SHOULDER_SAMPLES)[1:]
    r = np.concatenate([[rb - bevel, rb, rb], rn + (rb - rn) * np.cos(0.5 * np.pi * t)])
    z = np.concatenate([[0.0, bevel, hb], hb + hs * t])
    body = hull(revolve(r, z, ROUND_SIDES))
    top = hb + hs
    neck = hull(cylinder_points(rn, top - OVERLAP, top + hn + OVERLAP, ROUND_SIDES // 2))
    cap = hull(cylinder_points(rc, top + hn, top + hn + hc, ROUND_SIDES // 2))
    return union_shape([body, neck, cap], {"radius": rb, "body_height": hb, "shoulder": hs,
                                           "neck_radius": rn, "neck_length": hn, "cap_height": hc})


def _wall_sector(r_out: np.ndarray, z_out: np.ndarray, inner: tuple[np.ndarray, np.ndarray],
                 a0: float, a1: float, n_arc: int) -> np.ndarray:
    """Points of one wall sector: the outer surface over [a0, a1] and the inner flat face.

    The sector reaches FUSE_OVERLAP past both of its edges so that neighbours fuse: the outer
    arc along the circle, the inner face along its own plane (outside the cavity polygon).

    Args:
        r_out, z_out: (K,) float outer profile, metres.
        inner: ((2,) radii, (2,) heights) of the inner face's bottom and top edges, metres.
        a0, a1: sector angles, radians.
        n_arc: outer samples over the sector.
    Returns:
        (M, 3) float points whose hull is the sector.
    """
    da = FUSE_OVERLAP / float(np.max(r_out))
    outer = sector_points(r_out, z_out, a0 - da, a1 + da, n_arc)
    inner_pts = sector_points(inner[0], inner[1], a0, a1, 2).reshape(len(inner[0]), 2, 3)
    along = inner_pts[:, 1] - inner_pts[:, 0]
    along /= np.linalg.norm(along, axis=1, keepdims=True)
    inner_pts[:, 0] -= FUSE_OVERLAP * along
    inner_pts[:, 1] += FUSE_OVERLAP * along
    return np.vstack([outer, inner_pts.reshape(-1, 3)])


def mug(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A mug: a hollow cylinder (wall sectors + bottom disc) with a 3-segment handle.

    The cavity is a regular polygon with one side per wall sector, so each sector is convex
    and the parts are exact.
    """
    ro = uniform(rng, *MUG_RADIUS)
    h = uniform(rng, *MUG_HEIGHT)
    wall = uniform(rng, *MUG_WALL)
    bottom = uniform(rng, *MUG_BOTTOM)
    rt = uniform(rng, *MUG_HANDLE_TUBE)
    reach = uniform(rng, *MUG_HANDLE_REACH)
    z_lo, z_hi = h * uniform(rng, 0.2, 0.3), h * uniform(rng, 0.72, 0.82)
    k = _clamp(cfg.max_convex_parts - 1 - MUG_HANDLE_PARTS, WALL_SECTORS)
    ri = ro - wall
    n_arc = math.ceil(ROUND_SIDES / k) + 1
    edges = np.linspace(0.0, 2 * np.pi, k + 1) + np.pi / k  # a sector centred on the handle side
    parts = [hull(_wall_sector(np.array([ro, ro]), np.array([0.0, h]),
                               (np.array([ri, ri]), np.array([0.0, h])), edges[i], edges[i + 1], n_arc))
             for i in range(k)]
    parts.append(hull(cylinder_points(ro - wall / 2, 0.0, bottom, ROUND_SIDES)))
    x0 = ro - wall / 2  # handle ends are buried in the wall, clear of the cavity
    centres = np.array([[x0, 0, z_lo], [ro + reach, 0, z_lo], [ro + reach, 0, z_hi], [x0, 0, z_hi]])
    parts += tube_parts(centres, np.full(4, rt), up=np.array([0.0, 1.0, 0.0]), n_sides=TUBE_SIDES)
    return union_shape(parts, {"radius": ro, "height": h, "wall": wall, "bottom": bottom,
                               "handle_radius": rt, "handle_reach": reach, "sectors": k})


def bowl(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A bowl: a rounded outer profile, a polygonal conical cavity; sectors plus a floor part."""
    R = uniform(rng, *BOWL_RADIUS)
    h = uniform(rng, *BOWL_HEIGHT)
    wall = uniform(rng, *BOWL_WALL)
    zb = uniform(rng, *BOWL_BOTTOM)
    rf = uniform(rng, *BOWL_FOOT) * R

    def r_out(z: np.ndarray) -> np.ndarray:  # quarter ellipse: flat foot, vertical rim; concave
        return rf + (R - rf) * np.sqrt(np.clip(1.0 - (1.0 - z / h) ** 2, 0.0, 1.0))

    k = _clamp(cfg.max_convex_parts - 1, BOWL_SECTORS)
    z_wall = zb + (h - zb) * (1 - np.cos(0.5 * np.pi * np.linspace(0, 1, BOWL_PROFILE_SAMPLES)))
    z_wall[-1] = h
    r_floor = float(r_out(np.array([zb]))[0]) - 2 * wall  # horizontal inset; the outer surface slopes here
    inner = (np.array([r_floor, R - wall]), np.array([zb, h]))
    n_arc = math.ceil(ROUND_SIDES / k) + 1
    edges = np.linspace(0.0, 2 * np.pi, k + 1)
    parts = [hull(_wall_sector(r_out(z_wall), z_wall, inner, edges[i], edges[i + 1], n_arc)) for i in range(k)]
    z_floor = np.array([0.0, 0.5 * zb, zb])
    floor_pts = np.vstack([revolve(r_out(z_floor), z_floor, ROUND_SIDES),
                           revolve(r_out(np.array([zb])), np.array([zb + OVERLAP]), ROUND_SIDES)])
    parts.append(hull(floor_pts))
    return union_shape(parts, {"radius": R, "height": h, "wall": wall, "floor": zb, "foot": rf, "sectors": k})


def torus(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A ring in the xy plane: a closed tube of straight convex segments."""
    R = uniform(rng, *TORUS_MAJOR)
    r = min(uniform(rng, *TORUS_MINOR), TORUS_MINOR_RATIO * R)
    k = _clamp(cfg.max_convex_parts, TORUS_SEGMENTS)
    a = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    centres = np.column_stack([R * np.cos(a), R * np.sin(a), np.zeros(k)])
    parts = tube_parts(centres, np.full(k, r), up=np.array([0.0, 0.0, 1.0]), n_sides=TUBE_SIDES, closed=True)
    return union_shape(parts, {"major_radius": R, "minor_radius": r, "segments": k})


def tool(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A T or L shaped tool: hammer (cylinder + box), mallet (two cylinders), L bracket (boxes)."""
    variant = str(rng.choice(["hammer", "mallet", "lbracket"]))
    if variant == "lbracket":
        l1, l2 = uniform(rng, *LBAR_LONG), uniform(rng, *LBAR_SHORT)
        w1, w2 = uniform(rng, *LBAR_WIDTH), uniform(rng, *LBAR_WIDTH)
        th = uniform(rng, *LBAR_THICK)
        long_arm = hull(box_points((l1, w1, th), (l1 / 2, 0.0, 0.0)))
        short_arm = hull(box_points((w2, l2, th), (l1 - w2 / 2, l2 / 2 - w1 / 2, 0.0)))
        return union_shape([long_arm, short_arm], {"variant": variant, "long": l1, "short": l2,
                                                   "widths": [w1, w2], "thickness": th})
    rh = uniform(rng, *TOOL_HANDLE_RADIUS)
    lh = uniform(rng, *TOOL_HANDLE_LEN)
    if variant == "hammer":
        hx, hy, hz = (uniform(rng, *rg) for rg in HAMMER_HEAD)
        hz = max(hz, 2 * rh + 0.006)  # the head must be thicker than the handle it holds
        hx = max(hx, 2 * rh + 0.006)
        head = hull(box_points((hx, hy, hz), (lh, 0.0, 0.0)))
        size = {"head": [hx, hy, hz]}
    else:
        hr = max(uniform(rng, *MALLET_HEAD_RADIUS), rh + 0.004)
        hl = uniform(rng, *MALLET_HEAD_LEN)
        head = hull(axis_cylinder_points(hr, [lh, -hl / 2, 0.0], [lh, hl / 2, 0.0], 24))
        size = {"head_radius": hr, "head_length": hl}
    handle = hull(axis_cylinder_points(rh, [0.0, 0.0, 0.0], [lh, 0.0, 0.0], 20))
    return union_shape([handle, head], {"variant": variant, "handle_radius": rh, "handle_length": lh, **size})


def banana(rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """A banana: a tapered tube swept along an arc in the xz plane, pointed ends."""
    rc = uniform(rng, *BANANA_ARC_RADIUS)
    phi = uniform(rng, *BANANA_ARC_ANGLE)
    r_max = uniform(rng, *BANANA_TUBE)
    k = _clamp(cfg.max_convex_parts, BANANA_SEGMENTS)
    s = np.linspace(0.0, 1.0, k + 1)
    alpha = -phi / 2 + phi * s
    centres = np.column_stack([rc * np.sin(alpha), np.zeros_like(alpha), rc * (1.0 - np.cos(alpha))])
    radii = r_max * (BANANA_END_RATIO + (1 - BANANA_END_RATIO) * np.sin(np.pi * s) ** 0.5)
    r_end = float(radii[0])
    parts = tube_parts(centres, radii, up=np.array([0.0, 1.0, 0.0]), n_sides=TUBE_SIDES,
                       tips=(2.0 * r_end, 1.0 * r_end))  # a stalk at one end, a blunt tip at the other
    return union_shape(parts, {"arc_radius": rc, "arc_angle": phi, "tube_radius": r_max, "segments": k})
