"""The ObjectLibrary contract, the on-disk layout, the index and atomic writes."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

import hgc.io.objects as store
from hgc.config import FAMILIES
from hgc.objects import ObjectLibrary, ObjectRecord, build_object, plan_library

from .conftest import SEED


def test_ids_and_splits(library):
    ids = library.ids()
    assert ids == sorted(ids) and len(ids) == len(FAMILIES)
    train, test = library.ids("train"), library.ids("test")
    assert train and test and sorted(train + test) == ids
    assert all(library.get(i).split == "test" for i in test)


def test_bad_split_names_the_argument(library):
    with pytest.raises(ValueError, match="split"):
        library.ids("validation")


def test_get_returns_a_full_record(library):
    rec = library.get("mug_000")
    assert isinstance(rec, ObjectRecord)
    assert rec.object_id == "mug_000" and rec.family == "mug" and rec.split in ("train", "test")
    assert rec.mesh.is_watertight and rec.mass > 0 and rec.inertia.shape == (3, 3)
    assert rec.convex_parts and all(p.is_watertight for p in rec.convex_parts)
    assert library.get("mug_000") is rec  # cached


def test_record_read_back_equals_the_built_one(library, small_cfg):
    spec = {s.object_id: s for s in plan_library(small_cfg, SEED)}["banana_000"]
    built = build_object(spec, small_cfg)
    read = library.get("banana_000")
    assert np.array_equal(built.mesh.vertices, read.mesh.vertices)
    assert np.array_equal(built.mesh.faces, read.mesh.faces)
    assert [p.vertices.tobytes() for p in built.convex_parts] == [p.vertices.tobytes() for p in read.convex_parts]
    assert built.mass == read.mass and np.array_equal(built.inertia, read.inertia)


def test_unknown_id_names_the_id_and_the_folder(library, library_root):
    with pytest.raises(KeyError, match="spaceship_000") as e:
        library.get("spaceship_000")
    assert str(library_root / "objects") in str(e.value)


def test_missing_library_says_how_to_build_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="flows.objects"):
        ObjectLibrary(tmp_path / "nowhere")


def test_layout_meta_and_index(library, library_root):
    d = library_root / "objects" / "torus_000"
    assert (d / "visual.obj").is_file() and (d / "meta.json").is_file()
    meta = json.loads((d / "meta.json").read_text())
    assert list(meta) == sorted(meta)
    for key in ("object_id", "family", "split", "mass", "volume", "inertia", "extents", "source", "num_parts",
                "seed", "warnings"):
        assert key in meta
    parts = sorted(p.name for p in (d / "collision").iterdir())
    assert parts == [f"part_{i:03d}.obj" for i in range(meta["num_parts"])]
    index = pq.read_table(library_root / "objects" / "index.parquet")
    assert index.column("object_id").to_pylist() == library.ids()
    assert set(index.column("split").to_pylist()) == {"train", "test"}
    row = index.to_pylist()[library.ids().index("torus_000")]
    assert row["num_parts"] == meta["num_parts"] and row["mass"] == meta["mass"]


def test_a_failed_write_leaves_nothing_behind(tmp_path, library, monkeypatch):
    rec = library.get("box_000")
    calls = {"n": 0}
    real = store.mesh_to_obj

    def failing(mesh):
        calls["n"] += 1
        if calls["n"] == 2:  # after visual.obj, while writing the parts
            raise OSError("disk full")
        return real(mesh)

    monkeypatch.setattr(store, "mesh_to_obj", failing)
    with pytest.raises(OSError, match="disk full"):
        store.write_object(tmp_path, "box_000", rec.mesh, rec.convex_parts, rec.meta())
    assert list((tmp_path / "objects").iterdir()) == []
    assert not store.object_exists(tmp_path, "box_000")


def test_rewrite_replaces_and_stale_temp_is_removed(tmp_path, library):
    rec = library.get("box_000")
    store.write_object(tmp_path, "box_000", rec.mesh, rec.convex_parts, rec.meta())
    store.write_object(tmp_path, "box_000", rec.mesh, rec.convex_parts, rec.meta())
    (tmp_path / "objects" / ".tmp-ball_000-abc").mkdir()  # what a killed build leaves
    assert store.list_object_ids(tmp_path) == ["box_000"]
    assert store.remove_stale_temp(tmp_path) == 1
    assert sorted(p.name for p in (tmp_path / "objects").iterdir() if not p.name.endswith(".lock")) == ["box_000"]


def test_object_ids_must_be_folder_safe(tmp_path):
    with pytest.raises(ValueError, match="folder-safe"):
        store.object_dir(tmp_path, "../evil")
