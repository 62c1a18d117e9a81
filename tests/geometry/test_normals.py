"""Cloud normals: the fast PCA against a slow reference, and known surfaces."""

import numpy as np

from hgc.geometry.normals import cloud_normals, cloud_normals_reference


def test_plane_normals_point_to_the_camera():
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(-0.1, 0.1, (2000, 2)), np.zeros(2000)]
    up = cloud_normals(pts, pts[:50], np.array([0.0, 0.0, 1.0]))
    assert np.allclose(up, [0, 0, 1], atol=1e-6)
    down = cloud_normals(pts, pts[:50], np.array([0.0, 0.0, -1.0]))
    assert np.allclose(down, [0, 0, -1], atol=1e-6)


def test_sphere_normals_are_radial_and_match_reference():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(3000, 3))
    pts = 0.05 * d / np.linalg.norm(d, axis=1, keepdims=True)
    seen = pts[pts[:, 2] > 0.02]  # the cap a camera above sees
    cam = np.array([0.0, 0.0, 1.0])
    n = cloud_normals(seen, seen[:40], cam)
    radial = seen[:40] / 0.05
    assert np.min(np.sum(n * radial, axis=1)) > 0.97  # within ~14 deg of the true normal
    ref = cloud_normals_reference(seen, seen[:40], cam)
    assert np.allclose(np.abs(np.sum(n * ref, axis=1)), 1.0, atol=1e-6) and np.all(np.sum(n * ref, axis=1) > 0)
