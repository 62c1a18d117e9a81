"""Decoding hand-made outputs, the predictor contract, checkpoints, and overfitting two views."""

import numpy as np
import pytest
import torch

from hgc.config import load_config
from hgc.grasps.encoding import AZIMUTH, DEPTH, ELEVATION, INPLANE, GraspCodec
from hgc.hand import load_hand
from hgc.model.checkpoint import load_checkpoint, save_checkpoint
from hgc.model.decoding import decode_grasps
from hgc.model.hgc_net import HeadLayout, HGCNet
from hgc.model.losses import hgc_losses
from hgc.model.predictor import GraspPredictor
from hgc.train.dataset import LabelledView, ViewDataset, collate_views
from tests.synthetic_views import synthetic_view


@pytest.fixture(scope="module")
def codec():
    return GraspCodec.from_hand(load_hand())


def one_hot_outputs(N: int, layout: HeadLayout) -> dict[str, torch.Tensor]:
    out = {name: torch.zeros(N, 5, w) for name, w in layout.fields}
    out["graspable"][..., 0] = 5.0  # every pair confidently not graspable ...
    return out


def test_decoding_hand_made_outputs(codec):
    """A point with graspable logits (0, 3), chosen bins and residuals decodes to that pose."""
    layout = HeadLayout()
    out = one_hot_outputs(10, layout)
    out["graspable"][3, 2] = torch.tensor([0.0, 3.0])
    bins = {"azimuth": (2, 0.25), "elevation": (1, -0.1), "inplane": (7, 0.0), "depth": (3, 0.4)}
    for name, (b, r) in bins.items():
        out[f"{name}_bin"][3, 2, b] = 4.0
        out[f"{name}_res"][3, 2, b] = r
    out["joints"][3, 2] = 0.5
    points = np.random.default_rng(0).uniform(-0.1, 0.1, (10, 3))
    g = decode_grasps(out, points, codec, 0.5, 100, 0.03, np.deg2rad(30))
    assert len(g) == 1 and g.types[0] == 2 and g.point_indices[0] == 3
    assert np.isclose(g.scores[0], torch.softmax(torch.tensor([0.0, 3.0]), 0)[1].item())
    from hgc.grasps.encoding import rotation_from_angles

    R = rotation_from_angles(*[np.array([s.decode(bins[s.name][0], bins[s.name][1])]) for s in (AZIMUTH, ELEVATION,
                                                                                                INPLANE)])
    p, q, j = codec.decode(points[3:4], np.array([2]), R, np.array([DEPTH.decode(3, 0.4)]), np.full((1, 20), 0.5))
    assert np.allclose(g.positions, p) and np.allclose(g.quaternions, q) and np.allclose(g.joints, j)


def test_top_bins_decode_the_runner_up_in_plane_angle_and_depth(codec):
    """top_bins 2: the best and second-best in-plane and depth bins, scored by their probability
    relative to the best; the argmax pose is the first and keeps its score."""
    layout = HeadLayout()
    out = one_hot_outputs(4, layout)
    out["graspable"][1, 0] = torch.tensor([0.0, 3.0])
    out["inplane_bin"][1, 0, 2], out["inplane_bin"][1, 0, 8] = 3.0, 2.0  # 180 deg apart: NMS keeps both
    out["depth_bin"][1, 0, 1], out["depth_bin"][1, 0, 6] = 3.0, 1.0  # 5 cm apart
    points = np.zeros((4, 3))
    one = decode_grasps(out, points, codec, 0.5, 100, 0.03, np.deg2rad(30))
    four = decode_grasps(out, points, codec, 0.5, 100, 0.03, np.deg2rad(30), top_bins=2)
    assert len(one) == 1 and len(four) == 4
    assert np.allclose(four.positions[0], one.positions[0]) and np.isclose(four.scores[0], one.scores[0])
    p = one.scores[0]
    assert np.allclose(sorted(four.scores, reverse=True), [p, p * np.exp(-1.0), p * np.exp(-2.0), p * np.exp(-3.0)])


def test_decoding_ranks_and_suppresses_duplicates(codec):
    layout = HeadLayout()
    out = one_hot_outputs(6, layout)
    for n, logit in ((0, 2.0), (1, 3.0), (4, 1.0)):  # points 0 and 1 at the same place, same bins
        out["graspable"][n, 0] = torch.tensor([0.0, logit])
    points = np.zeros((6, 3))
    points[4] = [0.2, 0.0, 0.0]
    g = decode_grasps(out, points, codec, 0.5, 100, 0.03, np.deg2rad(30))
    assert g.point_indices.tolist() == [1, 4]
    assert np.all(np.diff(g.scores) <= 0)
    none = decode_grasps(one_hot_outputs(6, layout), points, codec, 0.5, 100, 0.03, 0.5)
    assert len(none) == 0 and none.joints.shape == (0, 20)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory, codec):
    torch.manual_seed(0)
    cfg = load_config(None, ["model.min_score=0.0"])
    model = HGCNet.from_config(cfg.model)
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "m.pt", model, codec, cfg.to_dict(), epoch=0)


def test_predictor_contract(checkpoint, codec):
    cloud = synthetic_view(codec, np.random.default_rng(1), n=2000).points
    g = GraspPredictor.from_checkpoint(checkpoint, device="cpu").predict(cloud)
    k = len(g)
    assert k > 0
    assert g.positions.shape == (k, 3) and g.quaternions.shape == (k, 4) and g.joints.shape == (k, 20)
    assert g.types.shape == (k,) and g.point_indices.max() < len(cloud)
    assert np.all(np.diff(g.scores) <= 0) and np.allclose(np.linalg.norm(g.quaternions, axis=1), 1)


@pytest.mark.parametrize("bad, match", [(np.zeros((0, 3)), "at least"), (np.full((100, 3), np.nan), "NaN"),
                                        (np.zeros((100, 2)), "shape"), ("points", "numbers")])
def test_predictor_rejects_bad_clouds(checkpoint, bad, match):
    with pytest.raises((ValueError, TypeError), match=match):
        GraspPredictor.from_checkpoint(checkpoint, device="cpu").predict(bad)


def test_checkpoint_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        GraspPredictor.from_checkpoint(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="junk.pt"):
        load_checkpoint(junk)
    torch.save({"format": "other"}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="format"):
        load_checkpoint(tmp_path / "other.pt")


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_overfitting_two_views_drives_the_loss_down(codec):
    torch.manual_seed(0)
    torch.set_num_threads(2)
    rng = np.random.default_rng(2)
    views = [LabelledView.from_scene_view(synthetic_view(codec, rng, n=768)) for _ in range(2)]
    batch = collate_views([ViewDataset(views, codec, 768, seed=0, rotate=False)[i] for i in range(2)])
    model = HGCNet(width=0.5, head_width=64)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = None
    for _ in range(120):
        loss = hgc_losses(model(batch["points"]), batch)["total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        first = float(loss.detach()) if first is None else first
    assert float(loss.detach()) <= 0.1 * first, (first, float(loss.detach()))


def test_ablation_variant_quaternion_without_joint_head(tmp_path, codec):
    """The Table I variant with a quaternion and no joint head predicts unit quaternions and the final preset."""
    torch.manual_seed(1)
    cfg = load_config(None, ["model.rotation=quaternion", "model.joint_head=false", "model.min_score=0.0",
                             "model.width=0.25", "model.head_width=16"])
    path = save_checkpoint(tmp_path / "q.pt", HGCNet.from_config(cfg.model), codec, cfg.to_dict(), epoch=0)
    g = GraspPredictor.from_checkpoint(path, device="cpu").predict(
        synthetic_view(codec, np.random.default_rng(3), n=1000).points)
    assert len(g) > 0 and np.allclose(np.linalg.norm(g.quaternions, axis=1), 1)
    assert np.allclose(g.joints, codec.joint_final[g.types])


def test_exported_checkpoint_predicts_the_same_and_records_provenance(checkpoint, tmp_path, codec):
    import json

    from hgc.model.checkpoint import export_checkpoint

    dst = export_checkpoint(checkpoint, tmp_path / "ship" / "hgc-net.pt", train_views=12)
    info = json.loads(dst.with_suffix(".json").read_text())
    assert info["train_views"] == 12 and info["config"]["model"]["rotation"] == "bins"
    assert "optimizer" not in load_checkpoint(dst)
    cloud = synthetic_view(codec, np.random.default_rng(4), n=1500).points
    a = GraspPredictor.from_checkpoint(checkpoint, device="cpu").predict(cloud)
    b = GraspPredictor.from_checkpoint(dst, device="cpu").predict(cloud)
    assert np.array_equal(a.point_indices, b.point_indices) and np.allclose(a.positions, b.positions)
