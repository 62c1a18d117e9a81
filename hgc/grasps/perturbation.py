"""Grasps moved by one small pose error: how wide a grasp's basin of success is.

A learned grasp is never exactly where its label was. Executing verified grasps again after
one perturbation of the palm measures how much error a grasp tolerates
(``benchmarks/pose_tolerance.py``). Each perturbation acts in the grasp's own frame, about
its *pivot*, the cloud point the grasp belongs to (``GraspSet.point_indices``):

- ``inplane``: the palm turned by ``amount`` rad about the approach axis (palm +z) through
  the pivot, clockwise or counter-clockwise at random;
- ``tilt``: turned by ``amount`` rad about an axis through the pivot across the approach, in a
  random direction of the palm's x-y plane (the approach leans ``amount`` away);
- ``sideways``: shifted by ``amount`` m across the approach, in a random direction;
- ``depth``: shifted by ``amount`` m along the approach (> 0 deeper, < 0 shallower).

Joints, types and scores are kept. Random signs and directions come from the generator the
caller passes, so the same seed perturbs the same way.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hgc.geometry import axis_angle_to_matrix, make_pose, matrix_to_quat
from hgc.grasps.grasp_set import GraspSet

KINDS = ("inplane", "tilt", "sideways", "depth")


def _across(R: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(K, 3) unit vectors across each palm's approach: a random direction in its x-y plane."""
    phi = rng.uniform(0.0, 2.0 * np.pi, len(R))
    return np.cos(phi)[:, None] * R[:, :, 0] + np.sin(phi)[:, None] * R[:, :, 1]


def perturb_poses(poses: np.ndarray, pivots: np.ndarray, kind: str, amount: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Palm poses after one perturbation of ``kind`` by ``amount`` (module docstring).

    Args:
        poses: (K, 4, 4) float, palm -> world. pivots: (K, 3) float m, world, the points
            turns are made about. kind: one of :data:`KINDS`. amount: rad for ``inplane`` /
            ``tilt``, m for ``sideways`` / ``depth``.
        rng: draws the random signs (inplane) and directions (tilt, sideways).
    Returns: (K, 4, 4) float, new palm -> world poses.
    """
    if kind not in KINDS:
        raise ValueError(f"perturbation kind {kind!r}: use one of {', '.join(KINDS)}")
    poses = np.asarray(poses, dtype=float)
    R, t = poses[:, :3, :3], poses[:, :3, 3]
    k = len(poses)
    if kind in ("sideways", "depth"):
        direction = _across(R, rng) if kind == "sideways" else R[:, :, 2]
        return make_pose(R, t + amount * direction)
    if kind == "inplane":
        return turned_about(poses, pivots, R[:, :, 2], amount * rng.choice([-1.0, 1.0], k))
    return turned_about(poses, pivots, _across(R, rng), np.full(k, float(amount)))


def turned_about(poses: np.ndarray, pivots: np.ndarray, axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(K, 4, 4) palm -> world poses turned by ``angles`` (K,) rad about ``axes`` (K, 3) unit, world
    frame, through ``pivots`` (K, 3) m. ``poses``: (K, 4, 4) palm -> world."""
    poses = np.asarray(poses, dtype=float)
    R, t = poses[:, :3, :3], poses[:, :3, 3]
    turn = axis_angle_to_matrix(axes, angles)  # (K, 3, 3), world frame, about the pivot
    p = np.asarray(pivots, dtype=float)
    return make_pose(turn @ R, p + np.einsum("kij,kj->ki", turn, t - p))


def inplane_turns(grasps: GraspSet, points: np.ndarray, count: int) -> GraspSet:
    """Every grasp turned about its approach axis through its cloud point to ``count`` evenly spaced
    in-plane angles (itself excluded): (K * (count - 1)) rows, grasp k's at k * (count - 1) + j,
    turned by 2 pi (j + 1) / count. Args: points: (N, 3) float m, the cloud ``point_indices`` index."""
    n = count - 1
    if len(grasps) == 0 or n < 1:
        return GraspSet.empty()
    rows = grasps.select(np.repeat(np.arange(len(grasps)), n))
    poses = rows.palm_poses()
    angles = np.tile(2.0 * np.pi * np.arange(1, n + 1) / count, len(grasps))
    turned = turned_about(poses, np.asarray(points, float)[rows.point_indices], poses[:, :3, 2], angles)
    return dataclasses.replace(rows, positions=turned[:, :3, 3], quaternions=matrix_to_quat(turned[:, :3, :3]))


def perturb_grasps(grasps: GraspSet, points: np.ndarray, kind: str, amount: float,
                   rng: np.random.Generator) -> GraspSet:
    """``grasps`` with their palm poses perturbed about their cloud points (:func:`perturb_poses`).

    Args: points: (N, 3) float m, world, the cloud ``grasps.point_indices`` index.
    """
    if len(grasps) == 0 or amount == 0.0:
        return grasps
    poses = perturb_poses(grasps.palm_poses(), np.asarray(points, float)[grasps.point_indices], kind, amount, rng)
    return dataclasses.replace(grasps, positions=poses[:, :3, 3], quaternions=matrix_to_quat(poses[:, :3, :3]))


def perturbed_method(propose, kind: str, amount: float, seed: int):
    """A proposer (view -> GraspSet) whose grasps are all perturbed once (:func:`perturb_grasps`).

    The random signs and directions of a view come from ``make_rng(seed, "perturbation", kind,
    amount, view_id)``: the same for any order or subset of views.
    """
    from hgc.rng import make_rng

    def propose_perturbed(view) -> GraspSet:
        rng = make_rng(seed, "perturbation", kind, float(amount), view.view_id)
        return perturb_grasps(propose(view), view.points, kind, amount, rng)
    return propose_perturbed
