"""PointNet++ backbone ops: every fast path against its slow reference, and the backbone."""

from __future__ import annotations

import pytest
import torch

from hgc.model import grouping, sampling
from hgc.model.grouping import (
    _ball_query_dense,
    _three_nn_dense,
    ball_query,
    ball_query_multi,
    ball_query_reference,
    gather_points,
    gather_points_reference,
    interpolate,
    interpolate_reference,
    three_nn_interpolate,
    three_nn_interpolate_reference,
    three_nn_weights,
)
from hgc.model.pointnet2 import FeaturePropagation, PointNet2Backbone, SetAbstraction, SharedMLP
from hgc.model.sampling import _fps_torch, farthest_point_sample, farthest_point_sample_reference

CUDA = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")


def _cloud(b: int, n: int, seed: int, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """(B, N, 3) uniform in a 0.3 m cube: tie-free, and sparse enough that small balls are not full."""
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(b, n, 3, generator=g, dtype=torch.float64) * 0.3).to(dtype)


# ------------------------------------------------------------------------------ sampling


def test_fps_torch_path_equals_reference():
    xyz = _cloud(2, 300, 0)
    idx = _fps_torch(xyz, 64)
    assert idx.dtype == torch.long and idx.shape == (2, 64)
    assert torch.equal(idx, farthest_point_sample_reference(xyz, 64))
    assert (idx[:, 0] == 0).all()


def test_fps_cpu_path_is_exact_fps_from_its_own_start():
    # fpsample's bucket FPS is exact FPS, but 1.0.2 starts from a point of its own choosing.
    xyz = _cloud(2, 2000, 1)
    idx = farthest_point_sample(xyz, 128)
    assert torch.equal(idx, farthest_point_sample_reference(xyz, 128, start=idx[:, 0]))
    assert torch.equal(idx, farthest_point_sample(xyz, 128))  # deterministic


def test_fps_k_equal_n_is_a_permutation_even_with_duplicate_points():
    xyz = _cloud(1, 100, 2).repeat(1, 2, 1)  # every point twice: bucket FPS repeats indices here
    for fn in (farthest_point_sample, _fps_torch):
        idx = fn(xyz, 200)
        assert torch.equal(idx[0].sort().values, torch.arange(200))
    assert torch.equal(_fps_torch(xyz, 150), farthest_point_sample_reference(xyz, 150))


def test_fps_small_cloud_and_bad_k():
    xyz = _cloud(3, 5, 3)
    assert torch.equal(farthest_point_sample(xyz, 5).sort(dim=1).values, torch.arange(5).expand(3, 5))
    with pytest.raises(ValueError, match="k=6"):
        farthest_point_sample(xyz, 6)
    with pytest.raises(ValueError, match="k=0"):
        farthest_point_sample(xyz, 0)


# ------------------------------------------------------------------------------ grouping


def test_gather_points_matches_reference_with_gradient():
    x = torch.randn(2, 50, 6, requires_grad=True)
    idx = torch.randint(0, 50, (2, 7, 4))
    out = gather_points(x, idx)
    assert out.shape == (2, 7, 4, 6)
    ref = gather_points_reference(x, idx)
    assert torch.equal(out, ref)
    w = torch.randn_like(out)
    (g,) = torch.autograd.grad((out * w).sum(), x)
    (g_ref,) = torch.autograd.grad((ref * w).sum(), x)
    torch.testing.assert_close(g, g_ref)


@pytest.mark.parametrize(("radius", "k"), [(0.02, 8), (0.05, 16), (0.1, 32)])
def test_ball_query_fast_paths_equal_reference(radius, k):
    xyz = _cloud(2, 400, 4, torch.float64)
    centers = torch.cat([xyz[:, :40], xyz[:, :5] + 1.0], dim=1)  # last 5: nothing within radius
    ref = ball_query_reference(xyz, centers, radius, k)
    counts = (ref != ref[..., :1]).sum(-1) + 1
    assert (counts[:, :40] < k).any() and (counts[:, 40:] == 1).all()  # some balls are not full
    assert torch.equal(ball_query(xyz, centers, radius, k), ref)  # KD-tree (CPU) path
    assert torch.equal(_ball_query_dense(xyz, centers, [radius], [k])[0], ref)  # CUDA path
    d = (gather_points(xyz, ref) - centers.unsqueeze(2)).norm(dim=-1)
    filled = torch.arange(k) < counts.unsqueeze(-1)  # the entries before the padding
    assert ((d[..., 1:] >= d[..., :-1]) | ~filled[..., 1:]).all()  # nearest first
    assert (d[..., :40, :][filled[..., :40, :]] < radius).all()


def test_ball_query_float32_and_k_above_n():
    xyz = _cloud(1, 20, 5)
    ref = ball_query_reference(xyz, xyz, 0.2, 32)
    assert torch.equal(ball_query(xyz, xyz, 0.2, 32), ref)
    assert torch.equal(_ball_query_dense(xyz.double(), xyz.double(), [0.2], [32])[0], ref)
    assert (ref[..., 0] == torch.arange(20)).all()  # a centre's nearest point is itself


def test_ball_query_multi_equals_one_query_per_scale():
    xyz = _cloud(2, 500, 6, torch.float64)
    centers = xyz[:, ::10]
    radii, ks = (0.02, 0.05, 0.03), (16, 8, 32)
    for got in (ball_query_multi(xyz, centers, radii, ks), _ball_query_dense(xyz, centers, radii, ks)):
        for idx, r, k in zip(got, radii, ks, strict=True):
            assert torch.equal(idx, ball_query_reference(xyz, centers, r, k))


@pytest.mark.parametrize("m", [1, 2, 60])
def test_three_nn_interpolate_fast_paths_equal_reference(m):
    dst, src = _cloud(2, 200, 7, torch.float64), _cloud(2, m, 8, torch.float64)
    feats = torch.randn(2, m, 5, dtype=torch.float64)
    ref = three_nn_interpolate_reference(dst, src, feats)
    torch.testing.assert_close(three_nn_interpolate(dst, src, feats), ref)
    torch.testing.assert_close(interpolate(feats, *_three_nn_dense(dst, src)), ref)
    if m == 1:
        torch.testing.assert_close(ref, feats.expand(2, 200, 5))


def test_three_nn_interpolate_exact_at_source_points_and_invariant_to_source_order():
    src = _cloud(1, 30, 9)
    feats = torch.randn(1, 30, 4)
    torch.testing.assert_close(three_nn_interpolate(src, src, feats), feats)
    perm = torch.randperm(30, generator=torch.Generator().manual_seed(0))
    dst = _cloud(1, 50, 10)
    torch.testing.assert_close(
        three_nn_interpolate(dst, src[:, perm], feats[:, perm]), three_nn_interpolate(dst, src, feats)
    )


def test_interpolate_backward_equals_reference():
    feats = torch.randn(2, 40, 6, dtype=torch.float64, requires_grad=True)
    idx = torch.randint(0, 40, (2, 90, 3))
    weights = torch.rand(2, 90, 3, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(interpolate, (feats, idx, weights))
    out, ref = interpolate(feats, idx, weights), interpolate_reference(feats, idx, weights)
    torch.testing.assert_close(out, ref)
    g = torch.randn_like(out)
    grads = torch.autograd.grad(out, (feats, weights), g)
    for a, b in zip(grads, torch.autograd.grad(ref, (feats, weights), g), strict=True):
        torch.testing.assert_close(a, b)


def test_three_nn_weights_shape_and_normalisation():
    idx, w = three_nn_weights(_cloud(2, 100, 11), _cloud(2, 10, 12))
    assert idx.shape == w.shape == (2, 100, 3) and idx.dtype == torch.long and w.dtype == torch.float32
    torch.testing.assert_close(w.sum(-1), torch.ones(2, 100))


# ------------------------------------------------------------------------------- layers


def _randomise_norms(module: torch.nn.Module, seed: int = 0) -> None:
    g = torch.Generator().manual_seed(seed)
    for m in module.modules():
        if isinstance(m, torch.nn.BatchNorm1d):
            n = m.num_features
            m.running_mean.copy_(torch.randn(n, generator=g) * 0.1)
            m.running_var.copy_(torch.rand(n, generator=g) + 0.5)
            m.weight.data.copy_(torch.rand(n, generator=g) + 0.5)
            m.bias.data.copy_(torch.randn(n, generator=g) * 0.1)


def test_shared_mlp_folded_eval_equals_plain_layers():
    mlp = SharedMLP(5, [16, 8])
    _randomise_norms(mlp)
    mlp.eval()
    x = torch.randn(3, 7, 5)
    ref = x
    for lin, bn in zip(mlp.linears, mlp.norms, strict=True):
        ref = torch.relu(bn(lin(ref).reshape(-1, lin.out_features))).reshape(3, 7, -1)
    torch.testing.assert_close(mlp(x), ref)


@pytest.mark.parametrize("in_channels", [0, 4])
@pytest.mark.parametrize("train", [True, False])
def test_set_abstraction_equals_reference(in_channels, train):
    torch.manual_seed(0)
    sa = SetAbstraction(32, (0.03, 0.06), (8, 16), ((16, 16), (16, 24)), in_channels).double()
    _randomise_norms(sa)
    sa.train(train)
    xyz = _cloud(2, 150, 13, torch.float64) + torch.tensor([0.4, -0.2, 0.1], dtype=torch.float64)
    feats = torch.randn(2, 150, in_channels, dtype=torch.float64) if in_channels else None
    new_xyz, out = sa(xyz, feats)
    assert new_xyz.shape == (2, 32, 3) and out.shape == (2, 32, 40) and sa.out_channels == 40
    ref_xyz, ref = sa.forward_reference(xyz, feats)
    assert torch.equal(new_xyz, ref_xyz)
    torch.testing.assert_close(out, ref)


@pytest.mark.parametrize("m", [1, 25])
@pytest.mark.parametrize("train", [True, False])
def test_feature_propagation_equals_reference(m, train):
    torch.manual_seed(0)
    fp = FeaturePropagation(12, 5, (16, 8)).double()
    _randomise_norms(fp)
    fp.train(train)
    fine, coarse = _cloud(2, 90, 14, torch.float64), _cloud(2, m, 15, torch.float64)
    args = (fine, coarse, torch.randn(2, m, 12, dtype=torch.float64), torch.randn(2, 90, 5, dtype=torch.float64))
    out = fp(*args)
    assert out.shape == (2, 90, 8)
    torch.testing.assert_close(out, fp.forward_reference(*args))


# ----------------------------------------------------------------------------- backbone


@pytest.mark.parametrize("grouping", ["msg", "ssg"])
def test_backbone_output_shape(grouping):
    net = PointNet2Backbone(grouping).eval()
    with torch.inference_mode():
        out = net(_cloud(2, 3000, 16))
    assert out.shape == (2, 3000, 128) and net.out_channels == 128
    assert torch.isfinite(out).all()


def test_backbone_width_features_and_small_cloud():
    net = PointNet2Backbone("msg", in_channels=3, width=0.25).eval()
    assert net.out_channels == 32
    xyz = _cloud(1, 40, 17)  # fewer points than every level's centres
    with torch.no_grad():
        assert net(xyz, torch.randn(1, 40, 3)).shape == (1, 40, 32)
    with pytest.raises(ValueError, match="in_channels"):
        net(xyz)
    with pytest.raises(ValueError, match="grouping"):
        PointNet2Backbone("nope")


def test_backbone_gradients_reach_every_parameter():
    torch.manual_seed(0)
    net = PointNet2Backbone("msg", in_channels=2, width=0.25).train()
    out = net(_cloud(2, 1500, 18), torch.randn(2, 1500, 2))
    (out * torch.randn_like(out)).sum().backward()
    for name, p in net.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


def test_backbone_eval_is_deterministic():
    net = PointNet2Backbone("msg", width=0.5).eval()
    xyz = _cloud(2, 2000, 19)
    with torch.inference_mode():
        assert torch.equal(net(xyz), net(xyz.clone()))


def test_backbone_non_cpu_code_path_equals_cpu_path(monkeypatch):
    # The CUDA path (torch FPS, dense ball query and 3-NN) run on CPU tensors, in float64 so
    # the distances agree with the KD-tree's exactly; FPS is the torch one in both runs.
    torch.manual_seed(0)
    net = PointNet2Backbone("msg", width=0.25).double().eval()
    xyz = _cloud(2, 1500, 21, torch.float64)
    monkeypatch.setattr(sampling, "_use_fpsample", lambda t: False)
    with torch.no_grad():
        cpu = net(xyz)
        monkeypatch.setattr(grouping, "_use_kdtree", lambda t: False)
        dense = net(xyz)
    torch.testing.assert_close(dense, cpu)


@CUDA
def test_backbone_runs_on_cuda_like_on_cpu():
    xyz = _cloud(2, 3000, 20)
    centers = xyz[:, ::7].contiguous()
    cuda = xyz.cuda(), centers.cuda()
    assert torch.equal(_fps_torch(cuda[0], 256).cpu(), _fps_torch(xyz, 256))
    scales = (0.02, 0.05), (16, 32)
    for got, ref in zip(ball_query_multi(*cuda, *scales), ball_query_multi(xyz, centers, *scales), strict=True):
        assert (got.cpu() == ref).float().mean() > 0.999  # float32 distances: rare near-ties may swap
    net = PointNet2Backbone("msg").eval()
    with torch.inference_mode():
        assert net.cuda()(cuda[0]).shape == (2, 3000, 128)
    net.train()
    out = net(cuda[0])
    out.square().mean().backward()
    assert all(p.grad is not None for p in net.parameters())


def test_training_output_of_a_view_does_not_depend_on_its_batch():
    """ViewNorm: per-view statistics, so a batch split over processes trains like one batch."""
    from hgc.model.pointnet2 import PointNet2Backbone

    torch.manual_seed(0)
    net = PointNet2Backbone(width=0.25).train()
    xyz = torch.rand(2, 600, 3, dtype=torch.float64) * 0.2
    net = net.double()
    both = net(xyz)
    alone = net(xyz[1:])
    assert torch.allclose(both[1:], alone, atol=1e-10)
