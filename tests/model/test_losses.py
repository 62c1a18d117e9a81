"""Loss terms of HGC-Net: names per variant, masks, per-view averaging, reference formulas."""

import numpy as np
import pytest
import torch

from hgc.geometry import quat_to_matrix, random_rotation
from hgc.grasps.encoding import GraspCodec
from hgc.hand import load_hand
from hgc.model.hgc_net import HeadLayout
from hgc.model.losses import LossWeights, geodesic_angle, hgc_losses, quaternion_to_matrix
from hgc.train.dataset import LabelledView, ViewDataset, collate_views
from tests.synthetic_views import synthetic_view


@pytest.fixture(scope="module")
def batch():
    codec = GraspCodec.from_hand(load_hand())
    rng = np.random.default_rng(0)
    views = [LabelledView.from_scene_view(synthetic_view(codec, rng, n=256)) for _ in range(2)]
    return collate_views([ViewDataset(views, codec, 200, seed=0)[i] for i in range(2)])


def fake_outputs(layout: HeadLayout, B: int, N: int, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    raw = torch.randn(B, N, 5, layout.width, generator=g, dtype=torch.float64, requires_grad=True)
    out = layout.split(raw)
    if "quaternion" in out:
        out["quaternion"] = torch.nn.functional.normalize(out["quaternion"], dim=-1)
    return raw, out


@pytest.mark.parametrize("rotation", ["bins", "quaternion"])
@pytest.mark.parametrize("joint_head", [True, False])
def test_terms_per_variant_are_finite_scalars(batch, rotation, joint_head):
    layout = HeadLayout(rotation, joint_head)
    _, out = fake_outputs(layout, 2, 200)
    terms = hgc_losses(out, batch)
    expected = {"graspable", "depth_cls", "depth_res", "total"}
    angle_terms = {f"{n}_{k}" for n in ("azimuth", "elevation", "inplane") for k in ("cls", "res")}
    expected |= angle_terms if rotation == "bins" else {"rotation_geodesic"}
    expected |= {"joints"} if joint_head else set()
    assert set(terms) == expected
    assert all(v.ndim == 0 and torch.isfinite(v) for v in terms.values())
    parts = sum(v for k, v in terms.items() if k != "total")
    assert torch.isclose(terms["total"], parts)


def test_gradients_only_where_the_labels_are(batch):
    """Graspable logits get gradient only at labelled points; pose and joint outputs only at positives."""
    layout = HeadLayout()
    raw, out = fake_outputs(layout, 2, 200)
    hgc_losses(out, batch)["total"].backward()
    grad = raw.grad  # (B, N, 5, width)
    pos = torch.zeros(2, 200, 5, dtype=torch.bool)
    pos[batch["view"], batch["point"], batch["type"]] = True
    g_logits = grad[..., :2].abs().sum(-1)
    assert (g_logits[~batch["labelled"]] == 0).all() and (g_logits[batch["labelled"]] > 0).all()
    g_pose = grad[..., 2:].abs().sum(-1)
    assert (g_pose[~pos] == 0).all() and (g_pose[pos] > 0).all()


def test_views_are_averaged_one_by_one(batch):
    """The loss of a batch is the mean of its views' losses (what makes data-parallel exact)."""
    _, out = fake_outputs(HeadLayout(), 2, 200)
    whole = hgc_losses(out, batch)
    singles = []
    for b in range(2):
        m = batch["view"] == b
        sub = {k: batch[k][b:b + 1] for k in ("points", "graspable", "labelled")}
        sub.update({k: batch[k][m] for k in ("point", "type", "bins", "residuals", "joints", "rotation")})
        sub["view"] = torch.zeros(int(m.sum()), dtype=torch.long)
        singles.append(hgc_losses({k: v[b:b + 1] for k, v in out.items()}, sub))
    for k in whole:
        assert torch.isclose(whole[k], (singles[0][k] + singles[1][k]) / 2), k


def test_graspable_loss_weights_positives(batch):
    """Reference: per view and type, sum(w * ce) / sum(w) with w = 1 (negative) or 10 (positive)."""
    _, out = fake_outputs(HeadLayout(), 2, 200)
    got = hgc_losses(out, batch, LossWeights(positive=10.0))["graspable"]
    logits, y, lab = out["graspable"].detach(), batch["graspable"], batch["labelled"]
    total = 0.0
    for b in range(2):
        for c in range(5):
            m = lab[b]
            ce = -torch.log_softmax(logits[b, m, c], -1).gather(1, y[b, m, c].long()[:, None])[:, 0]
            w = torch.where(y[b, m, c], 10.0, 1.0).double()
            total += float((w * ce).sum() / w.sum())
    assert np.isclose(float(got.detach()), total / 2)


def test_no_positives_gives_zero_pose_terms(batch):
    _, out = fake_outputs(HeadLayout(), 2, 200)
    empty = dict(batch)
    empty["graspable"] = torch.zeros_like(batch["graspable"])
    for k in ("point", "type", "view", "bins"):
        empty[k] = batch[k][:0]
    for k in ("residuals", "joints", "rotation"):
        empty[k] = batch[k][:0]
    terms = hgc_losses(out, empty)
    assert all(float(v.detach()) == 0 for k, v in terms.items() if k not in ("graspable", "total"))


def test_quaternion_and_geodesic_match_numpy():
    rng = np.random.default_rng(1)
    q = np.stack([np.r_[rng.normal(size=4)] for _ in range(50)])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    assert np.allclose(quaternion_to_matrix(torch.from_numpy(q)).numpy(), quat_to_matrix(q))
    Ra = np.stack([random_rotation(rng) for _ in range(50)])
    Rb = np.stack([random_rotation(rng) for _ in range(50)])
    ref = np.arccos(np.clip((np.trace(Ra @ Rb.transpose(0, 2, 1), axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert np.allclose(geodesic_angle(torch.from_numpy(Ra), torch.from_numpy(Rb)).numpy(), ref, atol=1e-5)


def test_ignored_point_types_get_no_graspable_gradient(batch):
    raw, out = fake_outputs(HeadLayout(), 2, 200)
    targets = dict(batch)
    ignore = torch.zeros_like(batch["graspable"])
    ignore[0, :50, 1] = True
    targets["ignore"] = ignore & batch["labelled"][..., None] & ~batch["graspable"]
    hgc_losses(out, targets)["total"].backward()
    g = raw.grad[..., :2].abs().sum(-1)
    assert (g[targets["ignore"]] == 0).all()
    keep = batch["labelled"][..., None].expand_as(ignore) & ~targets["ignore"]
    assert (g[keep] > 0).all()


def test_soft_target_of_ones_is_the_binary_loss_and_pulls_toward_the_score(batch):
    """A target equal to ``graspable`` gives the binary loss; with a target s at the positives
    the loss's gradient vanishes where the predicted probability equals s (checked by
    descending on one free logit pair per point-type)."""
    _, out = fake_outputs(HeadLayout(), 2, 200)
    binary = hgc_losses(out, batch)["graspable"]
    same = hgc_losses(out, {**batch, "target": batch["graspable"].double()})["graspable"]
    assert torch.isclose(binary, same)
    # descend on the graspable logits alone against a target of 0.3 at every positive
    logits = torch.zeros_like(out["graspable"], requires_grad=True)
    target = batch["graspable"].double() * 0.3
    opt = torch.optim.SGD([logits], lr=50.0)
    for _ in range(400):
        opt.zero_grad()
        hgc_losses({**out, "graspable": logits}, {**batch, "target": target})["graspable"].backward()
        opt.step()
    p = torch.softmax(logits.detach(), -1)[..., 1]
    pos = batch["graspable"] & batch["labelled"][..., None]
    neg = ~batch["graspable"] & batch["labelled"][..., None]
    assert torch.allclose(p[pos], torch.full_like(p[pos], 0.3), atol=0.02)
    assert (p[neg] < 0.05).all()
