"""The cheap execution settings: named settings, the lift verdict, sleeping objects, and outcomes
that agree with the reference settings on stored labels."""

import mujoco
import numpy as np
import pytest

from hgc.geometry import make_pose, quat_to_matrix
from hgc.sim.arm import LIFT_HEIGHT, LIFT_STEPS
from hgc.sim.execution_settings import (
    FAST,
    LIFT_DECISION_MARGIN,
    LIFT_DECISION_MIN_RISE,
    LIFT_SETTLED_CHUNKS,
    REFERENCE,
    ExecutionSettings,
    execution_settings,
)
from hgc.sim.scene_grasp import LIFT_SUCCESS, LiftVerdict, SceneGraspWorld


def test_named_settings_and_their_errors():
    assert execution_settings("reference") is REFERENCE and execution_settings("fast") is FAST
    with pytest.raises(KeyError, match="known: reference, fast.*scenes.execution"):
        execution_settings("turbo")
    with pytest.raises(ValueError, match="stall_speed"):
        ExecutionSettings(name="bad", stall_speed=0.0, decide_lift=False)
    with pytest.raises(ValueError, match="approach_speed"):
        ExecutionSettings(name="bad", stall_speed=0.1, decide_lift=False, approach_speed=5.0)


def _feed(verdict: LiftVerdict, slip_per_chunk: float, chunks: int = LIFT_STEPS // 10) -> tuple[int, float | None]:
    """Chunk at which the verdict decided and its prediction; the wrist rises linearly, the
    object follows it less ``slip_per_chunk`` m per chunk (after a 2 cm slip in the first 5)."""
    z = verdict.z0
    for k in range(1, chunks + 1):
        wrist = LIFT_HEIGHT * k / chunks
        step = LIFT_HEIGHT / chunks
        z += step - (0.004 if k <= 5 else slip_per_chunk)
        got = verdict.update(z, wrist)
        if got is not None:
            return k, got
    return chunks, None


def test_lift_verdict_decides_held_objects_early_and_leaves_slipping_ones_to_the_end():
    k, predicted = _feed(LiftVerdict(0.1), 0.0)  # held after a 2 cm slip: rises 23 cm in the end
    assert predicted == pytest.approx(LIFT_HEIGHT - 0.02, abs=1e-9)
    assert LIFT_HEIGHT * k / (LIFT_STEPS // 10) >= LIFT_DECISION_MIN_RISE
    assert k < LIFT_STEPS // 10 // 2, "a held object is decided in the first half of the lift"
    # Still slipping 1 mm per chunk (0.05 m/s): never settled, no verdict.
    assert _feed(LiftVerdict(0.1), 0.001)[1] is None


def test_lift_verdict_leaves_close_calls_to_the_full_lift():
    verdict = LiftVerdict(0.0)
    near = LIFT_SUCCESS + LIFT_DECISION_MARGIN / 2  # predicted rise inside the margin
    for k in range(1, LIFT_SETTLED_CHUNKS + 10):
        wrist = 0.06 + 0.001 * k
        assert verdict.update(near - (LIFT_HEIGHT - wrist), wrist) is None
    low = LiftVerdict(0.0)  # settled far below the threshold: a drop, decided
    got = [low.update(0.1 - (LIFT_HEIGHT - (0.06 + 0.001 * k)), 0.06 + 0.001 * k) for k in range(1, 8)]
    assert got[-1] == pytest.approx(0.1) and got[-1] < LIFT_SUCCESS - LIFT_DECISION_MARGIN


def _stored_grasps(labels, n: int):
    """The first ``n`` stored labels: (palm (4, 4) world, type, object index, joints (20,))."""
    out = []
    for i, lab in enumerate(labels):
        for r, c in zip(*np.nonzero(lab.graspable), strict=True):
            out.append((make_pose(quat_to_matrix(lab.quaternion[r, c]), lab.position[r, c]), int(c), i,
                        lab.joints[r, c]))
    return out[:n]


def test_objects_start_asleep_and_only_what_the_hand_touches_moves(labelled_scene):
    """MuJoCo's own sleep state: every object asleep at the start, the hand awake; after a grasp
    the objects that were never woken are exactly where they rested (an independent check of
    'frozen until touched': their qpos, not the execution's own figures)."""
    world, labels = labelled_scene
    # One more object alone in a corner of the table, as it rests in the pile (a pile object
    # that lies on the table itself, moved there): the pile wakes as a whole, it must not.
    low = [float((r.mesh.vertices @ T[:3, :3].T + T[:3, 3])[:, 2].min()) for r, T in zip(world.records, world.poses,
                                                                                            strict=True)]
    k = int(np.argmin(low))
    alone = world.poses[k].copy()
    alone[:2, 3] = (0.3, -0.3)
    records, poses = [*world.records, world.records[k]], np.concatenate([world.poses, alone[None]])
    fast = SceneGraspWorld(world.hand, records, poses, world.table_half_extent, FAST)
    d = mujoco.MjData(fast.model)
    fast.reset(d)
    assert d.ntree_awake == 1, "only the hand's tree is awake at the start"
    rest = d.qpos.copy()
    m = fast.model
    woken = np.zeros(m.ntree, dtype=bool)

    def trace(state, phase):  # every few steps: which trees are awake
        woken[:] |= state.tree_asleep < 0

    fast.executor.on_step = trace
    palm, c, i, joints = _stored_grasps(labels, 1)[0]
    fast.execute(d, palm, c, i, joints)
    for j, body in enumerate(fast.object_bodies):
        jnt = m.body_jntadr[body]
        q = slice(m.jnt_qposadr[jnt], m.jnt_qposadr[jnt] + 7)
        if j == i:
            assert woken[m.body_treeid[body]] and not np.array_equal(d.qpos[q], rest[q]), "the grasped object moved"
        elif not woken[m.body_treeid[body]]:
            assert np.array_equal(d.qpos[q], rest[q])
    assert not woken[m.body_treeid[fast.object_bodies[-1]]], "the object alone in the corner slept throughout"
    reference = SceneGraspWorld(world.hand, records, poses, world.table_half_extent, REFERENCE)
    d2 = mujoco.MjData(reference.model)
    reference.reset(d2)
    assert d2.ntree_awake == len(records) + 1, "the reference keeps every object awake"


def test_fast_and_reference_agree_on_stored_labels_with_fewer_steps(labelled_scene):
    """Stored labels (verified grasps) lift under both settings alike, and the fast ones take
    fewer steps (the benchmark measures the agreement on >= 1,000 label-stage executions)."""
    world, labels = labelled_scene
    grasps = _stored_grasps(labels, 8)
    assert len(grasps) >= 4
    fast = SceneGraspWorld(world.hand, world.records, world.poses, world.table_half_extent, FAST)
    ref = SceneGraspWorld(world.hand, world.records, world.poses, world.table_half_extent, REFERENCE)
    df, dr = mujoco.MjData(fast.model), mujoco.MjData(ref.model)
    same, fewer = 0, 0
    for palm, c, i, joints in grasps:
        a, b = fast.execute(df, palm, c, i, joints), ref.execute(dr, palm, c, i, joints)
        same += a.success == b.success
        fewer += a.steps < b.steps
        if a.success and b.success:
            assert a.lift == pytest.approx(b.lift, abs=LIFT_DECISION_MARGIN + 0.01)
    assert same >= len(grasps) - 1
    assert fewer >= len(grasps) - 1
