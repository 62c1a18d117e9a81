"""The colour image cuts clusters where touching objects differ in colour: a red box against a blue
one comes apart, a long yellow object stays whole (geometry alone cuts it), a box whose faces are
shaded differently stays one object; the Lab conversion against published values."""

import numpy as np

from hgc.perception.colour_split import split_by_colour, srgb_to_lab
from hgc.perception.segmentation import SPLIT_EXTENT, split_long

RADIUS = 0.006
MIN_CLUSTER = 40


def _box_surface(rng, lo, hi, n):
    """n points on the top and four sides of the box [lo, hi] (m)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    p = rng.uniform(lo, hi, (n, 3))
    face = rng.integers(0, 5, n)
    p[face == 0, 2] = hi[2]
    p[face == 1, 0], p[face == 2, 0] = lo[0], hi[0]
    p[face == 3, 1], p[face == 4, 1] = lo[1], hi[1]
    return p


def test_lab_of_known_colours():
    lab = srgb_to_lab(np.array([[255, 255, 255], [0, 0, 0], [255, 0, 0]]))
    assert np.allclose(lab[0], [100, 0, 0], atol=0.5) and np.allclose(lab[1], [0, 0, 0], atol=0.5)
    assert np.allclose(lab[2], [53.2, 80.1, 67.2], atol=1.0)  # sRGB red, D65


def test_touching_boxes_of_two_colours_come_apart():
    rng = np.random.default_rng(0)
    red = _box_surface(rng, [-0.06, -0.03, 0.0], [0.0, 0.03, 0.08], 1500)
    blue = _box_surface(rng, [0.0, -0.03, 0.0], [0.06, 0.03, 0.06], 1500)
    points = np.vstack([red, blue])
    rgb = np.vstack([np.tile([200, 30, 30], (1500, 1)), np.tile([30, 40, 200], (1500, 1))])
    rgb = np.clip(rgb + rng.normal(0, 8, rgb.shape), 0, 255).astype(np.uint8)  # sensor noise
    cut = split_by_colour(points, np.zeros(3000, int), rgb, RADIUS, MIN_CLUSTER)
    assert len(np.unique(cut)) == 2
    assert (cut[:1500] == cut[0]).mean() > 0.97 and (cut[1500:] == cut[-1]).mean() > 0.97 and cut[0] != cut[-1]


def test_a_long_object_of_one_colour_and_a_shaded_box_stay_whole():
    rng = np.random.default_rng(1)
    long_one = _box_surface(rng, [-0.11, -0.02, 0.0], [0.11, 0.02, 0.04], 2000)  # 22 cm, a banana's length
    yellow = np.clip(np.tile([220, 200, 40], (2000, 1)) + rng.normal(0, 8, (2000, 3)), 0, 255).astype(np.uint8)
    labels = np.zeros(2000, int)
    assert len(np.unique(split_long(long_one, labels, SPLIT_EXTENT))) == 2  # geometry alone cuts it
    assert len(np.unique(split_by_colour(long_one, labels, yellow, RADIUS, MIN_CLUSTER))) == 1
    box = _box_surface(rng, [-0.04, -0.04, 0.0], [0.04, 0.04, 0.1], 2000)
    shade = np.where(box[:, 2:3] > 0.099, 1.0, 0.75)  # the top lit, the sides darker: one object
    grey = np.clip(np.array([150, 150, 160]) * shade + rng.normal(0, 6, (2000, 3)), 0, 255).astype(np.uint8)
    assert len(np.unique(split_by_colour(box, np.zeros(2000, int), grey, RADIUS, MIN_CLUSTER))) == 1
