"""Pose perturbations about a grasp's cloud point: each moves the palm exactly as named."""

import numpy as np
import pytest

from hgc.geometry import make_pose, random_rotation
from hgc.grasps.grasp_set import GraspSet
from hgc.grasps.perturbation import perturb_grasps, perturb_poses


@pytest.fixture
def poses_and_pivots():
    rng = np.random.default_rng(0)
    R = np.stack([random_rotation(rng) for _ in range(50)])
    pivots = rng.uniform(-0.2, 0.2, (50, 3))
    # palms 2-8 cm behind their pivots along the approach, offset a little across it
    t = pivots - R[:, :, 2] * rng.uniform(0.02, 0.08, (50, 1)) + rng.normal(0, 0.01, (50, 3))
    return make_pose(R, t), pivots


def _angle(Ra, Rb):
    return np.arccos(np.clip((np.trace(np.swapaxes(Ra, -1, -2) @ Rb, axis1=-2, axis2=-1) - 1) / 2, -1, 1))


def test_inplane_turns_about_the_approach_through_the_pivot(poses_and_pivots):
    P, p = poses_and_pivots
    Q = perturb_poses(P, p, "inplane", np.deg2rad(30), np.random.default_rng(1))
    np.testing.assert_allclose(Q[:, :3, 2], P[:, :3, 2], atol=1e-12)  # same approach
    np.testing.assert_allclose(_angle(P[:, :3, :3], Q[:, :3, :3]), np.deg2rad(30), atol=1e-9)
    # the pivot keeps its coordinates in the palm frame: the palm turned about it
    local = lambda T: np.einsum("kji,kj->ki", T[:, :3, :3], p - T[:, :3, 3])  # noqa: E731
    np.testing.assert_allclose(local(Q)[:, 2], local(P)[:, 2], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(Q[:, :3, 3] - p, axis=1), np.linalg.norm(P[:, :3, 3] - p, axis=1),
                               atol=1e-12)
    signs = np.sign(np.einsum("ki,ki->k", np.cross(P[:, :3, 1], Q[:, :3, 1]), P[:, :3, 2]))
    assert (signs > 0).any() and (signs < 0).any(), "both turning directions are drawn"


def test_tilt_leans_the_approach_by_the_amount(poses_and_pivots):
    P, p = poses_and_pivots
    Q = perturb_poses(P, p, "tilt", np.deg2rad(10), np.random.default_rng(2))
    lean = np.arccos(np.clip(np.einsum("ki,ki->k", P[:, :3, 2], Q[:, :3, 2]), -1, 1))
    np.testing.assert_allclose(lean, np.deg2rad(10), atol=1e-9)
    np.testing.assert_allclose(_angle(P[:, :3, :3], Q[:, :3, :3]), np.deg2rad(10), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(Q[:, :3, 3] - p, axis=1), np.linalg.norm(P[:, :3, 3] - p, axis=1),
                               atol=1e-12)


def test_shifts_move_across_or_along_the_approach_only(poses_and_pivots):
    P, p = poses_and_pivots
    side = perturb_poses(P, p, "sideways", 0.005, np.random.default_rng(3))
    d = side[:, :3, 3] - P[:, :3, 3]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 0.005, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ki,ki->k", d, P[:, :3, 2]), 0.0, atol=1e-12)
    np.testing.assert_array_equal(side[:, :3, :3], P[:, :3, :3])
    deeper = perturb_poses(P, p, "depth", -0.01, np.random.default_rng(3))
    np.testing.assert_allclose(deeper[:, :3, 3] - P[:, :3, 3], -0.01 * P[:, :3, 2], atol=1e-12)


def test_same_seed_same_perturbation_and_bad_kind_named(poses_and_pivots):
    P, p = poses_and_pivots
    a = perturb_poses(P, p, "tilt", 0.2, np.random.default_rng(5))
    b = perturb_poses(P, p, "tilt", 0.2, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="inplane, tilt, sideways, depth"):
        perturb_poses(P, p, "twist", 0.1, np.random.default_rng(0))


def test_grasps_keep_everything_but_the_pose(poses_and_pivots):
    from hgc.geometry import matrix_to_quat

    P, p = poses_and_pivots
    g = GraspSet(P[:, :3, 3], matrix_to_quat(P[:, :3, :3]), np.ones((50, 20)), np.arange(50) % 5,
                 np.linspace(1, 0, 50), np.arange(50))
    moved = perturb_grasps(g, p, "inplane", 0.5, np.random.default_rng(0))
    np.testing.assert_array_equal(moved.joints, g.joints)
    np.testing.assert_array_equal(moved.types, g.types)
    np.testing.assert_allclose(_angle(g.palm_poses()[:, :3, :3], moved.palm_poses()[:, :3, :3]), 0.5, atol=1e-9)
    assert perturb_grasps(g, p, "inplane", 0.0, np.random.default_rng(0)) is g
