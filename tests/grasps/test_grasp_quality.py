"""Grasp synthesis quality: kept grasps are robust, random and open-hand grasps fail.

Runs the real protocol (FCL pre-filter, MuJoCo trials) on small procedural objects.
"""

from collections import OrderedDict

import fcl
import mujoco
import numpy as np
import pytest

from hgc.config import load_config
from hgc.geometry import axis_angle_to_matrix, make_pose, random_rotation
from hgc.grasps.candidates import collision_free, make_candidates
from hgc.grasps.synthesis import make_world, plan_trials
from hgc.hand import GraspType, Hand, load_hand
from hgc.objects import build_object, plan_library
from hgc.objects.collision import fcl_objects
from hgc.sim.grasp_trial import MAX_SLIP, MAX_TURN

FAMILIES = ("cylinder", "box", "torus")
ROBUST_RATE = 0.9  # the bound for re-simulated successful grasps
TRIALS_PER_OBJECT = 400
LOST = (MAX_SLIP, MAX_TURN)  # re-checks judge by the loss thresholds, not the keep margin


@pytest.fixture(scope="module")
def hand():
    return load_hand()


@pytest.fixture(scope="module")
def synthesized(hand, repo_root):
    """Per family: (record, candidates simulated, results)."""
    # 400 trials per object (smoke: 200) keep ~130 successes: the hold-rate checks below then
    # measure the rate to about +-2.5 points instead of +-3.5 (at 200 the heavier-object rate
    # sat within one grasp of its bound on MuJoCo 4.0.1 and 4.1 alike).
    cfg = load_config(repo_root / "conf" / "smoke.yaml", [f"grasps.max_trials_per_object={TRIALS_PER_OBJECT}"])
    specs = {s.family: s for s in reversed(plan_library(cfg, 0))}
    out = {}
    for fam in FAMILIES:
        rec = build_object(specs[fam], cfg)
        plan = plan_trials(hand, rec, cfg.grasps, seed=0)
        world = make_world(hand, rec)
        res = world.run_many(plan.candidates.palm_poses(), plan.candidates.type)
        out[fam] = (rec, plan.candidates, res)
    return out


def _successes(synth):
    for rec, cands, res in synth.values():
        ok = np.array([r.success for r in res])
        yield rec, cands.select(ok)


def test_every_object_has_successful_grasps(synthesized):
    for fam, (_, _, res) in synthesized.items():
        assert sum(r.success for r in res) >= 3, f"{fam}: too few successful grasps"


def test_successful_grasps_hold_under_other_shake_directions(hand, synthesized):
    rng = np.random.default_rng(7)
    held = []
    for rec, good in _successes(synthesized):
        world = make_world(hand, rec)
        d = mujoco.MjData(world.model)
        held += [world.run(d, P, int(t), shake_axes=random_rotation(rng), keep=LOST).success
                 for P, t in zip(good.palm_poses(), good.type, strict=True)]
    assert len(held) >= 10 and np.mean(held) >= ROBUST_RATE, f"{np.mean(held):.2f} of {len(held)}"


def test_successful_grasps_hold_a_heavier_object(hand, synthesized):
    held = []
    for rec, good in _successes(synthesized):
        world = make_world(hand, rec, mass_scale=1.5)
        held += [r.success for r in world.run_many(good.palm_poses(), good.type, keep=LOST)]
    assert len(held) >= 10 and np.mean(held) >= ROBUST_RATE, f"{np.mean(held):.2f} of {len(held)}"


def test_random_palm_poses_near_the_object_mostly_fail(hand, synthesized):
    rng = np.random.default_rng(3)
    wins, tried = 0, 0
    for rec, _, _ in synthesized.values():
        k = 60
        R = np.stack([random_rotation(rng) for _ in range(k)])
        t = rng.normal(size=(k, 3)) * 0.06
        # Random orientation, palm centre 3-10 cm from the object's centre.
        poses = make_pose(R, t)
        types = rng.integers(0, 5, size=k)
        parts = fcl_objects(rec, np.eye(4))
        collider = hand.collider()
        free = [not collider.collides(P, hand.grasp_type(int(c)).init, parts)
                for P, c in zip(poses, types, strict=True)]
        poses, types = poses[free], types[free]
        world = make_world(hand, rec)
        wins += sum(r.success for r in world.run_many(poses, types))
        tried += len(types)
    base = np.mean([r.success for _, _, res in synthesized.values() for r in res])
    assert tried >= 30
    assert wins / tried < 0.5 * base, f"random poses hold {wins}/{tried}, candidates {base:.2f}"


def test_fingers_left_open_fail(hand, synthesized):
    """The same successful poses with the final preset replaced by the initial one."""
    open_types = OrderedDict((n, GraspType(n, t.index, t.init, t.init)) for n, t in hand.grasp_types.items())
    open_hand = Hand(hand.description, open_types)
    held = []
    for rec, good in _successes(synthesized):
        world = make_world(open_hand, rec)
        held += [r.success for r in world.run_many(good.palm_poses(), good.type)]
    assert len(held) >= 10 and np.mean(held) <= 0.05, f"open hand held {np.mean(held):.2f}"


def test_prefilter_drops_poses_inside_the_object(hand):
    """A candidate whose palm sits inside a box is dropped; one well outside is kept."""
    parts = [fcl.CollisionObject(fcl.Box(0.06, 0.06, 0.06), fcl.Transform())]
    pts = np.array([[0.03, 0.0, 0.0], [0.03, 0.0, 0.0]])
    nrm = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    deep = make_candidates(hand, pts[:1], nrm[:1], [0.12], [0.0], [4])  # even the pre-grasp is inside the box
    shallow = make_candidates(hand, pts[:1], nrm[:1], [-0.2], [0.0], [4])  # hand 20 cm away
    assert not collision_free(hand, deep, parts)[0]
    assert collision_free(hand, shallow, parts)[0]


def test_candidate_frames_follow_eq1(hand):
    rng = np.random.default_rng(0)
    n = rng.normal(size=(20, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = rng.normal(size=(20, 3)) * 0.05
    c = make_candidates(hand, p, n, [0.01, 0.02], [-1.0, 0.5], [0, 3])
    R = c.palm_poses()[:, :3, :3]
    np.testing.assert_allclose(np.einsum("kij,kjl->kil", R.transpose(0, 2, 1), R), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-9)
    np.testing.assert_allclose(R[:, :, 2], -c.normal, atol=1e-9)  # palm z = approach = -normal
    # Turning the in-plane angle rotates the finger axis about the approach by the difference.
    a = make_candidates(hand, p[:1], n[:1], [0.01], [0.0, 0.7], [0])
    Ra = a.palm_poses()[:, :3, :3]
    expected = axis_angle_to_matrix(-n[0], 0.7) @ Ra[0]
    np.testing.assert_allclose(Ra[1], expected, atol=1e-9)


def test_budgeted_fcl_filter_tests_few_candidates_and_matches_the_test_everything_reference():
    """budget_free calls the FCL test only until each type's share is met, and picks exactly
    what testing every row first and then taking each type's free rows in the same random
    order (water-filling the shares) picks."""
    from hgc.grasps.synthesis import budget_free

    rng = np.random.default_rng(4)
    types = rng.integers(0, 5, 3000)
    free = rng.uniform(size=3000) < np.where(types == 3, 0.002, 0.4)  # type 3: almost never free
    calls = []

    def test(k):
        calls.append(k)
        return bool(free[k])

    picked, tested, colliding = budget_free(types, 200, np.random.default_rng(9), test)
    assert len(picked) == 200 and tested == len(calls) < 3000 // 2
    assert colliding == tested - 200 and np.all(free[picked])
    # reference: every row tested, each type's free rows in the same permutation order
    order = np.random.default_rng(9)
    groups = [order.permutation(np.flatnonzero(types == t)) for t in np.unique(types)]
    free_lists = [[int(k) for k in g if free[k]] for g in groups]
    take, left = [0] * len(groups), 200
    while left > 0:
        open_ = [i for i, f in enumerate(free_lists) if take[i] < len(f)]
        share = max(left // len(open_), 1)
        for i in open_:
            add = min(share, len(free_lists[i]) - take[i], left)
            take[i] += add
            left -= add
    reference = sorted(k for f, n in zip(free_lists, take, strict=True) for k in f[:n])
    assert picked.tolist() == reference
    counts = np.bincount(types[picked], minlength=5)
    assert counts[3] == free[types == 3].sum() and counts.max() - counts[[0, 1, 2, 4]].min() <= 1
    everything, _, _ = budget_free(types, 0, np.random.default_rng(9), lambda k: bool(free[k]))
    assert everything.tolist() == np.flatnonzero(free).tolist()
