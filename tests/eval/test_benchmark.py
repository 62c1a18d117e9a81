"""Evaluation scenes from a seed: unlabelled views, determinism, resume, user mesh folders and their errors."""

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from hgc.config import load_config
from hgc.eval.benchmark import NOT_SHAPING, SHAPING_SETTINGS, build_eval_scenes, library_root
from hgc.io import SceneStore
from hgc.objects import MeshImportError, ObjectLibrary, build_library

REPO = Path(__file__).resolve().parents[2]


def smoke_config(*overrides):
    return load_config(REPO / "conf" / "smoke.yaml", list(overrides))


@pytest.fixture(scope="module")
def tiny_library(tmp_path_factory):
    """Two test objects (a box and a cylinder: exact parts, built in well under a second)."""
    root = tmp_path_factory.mktemp("bench_lib")
    cfg = smoke_config("objects.families=[box, cylinder]", "objects.num_objects=4", "objects.test_fraction=0.5")
    build_library(cfg, root, seed=0)
    assert len(ObjectLibrary(root).ids("test")) == 2
    return root, cfg


def _points(root, split):
    store = SceneStore(root, split)
    return [store.view(i).points for i in range(store.num_views)]


def test_scenes_are_unlabelled_and_stored(tiny_library):
    data, cfg = tiny_library
    root, split = build_eval_scenes(cfg, data, seed=3, num_scenes=2, objects_per_scene=2, log=lambda _: None)
    assert Path(root).parent == data / "benchmarks" and split == "test"
    assert re.fullmatch(r"test-split-dense-2-seed3-[0-9a-f]{8}", Path(root).name)
    settings = json.loads((Path(root) / "settings.json").read_text())
    assert settings["depth_noise"] == cfg.scenes.depth_noise and settings["seed"] == 3
    store = SceneStore(root, split)
    assert store.num_views == 2 * cfg.scenes.num_views
    assert len(set(store.metadata()["scene_id"].to_pylist())) == 2
    for i in range(store.num_views):
        v = store.view(i)
        assert v.points.shape == (cfg.scenes.points_per_view, 3)
        assert not v.graspable.any() and not v.labelled.any()
        assert np.isnan(v.positions).all() and np.isnan(v.joints).all() and np.isnan(v.scores).all()
        assert sorted(oid for oid, _ in v.objects) == ObjectLibrary(data).ids("test")
        assert (v.object_index >= 0).any()


def test_same_seed_same_points_and_rerun_skips_finished_batches(tiny_library):
    data, cfg = tiny_library
    quiet = {"log": lambda _: None}
    root, split = build_eval_scenes(cfg, data, seed=5, num_scenes=1, objects_per_scene=2, **quiet)
    first = _points(root, split)
    marker = sorted(Path(root, "scenes", "test").glob("batch-*.parquet"))[0]
    mtime = marker.stat().st_mtime_ns
    assert build_eval_scenes(cfg, data, seed=5, num_scenes=1, objects_per_scene=2, **quiet) == (root, split)
    assert marker.stat().st_mtime_ns == mtime  # finished batch kept, not rewritten
    shutil.rmtree(root)
    build_eval_scenes(cfg, data, seed=5, num_scenes=1, objects_per_scene=2, **quiet)
    for a, b in zip(first, _points(root, split), strict=True):
        np.testing.assert_array_equal(a, b)
    other, _ = build_eval_scenes(cfg, data, seed=6, num_scenes=1, objects_per_scene=2, **quiet)
    assert not np.array_equal(_points(other, split)[0], first[0])


def test_every_scenes_setting_is_classified_and_a_shaping_change_makes_new_scenes(tiny_library):
    """A benchmark's folder is keyed by every setting that shapes its scenes: change one and the
    next run builds new scenes (other points); a labelling-only setting reuses them."""
    from hgc.config import ScenesConfig

    assert set(SHAPING_SETTINGS) | set(NOT_SHAPING) == set(ScenesConfig.model_fields)
    assert not set(SHAPING_SETTINGS) & set(NOT_SHAPING)
    data, cfg = tiny_library
    quiet = {"log": lambda _: None}
    base, _ = build_eval_scenes(cfg, data, seed=8, num_scenes=1, objects_per_scene=2, **quiet)
    noisier = cfg.replace(scenes=cfg.scenes.replace(depth_noise=0.003))
    other, _ = build_eval_scenes(noisier, data, seed=8, num_scenes=1, objects_per_scene=2, **quiet)
    assert other != base
    assert not np.array_equal(_points(other, "test")[0], _points(base, "test")[0])
    labelling = cfg.replace(scenes=cfg.scenes.replace(trials_per_object=7, robustness_trials=2))
    same, _ = build_eval_scenes(labelling, data, seed=8, num_scenes=1, objects_per_scene=2, **quiet)
    assert same == base


def _open_box_mm(path):
    """A scanned-like object: a 60 x 40 x 80 mm box, subdivided, its top side missing (not watertight)."""
    m = trimesh.creation.box((60.0, 40.0, 80.0)).subdivide().subdivide()
    m.update_faces(m.face_normals[:, 2] < 0.5)
    m.remove_unreferenced_vertices()
    assert not m.is_watertight
    m.export(path)


def test_folder_of_user_meshes_imports_and_renders(tmp_path):
    folder = tmp_path / "My Scans"
    folder.mkdir()
    _open_box_mm(folder / "cup.obj")
    trimesh.creation.icosphere(subdivisions=2, radius=0.03).export(folder / "ball.stl")  # metres
    cfg = smoke_config()
    data = tmp_path / "data"
    root, split = build_eval_scenes(cfg, data, seed=0, num_scenes=1, objects_dir=folder, layout="structured",
                                    log=lambda _: None)
    assert re.fullmatch(r"my_scans-structured-2-seed0-[0-9a-f]{8}", Path(root).name)
    lib = ObjectLibrary(library_root(data, folder))
    assert lib.root == data / "benchmarks" / "my_scans"
    assert lib.ids("test") == ["my_scans_ball", "my_scans_cup"]
    cup = lib.get("my_scans_cup")
    assert np.allclose(np.sort(cup.extents), [0.04, 0.06, 0.08], atol=1e-6)  # mm detected
    assert cup.warnings  # not watertight: mass from the convex hull
    assert lib.get("my_scans_ball").extents.max() == pytest.approx(0.06, abs=1e-3)
    store = SceneStore(root, split)
    seen = set()
    for i in range(store.num_views):
        v = store.view(i)
        seen |= {v.objects[j][0] for j in np.unique(v.object_index[v.object_index >= 0])}
    assert seen == {"my_scans_ball", "my_scans_cup"}


def test_folder_without_meshes_is_a_clear_error(tmp_path):
    folder = tmp_path / "empty"
    folder.mkdir()
    (folder / "README.txt").write_text("no meshes here")
    with pytest.raises(MeshImportError, match=r"empty: no mesh files .*objects-dir"):
        build_eval_scenes(smoke_config(), tmp_path / "data", 0, 1, objects_dir=folder, log=lambda _: None)
    with pytest.raises(MeshImportError, match="missing: import folder not found"):
        build_eval_scenes(smoke_config(), tmp_path / "data", 0, 1, objects_dir=tmp_path / "missing",
                          log=lambda _: None)


def test_corrupt_mesh_is_a_clear_error_naming_the_file(tmp_path):
    folder = tmp_path / "scans"
    folder.mkdir()
    trimesh.creation.icosphere(subdivisions=2, radius=0.03).export(folder / "ball.stl")
    (folder / "broken.obj").write_text("this is not\nan obj file\n")
    with pytest.raises(MeshImportError, match=r"broken\.obj: mesh has no faces.*fix or remove that file"):
        build_eval_scenes(smoke_config(), tmp_path / "data", 0, 1, objects_dir=folder, log=lambda _: None)
    (folder / "broken.obj").write_text("v 0 0 0\nv 0.1 0 nan\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 2 4\n")
    with pytest.raises(MeshImportError, match=r"broken\.obj: .*non-finite coordinates"):
        build_eval_scenes(smoke_config(), tmp_path / "data", 0, 1, objects_dir=folder, log=lambda _: None)


def test_a_pregrasp_inside_its_own_target_is_a_collision(tiny_library):
    """The open hand placed so that its pre-grasp sits inside the target: MuJoCo reports the
    hand penetrating it (the independent measure), and the execution ends as a collision
    before any step instead of flinging the object."""
    import mujoco

    from hgc.geometry import make_pose
    from hgc.hand import load_hand
    from hgc.sim.execution import APPROACH_DISTANCE, OBSTACLE_TOLERANCE, pregrasp_pose
    from hgc.sim.hand_state import hand_contact_rows
    from hgc.sim.scene_grasp import SceneGraspWorld

    data, cfg = tiny_library
    lib = ObjectLibrary(data)
    rec = lib.get(lib.ids("test")[0])
    rest = np.eye(4)
    rest[2, 3] = 0.3  # held in the air, far from the table: only the target can be hit
    hand = load_hand()
    world = SceneGraspWorld(hand, [rec], rest[None], cfg.scenes.table_half_extent)
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # palm +z (the approach) points down
    centre = rest[:3, 3]
    palm = make_pose(down, centre + down[:, 2] * APPROACH_DISTANCE)  # its pre-grasp lies at the object's centre
    d = mujoco.MjData(world.model)
    world.reset(d)
    world.idx.place(d, pregrasp_pose(palm), hand.grasp_type(0).init)
    mujoco.mj_forward(world.model, d)
    rows, other, _ = hand_contact_rows(world.model, d, world.idx.hand_body)
    assert np.any(d.contact.dist[rows[other == world.object_bodies[0]]] < -OBSTACLE_TOLERANCE)
    res = world.execute(mujoco.MjData(world.model), palm, 0, 0)
    assert res.outcome == "collision" and res.approached == 0.0
