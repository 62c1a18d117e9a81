"""HGC-Net on a workspace wider than its training crop: cut into tiles whose cores partition the
cloud; a cloud that fits the crop goes to the network whole (the same grasps)."""

import numpy as np
import pytest

from hgc.selection.tiling import TILE_MARGIN, TiledPredictor, tile_cores

EXTENT = 0.45  # m, scenes.crop_extent


def _boxes(centres, rng, n=1500):
    """A table patch around each centre with a 6 x 6 x 8 cm box on it, as surface samples."""
    parts = []
    for cx, cy in centres:
        table = np.c_[rng.uniform(cx - 0.12, cx + 0.12, (n, 2)), np.zeros(n)]
        u = rng.uniform(-0.5, 0.5, (n, 3)) * (0.06, 0.06, 0.08)
        face = rng.integers(0, 5, n)
        normals = np.array([[0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)[face]
        box = np.array([cx, cy, 0.04]) + np.where(normals != 0, normals * np.array([0.03, 0.03, 0.04]), u)
        parts += [table, box]
    return np.vstack(parts).astype(np.float32)


def test_cores_partition_a_wide_cloud_and_one_core_covers_a_narrow_one():
    rng = np.random.default_rng(0)
    wide = np.c_[rng.uniform(-0.5, 0.6, (4000, 2)), np.zeros(4000)]
    cores = tile_cores(wide, EXTENT)
    side = EXTENT - 2 * TILE_MARGIN
    assert len(cores) == 16 and all(np.isclose(x1 - x0, side) and np.isclose(y1 - y0, side) for x0, y0, x1, y1 in cores)
    inside = np.array([[(x0 <= p[0] < x1) and (y0 <= p[1] < y1) for x0, y0, x1, y1 in cores] for p in wide])
    assert (inside.sum(1) == 1).all()  # every point in exactly one core
    narrow = wide[(np.abs(wide[:, 0]) < 0.2) & (np.abs(wide[:, 1]) < 0.2)]
    assert len(tile_cores(narrow, EXTENT)) == 1


@pytest.fixture(scope="module")
def predictor():
    from hgc.model import GraspPredictor

    return GraspPredictor.from_checkpoint(None, device="cpu", min_score=0.02, max_candidates=2000)


def test_tiles_propose_on_every_object_of_a_wide_table(predictor):
    rng = np.random.default_rng(1)
    cloud = _boxes([(-0.4, -0.3), (0.45, 0.35)], rng)  # 1.1 x 0.9 m: no single crop holds both
    tiled = TiledPredictor(predictor, EXTENT, 3000, seed=0)
    grasps = tiled.predict(cloud)
    assert tiled.tiles > 1 and len(grasps) > 0
    assert np.all(np.diff(grasps.scores) <= 0)  # ranked
    on_box = cloud[grasps.point_indices, 2] > 0.01
    near = [np.linalg.norm(cloud[grasps.point_indices, :2] - c, axis=1) < 0.06 for c in ((-0.4, -0.3), (0.45, 0.35))]
    assert all((m & on_box).any() for m in near)  # grasps on both boxes
    assert len(np.unique(grasps.point_indices)) >= 0.5 * len(grasps)


def test_a_cloud_within_the_crop_gets_the_networks_own_grasps(predictor):
    cloud = _boxes([(0.0, 0.0)], np.random.default_rng(2))
    tiled = TiledPredictor(predictor, EXTENT, 3000)
    a, b = tiled.predict(cloud), predictor.predict(cloud)
    assert tiled.tiles == 1 and np.array_equal(a.point_indices, b.point_indices) and np.array_equal(a.scores, b.scores)
