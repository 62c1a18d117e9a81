"""Importing user meshes: units, names, repair, mass tables, and errors that name the file."""

from __future__ import annotations

import logging
import os
import re

import mujoco
import numpy as np
import pytest
import trimesh

from hgc.config import ObjectsConfig
from hgc.io.objects import META_FILE, objects_dir
from hgc.objects import MeshImportError, ObjectLibrary, build_library, find_mesh_files, load_mesh_file, plan_library
from hgc.objects.importer import NOT_WATERTIGHT_WARNING
from hgc.objects.mjcf import object_mjcf
from hgc.objects.record import MASS_FROM_DEFAULT, MASS_FROM_DENSITY, MASS_FROM_MASS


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
    cfg = ObjectsConfig(num_objects=1).replace(import_dirs=(str(tmp_path),))
    with pytest.raises(MeshImportError, match=str(tmp_path)):
        plan_library(cfg, 0)


def test_import_error_is_a_value_error():
    assert issubclass(MeshImportError, ValueError)


# --------------------------------------------------------------------------- mass tables

DRILL = (0.1, 0.05, 0.18)  # m, box standing in for a YCB power drill (9e-4 m^3)
BLOCK = (0.08, 0.05, 0.04)  # m, 1.6e-4 m^3
BALL_RADIUS = 0.03  # m
MASS_CSV = "file,mass,density,note\n# a comment line\n035_power_drill,0.5,,YCB drill\nblock.stl,,700\n"
MASS_YAML = "035_power_drill: {mass: 0.5, note: YCB drill}\nblock.stl:\n  density: 700\n"


def _shop(root, table_name=None, table=""):
    """Three meshes (a drill in a YCB-style folder, a loose block, a loose ball) and a mass table."""
    _box(root / "035_power_drill" / "google_16k" / "textured.obj", DRILL)
    _box(root / "block.stl", BLOCK)
    trimesh.creation.icosphere(subdivisions=2, radius=BALL_RADIUS).export(root / "ball.obj")
    if table_name:
        (root / table_name).write_text(table)
    return root


def _mjcf_mass(rec):
    asset, body = object_mjcf(rec, "obj")
    m = mujoco.MjModel.from_xml_string(f"<mujoco><asset>{asset}</asset><worldbody>{body}</worldbody></mujoco>")
    return float(m.body_mass[m.body("obj").id])


@pytest.mark.parametrize("table_name, table, drill_line", [
    ("masses.csv", MASS_CSV, "masses.csv line 3"),
    ("masses.yaml", MASS_YAML, "masses.yaml line 1"),
])
def test_mass_table_sets_masses_that_reach_the_library_and_mujoco(tmp_path, caplog, table_name, table, drill_line):
    src = _shop(tmp_path / "shop", table_name, table)
    cfg = ObjectsConfig(num_objects=0, import_dirs=(str(src),), import_split="train", decomposition="hull")
    with caplog.at_level(logging.INFO, logger="hgc.objects.build"):
        build_library(cfg, tmp_path / "data", seed=0)
    lib = ObjectLibrary(tmp_path / "data")
    assert lib.ids() == ["shop_035_power_drill", "shop_ball", "shop_block"]

    drill = lib.get("shop_035_power_drill")
    assert drill.mass == 0.5 and drill.mass_source == MASS_FROM_MASS
    assert lib.meta("shop_035_power_drill")["mass_source"] == "declared mass"
    assert drill.params["mass_table"].endswith(drill_line)
    assert drill.params["density"] == pytest.approx(0.5 / np.prod(DRILL))
    box = trimesh.creation.box(DRILL)
    box.density = 0.5 / box.volume
    assert np.allclose(drill.inertia, box.moment_inertia, rtol=1e-6, atol=1e-12)  # shape's inertia at 0.5 kg

    block = lib.get("shop_block")
    assert block.mass == pytest.approx(700.0 * np.prod(BLOCK)) and block.mass_source == MASS_FROM_DENSITY
    ball = lib.get("shop_ball")
    assert ball.mass == pytest.approx(500.0 * ball.volume) and ball.mass_source == MASS_FROM_DEFAULT
    assert "mass_table" not in ball.params
    assert any("ball.obj: not in a mass table" in r.getMessage() for r in caplog.records)

    for rec in (drill, block, ball):
        assert _mjcf_mass(rec) == pytest.approx(rec.mass, rel=1e-8)  # MJCF keeps 9 digits

    build_library(cfg, tmp_path / "again", seed=0)  # deterministic: same metadata to the byte
    for oid in lib.ids():
        assert ((objects_dir(tmp_path / "again") / oid / META_FILE).read_bytes()
                == (objects_dir(tmp_path / "data") / oid / META_FILE).read_bytes())


def test_non_watertight_mesh_with_a_declared_mass_uses_its_convex_hull(tmp_path):
    src = tmp_path / "open"
    src.mkdir()
    tube = trimesh.creation.cylinder(0.03, 0.1)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.5)  # no caps: not watertight after repair
    tube.export(src / "tube.obj")
    (src / "masses.csv").write_text("file,mass\ntube,0.2\n")
    cfg = ObjectsConfig(num_objects=0, import_dirs=(str(src),), decomposition="hull")
    build_library(cfg, tmp_path / "data", seed=0)
    rec = ObjectLibrary(tmp_path / "data").get("open_tube")
    assert NOT_WATERTIGHT_WARNING in rec.warnings
    hull = tube.convex_hull
    assert rec.volume == pytest.approx(hull.volume, rel=1e-6)
    assert rec.mass == 0.2 and rec.mass_source == MASS_FROM_MASS
    hull.density = 0.2 / hull.volume
    assert np.allclose(rec.inertia, hull.moment_inertia, rtol=1e-5, atol=1e-12)
    assert _mjcf_mass(rec) == pytest.approx(0.2)


@pytest.mark.parametrize("table_name, table, message", [
    ("masses.csv", "file,mass\nhammer.obj,0.3\n",
     r"masses\.csv line 2, field file: 'hammer\.obj' matches no mesh in .*shop"),
    ("masses.csv", "file,mass,density\nblock.stl,0.3,700\n",
     r"masses\.csv line 2, fields mass, density: both given for 'block\.stl'"),
    ("masses.csv", "file,mass,density\n\nblock.stl,,\n",
     r"masses\.csv line 3, fields mass, density: neither given"),
    ("masses.csv", "file,mass\nblock.stl,-0.2\n",
     r"masses\.csv line 2, field mass: must be a positive number \(kg\), got -0\.2"),
    ("masses.csv", "file,mass\nblock.stl,0\n", r"masses\.csv line 2, field mass: must be a positive number"),
    ("masses.csv", "file,density\nblock.stl,heavy\n",
     r"masses\.csv line 2, field density: 'heavy' is not a number \(kg/m\^3\)"),
    ("masses.csv", "file,density\nblock.stl,0.7\n",
     r"masses\.csv line 2, field density: 0\.7 kg/m\^3 is outside 5-20000 kg/m\^3"),
    ("masses.csv", "file,mass\nblock.stl,0.3\nBLOCK,0.4\n",
     r"masses\.csv line 3, field file: 'BLOCK' is 'block', already listed at .*masses\.csv line 2"),
    ("masses.csv", "name,kg\nblock.stl,0.3\n", r"masses\.csv line 1: header 'name,kg' must name a file column"),
    ("masses.csv", "file,mass\nblock.stl,0.3,extra\n", r"masses\.csv line 2: 3 fields but the header has 2"),
    ("masses.yaml", "block.stl: 0.3\n", r"masses\.yaml line 1: expected \{mass: kg\} or \{density: kg/m\^3\}"),
    ("masses.yaml", "ball: {mass: 0.1}\nblock.stl: {weight: 2}\n",
     r"masses\.yaml line 2, field weight: unknown or repeated field"),
    ("masses.yaml", "035_power_drill: {mass: 0.5, density: 300}\n",
     r"masses\.yaml line 1, fields mass, density: both given for '035_power_drill'"),
])
def test_bad_mass_tables_fail_the_plan_naming_table_line_and_field(tmp_path, table_name, table, message):
    src = _shop(tmp_path / "shop", table_name, table)
    cfg = ObjectsConfig(num_objects=0, import_dirs=(str(src),), decomposition="hull")
    with pytest.raises(MeshImportError, match=message):
        plan_library(cfg, 0)


def test_ambiguous_names_and_two_tables_are_errors(tmp_path):
    src = _shop(tmp_path / "shop", "masses.csv", "file,mass\ntextured,0.5\n")
    _box(src / "004_sugar_box" / "google_16k" / "textured.obj", (0.09, 0.04, 0.18))
    with pytest.raises(MeshImportError, match=r"line 2, field file: 'textured' matches 2 meshes "
                                              r"\(004_sugar_box, 035_power_drill\)"):
        find_mesh_files(src)
    (src / "masses.csv").write_text("file,mass\n035_power_drill/google_16k/textured.obj,0.5\n")
    assert {s.name: s.declared and s.declared.mass for s in find_mesh_files(src)}["035_power_drill"] == 0.5
    (src / "masses.yaml").write_text("ball: {mass: 0.1}\n")
    with pytest.raises(MeshImportError, match=r"masses\.csv: 2 mass tables in one folder"):
        find_mesh_files(src)


@pytest.mark.parametrize("mass, density", [(500.0, "3.125e+06"), (0.0001, "0.625")])
def test_a_mass_implying_an_absurd_density_fails_the_build_naming_both(tmp_path, mass, density):
    src = _shop(tmp_path / "shop", "masses.csv", f"file,mass\nblock.stl,{mass}\n")
    cfg = ObjectsConfig(num_objects=0, import_dirs=(str(src),), decomposition="hull")
    with pytest.raises(MeshImportError, match=rf"masses\.csv line 2, field mass: {mass:g} kg in the 0\.00016 m\^3 "
                                              rf"of .*block\.stl is a density of {re.escape(density)} kg/m\^3, "
                                              r"outside 5-20000"):
        build_library(cfg, tmp_path / "data", seed=0)
