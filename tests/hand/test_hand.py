"""The hand: contract, MJCF stepping, FK vs MuJoCo, presets, FCL collision."""

import fcl
import mujoco
import numpy as np
import pytest

from hgc.geometry import axis_angle_to_matrix, make_pose, matrix_to_quat, quat_to_matrix
from hgc.hand import load_hand
from hgc.hand.kinematics import link_poses_reference

FK_TOLERANCE = 1e-6  # m, the bound between numpy FK and MuJoCo


@pytest.fixture(scope="module")
def hand():
    return load_hand("hit_dlr2")


def random_pose(rng):
    R = axis_angle_to_matrix(rng.normal(size=3), rng.uniform(-np.pi, np.pi))
    return make_pose(R, rng.uniform(-0.3, 0.3, size=3))


def random_joints(hand, rng, n=None):
    lo, hi = hand.joint_limits.T
    q = rng.uniform(lo, hi, size=(n, 20) if n else 20)
    return hand.couple(q)


def test_contract_names_and_presets(hand):
    assert len(hand.joint_names) == 20 and hand.joint_names[0] == "thumb_abd"
    assert hand.joint_names[:4] == ["thumb_abd", "thumb_in", "thumb_out", "thumb_tip"]
    assert len(hand.actuator_names) == 15
    assert hand.joint_limits.shape == (20, 2)
    assert list(hand.grasp_types) == ["parallel_extension", "pen_pinch", "palmar_pinch",
                                      "precision_sphere", "medium_wrap"]
    lo, hi = hand.joint_limits.T
    for t in hand.grasp_types.values():
        for p in (t.init, t.final):
            assert p.shape == (20,) and np.all(p >= lo - 1e-9) and np.all(p <= hi + 1e-9)
            np.testing.assert_allclose(hand.couple(p), p)  # TIP = OUT in every preset


def test_mjcf_steps_two_seconds_with_random_control_without_warnings(hand):
    m = mujoco.MjModel.from_xml_string(hand.to_mjcf())
    d = mujoco.MjData(m)
    assert m.nu == 15 and m.njnt == 21  # free root + 20 hinges
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange.T
    steps = int(2.0 / m.opt.timestep)
    for k in range(steps):
        if k % 50 == 0:
            d.ctrl[:] = rng.uniform(lo, hi)
            d.mocap_pos[0] = [0, 0, 0.3] + rng.uniform(-0.05, 0.05, 3)
        mujoco.mj_step(m, d)
    assert all(d.warning[i].number == 0 for i in range(len(d.warning)))
    assert np.all(np.isfinite(d.qpos))


def _mujoco_state(hand, m, d, palm_pose, joints):
    d.qpos[:3] = palm_pose[:3, 3]
    d.qpos[3:7] = matrix_to_quat(palm_pose[:3, :3])
    for name, q in zip(hand.joint_names, joints, strict=True):
        d.joint(name).qpos[0] = q
    mujoco.mj_kinematics(m, d)


def test_fk_matches_mujoco(hand):
    m = mujoco.MjModel.from_xml_string(hand.to_mjcf())
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    poses = np.stack([random_pose(rng) for _ in range(20)])
    joints = random_joints(hand, rng, 20)
    fast = hand.link_poses(poses, joints)
    geoms = hand.geom_poses(poses, joints)
    geom_names = [g.name for lk in hand.description.links for g in lk.geoms]
    for b in range(20):
        _mujoco_state(hand, m, d, poses[b], joints[b])
        for i, name in enumerate(hand.link_names):
            body = d.body(name)
            assert np.abs(fast[b, i, :3, 3] - body.xpos).max() < FK_TOLERANCE
            assert np.abs(fast[b, i, :3, :3] - body.xmat.reshape(3, 3)).max() < 1e-6
        for g, name in enumerate(geom_names):
            assert np.abs(geoms[b, g, :3, 3] - d.geom(name).xpos).max() < FK_TOLERANCE
            assert np.abs(geoms[b, g, :3, :3] - d.geom(name).xmat.reshape(3, 3)).max() < 1e-6


def test_fast_fk_matches_reference(hand):
    rng = np.random.default_rng(2)
    poses = np.stack([random_pose(rng) for _ in range(5)])
    joints = random_joints(hand, rng, 5)
    fast = hand.link_poses(poses, joints)
    for b in range(5):
        np.testing.assert_allclose(fast[b], link_poses_reference(hand.description, poses[b], joints[b]), atol=1e-12)


def test_preset_applied_in_mujoco_reaches_its_shape(hand):
    """Servoing to each final preset from its init preset lands within 3 deg (free space)."""
    m = mujoco.MjModel.from_xml_string(hand.to_mjcf())
    d = mujoco.MjData(m)
    jid = [m.joint(n).qposadr[0] for n in hand.joint_names]
    for t in hand.grasp_types.values():
        mujoco.mj_resetData(m, d)
        for name, q in zip(hand.joint_names, t.init, strict=True):
            d.joint(name).qpos[0] = q
        d.ctrl[:] = hand.actuator_targets(t.final)
        for _ in range(int(1.0 / m.opt.timestep)):
            mujoco.mj_step(m, d)
        err = np.rad2deg(np.abs(d.qpos[jid] - t.final))
        assert err.max() < 3.0, f"{t.name}: {hand.joint_names[int(err.argmax())]} off by {err.max():.1f} deg"


def _box(half, pose):
    return fcl.CollisionObject(fcl.Box(*(2 * np.asarray(half))), fcl.Transform(pose[:3, :3], pose[:3, 3]))


def test_collision_far_touching_and_fully_contained(hand):
    coll = hand.collider()
    palm = np.eye(4)
    q = hand.grasp_types["medium_wrap"].init
    far = _box([0.05, 0.05, 0.05], make_pose(np.eye(3), [1.0, 0, 0]))
    assert not coll.collides(palm, q, [far])
    # A box crossing the forefinger's proximal link.
    tip = hand.link_poses(palm, q)[hand.link_names.index("fore_proximal")]
    cross = _box([0.005, 0.005, 0.005], make_pose(np.eye(3), tip[:3, 3] + tip[:3, 1] * 0.02))
    assert coll.collides(palm, q, [cross])
    assert "fore_proximal" in coll.colliding_geoms(palm, q, [cross])
    # The whole hand inside one big box: only containment can detect this.
    around = _box([0.5, 0.5, 0.5], make_pose(np.eye(3), [0, 0.05, 0]))
    assert coll.collides(palm, q, [around])
    # A hand geom, e.g. the palm box, is reported even when it holds a small object fully inside it.
    inside = _box([0.002, 0.002, 0.002], make_pose(np.eye(3), [-0.0107, 0.04, -0.0285]))
    assert coll.colliding_geoms(palm, q, [inside]) == ["palm"]


def test_quaternion_roundtrip():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(100, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.sign(q[:, :1])
    np.testing.assert_allclose(matrix_to_quat(quat_to_matrix(q)), q, atol=1e-10)


def test_bad_presets_are_rejected_with_the_file_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("types:\n  t:\n    init: {thumb: [0, 90, 5, 5], fore: [0,5,5,5], middle: [0,5,5,5], "
                   "ring: [0,5,5,5], little: [0,5,5,5]}\n    final: {thumb: [0,5,5,5], fore: [0,5,5,5], "
                   "middle: [0,5,5,5], ring: [0,5,5,5], little: [0,5,5,5]}\n")
    with pytest.raises(ValueError, match=r"bad.yaml: types.t.init: thumb_in"):
        load_hand("hit_dlr2", presets=bad)
    uncoupled = tmp_path / "uncoupled.yaml"
    uncoupled.write_text(bad.read_text().replace("[0, 90, 5, 5]", "[0, 5, 5, 9]"))
    with pytest.raises(ValueError, match="must equal OUT"):
        load_hand("hit_dlr2", presets=uncoupled)
    with pytest.raises(ValueError, match="unknown hand"):
        load_hand("shadow")


def test_fingertips_are_the_distal_link_ends(hand):
    """Fingertip = distal joint + 27 mm along the distal link, checked against MuJoCo's frames."""
    m = mujoco.MjModel.from_xml_string(hand.to_mjcf())
    d = mujoco.MjData(m)
    rng = np.random.default_rng(4)
    pose, q = random_pose(rng), random_joints(hand, rng)
    _mujoco_state(hand, m, d, pose, q)
    tips = hand.fingertip_positions(pose, q)[0]
    for k, finger in enumerate(["thumb", "fore", "middle", "ring", "little"]):
        b = d.body(f"{finger}_distal")
        expected = b.xpos + b.xmat.reshape(3, 3)[:, 1] * 0.027
        assert np.abs(tips[k] - expected).max() < FK_TOLERANCE
