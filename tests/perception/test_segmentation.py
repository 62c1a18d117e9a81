"""The table plane and the objects on it, found from a cloud alone (hgc.perception.segmentation)."""

import numpy as np

from hgc.perception.segmentation import (
    SPLIT_EXTENT,
    fit_table_plane,
    main_extent,
    segment_objects,
    segmentation_agreement,
    split_long,
)
from hgc.selection.proposals import target_of

SPACING = 0.003  # m between the synthetic cloud's points (the views': ~3 mm)


def box_surface(centre, half, rng, spacing=SPACING) -> np.ndarray:
    """(K, 3) points on the top and the four sides of a box standing on z = 0 (m)."""
    c, h = np.asarray(centre, float), np.asarray(half, float)
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            if axis == 2 and sign < 0:
                continue  # the bottom rests on the table
            u, v = [a for a in range(3) if a != axis]
            gu = np.arange(-h[u], h[u], spacing)
            gv = np.arange(-h[v], h[v], spacing)
            uu, vv = np.meshgrid(gu, gv)
            p = np.zeros((uu.size, 3))
            p[:, u], p[:, v], p[:, axis] = uu.ravel(), vv.ravel(), sign * h[axis]
            faces.append(p + c + [0, 0, h[2]])
    return np.vstack(faces) + rng.normal(0, 0.0005, (sum(len(f) for f in faces), 3))


def table_cloud(tilt, rng, half=0.2, spacing=SPACING, noise=0.001):
    """(K, 3) points of a table plane z = tilt[0] x + tilt[1] y + tilt[2] with Gaussian noise."""
    g = np.arange(-half, half, spacing)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    return np.stack([x, y, tilt[0] * x + tilt[1] * y + tilt[2] + rng.normal(0, noise, len(x))], 1)


def scene(rng, gap=0.05, tilt=(0.0, 0.0, 0.0)):
    """(points, truth): a table and two boxes ``gap`` m apart (truth: -1 table, 0, 1)."""
    table = table_cloud(tilt, rng)
    a = box_surface((-0.05 - gap / 2, 0.0, 0.0), (0.05, 0.03, 0.04), rng)
    b = box_surface((0.04 + gap / 2, 0.02, 0.0), (0.04, 0.04, 0.03), rng)
    keep = ~((np.abs(table[:, 0] + 0.05 + gap / 2) < 0.05) & (np.abs(table[:, 1]) < 0.03))  # under box a: unseen
    keep &= ~((np.abs(table[:, 0] - 0.04 - gap / 2) < 0.04) & (np.abs(table[:, 1] - 0.02) < 0.04))
    points = np.vstack([table[keep], a, b])
    truth = np.concatenate([np.full(keep.sum(), -1), np.zeros(len(a), int), np.ones(len(b), int)])
    return points, truth


def test_the_plane_fit_matches_a_least_squares_fit_of_the_true_table_points():
    rng = np.random.default_rng(0)
    tilt = (0.03, -0.02, 0.004)
    points, truth = scene(rng, tilt=tilt)
    coef, height = fit_table_plane(points)
    table = points[truth < 0]  # the independent reference: the true table points alone, plain least squares
    ref = np.linalg.lstsq(np.c_[table[:, :2], np.ones(len(table))], table[:, 2], rcond=None)[0]
    assert np.allclose(coef, ref, atol=2e-3), (coef, ref)
    assert np.allclose(coef, tilt, atol=3e-3)
    assert np.abs(height[truth < 0]).max() < 0.006 and np.median(height[truth >= 0]) > 0.01


def test_two_boxes_apart_are_two_clusters_and_the_table_is_none():
    rng = np.random.default_rng(1)
    points, truth = scene(rng, gap=0.05, tilt=(0.02, 0.01, 0.0))
    strays = rng.uniform([-0.2, -0.2, 0.12], [0.2, 0.2, 0.2], (15, 3))  # isolated points above the boxes
    labels = segment_objects(np.vstack([points, strays]))
    labels, stray_labels = labels[:len(points)], labels[len(points):]
    assert set(np.unique(labels)) == {-1, 0, 1}
    assert np.all(stray_labels == -1)  # density: a lone point starts no cluster
    assert np.mean(labels[truth < 0] == -1) > 0.99
    for o in (0, 1):  # each box is one cluster, and that cluster holds nothing else
        mine = labels[(truth == o) & (labels >= 0)]
        assert len(np.unique(mine)) == 1 and np.mean(labels[truth == o] >= 0) > 0.8
    assert np.sum(labels == 0) >= np.sum(labels == 1)  # numbered largest first
    agreement = segmentation_agreement(labels, truth)
    assert agreement == {"objects": 2, "clusters": 2, "merged": 0, "split": 0, "missed": 0, "exact": 2}


def test_touching_boxes_merge_and_the_cut_of_a_long_cluster_parts_them():
    rng = np.random.default_rng(2)
    points, truth = scene(rng, gap=0.002)  # 10 + 8 cm long boxes 2 mm apart: one cluster of 18 cm
    merged = segmentation_agreement(segment_objects(points, split=0.0), truth)
    assert merged["clusters"] == 1 and merged["merged"] == 2 and merged["exact"] == 0
    labels = segment_objects(points)  # SPLIT_EXTENT 14 cm: cut in two, by k-means (where the points' mass
    assert len(np.unique(labels[labels >= 0])) == 2  # parts them, not at the gap: each box is most of one piece)
    majority = [np.bincount(labels[(truth == o) & (labels >= 0)]).argmax() for o in (0, 1)]
    assert majority[0] != majority[1]
    assert main_extent(points[truth == 0]) < SPLIT_EXTENT < main_extent(points[truth >= 0])


def test_a_cut_gives_pieces_no_longer_than_the_split_and_keeps_short_clusters():
    rng = np.random.default_rng(5)
    long_box = box_surface((0.0, 0.0, 0.0), (0.15, 0.02, 0.02), rng)  # 30 cm: three pieces of 10 cm
    short = box_surface((0.0, 0.1, 0.0), (0.03, 0.03, 0.02), rng)
    points = np.vstack([long_box, short])
    labels = split_long(points, np.r_[np.zeros(len(long_box), int), np.ones(len(short), int)], SPLIT_EXTENT)
    assert len(np.unique(labels[:len(long_box)])) == 3 and len(np.unique(labels[len(long_box):])) == 1
    assert all(main_extent(points[labels == c]) <= SPLIT_EXTENT for c in np.unique(labels))
    assert np.array_equal(split_long(points, labels, 0.0), labels)  # 0: no cuts


def test_a_split_object_is_counted_split():
    truth = np.array([0] * 50 + [1] * 50 + [-1] * 10)
    labels = np.array([0] * 25 + [1] * 25 + [2] * 50 + [-1] * 10)
    assert segmentation_agreement(labels, truth) == {"objects": 2, "clusters": 3, "merged": 0, "split": 1,
                                                     "missed": 0, "exact": 1}
    assert segmentation_agreement(np.full(110, -1), truth)["missed"] == 2


def test_the_same_cloud_gives_the_same_clusters():
    points, _ = scene(np.random.default_rng(3))
    assert np.array_equal(segment_objects(points, seed=4), segment_objects(points, seed=4))


def test_a_grasp_on_a_table_point_of_a_cluster_goes_to_the_clusters_object():
    truth = np.array([-1, 2, 2, 2, 1, -1])
    clusters = np.array([0, 0, 0, 0, 1, 2])
    assert target_of(truth, clusters, 1) == 2  # on an object point: that object
    assert target_of(truth, clusters, 0) == 2  # a table point in cluster 0: the object most of it lies on
    assert target_of(truth, clusters, 5) == -1  # a cluster of table points only: no object
