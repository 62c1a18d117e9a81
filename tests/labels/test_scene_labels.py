"""Scene labels: transfer + FCL filter + KD-tree broadcast, and in-scene lifts of labelled grasps."""

import mujoco
import numpy as np
import pytest

from hgc.geometry import make_pose, quat_to_matrix
from hgc.hand import load_hand
from hgc.labels import broadcast_labels, label_scene
from hgc.labels.broadcast import broadcast_labels_reference
from hgc.labels.scene_grasps import ObjectLabels, table_fcl
from hgc.objects import ObjectLibrary
from hgc.objects.collision import fcl_objects
from hgc.sim.drop import settle
from hgc.sim.scene_grasp import SceneGraspWorld

LIFT_RATE = 0.5  # "most" labelled grasps executed in their scene must lift the object


@pytest.fixture(scope="module")
def scenes(grasp_library):
    """Six settled, labelled scenes of the fixture library's objects."""
    root, cfg = grasp_library
    lib = ObjectLibrary(root)
    hand = load_hand()
    rng = np.random.default_rng(11)
    out = []
    for _ in range(6):
        ids = rng.choice(lib.ids(), size=cfg.scenes.objects_per_scene, replace=False)
        records = [lib.get(i) for i in ids]
        s = settle(records, cfg.scenes, rng)
        out.append((records, s.poses, label_scene(root, hand, records, s.poses, cfg.scenes.table_half_extent)))
    return hand, cfg, out


def test_labelled_grasps_are_collision_free_in_the_full_scene(scenes):
    hand, cfg, out = scenes
    collider = hand.collider()
    total = 0
    for records, poses, labels in out:
        parts = [fcl_objects(r, T) for r, T in zip(records, poses, strict=True)]
        for i, lab in enumerate(labels):
            others = [table_fcl(cfg.scenes.table_half_extent)] + [o for j, p in enumerate(parts) if j != i for o in p]
            for r, c in zip(*np.nonzero(lab.graspable), strict=True):
                P = make_pose(quat_to_matrix(lab.quaternion[r, c]), lab.position[r, c])
                assert not collider.colliding_geoms(P, hand.grasp_type(int(c)).init, others)
                assert not collider.colliding_geoms(P, lab.joints[r, c], others)
                total += 1
    assert total > 0, "no labelled grasp in any scene"


def test_labelled_grasps_lift_their_object_in_the_scene(scenes):
    hand, cfg, out = scenes
    results = []
    for records, poses, labels in out:
        world = SceneGraspWorld(hand, records, poses, cfg.scenes.table_half_extent)
        d = mujoco.MjData(world.model)
        for i, lab in enumerate(labels):
            for r, c in list(zip(*np.nonzero(lab.graspable), strict=True))[:5]:
                P = make_pose(quat_to_matrix(lab.quaternion[r, c]), lab.position[r, c])
                results.append(world.execute(d, P, int(c), i, lab.joints[r, c]).success)
    print(f"lift rate of labelled grasps: {np.mean(results):.2f} of {len(results)}")
    assert len(results) >= 5 and np.mean(results) >= LIFT_RATE


def _toy_labels(rng, n_points=40):
    pts = rng.uniform(-0.05, 0.05, size=(n_points, 3))
    g = rng.random((n_points, 5)) < 0.4
    def nan_where(shape):
        a = rng.normal(size=(n_points, 5) + shape)
        a[~g] = np.nan
        return a
    score = rng.random((n_points, 5))
    score[~g] = np.nan
    return ObjectLabels(pts, g, nan_where((3,)), nan_where((4,)), nan_where((20,)), score, 0, 0)


def test_kdtree_broadcast_matches_brute_force():
    rng = np.random.default_rng(0)
    objs = [_toy_labels(rng), _toy_labels(rng)]
    obs = rng.uniform(-0.06, 0.06, size=(3000, 3))
    idx = rng.integers(-1, 2, size=3000)
    fast = broadcast_labels(obs, idx, objs, 0.01, 0.05, np.random.default_rng(1))
    slow = broadcast_labels_reference(obs, idx, objs, 0.01, 0.05, np.random.default_rng(1))
    for f in ("graspable", "labelled"):
        np.testing.assert_array_equal(getattr(fast, f), getattr(slow, f))
    for f in ("positions", "quaternions", "joints", "scores"):
        np.testing.assert_allclose(getattr(fast, f), getattr(slow, f), equal_nan=True, rtol=1e-6)
    # Radius: every labelled object point lies within 1 cm of a labelled point of its own object.
    for i, ob in enumerate(objs):
        mine = np.flatnonzero(fast.labelled & (idx == i))
        d = np.linalg.norm(obs[mine, None] - ob.points[None], axis=2).min(axis=1)
        assert np.all(d <= 0.01)
    # Table points: about 5% labelled (negative), never graspable.
    table = idx < 0
    assert 0.02 < fast.labelled[table].mean() < 0.09
    assert not fast.graspable[table].any()
