"""The protocols: DexGraspBench's triple and force test, the paper's placed mode, the friction setting."""

import mujoco
import numpy as np
import pytest

from hgc.eval import dexgraspbench as dx
from hgc.eval.physics import protocol_physics
from hgc.eval.protocol import execute
from hgc.geometry import make_pose, quat_to_matrix
from hgc.sim.execution import APPROACH_DISTANCE
from hgc.sim.hand_state import hand_contact_rows
from hgc.sim.scene_grasp import SceneGraspWorld


def _labels(labels):
    """(object, (4, 4) palm pose, type, joints) of every label of the scene."""
    out = []
    for i, lab in enumerate(labels):
        for r, c in zip(*np.nonzero(lab.graspable), strict=True):
            out.append((i, make_pose(quat_to_matrix(lab.quaternion[r, c]), lab.position[r, c]), int(c),
                        lab.joints[r, c]))
    return out


@pytest.fixture()
def world(labelled_scene):
    """A fresh world of the labelled scene (protocol physics changes the model), and its labels."""
    built, labels = labelled_scene
    w = SceneGraspWorld(built.hand, built.records, built.poses, built.table_half_extent)
    return w, _labels(labels)


def test_protocol_physics_sets_mass_and_the_friction_mujoco_uses(world):
    """Mass and inertia of every object, and the friction of hand contacts as MuJoCo computes it
    in a contact (the hand's priority decides it: the hand's geoms must carry the setting)."""
    w, found = world
    m = w.model
    mass0, inertia0 = m.body_mass[w.object_bodies].copy(), m.body_inertia[w.object_bodies].copy()
    table = np.flatnonzero(m.geom_bodyid == 0)
    table_friction = m.geom_friction[table].copy()
    protocol_physics(w, "dexgraspbench", friction=0.3)
    assert np.allclose(m.body_mass[w.object_bodies], dx.MASS)
    assert np.allclose(m.body_inertia[w.object_bodies], inertia0 * (dx.MASS / mass0)[:, None])
    assert np.array_equal(m.geom_friction[table], table_friction)
    seen = []

    def at_stall(dd, body):  # the friction of every hand contact at the stall, as MuJoCo set it
        rows, other, _ = hand_contact_rows(m, dd, w.idx.hand_body)
        seen.append((dd.contact.friction[rows].copy(), other))
    for i, palm, c, joints in found[:3]:
        w.execute(mujoco.MjData(m), palm, c, i, joints, on_stall=at_stall)
    assert seen and sum(len(f) for f, _ in seen) > 0
    for f, other in seen:
        assert np.allclose(f[:, 0], 0.3)  # sliding, in every hand contact (the table's too)
        assert np.allclose(f[other != 0, 2], dx.FRICTION[1])  # [2]: torsional (2 sliding first)
    with pytest.raises(ValueError, match="evaluate.friction"):
        protocol_physics(w, "approach", friction=0.0)


def test_an_object_nobody_holds_resists_no_force_direction(world):
    """Fails-control of the force test: a resting object with gravity off slides away under
    the first force (no weight, so no friction from the table)."""
    w, _ = world
    protocol_physics(w, "dexgraspbench")
    d = mujoco.MjData(w.model)
    w.reset(d)
    mujoco.mj_forward(w.model, d)
    assert dx.force_test(w.model, d, int(w.object_bodies[0]), w.scratch()) == 0
    assert w.model.opt.gravity[2] < 0  # restored


def test_labels_pass_the_force_test_and_open_fingers_fail(world):
    """Labels that lift in our protocol: some pass all six directions; the same grasps with the
    fingers held at the open preset never do."""
    w, found = world
    protocol_physics(w, "dexgraspbench")
    d = mujoco.MjData(w.model)
    passed = 0
    for i, palm, c, joints in found[:6]:
        res = execute(w, d, "dexgraspbench", palm, c, i, joints)
        if res.success:
            assert res.outcome == "lifted" and res.directions == len(dx.DIRECTIONS)
            assert res.lift == pytest.approx(dx.LIFT_HEIGHT, abs=dx.MAX_SHIFT)
            passed += 1
        else:
            assert res.outcome in ("dropped", "slipped", "no_contact", "collision")
        init = w.hand.grasp_type(c).init
        # open: the triple's grasp and squeeze at the initial preset (a squeeze of 0.15 rad stays open)
        opened = execute(w, d, "dexgraspbench", palm, c, i, init - 0.5 * np.sign(w.hand.grasp_type(c).final - init))
        assert not opened.success
    assert passed >= 1


def test_pregrasp_deep_inside_anything_is_a_collision(grasp_library):
    """DexGraspBench's first check: the hand at the pre-grasp penetrating > 1 cm fails at once."""
    from hgc.hand import load_hand
    from hgc.objects import ObjectLibrary

    root, cfg = grasp_library
    lib = ObjectLibrary(root)
    rest = np.eye(4)
    rest[2, 3] = 0.3  # held in the air: only the target can be hit
    w = SceneGraspWorld(load_hand(), [lib.get(lib.ids()[0])], rest[None], cfg.scenes.table_half_extent)
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    palm = make_pose(down, rest[:3, 3] + down[:, 2] * APPROACH_DISTANCE)  # the pre-grasp at the object's centre
    res = dx.dexgraspbench_execute(w, mujoco.MjData(w.model), palm, 0, 0)
    assert res.outcome == "collision" and res.steps == 0


def test_placed_mode_ignores_the_proposed_joints(world):
    """The paper's placed mode closes toward the final preset whatever joints were proposed."""
    w, found = world
    d = mujoco.MjData(w.model)
    i, palm, c, joints = found[0]
    a = execute(w, d, "placed", palm, c, i, joints)
    b = execute(w, d, "placed", palm, c, i, w.hand.grasp_type(c).init)
    assert a.outcome == b.outcome and a.lift == pytest.approx(b.lift, abs=1e-9)
    assert np.allclose(a.joints, b.joints)
