"""Scene labels: in-scene trials, the checks of a stored label, KD-tree broadcast, lifts in the scene."""

import mujoco
import numpy as np
import pytest

from hgc.geometry import make_pose, quat_to_matrix
from hgc.hand import load_hand
from hgc.labels import broadcast_labels, label_scene
from hgc.labels.broadcast import broadcast_labels_reference
from hgc.labels.scene_grasps import ObjectLabels
from hgc.objects.collision import fcl_objects
from hgc.sim.drop import table_fcl
from hgc.sim.execution import TABLE_TOLERANCE, pregrasp_pose
from hgc.sim.scene_grasp import SceneGraspWorld
from tests.conftest import settled_scene

LIFT_RATE = 0.8  # labelled grasps executed again in their scene (approach, close, lift) that lift


@pytest.fixture(scope="module")
def scenes(grasp_library):
    """Six settled, labelled scenes of the fixture library's objects."""
    root, cfg = grasp_library
    hand = load_hand()
    rng = np.random.default_rng(11)
    out = []
    for _ in range(6):
        records, poses = settled_scene(root, cfg, rng)
        labels, trials = label_scene(root, hand, records, poses, cfg, f"test-{len(out)}", rng)
        out.append((records, poses, labels, trials))
    return hand, cfg, out


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_labels_come_from_lifted_trials_and_pass_the_scene_checks(scenes):
    """Pairwise FCL (no broad phase): the open hand at the label's pre-grasp and the closed
    hand at the label are free of the neighbours and of the table below its tolerance."""
    hand, cfg, out = scenes
    collider = hand.collider()
    total = 0
    for records, poses, labels, trials in out:
        assert len(trials["success"]) > 0
        parts = [fcl_objects(r, T) for r, T in zip(records, poses, strict=True)]
        for i, lab in enumerate(labels):
            lifted = sum(s for s, k in zip(trials["success"], trials["object_index"], strict=True) if k == i)
            assert lab.kept == lifted and lab.graspable.sum() <= lifted
            others = [o for j, p in enumerate(parts) if j != i for o in p]
            for r, c in zip(*np.nonzero(lab.graspable), strict=True):
                assert lab.labelled[r]
                P = make_pose(quat_to_matrix(lab.quaternion[r, c]), lab.position[r, c])
                init = hand.grasp_type(int(c)).init
                scene = [table_fcl(cfg.scenes.table_half_extent, sink=TABLE_TOLERANCE), *others]
                assert not collider.colliding_geoms(pregrasp_pose(P), init, scene)
                assert not collider.colliding_geoms(P, lab.joints[r, c], scene)
                total += 1
    assert total > 0, "no labelled grasp in any scene"


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_labelled_grasps_lift_their_object_in_the_scene(scenes):
    hand, cfg, out = scenes
    results = []
    for records, poses, labels, _ in out:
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
    labelled = g.any(1) | (rng.random(n_points) < 0.5)
    return ObjectLabels(pts, labelled, g, nan_where((3,)), nan_where((4,)), nan_where((20,)), score, 0, 0)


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
    # Radius: every labelled object point's nearest surface point is within 1 cm and labelled.
    for i, ob in enumerate(objs):
        mine = np.flatnonzero(fast.labelled & (idx == i))
        d = np.linalg.norm(obs[mine, None] - ob.points[None], axis=2)
        assert np.all(d.min(axis=1) <= 0.01) and np.all(ob.labelled[d.argmin(axis=1)])
    # Table points: about 5% labelled (negative), never graspable.
    table = idx < 0
    assert 0.02 < fast.labelled[table].mean() < 0.09
    assert not fast.graspable[table].any()


def _some_labels(out, per_scene=4):
    for records, poses, labels, _ in out:
        found = [(i, r, c) for i, lab in enumerate(labels) for r, c in zip(*np.nonzero(lab.graspable), strict=True)]
        yield records, poses, labels, found[:per_scene]


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_fingers_left_open_do_not_lift(scenes):
    """Control: the labelled poses executed by a hand whose final presets are its initial
    ones (the fingers never close, nor squeeze) fail."""
    from collections import OrderedDict

    from hgc.hand import GraspType, Hand

    hand, cfg, out = scenes
    open_hand = Hand(hand.description, OrderedDict((n, GraspType(n, t.index, t.init, t.init))
                                                   for n, t in hand.grasp_types.items()))
    lifted = []
    for records, poses, labels, found in _some_labels(out):
        world = SceneGraspWorld(open_hand, records, poses, cfg.scenes.table_half_extent)
        d = mujoco.MjData(world.model)
        for i, r, c in found:
            P = make_pose(quat_to_matrix(labels[i].quaternion[r, c]), labels[i].position[r, c])
            lifted.append(world.execute(d, P, int(c), i).success)
    assert len(lifted) >= 3 and np.mean(lifted) <= 0.1, f"open hand lifted {np.mean(lifted):.2f}"


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_a_neighbour_in_the_way_is_a_collision(scenes, grasp_library):
    """The same grasp with another object dropped into its pre-grasp fails as a collision."""
    hand, cfg, out = scenes
    root, _ = grasp_library
    outcomes = []
    for records, poses, labels, found in _some_labels(out, per_scene=2):
        for i, r, c in found:
            P = make_pose(quat_to_matrix(labels[i].quaternion[r, c]), labels[i].position[r, c])
            wall = np.eye(4)
            wall[:3, 3] = pregrasp_pose(P)[:3, 3] + P[:3, 2] * 0.02  # 2 cm in front of the pre-grasp palm
            blocker = records[(i + 1) % len(records)]
            world = SceneGraspWorld(hand, [*records, blocker], np.concatenate([poses, wall[None]]),
                                    cfg.scenes.table_half_extent)
            res = world.execute(mujoco.MjData(world.model), P, int(c), i, labels[i].joints[r, c])
            outcomes.append(res.outcome)
    assert outcomes and all(o == "collision" for o in outcomes), outcomes
