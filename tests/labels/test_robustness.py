"""Robustness-scored scene labels: perturbed re-executions, the score they give, the choice of label."""

from collections import OrderedDict

import mujoco
import numpy as np
import pytest

from hgc.geometry import make_pose, quat_to_matrix
from hgc.hand import GraspType, Hand, load_hand
from hgc.io.grasps import read_object_grasps
from hgc.labels import label_scene
from hgc.labels.robustness import PERTURBATIONS, perturbed_palms, robustness
from hgc.labels.scene_grasps import surface_points
from hgc.sim.scene_grasp import SceneGraspWorld
from tests.conftest import settled_scene

TRIALS = 2  # perturbed executions per label in these tests: one in-plane turn, one tilt


def test_perturbed_palms_cycle_through_the_named_errors():
    rng = np.random.default_rng(0)
    R = quat_to_matrix(np.array([0.3, 0.5, -0.2, 0.8]) / np.linalg.norm([0.3, 0.5, -0.2, 0.8]))
    pivot = np.array([0.05, -0.02, 0.04])
    palm = make_pose(R, pivot - 0.06 * R[:, 2])
    out = perturbed_palms(palm, pivot, 4, rng)
    assert out.shape == (4, 4, 4)
    for j, Q in enumerate(out):
        kind, amount = PERTURBATIONS[j % len(PERTURBATIONS)]
        lean = np.arccos(np.clip(Q[:3, 2] @ palm[:3, 2], -1, 1))
        turn = np.arccos(np.clip((np.trace(palm[:3, :3].T @ Q[:3, :3]) - 1) / 2, -1, 1))
        np.testing.assert_allclose(turn, amount, atol=1e-9)
        np.testing.assert_allclose(lean, 0.0 if kind == "inplane" else amount, atol=1e-9)
        # turned about the surface point: the pivot stays where it was relative to the palm's distance
        np.testing.assert_allclose(np.linalg.norm(Q[:3, 3] - pivot), 0.06, atol=1e-12)


@pytest.fixture(scope="module")
def robust_scene(grasp_library):
    """One settled scene of the fixture library labelled twice: without and with robustness trials."""
    root, cfg = grasp_library
    records, poses = settled_scene(root, cfg, np.random.default_rng(5))
    hand = load_hand()
    plain = label_scene(root, hand, records, poses, cfg, "robust-0", np.random.default_rng(9))
    scored_cfg = cfg.model_copy(update={"scenes": cfg.scenes.model_copy(update={"robustness_trials": TRIALS})})
    scored = label_scene(root, hand, records, poses, scored_cfg, "robust-0", np.random.default_rng(9))
    return root, cfg, records, poses, plain, scored


def test_robustness_trials_leave_the_proposals_alone_and_score_every_label(robust_scene):
    root, _, records, _, (plain_labels, plain), (labels, trials) = robust_scene
    # the same proposals were executed with the same outcomes: the perturbations draw from their own stream
    for key in ("object_index", "point_id", "type", "success", "outcome"):
        assert list(plain[key]) == list(trials[key]), key
    ok = np.asarray(trials["success"], bool)
    rob = np.asarray(trials["robustness"], float)
    assert ok.any(), "no label in the scene: the test needs at least one"
    assert np.all(np.isfinite(rob[ok])) and np.all(np.isnan(rob[~ok]))
    np.testing.assert_allclose(rob[ok] * (1 + TRIALS), np.round(rob[ok] * (1 + TRIALS)), atol=1e-6)
    assert np.all((rob[ok] >= 1 / (1 + TRIALS) - 1e-9) & (rob[ok] <= 1.0))
    assert np.all(np.isnan(np.asarray(plain["robustness"], float)))
    # each (surface point, type) label carries the best robustness of the grasps that lifted there
    obj, point, type_ = (np.asarray(trials[k]) for k in ("object_index", "point_id", "type"))
    for i, lab in enumerate(labels):
        np.testing.assert_array_equal(lab.graspable, plain_labels[i].graspable)
        point_ids = surface_points(read_object_grasps(root, records[i].object_id))[0]
        for r, c in zip(*np.nonzero(lab.graspable), strict=True):
            there = ok & (obj == i) & (point == point_ids[r]) & (type_ == c)
            assert there.any()
            assert lab.score[r, c] == pytest.approx(rob[there].max())


def test_a_hand_that_never_closes_scores_only_its_verified_lift(robust_scene):
    """Control: the perturbed executions of an open hand (final preset = initial) never lift,
    so a label's robustness falls to its floor 1 / (1 + trials)."""
    _, cfg, records, poses, _, (labels, _) = robust_scene
    hand = load_hand()
    open_hand = Hand(hand.description, OrderedDict((n, GraspType(n, t.index, t.init, t.init))
                                                   for n, t in hand.grasp_types.items()))
    world = SceneGraspWorld(open_hand, records, poses, cfg.scenes.table_half_extent)
    d = mujoco.MjData(world.model)
    found = [(i, r, c) for i, lab in enumerate(labels) for r, c in zip(*np.nonzero(lab.graspable), strict=True)]
    for i, r, c in found[:3]:
        P = make_pose(quat_to_matrix(labels[i].quaternion[r, c]), labels[i].position[r, c])
        still_open = open_hand.grasp_type(int(c)).init  # closing targets = the open preset
        score, lifted = robustness(world, d, P, int(c), i, still_open, labels[i].points[r], TRIALS,
                                   np.random.default_rng(0))
        assert lifted == 0 and score == pytest.approx(1 / (1 + TRIALS))
