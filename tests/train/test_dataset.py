"""Training samples: point sampling, augmentation that moves the labels, determinism, batching."""

import dataclasses

import numpy as np
import pytest
import torch

from hgc.geometry import quat_to_matrix
from hgc.grasps.encoding import GraspCodec
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.train.dataset import LabelledView, ViewDataset, collate_views, load_views, rotation_z, sample_view
from hgc.train.loop import epoch_order, split_views
from tests.synthetic_views import synthetic_view, write_synthetic_store


@pytest.fixture(scope="module")
def codec():
    return GraspCodec.from_hand(load_hand())


@pytest.fixture(scope="module")
def view(codec):
    return LabelledView.from_scene_view(synthetic_view(codec, np.random.default_rng(0)))


def test_rotation_moves_labels_with_the_points(view, codec):
    """Decoding the targets of a rotated sample gives the original labels rotated the same way."""
    rng = np.random.default_rng(1)
    points, graspable, labelled, pos = sample_view(view, 600, rng, rotate=True, jitter=0.0)
    theta = np.random.default_rng(1)  # the same draws: choice, then the angle
    theta.choice(len(view.points), 600, replace=False)
    Rz = rotation_z(theta.uniform(0.0, 2.0 * np.pi))
    t = codec.encode(points[pos["point"]], pos["positions"], pos["quaternions"], pos["joints"], pos["type"])
    p2, q2, j2 = codec.decode_targets(points[pos["point"]], pos["type"], t)
    assert np.abs(p2 - pos["positions"]).max() < 1e-5  # labels stay consistent with their points
    # The rotated labels are the originals turned by Rz: compare through the original points.
    orig = {(int(n), int(c)): k for k, (n, c) in enumerate(zip(view.point, view.type, strict=True))}
    idx = np.random.default_rng(1).choice(len(view.points), 600, replace=False)
    for k in range(len(pos["point"])):
        o = orig[(int(idx[pos["point"][k]]), int(pos["type"][k]))]
        assert np.allclose(pos["positions"][k], Rz @ view.positions[o], atol=1e-5)
        assert np.allclose(quat_to_matrix(pos["quaternions"][k]), Rz @ quat_to_matrix(view.quaternions[o]), atol=1e-5)
        assert np.allclose(points[pos["point"][k]], Rz @ view.points[idx[pos["point"][k]]], atol=1e-5)
    assert len(pos["point"]) > 50 and graspable.sum() == len(pos["point"])


def test_rotation_turns_the_azimuth_and_keeps_elevation_and_depth(view, codec):
    plain = sample_view(view, 600, np.random.default_rng(2), rotate=False, jitter=0.0)
    turned = sample_view(view, 600, np.random.default_rng(2), rotate=True, jitter=0.0)
    ta = codec.encode(plain[0][plain[3]["point"]], plain[3]["positions"], plain[3]["quaternions"],
                      plain[3]["joints"], plain[3]["type"])
    tb = codec.encode(turned[0][turned[3]["point"]], turned[3]["positions"], turned[3]["quaternions"],
                      turned[3]["joints"], turned[3]["type"])
    side = plain[3]["type"] == 4
    assert np.array_equal(plain[3]["point"], turned[3]["point"])
    from hgc.grasps.encoding import DEPTH, ELEVATION

    for i, spec in ((1, ELEVATION), (3, DEPTH)):
        va, vb = spec.decode(ta.bins[:, i], ta.residuals[:, i]), spec.decode(tb.bins[:, i], tb.residuals[:, i])
        assert np.allclose(va, vb, atol=1e-4)
    assert np.allclose(ta.joints, tb.joints, atol=1e-6)
    from hgc.grasps.encoding import AZIMUTH

    az_a = AZIMUTH.decode(ta.bins[side, 0], ta.residuals[side, 0])
    az_b = AZIMUTH.decode(tb.bins[side, 0], tb.residuals[side, 0])
    shift = np.mod(az_b - az_a, 2 * np.pi)
    assert np.allclose(shift, shift[0], atol=1e-6) and shift[0] > 1e-3  # one common turn


def test_samples_are_seeded_by_epoch_and_index(view, codec):
    ds = ViewDataset([view, view], codec, 500, seed=3, rotate=True, jitter=0.001)
    a, b = ds[0], ds[0]
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(ds[0]["points"], ds[1]["points"])
    ds.set_epoch(1)
    assert not torch.equal(ds[0]["points"], a["points"])


def test_short_view_is_padded_and_jitter_is_bounded(view, codec):
    pts, g, lab, pos = sample_view(view, 3000, np.random.default_rng(4), rotate=False, jitter=0.002)
    assert pts.shape == (3000, 3) and g.shape == (3000, 5) and lab.shape == (3000,)
    ref = sample_view(view, 3000, np.random.default_rng(4), rotate=False, jitter=0.0)[0]
    assert np.abs(pts - ref).max() <= 3 * 0.002 + 1e-9


def test_collate_concatenates_positives_with_their_view(view, codec):
    ds = ViewDataset([view, view], codec, 400, seed=0)
    s0, s1 = ds[0], ds[1]
    b = collate_views([s0, s1])
    assert b["points"].shape == (2, 400, 3) and b["graspable"].shape == (2, 400, 5)
    assert b["bins"].shape == (len(s0["point"]) + len(s1["point"]), 4) and b["rotation"].shape[1:] == (3, 3)
    assert (b["view"] == 0).sum() == len(s0["point"]) and (b["view"] == 1).sum() == len(s1["point"])
    assert b["graspable"][b["view"], b["point"], b["type"]].all()


def test_store_views_split_by_scene(tmp_path, codec):
    write_synthetic_store(tmp_path, codec, scenes=3, views_per_scene=2, n=256)
    store = SceneStore(tmp_path, "train")
    train, val = split_views(store, 1)
    assert len(train) == 4 and len(val) == 2
    ids = store.metadata()["scene_id"].to_pylist()
    assert not {ids[i] for i in train} & {ids[i] for i in val}
    assert len(load_views(store, val)) == 2
    with pytest.raises(ValueError, match="val_scenes"):
        split_views(store, 3)


def test_epoch_order_is_a_seeded_capped_permutation():
    a = epoch_order(10, 0, 0, 0, 3)
    assert a.shape == (3, 3) and len(set(a.ravel())) == 9
    assert np.array_equal(a, epoch_order(10, 0, 0, 0, 3))
    assert not np.array_equal(a, epoch_order(10, 0, 1, 0, 3))
    assert epoch_order(10, 0, 0, 4, 2).shape == (2, 2)
    with pytest.raises(ValueError, match="batch_size"):
        epoch_order(1, 0, 0, 0, 2)


def test_near_positive_negatives_matches_brute_force():
    from hgc.train.dataset import near_positive_negatives

    rng = np.random.default_rng(5)
    pts = rng.uniform(0, 0.1, (400, 3))
    g = rng.uniform(size=(400, 5)) < 0.02
    lab = rng.uniform(size=400) < 0.7
    got = near_positive_negatives(pts, g, lab, 0.01)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    for c in range(5):
        near = (d[:, g[:, c]] < 0.01).any(1) if g[:, c].any() else np.zeros(400, bool)
        assert np.array_equal(got[:, c], near & lab & ~g[:, c])
    assert not near_positive_negatives(pts, g, lab, 0.0).any()


def test_soft_target_carries_each_positives_score(view, codec):
    """The target is the positive's stored score where graspable, 0 elsewhere; without
    soft_target there is none (the loss then uses graspable)."""
    rng = np.random.default_rng(3)
    scored = dataclasses.replace(view, scores=rng.uniform(0.2, 1.0, len(view.scores)))
    s = ViewDataset([scored], codec, 300, seed=0, rotate=False, soft_target=True)[0]
    assert "target" not in ViewDataset([scored], codec, 300, seed=0)[0]
    target, g = s["target"].numpy(), s["graspable"].numpy()
    assert np.all(target[~g] == 0) and np.all((target[g] >= 0.2) & (target[g] <= 1.0))
    # the same draw, positive by positive: the target is the score of the label it came from
    pts = s["points"].numpy()
    assert len(s["point"]) > 0
    for j, c in zip(s["point"].numpy(), s["type"].numpy(), strict=True):
        src = np.flatnonzero((scored.type == c) & np.all(scored.points[scored.point] == pts[j], axis=1))
        assert len(src) == 1 and np.isclose(scored.scores[src[0]], target[j, c], atol=1e-6)


def test_first_scene_views_are_nested_subsets_of_whole_scenes():
    import pyarrow as pa

    from hgc.train.loop import first_scene_views

    class Store:  # the store's metadata table only: two views per scene, scenes out of id order
        def metadata(self):
            return pa.table({"scene_id": [f"train-{s:05d}" for s in (3, 3, 0, 0, 2, 2, 1, 1)]})

    indices = list(range(8))
    quarter, half, whole = (first_scene_views(Store(), indices, f) for f in (0.25, 0.5, 1.0))
    assert quarter == [2, 3] and half == [2, 3, 6, 7] and whole == indices
    assert first_scene_views(Store(), indices, 0.01) == [2, 3]  # at least one scene


def test_first_views_keep_each_scenes_first_views_of_a_real_store(tmp_path, codec):
    from hgc.train.loop import first_views

    write_synthetic_store(tmp_path, codec, scenes=3, views_per_scene=3, n=128)
    store = SceneStore(tmp_path, "train")
    train, _ = split_views(store, 1)
    meta = store.metadata()
    one, two = first_views(store, train, 1), first_views(store, train, 2)
    assert len(one) == 2 and len(two) == 4 and set(one) < set(two) <= set(train)
    within = meta["view_index"].to_pylist()
    assert all(within[i] == 0 for i in one) and all(within[i] < 2 for i in two)
    scenes = meta["scene_id"].to_pylist()
    assert {scenes[i] for i in one} == {scenes[i] for i in train}, "every scene keeps a view"
    assert first_views(store, train, 0) == train
