"""Ferrari-Canny epsilon: known cube grasps, agreement with the brute-force reference, invariances."""

import numpy as np
import pytest

from hgc.grasps.quality import (
    EDGES,
    contact_wrenches,
    epsilon_quality,
    epsilon_quality_reference,
    force_closure,
)

HALF = 0.03  # m, half side of the test cube (centre of mass at the origin)
PINCH_OFFSET = 0.01  # m, the two fingers on the -x face sit this far either side of the centre line


def pinch(friction=0.5):
    """A cube held on opposite faces: two fingers on the -x face, a thumb on the +x face."""
    P = np.array([[-HALF, PINCH_OFFSET, 0.0], [-HALF, -PINCH_OFFSET, 0.0], [HALF, 0.0, 0.0]])
    N = np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0]])
    return P, N, np.zeros(3), friction, HALF


def six_faces():
    P = np.vstack([np.eye(3), -np.eye(3)]) * HALF
    return P, -P / HALF, np.zeros(3), 0.5, HALF


def test_wrenches_have_unit_normal_force_and_scaled_torque():
    P, N, c, mu, s = pinch()
    w = contact_wrenches(P, N, c, mu, s)
    assert w.shape == (3 * EDGES, 6)
    f = w[:, :3].reshape(3, EDGES, 3)
    np.testing.assert_allclose(np.einsum("ced,cd->ce", f, N), 1.0)  # unit normal component
    tangential = f - N[:, None] * 1.0
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=2), mu)  # on the cone's rim
    np.testing.assert_allclose(w[:, 3:], np.cross(np.repeat(P, EDGES, 0), w[:, :3]) / s)


def test_opposite_faces_pinch_is_force_closure_with_the_known_epsilon():
    P, N, c, mu, s = pinch(friction=1.0)
    # Exact for 6 cone edges and mu = 1 (found by the brute-force enumeration, a rational 1/7).
    assert epsilon_quality(P, N, c, mu, s, edges=6) == pytest.approx(1.0 / 7.0, rel=1e-9)
    P, N, c, mu, s = pinch(friction=0.5)
    eps = epsilon_quality(P, N, c, mu, s)
    assert eps > 0.05 and force_closure(P, N, c, mu, s)
    assert eps == pytest.approx(epsilon_quality_reference(P, N, c, mu, s, edges=EDGES), rel=1e-9)


def test_without_friction_the_pinch_is_not_force_closure():
    P, N, c, _, s = pinch()
    assert epsilon_quality(P, N, c, 0.0, s) == 0.0
    assert not force_closure(P, N, c, 0.0, s)


def test_two_point_contacts_never_resist_torsion_about_their_line():
    P = np.array([[-HALF, 0.0, 0.0], [HALF, 0.0, 0.0]])
    N = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert epsilon_quality(P, N, np.zeros(3), 1.0, HALF) == 0.0


def test_contacts_on_one_face_are_not_force_closure():
    P = np.array([[-HALF, 0.01, 0.0], [-HALF, -0.01, 0.01], [-HALF, 0.0, -0.01]])
    N = np.tile([1.0, 0.0, 0.0], (3, 1))
    assert epsilon_quality(P, N, np.zeros(3), 0.5, HALF) == 0.0
    assert epsilon_quality_reference(P, N, np.zeros(3), 0.5, HALF, edges=4) == 0.0


def test_fewer_than_two_contacts_give_zero():
    assert epsilon_quality(np.zeros((1, 3)), np.array([[0, 0, 1.0]]), np.zeros(3), 0.5, 0.1) == 0.0
    assert epsilon_quality(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3), 0.5, 0.1) == 0.0


def test_six_faces_beat_the_three_finger_pinch():
    assert epsilon_quality(*six_faces()) > 1.5 * epsilon_quality(*pinch())


def test_fast_agrees_with_reference_on_random_contact_sets():
    rng = np.random.default_rng(0)
    compared, positive = 0, 0
    while compared < 12:
        C = int(rng.integers(3, 5))
        dirs = rng.normal(size=(C, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        P = dirs * 0.04  # contacts on a sphere of radius 4 cm around its centre
        N = -dirs + 0.3 * rng.normal(size=(C, 3))  # roughly inward normals
        N /= np.linalg.norm(N, axis=1, keepdims=True)
        c = rng.normal(size=3) * 0.005
        mu = float(rng.uniform(0.3, 1.0))
        fast = epsilon_quality(P, N, c, mu, 0.04, edges=4)
        ref = epsilon_quality_reference(P, N, c, mu, 0.04, edges=4)
        assert fast == pytest.approx(ref, rel=0.05, abs=1e-9)
        compared += 1
        positive += ref > 0
    assert positive >= 4  # the comparison covers force-closure sets, not only zeros


def test_translating_everything_changes_nothing():
    P, N, c, mu, s = pinch()
    shift = np.array([0.3, -1.2, 0.7])
    assert epsilon_quality(P + shift, N, c + shift, mu, s) == pytest.approx(epsilon_quality(P, N, c, mu, s), rel=1e-9)


def test_epsilon_grows_with_friction():
    eps = [epsilon_quality(*pinch(friction=mu)) for mu in (0.1, 0.3, 0.5, 0.8)]
    assert all(b > a for a, b in zip(eps, eps[1:], strict=False)), eps
