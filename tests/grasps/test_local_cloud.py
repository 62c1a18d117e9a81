"""The cloud around a grasp in the palm frame: fast crop against the slow reference, known points."""

import numpy as np
import pytest

from hgc.geometry import make_pose, random_rotation
from hgc.grasps.local_cloud import BOX_HI, BOX_LO, COORD_SCALE, grasp_crops, grasp_crops_reference, grasp_globals


@pytest.mark.parametrize("n", [6000, 12000])  # a cloud kept whole, and one cut to CROP_CLOUD_POINTS first
def test_fast_crop_equals_reference(n):
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.3, 0.3, (n, 3))
    owner = rng.integers(-1, 4, n)
    poses = np.stack([make_pose(random_rotation(rng), rng.uniform(-0.1, 0.1, 3)) for _ in range(12)])
    targets = rng.integers(0, 4, 12)
    for m in (64, 2000):  # a subset of the box, and fewer points than asked (repeats)
        fast = grasp_crops(pts, owner, poses, targets, m, np.random.default_rng(5))
        slow = grasp_crops_reference(pts, owner, poses, targets, m, np.random.default_rng(5))
        assert np.array_equal(fast, slow)


def test_known_points_land_at_their_palm_coordinates_with_flags():
    R = random_rotation(np.random.default_rng(1))
    T = make_pose(R, np.array([0.1, -0.05, 0.2]))
    local = np.array([[0.0, 0.05, 0.08], [0.02, 0.1, -0.1], [0.0, 0.0, 0.5]])  # in, in (approach path), out
    world = local @ R.T + T[:3, 3]
    crop = grasp_crops(world, np.array([3, -1, 3]), T[None], np.array([3]), 8, np.random.default_rng(0))[0]
    got = crop[:, :3] * COORD_SCALE
    near = [np.isclose(got, p, atol=1e-6).all(1) for p in local]
    assert near[0].any() and near[1].any() and not near[2].any()  # the far point is outside the box
    assert np.all(near[0] | near[1])
    for r in crop:
        on_target = np.allclose(r[:3] * COORD_SCALE, local[0], atol=1e-6)
        assert r[3] == float(on_target) and r[4] == float(not on_target)
    assert np.all(BOX_LO < local[:2]) and np.all(local[:2] < BOX_HI)


def test_empty_box_gives_zeros_and_globals_give_gravity_in_palm_frame():
    T = np.eye(4)
    crop = grasp_crops(np.array([[1.0, 1.0, 1.0]]), np.array([0]), T[None], np.array([0]), 4,
                       np.random.default_rng(0))
    assert not crop.any()
    g = grasp_globals(np.stack([np.eye(4), make_pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3))]), np.array([2, 4]), 5)
    assert np.array_equal(g[:, :5].argmax(1), [2, 4])
    assert np.allclose(g[0, 5:], [0, 0, -1]) and np.allclose(g[1, 5:], [0, 0, 1])  # palm up: gravity along +z
