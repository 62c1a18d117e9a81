"""Read access to a built object library (contract: ``hgc.objects.ObjectLibrary``)."""

from __future__ import annotations

import threading
from collections import Counter
from pathlib import Path
from typing import Any

from hgc.io.objects import list_object_ids, objects_dir, read_object, read_object_meta
from hgc.objects.record import SPLITS, ObjectRecord, record_from_meta

BUILD_HINT = "build it with `python -m flows.objects --data-dir {root}`"


class ObjectLibrary:
    """The objects under ``root/objects/`` (``root`` is the data directory, e.g. ``data/``).

    Metadata of every object is read once at construction; meshes are read on first
    :meth:`get` and cached (records are shared: copy a mesh before changing it).

    Raises:
        FileNotFoundError: ``root/objects/`` does not exist (the message says how to build it).
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.folder = objects_dir(self.root)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"no object library at {self.folder}; {BUILD_HINT.format(root=self.root)}")
        self._meta: dict[str, dict[str, Any]] = {oid: read_object_meta(self.root, oid)
                                                 for oid in list_object_ids(self.root)}
        self._cache: dict[str, ObjectRecord] = {}
        self._lock = threading.Lock()

    def ids(self, split: str | None = None) -> list[str]:
        """Sorted object ids, all or of one split ("train" / "test").

        Raises:
            ValueError: ``split`` is not None, "train" or "test" (names the argument).
        """
        if split is not None and split not in SPLITS:
            raise ValueError(f"split: must be None, 'train' or 'test', got {split!r}")
        return sorted(oid for oid, m in self._meta.items() if split is None or m["split"] == split)

    def meta(self, object_id: str) -> dict[str, Any]:
        """The metadata of one object (the content of its meta.json)."""
        self._check(object_id)
        return self._meta[object_id]

    def get(self, object_id: str) -> ObjectRecord:
        """The object with its meshes (metres, object frame: origin at the centre of mass).

        Raises:
            KeyError: unknown id (names the id and the library folder).
        """
        self._check(object_id)
        with self._lock:
            rec = self._cache.get(object_id)
            if rec is None:
                mesh, parts, meta = read_object(self.root, object_id)
                rec = record_from_meta(meta, mesh, parts)
                self._cache[object_id] = rec
        return rec

    def family_counts(self, split: str | None = None) -> dict[str, int]:
        """Number of objects per family (optionally in one split)."""
        return dict(sorted(Counter(self._meta[i]["family"] for i in self.ids(split)).items()))

    def _check(self, object_id: str) -> None:
        if object_id not in self._meta:
            raise KeyError(f"unknown object {object_id!r} in {self.folder} ({len(self._meta)} objects)")

    def __len__(self) -> int:
        return len(self._meta)

    def __contains__(self, object_id: object) -> bool:
        return object_id in self._meta

    def __repr__(self) -> str:
        return f"ObjectLibrary({str(self.root)!r}, {len(self)} objects)"
