"""Bin encoding of grasp labels (hgc.grasps.encoding) and pose-NMS (hgc.grasps.nms)."""

import numpy as np
import pytest

from hgc.geometry import matrix_to_quat, quat_to_matrix, random_rotation
from hgc.grasps.encoding import (
    AZIMUTH,
    BINS,
    DEPTH,
    ELEVATION,
    INPLANE,
    INPLANE_REFERENCES,
    GraspCodec,
    angles_from_rotation,
    inplane_reference,
    rotation_from_angles,
)
from hgc.grasps.nms import pose_nms, pose_nms_reference, rotation_angle_between
from hgc.hand import load_hand


@pytest.fixture(scope="module")
def codec():
    return GraspCodec.from_hand(load_hand())


def random_labels(codec, rng, k=500):
    """Random grasps whose closing point lies on the approach line through the point."""
    R = np.stack([random_rotation(rng) for _ in range(k)])
    R[:, :, 2] *= np.where(R[:, 2, 2] > 0, -1, 1)[:, None]  # approach from above: el <= 90 deg
    R[:, :, 0] = np.cross(R[:, :, 1], R[:, :, 2])
    types = rng.integers(0, 5, k)
    points = rng.uniform(-0.2, 0.2, (k, 3))
    depth = rng.uniform(0.0, 0.08, k)
    pos = points + depth[:, None] * R[:, :, 2] - np.einsum("kij,kj->ki", R, codec.closing_points[types])
    joints = codec.joint_init[types] + rng.uniform(-0.2, 1.2, (k, 20)) * (codec.joint_final - codec.joint_init)[types]
    return points, pos, matrix_to_quat(R), joints, types


@pytest.mark.parametrize("reference", INPLANE_REFERENCES)
def test_angles_round_trip(reference):
    rng = np.random.default_rng(0)
    az, el, ip = rng.uniform(0, 2 * np.pi, 300), rng.uniform(0.01, np.pi / 2, 300), rng.uniform(-np.pi, np.pi, 300)
    R = rotation_from_angles(az, el, ip, reference)
    assert np.allclose(R.transpose(0, 2, 1) @ R, np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    az2, el2, ip2 = angles_from_rotation(R, reference)
    assert np.allclose(az2, az) and np.allclose(el2, el) and np.allclose(ip2, ip)


def test_transport_round_trip_over_every_approach_we_use_top_down_and_horizontal_included():
    """Any palm orientation approaching from above (el in [0, 90] deg) encodes and decodes to itself."""
    rng = np.random.default_rng(5)
    R = np.stack([random_rotation(rng) for _ in range(2000)])
    R[:, :, 2] *= np.where(R[:, 2, 2] > 0, -1, 1)[:, None]
    R[:, :, 0] = np.cross(R[:, :, 1], R[:, :, 2])
    top = rotation_from_angles(rng.uniform(0, 2 * np.pi, 50), np.zeros(50), rng.uniform(-np.pi, np.pi, 50))
    side = rotation_from_angles(rng.uniform(0, 2 * np.pi, 50), np.full(50, np.pi / 2), rng.uniform(-np.pi, np.pi, 50))
    R = np.concatenate([R, top, side])
    back = rotation_from_angles(*angles_from_rotation(R))
    np.testing.assert_allclose(back, R, atol=1e-9)
    y0 = inplane_reference(R[:, :, 2])
    np.testing.assert_allclose(np.linalg.norm(y0, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ki,ki->k", y0, R[:, :, 2]), 0.0, atol=1e-12)


def _tilted_yaws(tilt_deg: float, directions: int = 6):
    """One hand yaw seen top-down, then tilted by ``tilt_deg`` toward ``directions`` azimuths."""
    from hgc.geometry import axis_angle_to_matrix

    base = rotation_from_angles(np.array([0.0]), np.array([0.0]), np.array([0.7]))[0]
    phis = np.arange(directions) * 2 * np.pi / directions
    axes = np.stack([np.cos(phis), np.sin(phis), np.zeros(directions)], 1)
    return axis_angle_to_matrix(axes, np.full(directions, np.deg2rad(tilt_deg))) @ base


def test_transport_inplane_is_continuous_near_top_down_and_elevation_is_not():
    """The same yaw tilted 3 deg any way: transport keeps ip within a few degrees; the earlier
    d a / d el reference spreads it over the whole circle (the degeneracy issue 17 measured)."""
    R = _tilted_yaws(3.0)
    _, el, ip = angles_from_rotation(R, "transport")
    np.testing.assert_allclose(el, np.deg2rad(3.0), atol=1e-9)
    spread = np.rad2deg(np.ptp(np.unwrap(ip)))
    assert spread < 1.0, f"transport: ip spreads {spread:.2f} deg over 6 tilt directions"
    _, _, ip_old = angles_from_rotation(R, "elevation")
    assert np.rad2deg(np.ptp(np.unwrap(ip_old))) > 200.0
    # and the bins: one in-plane bin for all six under transport
    assert len(set(INPLANE.encode(ip)[0].tolist())) == 1


def test_transport_reference_is_smooth_in_the_approach():
    """Nearby approaches have nearby references, across the whole hemisphere (finite differences)."""
    rng = np.random.default_rng(2)
    a = rng.normal(size=(500, 3))
    a[:, 2] = -np.abs(a[:, 2])
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    a = np.concatenate([a, [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]])
    step = rng.normal(size=a.shape) * 1e-4
    b = a + step - np.einsum("ki,ki->k", step, a)[:, None] * a
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    moved = np.linalg.norm(inplane_reference(b) - inplane_reference(a), axis=1)
    assert moved.max() < 5 * np.linalg.norm(b - a, axis=1).max()


def test_top_down_elevation_reference_only_difference_of_azimuth_and_inplane_matters():
    R1 = rotation_from_angles(np.array([0.3]), np.array([0.0]), np.array([0.5]), "elevation")
    R2 = rotation_from_angles(np.array([1.3]), np.array([0.0]), np.array([1.5]), "elevation")
    assert np.allclose(R1, R2)
    assert np.allclose(R1[0, :, 2], [0, 0, -1])
    # transport: at top-down the azimuth does not matter, the in-plane angle alone sets the yaw
    T1 = rotation_from_angles(np.array([0.3]), np.array([0.0]), np.array([0.5]))
    T2 = rotation_from_angles(np.array([1.3]), np.array([0.0]), np.array([0.5]))
    assert np.allclose(T1, T2) and not np.allclose(T1, R1)


@pytest.mark.parametrize("spec", BINS)
def test_bins_round_trip_and_range(spec):
    v = np.random.default_rng(1).uniform(spec.start - spec.width, spec.start + (spec.count + 1) * spec.width, 1000)
    b, r = spec.encode(v)
    assert b.min() >= 0 and b.max() <= spec.count - 1
    inside = (v >= spec.start) & (v < spec.start + spec.count * spec.width)
    assert np.all(np.abs(r[inside]) <= 0.5 + 1e-9)
    assert np.allclose(spec.decode(b, r), v)


def test_values_fall_in_the_public_codes_bins():
    """Known values land in the bins of the public code (azimuth 6 x 60 deg from 0, elevation
    6 x 15 deg from 0, in-plane 12 x 30 deg from -180, depth 8 x 1 cm from 0), with residuals
    that measure the offset from the bin centre in bin widths."""
    deg = np.deg2rad
    cases = [(AZIMUTH, deg([1, 59, 61, 181, 359]), [0, 0, 1, 3, 5], [-29 / 60, 29 / 60, -29 / 60, -29 / 60, 29 / 60]),
             (ELEVATION, deg([0.5, 14, 16, 89]), [0, 0, 1, 5], [-7 / 15, 6.5 / 15, -6.5 / 15, 6.5 / 15]),
             (INPLANE, deg([-179, -151, -149, 0, 179]), [0, 0, 1, 6, 11], [-14 / 30, 14 / 30, -14 / 30, -0.5, 14 / 30]),
             (DEPTH, np.array([0.001, 0.0099, 0.0101, 0.075]), [0, 0, 1, 7], [-0.4, 0.49, -0.49, 0.0])]
    for spec, values, bins, residuals in cases:
        b, r = spec.encode(values)
        assert b.tolist() == bins, spec.name
        assert np.allclose(r, residuals, atol=1e-9), (spec.name, r)


def test_label_encode_decode_round_trip(codec):
    rng = np.random.default_rng(2)
    points, pos, quat, joints, types = random_labels(codec, rng)
    t = codec.encode(points, pos, quat, joints, types)
    assert t.bins.shape == (500, 4) and t.residuals.shape == (500, 4) and t.joints.shape == (500, 20)
    p2, q2, j2 = codec.decode_targets(points, types, t)
    assert np.abs(p2 - pos).max() < 1e-9
    assert rotation_angle_between(q2, quat).max() < 1e-6
    assert np.abs(j2 - joints).max() < 1e-9


def test_residual_precision_bounds_the_error(codec):
    """Decoding with the bin centre (residual 0) is off by at most half a bin per quantity."""
    rng = np.random.default_rng(3)
    points, pos, quat, joints, types = random_labels(codec, rng)
    t = codec.encode(points, pos, quat, joints, types)
    depth = DEPTH.decode(t.bins[:, 3], np.zeros(len(types)))
    R = codec.decode_rotation_bins(t.bins, np.zeros_like(t.residuals))
    R_true = quat_to_matrix(quat)
    approach_err = np.arccos(np.clip(np.sum(R[:, :, 2] * R_true[:, :, 2], 1), -1, 1))
    # Half an elevation bin plus half an azimuth bin (scaled by sin el) bounds the approach error.
    assert approach_err.max() <= ELEVATION.width / 2 + AZIMUTH.width / 2 + 1e-9
    assert np.abs(depth - DEPTH.decode(t.bins[:, 3], t.residuals[:, 3])).max() <= DEPTH.width / 2 + 1e-12


def test_no_joint_head_decodes_final_preset(codec):
    types = np.array([0, 3, 4])
    R = rotation_from_angles(np.zeros(3), np.full(3, 0.5), np.zeros(3))
    _, _, j = codec.decode(np.zeros((3, 3)), types, R, np.full(3, 0.03), None)
    assert np.allclose(j, codec.joint_final[types])


def test_codec_survives_a_dict(codec):
    c2 = GraspCodec.from_dict(codec.to_dict())
    assert all(np.allclose(getattr(c2, k), getattr(codec, k)) for k in GraspCodec.FIELDS)
    assert c2.inplane_reference == codec.inplane_reference == "transport"
    # a checkpoint's codec written before the setting existed measured ip from d a / d el
    legacy = {k: v for k, v in codec.to_dict().items() if k != "inplane_reference"}
    assert GraspCodec.from_dict(legacy).inplane_reference == "elevation"
    with pytest.raises(ValueError, match="model.inplane_reference"):
        GraspCodec.from_hand(load_hand(), "azimuth")


def test_pose_nms_matches_reference_and_suppresses_neighbours():
    rng = np.random.default_rng(4)
    k = 300
    pos = rng.uniform(-0.05, 0.05, (k, 3))
    quat = matrix_to_quat(rotation_from_angles(rng.uniform(0, 0.6, k), rng.uniform(0.2, 0.6, k),
                                               rng.uniform(-0.5, 0.5, k)))
    scores, types = rng.uniform(size=k), rng.integers(0, 2, k)
    keep = pose_nms(pos, quat, scores, types)
    assert np.array_equal(keep, pose_nms_reference(pos, quat, scores, types))
    assert 1 < len(keep) < k
    assert np.all(np.diff(scores[keep]) <= 0)
    assert keep[0] == np.argmax(scores)
    for i, a in enumerate(keep):  # no two kept grasps of one type are within both thresholds
        for b in keep[:i]:
            if types[a] == types[b]:
                assert (np.linalg.norm(pos[a] - pos[b]) >= 0.03
                        or rotation_angle_between(quat[a], quat[b]) >= np.deg2rad(30) - 1e-9)


def test_pose_nms_keeps_distinct_types_and_far_grasps():
    pos = np.array([[0, 0, 0], [0.001, 0, 0], [0.001, 0, 0], [0.2, 0, 0]], float)
    quat = np.tile([1.0, 0, 0, 0], (4, 1))
    keep = pose_nms(pos, quat, np.array([0.9, 0.8, 0.7, 0.6]), np.array([0, 0, 1, 0]))
    assert keep.tolist() == [0, 2, 3]
