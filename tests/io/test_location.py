"""``hgc.io.location``: local paths and file:// URLs as they are, other fsspec URLs through a mirror.

The flows' round trip through a ``memory://`` data directory: tests/flows/test_location_flows.py.
"""

from __future__ import annotations

import importlib.util

import fsspec
import pytest

from hgc.io.location import DataLocation, in_finish_order, mirror_dir


def test_plain_path_and_file_url_are_the_same_local_folder(tmp_path):
    plain, url = DataLocation.of(tmp_path), DataLocation.of(f"file://{tmp_path}")
    assert plain.local == url.local == tmp_path
    assert plain.remote is None and url.remote is None
    assert plain.pull() == 0 and url.push(tmp_path) == 0  # no-ops: nothing to mirror


def test_unknown_protocol_and_missing_package_fail_with_one_line():
    with pytest.raises(ValueError, match="nosuchfs://bucket/x") as e:
        DataLocation.of("nosuchfs://bucket/x")
    assert "unknown protocol" in str(e.value) and "\n" not in str(e.value)
    if importlib.util.find_spec("s3fs") is None:
        with pytest.raises(ImportError, match=r"pip install s3fs") as e:
            DataLocation.of("s3://bucket/prefix")
        assert "s3://bucket/prefix" in str(e.value) and "\n" not in str(e.value)


def test_files_that_mark_a_unit_finished_move_last():
    batch = ["scenes/train/batch-00000.parquet", "scenes/train/batch-00000.zarr/zarr.json",
             "scenes/train/trials-00000.parquet", "scenes/train/batch-00000.zarr/points/c/0/0"]
    assert in_finish_order(batch) == [batch[2], batch[3], batch[1], batch[0]]
    library = ["objects/index.parquet", "objects/box_000/meta.json", "objects/box_000/visual.obj"]
    assert in_finish_order(library) == library[::-1]


def test_push_skips_temporary_names_and_files_already_there(memory_url, tmp_path, monkeypatch):
    monkeypatch.setenv("HGC_CACHE", str(tmp_path / "cache"))
    loc = DataLocation.of(memory_url + "/")
    assert loc.remote == memory_url and loc.local == mirror_dir(memory_url)
    assert loc.local.is_relative_to(tmp_path / "cache" / "mirrors")
    unit = loc.local / "grasps" / "object_id=a"
    (unit / ".tmp-part-00001-x.parquet").parent.mkdir(parents=True)
    for name in ("part-00000.parquet", ".tmp-part-00001-x.parquet", ".part-00000.lock", "_tmp-y"):
        (unit / name).write_text(name)
    assert loc.push(unit) == 1
    fs, root = fsspec.core.url_to_fs(memory_url)
    assert [p.rsplit("/", 1)[1] for p in fs.find(root)] == ["part-00000.parquet"]  # no temporary upload left
    assert loc.push(unit) == 0  # same size on both sides
    (loc.local / "objects").mkdir()
    (loc.local / "objects" / "index.parquet").write_text("index")
    assert loc.push("") == 1 and fs.isfile(f"{root}/objects/index.parquet")  # the whole data directory
