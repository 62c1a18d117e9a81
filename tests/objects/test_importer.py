"""Importing user meshes: units, names, repair, and errors that name the file."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest
import trimesh

from hgc.config import ObjectsConfig
from hgc.objects import MeshImportError, ObjectLibrary, build_library, find_mesh_files, load_mesh_file, plan_library
from hgc.objects.importer import NOT_WATERTIGHT_WARNING


def _box(path, size, shift=(0.0, 0.0, 0.0)):
    path.parent.mkdir(parents=True, exist_ok=True)
    m = trimesh.creation.box(size)
    m.apply_translation(shift)
    m.export(path)
    return path


def test_mm_stl_is_detected_and_scaled(tmp_path):
    f = _box(tmp_path / "part.stl", (80.0, 40.0, 20.0), shift=(500.0, 0.0, 0.0))
    imp = load_mesh_file(f, "auto", 0.03, 0.25)
    assert imp.units == "mm" and imp.watertight
    assert np.allclose(np.sort(imp.mesh.extents), [0.02, 0.04, 0.08])


def test_declared_units_are_used(tmp_path):
    f = _box(tmp_path / "part.ply", (8.0, 4.0, 2.0))
    assert load_mesh_file(f, "cm", 0.03, 0.25).mesh.extents.max() == pytest.approx(0.08)


def test_ycb_layout_names_objects_after_their_folder(tmp_path):
    root = tmp_path / "ycb"
    _box(root / "003_cracker_box" / "google_16k" / "textured.obj", (0.16, 0.06, 0.21))
    _box(root / "003_cracker_box" / "google_16k" / "nontextured.ply", (0.16, 0.06, 0.21))
    _box(root / "003_cracker_box" / "poisson" / "textured.obj", (0.16, 0.06, 0.21))
    _box(root / "011_banana" / "banana.obj", (0.18, 0.04, 0.04))
    _box(root / "kitchen" / "cup.stl", (0.08, 0.08, 0.1))
    _box(root / "kitchen" / "plate.stl", (0.2, 0.2, 0.02))
    _box(root / "loose_sponge.stl", (0.1, 0.07, 0.03))
    (root / "README.txt").write_text("not a mesh")
    found = {s.name: s.path.relative_to(root).as_posix() for s in find_mesh_files(root)}
    assert found == {
        "003_cracker_box": "003_cracker_box/google_16k/textured.obj",
        "011_banana": "011_banana/banana.obj",
        "kitchen_cup": "kitchen/cup.stl",
        "kitchen_plate": "kitchen/plate.stl",
        "loose_sponge": "loose_sponge.stl",
    }
    cfg = ObjectsConfig(num_objects=2, families=("box",), import_dirs=(str(root),), decomposition="hull")
    ids = [s.object_id for s in plan_library(cfg, 0)]
    assert "ycb_003_cracker_box" in ids and "ycb_kitchen_plate" in ids and "box_001" in ids


def test_imported_objects_join_the_library(tmp_path):
    src = tmp_path / "meshes"
    _box(src / "brick" / "model.stl", (60.0, 30.0, 20.0), shift=(5.0, 5.0, 5.0))
    tube = trimesh.creation.cylinder(0.03, 0.1)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.5)  # no caps: holes repair cannot close
    tube.export(src / "tube.obj")
    cfg = ObjectsConfig(num_objects=0, import_dirs=(str(src),), import_split="test", decomposition="hull")
    build_library(cfg, tmp_path / "data", seed=0)
    lib = ObjectLibrary(tmp_path / "data")
    assert lib.ids() == lib.ids("test") == ["meshes_brick", "meshes_tube"]
    brick = lib.get("meshes_brick")
    assert brick.family == "imported" and brick.source.endswith("model.stl")
    assert brick.params["units"] == "mm" and np.abs(brick.mesh.center_mass).max() < 1e-6
    assert brick.mass == pytest.approx(500.0 * 0.06 * 0.03 * 0.02)
    tube_rec = lib.get("meshes_tube")
    assert NOT_WATERTIGHT_WARNING in tube_rec.warnings
    assert tube_rec.volume == pytest.approx(tube.convex_hull.volume, rel=1e-6)
    assert lib.meta("meshes_tube")["warnings"] == [NOT_WATERTIGHT_WARNING]


@pytest.mark.parametrize("name, content", [
    ("corrupt.stl", os.urandom(64) + b"\xff" * 200),
    ("corrupt.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n"),
    ("empty.obj", b"# nothing here\n"),
    ("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
])
def test_bad_files_raise_naming_the_file(tmp_path, name, content):
    f = tmp_path / name
    f.write_bytes(content)
    with pytest.raises(MeshImportError, match=name):
        load_mesh_file(f)


def test_absurd_size_raises_naming_the_file(tmp_path):
    f = _box(tmp_path / "building.stl", (8000.0, 4000.0, 2000.0))
    with pytest.raises(MeshImportError, match=r"building\.stl: size out of range"):
        load_mesh_file(f, "auto", 0.03, 0.25)
    with pytest.raises(MeshImportError, match=r"building\.stl: size out of range"):
        load_mesh_file(f, "mm", 0.03, 0.25)


def test_folder_without_meshes_is_an_error(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(MeshImportError, match=str(tmp_path)):
        find_mesh_files(tmp_path)
    with pytest.raises(MeshImportError, match="not found"):
        find_mesh_files(tmp_path / "missing")
    cfg = replace(ObjectsConfig(num_objects=1), import_dirs=(str(tmp_path),))
    with pytest.raises(MeshImportError, match=str(tmp_path)):
        plan_library(cfg, 0)


def test_import_error_is_a_value_error():
    assert issubclass(MeshImportError, ValueError)
