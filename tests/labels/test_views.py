"""Labelled views: points on real surfaces, labels consistent with the scene, determinism."""


import numpy as np
import pytest
import trimesh

from hgc.hand import load_hand
from hgc.labels.views import make_scene_views
from hgc.objects import ObjectLibrary

SURFACE_TOLERANCE = 0.002  # m, the bound: points lie on object or table surfaces


@pytest.fixture(scope="module")
def views(grasp_library):
    root, cfg = grasp_library
    exact = cfg.replace(scenes=cfg.scenes.replace(depth_noise=0.0))
    lib = ObjectLibrary(root)
    v, _, _ = make_scene_views(root, load_hand(), lib, "train", 0, exact)
    return root, exact, lib, v


def test_points_lie_on_object_or_table_surfaces(views):
    _, cfg, lib, vs = views
    for v in vs:
        assert v.points.dtype == np.float32 and v.points.shape == (cfg.scenes.points_per_view, 3)
        table = v.object_index < 0
        assert np.abs(v.points[table, 2]).max() < SURFACE_TOLERANCE
        for i, (oid, pose) in enumerate(v.objects):
            mine = v.object_index == i
            if not mine.any():
                continue
            parts = [p.copy().apply_transform(pose) for p in lib.get(oid).convex_parts]
            d = np.min([np.abs(trimesh.proximity.signed_distance(p, v.points[mine])) for p in parts], axis=0)
            assert d.max() < SURFACE_TOLERANCE, f"{oid}: point {d.max() * 1000:.1f} mm off the surface"


def test_labels_are_consistent(views):
    _, cfg, _, vs = views
    for v in vs:
        g = v.graspable
        assert not g[v.object_index < 0].any()  # the table is never graspable
        assert np.all(v.labelled[g.any(1)])
        assert np.isnan(v.positions[~g]).all() and np.isfinite(v.positions[g]).all()
        # A labelled grasp's palm is near its point: the hand reaches it (< 25 cm).
        pts = np.repeat(v.points[:, None], 5, axis=1)[g]
        assert np.all(np.linalg.norm(v.positions[g] - pts, axis=1) < 0.25)
        # Table negatives: about gamma of the table points.
        table = v.object_index < 0
        assert abs(v.labelled[table].mean() - cfg.scenes.table_negative_rate) < 0.05


def test_another_scene_gives_other_views(views):
    """Same seed, same views: tests/flows/test_resume.py compares whole stores of separate runs."""
    root, cfg, lib, vs = views
    other, _, _ = make_scene_views(root, load_hand(), lib, "train", 1, cfg)
    assert not np.array_equal(other[0].points, vs[0].points)


def test_scene_pool_is_the_split_and_needs_every_objects_grasps(grasp_library, tmp_path):
    """Scenes draw from the library's split, not from what the grasp store holds: an object
    whose trials are not all on disk stops the stage, named, instead of leaving the pool."""
    import shutil

    from hgc.io.grasps import GRASPS_DIR, object_dir
    from hgc.io.objects import OBJECTS_DIR
    from hgc.labels.views import scene_object_pool
    from hgc.objects import ObjectLibrary

    root, _ = grasp_library
    copy = tmp_path / "data"
    for sub in (OBJECTS_DIR, GRASPS_DIR):
        shutil.copytree(root / sub, copy / sub)
    library = ObjectLibrary(copy)
    assert scene_object_pool(copy, library, "train") == library.ids("train")
    victim = library.ids("train")[1]
    parts = sorted(object_dir(copy, victim).glob("part-*.parquet"))
    parts[-1].unlink()  # the last chunk of its plan is missing: a grasps run still going, or killed
    with pytest.raises(FileNotFoundError, match=f"unfinished grasp trials \\({victim}\\).*flows.grasps"):
        scene_object_pool(copy, library, "train")
    with pytest.raises(FileNotFoundError, match="no test objects"):
        scene_object_pool(copy, library, "test")
