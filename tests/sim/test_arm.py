"""The arm motions after the stall: the wrist's path (against a slow reference), the palm's
acceleration as MuJoCo measures it, the grip, and the protocols that pick a motion."""

import mujoco
import numpy as np
import pytest

from hgc.eval.drop_causes import GripTrace
from hgc.eval.physics import MODE_ARM, PAPER_FORCE, PAPER_KP, PAPER_VISCOSITY, protocol_physics
from hgc.eval.protocol import execute
from hgc.geometry import make_pose, quat_to_matrix
from hgc.hand.mjcf import TIMESTEP
from hgc.sim.arm import (
    LIFT_HEIGHT,
    LIFT_STEPS,
    SMOOTH,
    STAIRCASE,
    ArmMotion,
    arm_motion,
    min_jerk,
)
from hgc.sim.execution import CHUNK
from hgc.sim.scene_grasp import SceneGraspWorld


def _reference_staircase(step: int) -> float:
    """The wrist target of the execution before the smooth arm, written as it was: a loop over
    chunks, each setting LIFT_HEIGHT * (chunk end) / LIFT_STEPS before its CHUNK steps."""
    for k in range(0, 10 * LIFT_STEPS, CHUNK):
        if k < step <= k + CHUNK:
            return LIFT_HEIGHT * min(1.0, (k + CHUNK) / LIFT_STEPS)
    return LIFT_HEIGHT


def test_staircase_rise_is_the_old_loop_step_by_step():
    for step in range(1, LIFT_STEPS + 120):
        assert STAIRCASE.rise(step) == pytest.approx(_reference_staircase(step), abs=1e-12)
    assert STAIRCASE.rise(0) == 0.0


def test_smooth_rise_starts_and_ends_at_rest_with_bounded_acceleration():
    k = np.arange(0, SMOOTH.settle_steps + SMOOTH.lift_steps + 50)
    z = np.array([SMOOTH.rise(int(i)) for i in k])
    assert np.all(z[: SMOOTH.settle_steps + 1] == 0.0), "the wrist is still while the squeeze settles"
    assert z[-1] == pytest.approx(LIFT_HEIGHT)
    assert np.all(np.diff(z) >= -1e-15), "never moves down"
    v = np.diff(z) / TIMESTEP
    a = np.diff(z, 2) / TIMESTEP**2
    assert abs(v[SMOOTH.settle_steps]) < 1e-3 and abs(v[-1]) < 1e-9, "starts and ends at rest"
    assert np.abs(a).max() == pytest.approx(SMOOTH.peak_acceleration, rel=0.02)
    assert SMOOTH.peak_acceleration < 0.3 * 9.81
    jumps = np.diff(np.array([STAIRCASE.rise(int(i)) for i in k]))
    assert jumps.max() == pytest.approx(LIFT_HEIGHT * CHUNK / LIFT_STEPS), "the staircase jumps 6.25 mm"


def test_min_jerk_against_its_definition():
    s = np.linspace(-0.2, 1.2, 57)
    c = np.clip(s, 0, 1)
    assert np.allclose(min_jerk(s), 10 * c**3 - 15 * c**4 + 6 * c**5)


def test_named_motions_and_bad_ones():
    assert arm_motion("smooth") is SMOOTH and arm_motion("staircase") is STAIRCASE
    with pytest.raises(KeyError, match="known: smooth, staircase.*scenes.arm"):
        arm_motion("jerky")
    with pytest.raises(ValueError, match="squeeze"):
        ArmMotion(name="bad", squeeze=-0.1, settle_steps=0, profile="smooth")
    with pytest.raises(ValueError, match="profile"):
        ArmMotion(name="bad", squeeze=0.1, settle_steps=0, profile="jump")


def _labels(labels, n):
    out = []
    for i, lab in enumerate(labels):
        for r, c in zip(*np.nonzero(lab.graspable), strict=True):
            out.append((i, make_pose(quat_to_matrix(lab.quaternion[r, c]), lab.position[r, c]), int(c),
                        lab.joints[r, c]))
    return out[:n]


def test_palm_acceleration_measured_in_mujoco_follows_the_motion(labelled_scene):
    """MuJoCo's palm (not the commanded path) accelerates far harder on the staircase: the
    weld chases a 6.25 mm jump every 20 ms; the smooth arm's palm stays near its command."""
    world, labels = labelled_scene
    palm_pose_grasps = _labels(labels, 2)
    assert palm_pose_grasps
    peaks = {}
    for arm in (SMOOTH, STAIRCASE):
        w = SceneGraspWorld(world.hand, world.records, world.poses, world.table_half_extent, arm=arm)
        d = mujoco.MjData(w.model)
        peak = []
        for i, palm, c, joints in palm_pose_grasps:
            trace = GripTrace(w.model, w.idx)
            w.execute(d, palm, c, i, joints, on_lift=trace.record)
            acc = trace.palm_acceleration(TIMESTEP)
            lifting = acc[arm.settle_steps + 2: arm.settle_steps + arm.lift_steps]
            if len(lifting):
                peak.append(np.abs(lifting).max())
        peaks[arm.name] = max(peak)
    assert peaks["smooth"] < 2.0 * SMOOTH.peak_acceleration
    assert peaks["staircase"] > 5.0 * peaks["smooth"]


def test_grip_holds_at_the_force_limit_and_open_fingers_lift_nothing(labelled_scene):
    """Lifted labels under the smooth arm: the hand presses on the object all the way up; the
    same grasps with the servo targets held at the open preset (fingers-open control) never lift."""
    world, labels = labelled_scene
    grasps = _labels(labels, 4)
    w = SceneGraspWorld(world.hand, world.records, world.poses, world.table_half_extent, arm=SMOOTH)
    d = mujoco.MjData(w.model)
    lifted = 0
    for i, palm, c, joints in grasps:
        trace = GripTrace(w.model, w.idx)
        r = w.execute(d, palm, c, i, joints, on_lift=trace.record)
        if r.success:
            lifted += 1
            carried = np.asarray(trace.grip[SMOOTH.settle_steps:])
            assert np.all(carried[:-1] > 0.5), "the hand keeps pressing on the object it carries"
        w.arm = ArmMotion(name="open", squeeze=0.0, settle_steps=0, profile="smooth")  # fingers-open control
        assert not w.execute(d, palm, c, i, world.hand.grasp_type(c).init).success
        w.arm = SMOOTH
    assert lifted >= 1


def test_modes_pick_their_motion_and_paper_sim_sets_its_servos(labelled_scene):
    world, labels = labelled_scene
    w = SceneGraspWorld(world.hand, world.records, world.poses, world.table_half_extent)
    protocol_physics(w, "approach_staircase")
    assert w.arm is STAIRCASE and MODE_ARM["approach"] is SMOOTH
    protocol_physics(w, "paper_sim")
    m, a = w.model, w.idx.ctrl_index
    assert np.all(m.actuator_gainprm[a, 0] == PAPER_KP) and np.all(m.actuator_biasprm[a, 1] == -PAPER_KP)
    assert np.all(m.actuator_forcerange[a, 1] == PAPER_FORCE) and m.opt.viscosity == PAPER_VISCOSITY
    d = mujoco.MjData(m)
    for i, palm, c, joints in _labels(labels, 3):
        r = execute(w, d, "paper_sim", palm, c, i, joints)
        assert r.outcome != "unstable", "the stiff servos stay stable at our time step"
    with pytest.raises(ValueError, match="evaluate.mode"):
        protocol_physics(w, "sideways")


def test_tabulated_rises_are_the_step_by_step_ones():
    for arm in (SMOOTH, STAIRCASE):
        table = arm.rises
        assert len(table) == arm.settle_steps + arm.lift_steps
        assert all(table[k - 1] == arm.rise(k) for k in range(1, len(table) + 1))
        assert np.all(np.diff(table) >= 0) and table[-1] == pytest.approx(LIFT_HEIGHT)
