"""Same config and seed -> byte-identical library; plan ids, seeds and splits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hgc.config import FAMILIES, ObjectsConfig, load_config
from hgc.objects import build_library, plan_library
from hgc.objects.decompose import decompose
from hgc.objects.shapes import box_points, hull, union
from hgc.rng import derive_seed

# Exact-part families only, so two builds stay quick; decomposition determinism is below.
CFG = ObjectsConfig(num_objects=8, families=("box", "mug", "torus", "banana", "bowl", "cone", "tool", "bottle"))


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_same_seed_gives_byte_identical_files(tmp_path):
    build_library(CFG, tmp_path / "a", seed=3)
    build_library(CFG, tmp_path / "b", seed=3)
    a, b = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert "objects/index.parquet" in a and "objects/mug_000/collision/part_000.obj" in a
    assert a.keys() == b.keys()
    for name in a:
        assert a[name] == b[name], f"{name} differs between two builds with the same seed"


def test_different_seed_gives_different_meshes(tmp_path):
    build_library(CFG, tmp_path / "a", seed=3)
    build_library(CFG, tmp_path / "b", seed=4)
    for oid in ("box_000", "mug_000", "banana_000"):
        va = (tmp_path / "a" / "objects" / oid / "visual.obj").read_bytes()
        vb = (tmp_path / "b" / "objects" / oid / "visual.obj").read_bytes()
        assert va != vb


def _l_shape():
    """A non-convex L of two 2 cm bars (10 cm and 8 cm long), metres."""
    return union([hull(box_points((0.1, 0.02, 0.02), (0.05, 0, 0))),
                  hull(box_points((0.02, 0.08, 0.02), (0.09, 0.04, 0)))])


@pytest.mark.parametrize("method", ["vhacd", "coacd"])
def test_decomposition_is_deterministic(method):
    L = _l_shape()
    a = decompose(L, method, 4, seed=5)
    b = decompose(L, method, 4, seed=5)
    assert 2 <= len(a) <= 4
    assert [p.vertices.tobytes() for p in a] == [p.vertices.tobytes() for p in b]
    assert all(p.is_watertight and p.is_convex for p in a)
    assert sum(p.volume for p in a) == pytest.approx(L.volume, rel=0.05)


def test_hull_decomposition_is_one_part():
    L = _l_shape()
    (part,) = decompose(L, "hull", 12)
    assert part.volume == pytest.approx(L.convex_hull.volume)


def test_plan_ids_seeds_and_round_robin():
    specs = plan_library(ObjectsConfig(num_objects=16), seed=0)
    ids = [s.object_id for s in specs]
    assert ids == sorted(ids) and len(set(ids)) == 16
    assert {"box_000", "box_001", "cylinder_000", "cylinder_001", "blob_000"} <= set(ids)
    assert "bottle_001" not in ids  # 16 = 14 families + box and cylinder again
    for s in specs:
        assert s.seed == derive_seed(0, "objects", s.object_id)
    assert plan_library(ObjectsConfig(num_objects=16), seed=0) == specs
    assert plan_library(ObjectsConfig(num_objects=16), seed=1) != specs


def test_split_per_family(repo_root):
    cfg = load_config(repo_root / "conf" / "default.yaml")
    specs = plan_library(cfg.objects, cfg.run.seed)
    assert len(specs) == 36
    for fam in FAMILIES:
        members = [s for s in specs if s.family == fam]
        n_test = sum(s.split == "test" for s in members)
        assert n_test == int(np.floor(cfg.objects.test_fraction * len(members) + 0.5))
    assert {s.split for s in specs} == {"train", "test"}


def test_split_depends_on_seed_not_order():
    cfg = ObjectsConfig(num_objects=70, test_fraction=0.4)
    a = {s.object_id for s in plan_library(cfg, 0) if s.split == "test"}
    b = {s.object_id for s in plan_library(cfg, 1) if s.split == "test"}
    assert len(a) == len(b) == 14 * 2 and a != b


def test_tiny_library_still_has_a_test_object(repo_root):
    cfg = load_config(repo_root / "conf" / "smoke.yaml")
    specs = plan_library(cfg.objects, cfg.run.seed)
    assert len(specs) == 6 and sum(s.split == "test" for s in specs) == 1


def test_paper_config_plans_at_least_179_objects(repo_root):
    cfg = load_config(repo_root / "conf" / "paper.yaml")
    specs = plan_library(cfg.objects, cfg.run.seed)
    assert len(specs) >= 179
    assert 0.15 * len(specs) <= sum(s.split == "test" for s in specs) <= 0.25 * len(specs)
