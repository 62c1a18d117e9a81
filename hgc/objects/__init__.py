"""The object library: procedural household families, mesh import, convex parts, storage.

Contract: ``ObjectLibrary(root)`` with ``ids(split=None)`` and ``get(object_id)`` giving an
:class:`ObjectRecord` (``.mesh`` in metres, object frame; ``.mass``; ``.split``).
"""

from hgc.objects.build import LibraryBuild, build_library, build_object, build_to_store
from hgc.objects.importer import MeshImportError, find_mesh_files, load_mesh_file
from hgc.objects.library import ObjectLibrary
from hgc.objects.plan import plan_library
from hgc.objects.record import IMPORTED_FAMILY, ObjectRecord, ObjectSpec

__all__ = [
    "IMPORTED_FAMILY",
    "LibraryBuild",
    "MeshImportError",
    "ObjectLibrary",
    "ObjectRecord",
    "ObjectSpec",
    "build_library",
    "build_object",
    "build_to_store",
    "find_mesh_files",
    "load_mesh_file",
    "plan_library",
]
