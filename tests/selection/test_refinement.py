"""Refinement at test time: a local search by the evaluator's score around the best candidates."""

import numpy as np

from hgc.geometry import quat_to_matrix
from hgc.grasps.grasp_set import GraspSet
from hgc.selection.refinement import refine_by_evaluator, variants


class TowardGoal:
    """A stand-in scorer with a known answer: the closer a palm is to GOAL, the higher its P(lift)."""

    GOAL = np.array([0.004, -0.003, 0.05])

    def score(self, points, object_index, grasps, targets):
        assert np.array_equal(targets, object_index[grasps.point_indices])
        return np.exp(-np.linalg.norm(grasps.positions - self.GOAL, axis=1) / 0.01)


def _grasps(k: int, rng) -> GraspSet:
    q = rng.normal(size=(k, 4))
    return GraspSet(rng.normal(0, 0.01, (k, 3)) + [0, 0, 0.05], q / np.linalg.norm(q, axis=1, keepdims=True),
                    np.zeros((k, 20)), rng.integers(0, 5, k), np.zeros(k), np.arange(k))


def test_variants_stay_within_the_shift_and_turn_limits():
    rng = np.random.default_rng(0)
    g = _grasps(5, rng)
    points = rng.normal(0, 0.02, (5, 3))
    shift, turn = 0.005, np.deg2rad(5.0)
    v = variants(g, points, 12, shift, turn, rng)
    assert len(v) == 60
    for k in range(5):
        R0 = quat_to_matrix(g.quaternions[k])
        for j in range(12):
            R = quat_to_matrix(v.quaternions[k * 12 + j])
            angle = np.arccos(np.clip((np.trace(R0.T @ R) - 1) / 2, -1, 1))
            moved = np.linalg.norm(v.positions[k * 12 + j] - g.positions[k])
            arm = np.linalg.norm(g.positions[k] - points[k])  # a turn about the point moves the palm along an arc
            assert angle <= turn + 1e-9 and moved <= max(shift, 2 * np.sin(turn / 2) * arm) + 1e-9
            assert v.types[k * 12 + j] == g.types[k] and v.point_indices[k * 12 + j] == g.point_indices[k]


def test_refinement_only_raises_scores_and_leaves_the_rest():
    rng = np.random.default_rng(1)
    scorer = TowardGoal()
    g = _grasps(8, rng)
    object_index = np.array([0, 0, 0, 1, 1, 1, 1, -1])
    g = g.select(np.arange(7))  # grasps of objects 0 and 1
    g = GraspSet(g.positions, g.quaternions, g.joints, g.types, scorer.score(None, object_index, g, object_index[:7]),
                 g.point_indices)
    ranked = g.select(np.argsort(-g.scores, kind="stable"))
    points = np.tile(TowardGoal.GOAL, (8, 1)) + rng.normal(0, 0.01, (8, 3))
    out = refine_by_evaluator(scorer, ranked, points, object_index, top=2, samples=32, shift=0.005,
                              turn=np.deg2rad(5), rng=np.random.default_rng(2))
    assert len(out) == len(ranked)
    owner = object_index[ranked.point_indices]
    top = np.concatenate([np.flatnonzero(owner == o)[:2] for o in (0, 1)])
    refined, rest = out.select(np.arange(4)), out.select(np.arange(4, 7))
    # each refined grasp's score is the scorer's for its pose, and no worse than where it began
    np.testing.assert_allclose(refined.scores,
                               scorer.score(None, object_index, refined, object_index[refined.point_indices]))
    before = dict(zip(ranked.point_indices[top].tolist(), ranked.scores[top].tolist(), strict=True))
    assert all(s >= before[p] - 1e-12 for p, s in zip(refined.point_indices.tolist(), refined.scores.tolist(),
                                                       strict=True))
    assert refined.scores.sum() > ranked.scores[top].sum()  # the search found better poses
    assert np.all(np.diff(refined.scores) <= 0)  # ranked again
    others = np.setdiff1d(np.arange(len(ranked)), top)
    np.testing.assert_array_equal(rest.positions, ranked.positions[others])  # untouched, in their order


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    """The slow obvious rotation matrix about a unit ``axis`` by ``angle`` rad."""
    x, y, z = axis
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_inplane_turns_against_a_rotation_by_hand():
    """Each grasp at count evenly spaced in-plane angles: the approach axis and the distance to
    the pivot kept, the palm turned by 2 pi (j + 1) / count about the approach through the point."""
    from hgc.grasps.perturbation import inplane_turns

    rng = np.random.default_rng(3)
    g = _grasps(4, rng)
    points = rng.normal(0, 0.02, (4, 3))
    turned = inplane_turns(g, points, 12)
    assert len(turned) == 4 * 11
    for k in range(4):
        R0 = quat_to_matrix(g.quaternions[k])
        p = points[g.point_indices[k]]
        for j in range(11):
            row = k * 11 + j
            turn = _rodrigues(R0[:, 2], 2 * np.pi * (j + 1) / 12)
            np.testing.assert_allclose(quat_to_matrix(turned.quaternions[row]), turn @ R0, atol=1e-9)
            np.testing.assert_allclose(turned.positions[row], p + turn @ (g.positions[k] - p), atol=1e-9)
            assert turned.types[row] == g.types[k]
    assert len(inplane_turns(g, points, 1)) == 0


def test_refinement_by_inplane_angles_finds_the_turned_goal():
    """A scorer that wants one in-plane angle, 90 deg from the grasp's: with 4 angles enumerated the
    refined grasp is turned there; the random variants (5 deg at most) cannot reach it."""
    from hgc.geometry import matrix_to_quat

    rng = np.random.default_rng(4)
    g = _grasps(1, rng)
    R0 = quat_to_matrix(g.quaternions[0])
    goal = _rodrigues(R0[:, 2], np.pi / 2) @ R0

    class TowardTurn:
        def score(self, points, object_index, grasps, targets):
            R = quat_to_matrix(grasps.quaternions)
            return np.exp(-np.linalg.norm(R - goal, axis=(1, 2)))

    scorer = TowardTurn()
    object_index = np.zeros(1, dtype=int)
    points = g.positions.copy()  # the pivot at the palm: turns do not move it
    g = GraspSet(g.positions, g.quaternions, g.joints, g.types, scorer.score(None, None, g, None), g.point_indices)
    random_only = refine_by_evaluator(scorer, g, points, object_index, top=1, samples=8, shift=0.005,
                                      turn=np.deg2rad(5), rng=np.random.default_rng(5))
    with_turns = refine_by_evaluator(scorer, g, points, object_index, top=1, samples=8, shift=0.005,
                                     turn=np.deg2rad(5), rng=np.random.default_rng(5), inplane=4)
    assert random_only.scores[0] < 0.5
    np.testing.assert_allclose(quat_to_matrix(with_turns.quaternions[0]), goal, atol=1e-9)
    assert abs(abs(matrix_to_quat(goal) @ with_turns.quaternions[0]) - 1) < 1e-9
