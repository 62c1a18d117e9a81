"""Scene store: atomic Zarr + Parquet batches, reading views across batches and splits."""

import subprocess
import sys

import numpy as np
import pytest

from hgc.geometry.transforms import make_pose, quat_to_matrix
from hgc.io import SceneStore, SceneView, finished_batches, write_scene_batch
from hgc.io.scenes import POINT_ARRAYS, batch_paths, remove_partial_writes, stored_views
from hgc.rng import make_rng

CONTRACT = "checks/contract.py"


def random_view(rng, n, view_id, scene_id, num_objects=3, view_index=None):
    """A view with random labels: about a third of the object point-types graspable."""
    obj = rng.integers(-1, num_objects, n).astype(np.int16)
    graspable = (rng.random((n, 5)) < 0.35) & (obj >= 0)[:, None]
    labelled = (obj >= 0) | (rng.random(n) < 0.05)

    def label(shape):
        a = rng.normal(size=(n, 5) + shape).astype(np.float32)
        a[~graspable] = np.nan
        return a

    q = rng.normal(size=(n, 5, 4))
    q = (q / np.linalg.norm(q, axis=-1, keepdims=True)).astype(np.float32)
    q[~graspable] = np.nan
    scores = rng.random((n, 5)).astype(np.float32)
    scores[~graspable] = np.nan
    objects = [(f"obj-{k}", make_pose(quat_to_matrix(rng.normal(size=4)), rng.normal(size=3) * 0.1))
               for k in range(num_objects)]
    return SceneView(points=rng.normal(size=(n, 3)).astype(np.float32), graspable=graspable,
                     positions=label((3,)), quaternions=q, joints=label((20,)), object_index=obj, objects=objects,
                     camera_pose=make_pose(quat_to_matrix(rng.normal(size=4)), rng.normal(size=3)),
                     labelled=labelled, scores=scores, view_id=view_id, scene_id=scene_id, view_index=view_index)


def batch_of(split, batch, sizes, seed=0):
    rng = make_rng(seed, split, batch)
    views = []
    for j, n in enumerate(sizes):
        scene = f"{split}-{batch:03d}{j // 2:02d}"
        views.append(random_view(rng, n, f"{scene}-v{j % 2}", scene))
    return views


def assert_same(a: SceneView, b: SceneView):
    for name, (_, dtype) in POINT_ARRAYS.items():
        x, y = getattr(a, name), getattr(b, name)
        assert y.dtype == np.dtype(dtype) and y.shape == x.shape, name
        assert np.array_equal(x, y, equal_nan=np.issubdtype(y.dtype, np.floating)), name
    assert np.array_equal(a.camera_pose, b.camera_pose) and b.camera_pose.dtype == np.float64
    assert [o for o, _ in a.objects] == [o for o, _ in b.objects]
    assert all(np.array_equal(p, q) for (_, p), (_, q) in zip(a.objects, b.objects, strict=True))
    assert (a.view_id, a.scene_id) == (b.view_id, b.scene_id)


def test_round_trip(tmp_path):
    views = batch_of("train", 0, [50, 130, 7])
    path = write_scene_batch(tmp_path, "train", 0, views, chunk_points=32)  # views span chunk boundaries
    assert path == batch_paths(tmp_path, "train", 0)[1] and path.is_file()
    store = SceneStore(tmp_path)
    assert store.num_views == len(store) == 3
    for i, v in enumerate(views):
        got = store.view(i)
        assert_same(v, got)
        assert np.isnan(got.positions[~got.graspable]).all() and np.isfinite(got.positions[got.graspable]).all()
        assert np.isnan(got.joints[~got.graspable]).all() and np.isnan(got.scores[~got.graspable]).all()
    assert [v.view_index for v in store.views()] == [0, 1, 0]  # order of appearance within each scene
    meta = store.metadata()
    assert meta["offset"].to_pylist() == [0, 50, 180] and meta["num_points"].to_pylist() == [50, 130, 7]
    assert meta["positives"].to_pylist()[1] == views[1].graspable.sum(0).tolist()
    assert meta["view_id"].to_pylist() == [v.view_id for v in views]
    assert store.batches_done("train") == {0} and SceneStore(tmp_path, "train").batches_done() == {0}


def test_killed_write_is_ignored_and_cleaned(tmp_path):
    write_scene_batch(tmp_path, "train", 0, batch_of("train", 0, [20, 20]))
    write_scene_batch(tmp_path, "train", 1, batch_of("train", 1, [20, 20]))
    group, meta = batch_paths(tmp_path, "train", 1)
    meta.unlink()  # killed after the group was renamed, before the parquet file
    tmp = group.parent / ".tmp-batch-00001-deadbeef.zarr"  # killed while writing the group
    tmp.mkdir()
    (tmp / "zarr.json").write_text("{")
    assert finished_batches(tmp_path, "train") == {0}
    assert SceneStore(tmp_path).num_views == 2
    views = batch_of("train", 1, [30], seed=5)
    write_scene_batch(tmp_path, "train", 1, views)
    assert not tmp.exists()
    assert not any(p.name.startswith(".") for p in group.parent.iterdir())
    store = SceneStore(tmp_path)
    assert store.num_views == 3 and finished_batches(tmp_path, "train") == {0, 1}
    assert_same(views[0], store.view(2))
    meta.unlink()
    assert remove_partial_writes(tmp_path, "train") == 1 and not group.exists()


def test_rewrite_replaces_a_finished_batch(tmp_path):
    write_scene_batch(tmp_path, "test", 0, batch_of("test", 0, [40, 40, 40]))
    views = batch_of("test", 0, [11], seed=9)
    write_scene_batch(tmp_path, "test", 0, views)
    store = SceneStore(tmp_path, "test")
    assert store.num_views == 1
    assert_same(views[0], store.view(0))


def test_views_across_batches_and_splits(tmp_path):
    train0, train1 = batch_of("train", 0, [10, 12]), batch_of("train", 1, [5, 6, 7])
    test0 = batch_of("test", 0, [9])
    write_scene_batch(tmp_path, "test", 0, test0)
    write_scene_batch(tmp_path, "train", 1, train1)  # written out of order: read in batch order
    write_scene_batch(tmp_path, "train", 0, train0)
    store = SceneStore(tmp_path)
    expected = train0 + train1 + test0
    assert store.num_views == 6
    for i, v in enumerate(expected):
        assert_same(v, store.view(i))
    assert_same(test0[0], store.view(-1))
    with pytest.raises(IndexError):
        store.view(6)
    assert store.metadata()["split"].to_pylist() == ["train"] * 5 + ["test"]
    test = SceneStore(tmp_path, "test")
    assert test.num_views == 1 and test.view(0).view_id == test0[0].view_id
    assert SceneStore(tmp_path, "train").batches_done() == {0, 1}
    with pytest.raises(ValueError, match="name the split"):
        store.batches_done()


def test_missing_and_empty_store(tmp_path):
    with pytest.raises(FileNotFoundError, match="flows.scenes"):
        SceneStore(tmp_path)
    (tmp_path / "scenes").mkdir()
    assert SceneStore(tmp_path).num_views == 0
    assert SceneStore(tmp_path, "test").metadata().num_rows == 0
    with pytest.raises(ValueError, match="split"):
        SceneStore(tmp_path, "val")


def _replace(view, **kw):
    fields = {k: getattr(view, k) for k in view.__dataclass_fields__}
    fields.update(kw)
    return SceneView(**fields)


@pytest.mark.parametrize("field, make, message", [
    ("positions", lambda v: v.positions.astype(np.float64), r"views\[1\]\.positions: dtype float64"),
    ("joints", lambda v: v.joints[:, :, :19], r"views\[1\]\.joints: shape"),
    ("points", lambda v: v.points[:-1], r"views\[1\]\.graspable: shape"),
    ("object_index", lambda v: v.object_index.astype(np.int64), r"views\[1\]\.object_index: dtype"),
    ("object_index", lambda v: np.full_like(v.object_index, 7), r"views\[1\]\.object_index: values"),
    ("scores", lambda v: np.zeros_like(v.scores), r"views\[1\]\.scores: must be finite where graspable"),
    ("quaternions", lambda v: v.quaternions * 2, r"views\[1\]\.quaternions: must be unit"),
    ("labelled", lambda v: np.zeros_like(v.labelled), r"views\[1\]\.labelled"),
    ("camera_pose", lambda v: np.eye(3), r"views\[1\]\.camera_pose"),
    ("objects", lambda v: [("a", np.eye(3))], r"views\[1\]\.objects\[0\]"),
    ("view_id", lambda v: "", r"views\[1\]\.view_id"),
])
def test_validation_names_the_field(tmp_path, field, make, message):
    views = batch_of("train", 0, [20, 20])
    views[1] = _replace(views[1], **{field: make(views[1])})
    with pytest.raises(ValueError, match=message):
        write_scene_batch(tmp_path, "train", 0, views)
    assert not (tmp_path / "scenes" / "train").exists() or not any((tmp_path / "scenes" / "train").iterdir())


def test_batch_argument_errors(tmp_path):
    views = batch_of("train", 0, [5, 5])
    with pytest.raises(ValueError, match="views: a batch needs"):
        write_scene_batch(tmp_path, "train", 0, [])
    with pytest.raises(ValueError, match="unique"):
        write_scene_batch(tmp_path, "train", 0, [views[0], views[0]])
    with pytest.raises(ValueError, match="split"):
        write_scene_batch(tmp_path, "dev", 0, views)
    with pytest.raises(ValueError, match="batch"):
        write_scene_batch(tmp_path, "train", -1, views)


def test_contract_checker_accepts_the_store(tmp_path, repo_root):
    checker = repo_root.parent / "shared" / CONTRACT
    if not checker.is_file():
        pytest.skip(f"{checker} not found")
    write_scene_batch(tmp_path, "train", 0, batch_of("train", 0, [200, 150]))
    r = subprocess.run([sys.executable, str(checker), "scenes", str(tmp_path)], cwd=repo_root,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "scenes: 2 views" in r.stdout


def test_first_scenes_selects_whole_scenes_in_scene_order(tmp_path):
    """Views of the first N scenes by scene id, however the batches were written."""
    write_scene_batch(tmp_path, "train", 1, batch_of("train", 1, [5, 6, 7]))  # scenes train-00100, train-00101
    write_scene_batch(tmp_path, "train", 0, batch_of("train", 0, [10, 12]))  # scene train-00000
    store = SceneStore(tmp_path, "train")
    scene = store.metadata()["scene_id"].to_pylist()
    assert [scene[i] for i in store.first_scenes(1)] == ["train-00000"] * 2
    assert [scene[i] for i in store.first_scenes(2)] == ["train-00000"] * 2 + ["train-00100"] * 2
    assert store.first_scenes(None) == store.first_scenes(0) == list(range(5))
    assert store.first_scenes(9) == list(range(5))


def test_stored_views_of_an_empty_split_name_the_command(tmp_path):
    write_scene_batch(tmp_path, "train", 0, batch_of("train", 0, [10, 12]))
    store, indices = stored_views(tmp_path, "train", 1)
    assert indices == [0, 1] and store.num_views == 2
    with pytest.raises(FileNotFoundError, match=r"no test-split views.*flows\.scenes.*or pass --seed"):
        stored_views(tmp_path, "test", hint="pass --seed")
