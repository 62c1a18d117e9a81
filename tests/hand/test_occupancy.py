"""Points inside the hand: the fast test against the slow reference, and against FCL."""

import fcl
import numpy as np
from scipy.spatial import cKDTree

from hgc.geometry import make_pose, random_rotation
from hgc.hand import load_hand
from hgc.hand.occupancy import points_in_hand, points_in_hand_reference, points_in_hand_tree


def test_fast_matches_reference_at_random_configurations():
    hand = load_hand()
    rng = np.random.default_rng(0)
    for _ in range(3):
        pose = make_pose(random_rotation(rng), rng.uniform(-0.05, 0.05, 3))
        lo, hi = hand.joint_limits.T
        joints = hand.couple(rng.uniform(lo, hi))
        geoms = hand.geom_poses(pose[None], joints[None])[0]
        pts = pose[:3, 3] + rng.uniform(-0.15, 0.2, (1500, 3))
        for inflate in (0.0, 0.004):
            fast = points_in_hand(hand.description, geoms, pts, inflate)
            assert np.array_equal(fast, points_in_hand_reference(hand.description, geoms, pts, inflate))
            tree_idx = points_in_hand_tree(hand.description, geoms, pts, cKDTree(pts), inflate)
            assert np.array_equal(tree_idx, np.flatnonzero(fast))
        assert 0 < fast.sum() < len(pts)  # the cloud straddles the hand


def test_agrees_with_fcl_on_tiny_spheres():
    """An independent measure: FCL distance from a 0.1 mm sphere at each point to the hand's geoms."""
    hand = load_hand()
    rng = np.random.default_rng(1)
    pose = np.eye(4)
    joints = hand.grasp_type(4).init
    geoms = hand.geom_poses(pose[None], joints[None])[0]
    objs = hand.collider().set_configuration(pose, joints)
    pts = rng.uniform([-0.08, -0.05, -0.07], [0.07, 0.22, 0.1], (400, 3))
    r = 1e-4  # a sphere of radius r touches a geom iff its centre is within r of it (boxes: but at the corners)
    fast = points_in_hand(hand.description, geoms, pts, inflate=r)
    hits = np.array([any(fcl.collide(fcl.CollisionObject(fcl.Sphere(r), fcl.Transform(p)), o, fcl.CollisionRequest(),
                                     fcl.CollisionResult()) for o in objs) for p in pts])
    assert np.array_equal(fast, hits)
    assert fast.any() and not fast.all()
