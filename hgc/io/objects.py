"""The object library store: one folder per object plus an index table.

Layout under the data directory ``root``::

    objects/
      index.parquet            one row per object (rebuilt from the meta.json files)
      <object_id>/
        visual.obj             the surface mesh, metres, object frame
        collision/part_000.obj convex collision parts, same frame, one file each
        meta.json              sorted keys: object_id, family, split, mass, volume, ...

OBJ files are written by this module with fixed formatting (``v`` lines with 9 decimals,
i.e. nanometres; 1-based ``f`` lines; no normals or textures), so equal meshes give equal
bytes. An object is written into ``objects/.tmp-<id>-<random>/`` and renamed into place,
so a killed build never leaves a half-written object; leftovers are removed by
:func:`remove_stale_temp`.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import trimesh

from hgc.io.locks import LOCK_SUFFIX, unit_lock

OBJECTS_DIR = "objects"
INDEX_FILE = "index.parquet"
META_FILE = "meta.json"
VISUAL_FILE = "visual.obj"
COLLISION_DIR = "collision"
TMP_PREFIX = ".tmp-"
OLD_PREFIX = ".old-"
OBJ_DECIMALS = 9  # vertex coordinates are written (and should be rounded) to nanometres
OBJECT_ID_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_.-]*$")
DIR_MODE = 0o755  # mkdtemp creates 0700 folders; the library is meant to be shared read-only

INDEX_SCHEMA = pa.schema([
    ("object_id", pa.string()),
    ("family", pa.string()),
    ("split", pa.string()),
    ("mass", pa.float64()),  # kg
    ("volume", pa.float64()),  # m^3
    ("extent", pa.float64()),  # m, longest side
    ("extent_x", pa.float64()),
    ("extent_y", pa.float64()),
    ("extent_z", pa.float64()),
    ("num_parts", pa.int32()),
    ("num_faces", pa.int32()),
    ("decomposition", pa.string()),
    ("seed", pa.uint64()),
    ("source", pa.string()),
    ("num_warnings", pa.int32()),
])


def objects_dir(root: str | Path) -> Path:
    """The library folder under the data directory ``root``."""
    return Path(root) / OBJECTS_DIR


def _check_id(object_id: str) -> None:
    if not OBJECT_ID_PATTERN.match(object_id):
        raise ValueError(f"object id {object_id!r} is not folder-safe (lowercase letters, digits, _ . -)")


def object_dir(root: str | Path, object_id: str) -> Path:
    """The folder of one object (it may not exist yet)."""
    _check_id(object_id)
    return objects_dir(root) / object_id


def object_exists(root: str | Path, object_id: str) -> bool:
    """Whether the object is fully written (its final folder holds meta.json)."""
    return (object_dir(root, object_id) / META_FILE).is_file()


def list_object_ids(root: str | Path) -> list[str]:
    """Ids of all fully written objects, sorted (temporary folders are ignored)."""
    folder = objects_dir(root)
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir()
                  if not p.name.startswith(".") and (p / META_FILE).is_file())


# --------------------------------------------------------------------------- OBJ


def mesh_to_obj(mesh: trimesh.Trimesh) -> str:
    """OBJ text of a mesh: one ``v`` line per vertex (metres, 9 decimals), ``f`` lines 1-based."""
    v = np.asarray(mesh.vertices, dtype=float) + 0.0  # + 0.0 turns -0.0 into 0.0
    f = np.asarray(mesh.faces, dtype=np.int64) + 1
    fmt = f"v %.{OBJ_DECIMALS}f %.{OBJ_DECIMALS}f %.{OBJ_DECIMALS}f"
    lines = ["# hgc object mesh: metres, object frame"]
    lines += [fmt % (x, y, z) for x, y, z in v]
    lines += [f"f {a} {b} {c}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def obj_to_mesh(text: str, name: str = "<obj>") -> trimesh.Trimesh:
    """Parse OBJ text written by :func:`mesh_to_obj` (triangles only) into a mesh, as is."""
    verts, faces = [], []
    for line in text.splitlines():
        if line.startswith("v "):
            verts.append(line[2:].split())
        elif line.startswith("f "):
            faces.append([tok.split("/")[0] for tok in line[2:].split()])
    if not verts or not faces:
        raise ValueError(f"{name}: no vertices or faces")
    v = np.asarray(verts, dtype=float)
    f = np.asarray(faces, dtype=np.int64) - 1
    return trimesh.Trimesh(v, f, process=False)


def _read_obj(path: Path) -> trimesh.Trimesh:
    return obj_to_mesh(path.read_text(), str(path))


# --------------------------------------------------------------------------- objects


def _write_text(path: Path, text: str) -> None:
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def meta_to_json(meta: dict[str, Any]) -> str:
    """Stable JSON text of an object's metadata (sorted keys, 2-space indent)."""
    return json.dumps(meta, sort_keys=True, indent=2, allow_nan=False) + "\n"


def write_object(root: str | Path, object_id: str, mesh: trimesh.Trimesh, parts: list[trimesh.Trimesh],
                 meta: dict[str, Any]) -> Path:
    """Write one object's folder atomically; an existing folder of that id is replaced.

    Args:
        root: data directory.
        object_id: folder-safe id; must equal ``meta["object_id"]``.
        mesh: visual mesh, metres, object frame.
        parts: convex collision parts, same frame.
        meta: JSON-ready metadata.
    Returns:
        The final folder.
    """
    _check_id(object_id)
    if meta.get("object_id") != object_id:
        raise ValueError(f"meta object_id {meta.get('object_id')!r} does not match {object_id!r}")
    folder = objects_dir(root)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f"{TMP_PREFIX}{object_id}-", dir=folder))
    try:
        os.chmod(tmp, DIR_MODE)
        _write_text(tmp / VISUAL_FILE, mesh_to_obj(mesh))
        (tmp / COLLISION_DIR).mkdir()
        for i, part in enumerate(parts):
            _write_text(tmp / COLLISION_DIR / f"part_{i:03d}.obj", mesh_to_obj(part))
        _write_text(tmp / META_FILE, meta_to_json(meta))  # written last: its presence marks a whole object
        final = folder / object_id
        old = None
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=f"{OLD_PREFIX}{object_id}-", dir=folder))
            os.replace(final, old / object_id)
        os.replace(tmp, final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def read_object_meta(root: str | Path, object_id: str) -> dict[str, Any]:
    """The metadata of one object.

    Raises:
        KeyError: no fully written object of that id (names the id and the folder).
    """
    path = object_dir(root, object_id) / META_FILE
    if not path.is_file():
        raise KeyError(f"no object {object_id!r} in {objects_dir(root)}")
    return json.loads(path.read_text())


def read_object(root: str | Path, object_id: str) -> tuple[trimesh.Trimesh, list[trimesh.Trimesh], dict[str, Any]]:
    """One object's visual mesh, convex parts (in part order) and metadata."""
    meta = read_object_meta(root, object_id)
    d = object_dir(root, object_id)
    mesh = _read_obj(d / VISUAL_FILE)
    parts = [_read_obj(d / COLLISION_DIR / f"part_{i:03d}.obj") for i in range(int(meta["num_parts"]))]
    return mesh, parts, meta


def object_lock(root: str | Path, object_id: str, wait: bool = True):
    """The one-writer lock of an object's folder (``hgc.io.locks.unit_lock``): hold it from
    "is the object built?" through its build and :func:`write_object`."""
    return unit_lock(objects_dir(root) / f".{object_id}{LOCK_SUFFIX}", wait=wait)


def _temp_owner(name: str) -> str:
    """The object id of a temporary folder ``.tmp-<id>-<random>`` / ``.old-<id>-<random>``."""
    return name.removeprefix(TMP_PREFIX).removeprefix(OLD_PREFIX).rsplit("-", 1)[0]


def remove_stale_temp(root: str | Path) -> int:
    """Delete temporary folders left by killed builds; returns how many were removed.

    A folder whose object's lock is held belongs to a live build (another run on the same
    library) and is left alone.
    """
    folder = objects_dir(root)
    if not folder.is_dir():
        return 0
    removed = 0
    for p in sorted(folder.iterdir()):
        if not (p.is_dir() and p.name.startswith((TMP_PREFIX, OLD_PREFIX))):
            continue
        with object_lock(root, _temp_owner(p.name), wait=False) as free:
            if free:
                shutil.rmtree(p, ignore_errors=True)
                removed += 1
    return removed


# --------------------------------------------------------------------------- index


def _index_row(meta: dict[str, Any]) -> dict[str, Any]:
    ext = [float(x) for x in meta["extents"]]
    return {
        "object_id": meta["object_id"], "family": meta["family"], "split": meta["split"],
        "mass": float(meta["mass"]), "volume": float(meta["volume"]), "extent": max(ext),
        "extent_x": ext[0], "extent_y": ext[1], "extent_z": ext[2],
        "num_parts": int(meta["num_parts"]), "num_faces": int(meta.get("num_faces", 0)),
        "decomposition": meta.get("decomposition", ""), "seed": int(meta["seed"]),
        "source": meta.get("source"), "num_warnings": len(meta.get("warnings", [])),
    }


def write_object_index(root: str | Path) -> Path:
    """Rebuild ``objects/index.parquet`` from every object's meta.json (atomic replace)."""
    folder = objects_dir(root)
    folder.mkdir(parents=True, exist_ok=True)
    rows = [_index_row(read_object_meta(root, oid)) for oid in list_object_ids(root)]
    table = pa.Table.from_pylist(rows, schema=INDEX_SCHEMA)
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}index-", suffix=".parquet", dir=folder)
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        os.chmod(tmp, 0o644)
        final = folder / INDEX_FILE
        os.replace(tmp, final)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return final


def read_object_index(root: str | Path) -> pa.Table:
    """The index table (see INDEX_SCHEMA).

    Raises:
        FileNotFoundError: no index yet (build the library with ``python -m flows.objects``).
    """
    path = objects_dir(root) / INDEX_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no object index; build the library with `python -m flows.objects`")
    return pq.read_table(path)
