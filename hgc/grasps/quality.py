"""Analytic force-closure quality of a grasp: the Ferrari-Canny epsilon (GraspIt!'s "epsilon quality").

Contact model: point contacts with Coulomb friction, each friction cone linearised by
``edges`` unit-normal-force edges. A contact at ``p`` with inward normal ``n`` (the
direction in which the hand pushes the object) contributes the edge wrenches

    w = [f, (p - c) x f / torque_scale],   f = n + mu (cos(phi) t1 + sin(phi) t2),

``c`` the object's centre of mass, ``t1``, ``t2`` tangents, ``phi`` evenly spaced. Forces
are unitless (unit normal force per edge), torques divided by ``torque_scale`` (m, e.g. the
object's largest radius) so that both share a scale. Q1 (epsilon) is the radius of the
largest origin-centred ball inside the convex hull of all edge wrenches (the "L1" grasp
wrench space: total normal force at most 1): the smallest disturbance wrench the grasp
may fail to resist. 0 when the origin is not strictly inside (no force closure).

Note: point contacts cannot resist a torque about the line through two contacts, so a
grasp of only two point contacts is never force closure, whatever the friction (a soft-finger
model would add torsional friction; GraspIt! uses point contacts for rigid links).

:func:`epsilon_quality` uses Qhull's facets; :func:`epsilon_quality_reference` enumerates
every hyperplane through 6 wrenches by brute force (slow, obvious, Qhull-free) and is used
by the tests to check it.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

EDGES = 8  # friction-cone edges per contact (GraspIt! and DexGraspBench linearise with 8)
FORCE_CLOSURE_EPS = 1e-6  # epsilon above which a grasp counts as force closure (below: numerical noise)
INSIDE_TOL = 1e-12  # a facet offset above -INSIDE_TOL puts the origin on (not strictly inside) the hull
REFERENCE_MAX_SUBSETS = 2_000_000  # the brute-force reference refuses larger problems (time and memory)
WRENCH_DIM = 6


def _tangents(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents per normal, (C, 3) each, forming a right-handed frame with it."""
    n = normals
    pick = np.argmin(np.abs(n), axis=1)  # the world axis least aligned with n
    e = np.eye(3)[pick]
    t1 = e - np.sum(e * n, axis=1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def contact_wrenches(points, normals, center, friction, torque_scale, edges: int = EDGES) -> np.ndarray:
    """Friction-cone edge wrenches of point contacts.

    Args:
        points: (C, 3) float, m, contact positions (any frame, the same as ``center``).
        normals: (C, 3) float, unit, pointing INTO the object (the force direction on it).
        center: (3,) float, m, the object's centre of mass.
        friction: Coulomb friction coefficient mu (>= 0).
        torque_scale: m, torques are divided by it (e.g. the object's largest radius).
        edges: cone edges per contact.
    Returns:
        (C * edges, 6) float: [force (3), torque / torque_scale (3)], contact-major order.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    t1, t2 = _tangents(n)
    phi = 2 * np.pi * np.arange(edges) / edges
    f = (n[:, None] + friction * (np.cos(phi)[None, :, None] * t1[:, None]
                                  + np.sin(phi)[None, :, None] * t2[:, None]))  # (C, E, 3)
    r = p - np.asarray(center, dtype=float)[None]
    tau = np.cross(r[:, None], f) / float(torque_scale)
    return np.concatenate([f, tau], axis=2).reshape(-1, WRENCH_DIM)


def epsilon_quality(points, normals, center, friction, torque_scale, edges: int = EDGES) -> float:
    """Ferrari-Canny epsilon (Q1) of point contacts; arguments as :func:`contact_wrenches`.

    Returns:
        float >= 0: min over the hull's facets of the origin's distance to them (Qhull
        normalises facet equations to unit normals), 0.0 when the origin is not strictly
        inside, for fewer than 2 contacts, or when the wrenches span less than 6 dimensions.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) < 2:
        return 0.0
    w = contact_wrenches(p, normals, center, friction, torque_scale, edges)
    try:
        hull = ConvexHull(w)
    except (QhullError, ValueError):  # flat (degenerate) wrench set: no ball fits in it
        return 0.0
    offsets = hull.equations[:, -1]  # unit normal . x + offset <= 0 inside
    if np.any(offsets >= -INSIDE_TOL):
        return 0.0
    return float(np.min(-offsets))


def epsilon_quality_reference(points, normals, center, friction, torque_scale, edges: int = EDGES) -> float:
    """Slow, obvious Q1: every hyperplane through 6 affinely independent wrenches that has all
    wrenches on one side is a facet plane; Q1 = the origin's least distance to them (0 if it
    is on or beyond one, or if none exists). Same arguments and result as :func:`epsilon_quality`."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) < 2:
        return 0.0
    w = contact_wrenches(p, normals, center, friction, torque_scale, edges)
    idx = np.array(list(combinations(range(len(w)), WRENCH_DIM)))
    if len(idx) > REFERENCE_MAX_SUBSETS:
        raise ValueError(f"{len(w)} wrenches: {len(idx)} subsets, more than REFERENCE_MAX_SUBSETS")
    best = np.inf
    for chunk in np.array_split(idx, max(1, len(idx) // 20000)):
        S = w[chunk]  # (B, 6, 6): 6 points per candidate plane
        D = S[:, 1:] - S[:, :1]  # (B, 5, 6) spanning differences
        # Plane normal: the null vector of D (last right-singular vector), offset through S[:, 0].
        _, sv, vt = np.linalg.svd(D)
        ok = sv[:, -1] > 1e-9 * np.maximum(sv[:, 0], 1e-300)  # 5 independent differences
        nrm = vt[:, -1][ok]
        b = np.einsum("bk,bk->b", nrm, S[ok, 0])
        side = w @ nrm.T - b[None]  # (W, B)
        tol = 1e-9
        up, down = np.all(side <= tol, axis=0), np.all(side >= -tol, axis=0)
        # Orient each supporting plane so that the wrenches lie on its negative side;
        # the origin's signed distance inside is then b (> 0 strictly inside).
        dist = np.concatenate([b[up], -b[down]])
        if len(dist):
            best = min(best, float(dist.min()))
    if not np.isfinite(best) or best <= INSIDE_TOL:
        return 0.0
    return best


def force_closure(points, normals, center, friction, torque_scale, edges: int = EDGES) -> bool:
    """True if the contacts are in force closure: epsilon above ``FORCE_CLOSURE_EPS``."""
    return epsilon_quality(points, normals, center, friction, torque_scale, edges) > FORCE_CLOSURE_EPS
