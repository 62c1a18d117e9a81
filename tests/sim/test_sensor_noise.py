"""The structured-light depth model against what it claims: noise that grows as its formula says,
holes only near depth edges (and on dark objects), flying pixels between the two surfaces."""

import numpy as np

from hgc.sim import sensor_noise as sn


def _step_image(near=0.6, far=0.9, shape=(120, 160)):
    """A square (rows/cols 40-80) at ``near`` m in front of a plane at ``far`` m; its object ids."""
    z = np.full(shape, far)
    z[40:80, 40:80] = near
    ids = np.full(shape, -1)
    ids[40:80, 40:80] = 0
    return z, ids


def test_noise_grows_with_distance_as_the_formula_says():
    rng = np.random.default_rng(0)
    for d in (0.5, 1.0, 1.5):
        z = np.full((200, 200), d)
        out = sn.structured_light(z, np.full(z.shape, -1), rng)
        assert np.isclose(out[out > 0].std(), sn.axial_sigma(d), rtol=0.1)
    assert sn.axial_sigma(1.5) > 2 * sn.axial_sigma(0.5)


def test_holes_lie_in_the_shadow_band_of_an_edge_and_flying_pixels_between_the_surfaces():
    z, ids = _step_image()
    out = sn.structured_light(z, np.full(z.shape, -1), np.random.default_rng(1))  # no object dark
    holes = np.argwhere(out == 0)
    assert len(holes) > 0
    # every hole is a background pixel within SHADOW_PX of the square
    inside = (holes >= 40 - sn.SHADOW_PX) & (holes < 80 + sn.SHADOW_PX)
    assert inside.all() and not ((holes >= 40) & (holes < 80)).all(axis=1).any()
    mixed = (out > 0.6 + 0.03) & (out < 0.9 - 0.03)
    assert mixed.sum() > 0
    rows, cols = np.nonzero(mixed)
    ring = (np.minimum(np.abs(rows - 39.5), np.abs(rows - 79.5)) < 2) | \
        (np.minimum(np.abs(cols - 39.5), np.abs(cols - 79.5)) < 2)
    assert ring.all()  # right at the edge


def test_dark_objects_lose_pixels_over_their_whole_surface_and_the_same_seed_gives_the_same_image():
    shape = (100, 400)
    z = np.full(shape, 0.8)
    ids = np.repeat(np.arange(40), 10)[None, :].repeat(shape[0], 0)  # 40 flat objects side by side
    out = sn.structured_light(z, ids, np.random.default_rng(2))
    lost = np.array([(out[:, 10 * i + 3: 10 * i + 7] == 0).mean() for i in range(40)])  # away from any edge
    dark = lost > 0.2
    assert 3 <= dark.sum() <= 20 and np.allclose(lost[dark], sn.DARK_DROP, atol=0.15) and (lost[~dark] == 0).all()
    again = sn.structured_light(z, ids, np.random.default_rng(2))
    assert np.array_equal(out, again)


def test_the_edge_filter_removes_every_flying_pixel_and_keeps_the_surfaces_away_from_edges():
    from hgc.perception.depth_cloud import drop_edge_pixels

    z, ids = _step_image()
    noisy = sn.structured_light(z, np.full(z.shape, -1), np.random.default_rng(3))
    clean = drop_edge_pixels(noisy)
    assert not ((clean > 0.6 + 0.03) & (clean < 0.9 - 0.03)).any()  # no depth between the two surfaces
    far = np.ones(z.shape, bool)
    far[40 - 6:80 + 6, 40 - 6:80 + 6] = False  # away from the square's edges
    far[40 + 3:80 - 3, 40 + 3:80 - 3] = True
    assert np.array_equal(clean[far], noisy[far])
