"""A bad mesh in an import folder: one error naming the file and what to do, and nothing half-written in the
library (objects built before it stay whole, a rerun without the file finishes the library)."""

from __future__ import annotations

import os
import re

import pytest

from hgc.config import ObjectsConfig
from hgc.io.locks import LOCK_SUFFIX
from hgc.io.objects import META_FILE, list_object_ids, objects_dir
from hgc.objects import MeshImportError, ObjectLibrary, build_library
from hgc.objects.importer import FIX_MESH
from tests.objects.test_importer import _box

BAD_MESHES = {  # file -> what the error says about it
    "empty.obj": (b"", r"file is empty \(0 bytes\)"),
    "comments.obj": (b"# exported by nothing\n", "mesh has no faces"),
    "noise.stl": (os.urandom(64) + b"\xff" * 200, "mesh has no faces"),
    "cut.ply": (b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n",
                "cannot read mesh, corrupt or truncated"),
    "nan.obj": (b"v nan 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 2 3\nf 1 2 4\n",
                r"1 of 4 vertices have non-finite coordinates"),
}


def _library_entries(root) -> list[str]:
    """The objects folder's entries but the (empty, kept) unit lock files."""
    folder = objects_dir(root)
    return sorted(p.name for p in folder.iterdir() if not p.name.endswith(LOCK_SUFFIX)) if folder.is_dir() else []


@pytest.mark.parametrize("name", sorted(BAD_MESHES))
def test_bad_mesh_fails_the_build_naming_the_file_and_leaves_nothing_half(tmp_path, name):
    content, what = BAD_MESHES[name]
    src = tmp_path / "meshes"
    _box(src / "a_brick.stl", (60.0, 30.0, 20.0))  # mm, sorted before the bad file: built first
    (src / name).write_bytes(content)
    cfg = ObjectsConfig(num_objects=1, families=("box",), import_dirs=(str(src),), import_split="train",
                        decomposition="hull")
    data = tmp_path / "data"
    with pytest.raises(MeshImportError, match=rf"{re.escape(str(src / name))}: {what}.*{re.escape(FIX_MESH)}") as e:
        build_library(cfg, data, seed=0)
    assert FIX_MESH in str(e.value).splitlines()[0]  # the command line shows the first line only
    entries = _library_entries(data)
    assert entries == ["box_000", "meshes_a_brick"], "temporary entries, the bad object or an index left"
    assert all((objects_dir(data) / e / META_FILE).is_file() for e in entries)  # whole objects only
    assert list_object_ids(data) == entries

    (src / name).unlink()  # the fix the message names: the rerun keeps what was built and finishes
    build = build_library(cfg, data, seed=0)
    assert sorted(build.skipped) == entries
    assert ObjectLibrary(data).ids() == sorted(["box_000", "meshes_a_brick"])
