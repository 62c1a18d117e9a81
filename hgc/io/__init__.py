"""Stores: the only package that reads or writes library, grasp and scene files.

Each store keeps to its own module (``hgc.io.objects`` for the object library,
``hgc.io.grasps`` for grasp trials, ``hgc.io.scenes`` for labelled scene views); this
package re-exports their main functions.
"""

from hgc.io.grasps import read_object_grasps
from hgc.io.objects import (
    INDEX_SCHEMA,
    list_object_ids,
    object_exists,
    objects_dir,
    read_object,
    read_object_index,
    read_object_meta,
    remove_stale_temp,
    write_object,
    write_object_index,
)
from hgc.io.scenes import SceneStore, SceneView, finished_batches, write_scene_batch

__all__ = [
    "INDEX_SCHEMA",
    "SceneStore",
    "SceneView",
    "finished_batches",
    "list_object_ids",
    "object_exists",
    "objects_dir",
    "read_object",
    "read_object_grasps",
    "read_object_index",
    "read_object_meta",
    "remove_stale_temp",
    "write_object",
    "write_object_index",
    "write_scene_batch",
]
