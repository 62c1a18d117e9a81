"""Import user meshes (.obj / .stl / .ply) into the object library.

Naming: every mesh file found (recursively, sorted) becomes one object named after
  * its folder, when the file sits in an object folder (``<name>/textured.obj``,
    ``<name>/google_16k/textured.obj``: layout folders such as ``google_16k`` are skipped)
    and either has a generic stem (textured, model, ...) or is that folder's only mesh;
  * ``<folder>_<stem>`` when an object folder holds several differently named meshes;
  * its file stem, when it lies directly in the imported folder.
Several files with the same name (YCB ships google_16k, poisson and tsdf variants) give
one object: the first by layout preference (google_16k first), then .obj/.ply/.stl.

Units: ``"m"``, ``"cm"`` or ``"mm"`` as declared, or ``"auto"``: the first of m, mm, cm
that puts the longest side within [min_extent, max_extent] (household objects in metres,
CAD exports in millimetres, a few scans in centimetres). Sizes outside that range after
conversion are an error naming the file.

Repair: merge duplicate vertices, drop degenerate and duplicate faces, make winding
consistent with outward normals, fill small holes. A mesh still not watertight keeps its
surface for display and sampling, takes volume, mass and centre of mass from its convex
hull, and carries a warning in its metadata.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

log = logging.getLogger(__name__)

MESH_SUFFIXES = (".obj", ".ply", ".stl")  # preference order when one object has several files
UNIT_SCALES = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
AUTO_UNIT_ORDER = ("m", "mm", "cm")  # the first that fits the extent range wins
# Folders that hold one variant of an object's mesh rather than naming the object (YCB, ShapeNet, ...),
# in preference order.
LAYOUT_DIRS = ("google_16k", "google_64k", "google_512k", "poisson", "tsdf", "meshes", "mesh",
               "models", "model")
GENERIC_STEMS = frozenset({"textured", "nontextured", "model", "model_normalized", "mesh", "untitled",
                           "object", "scan"})
NOT_WATERTIGHT_WARNING = "mesh is not watertight after repair: volume, mass and centre of mass use its convex hull"


class MeshImportError(ValueError):
    """A mesh file or folder that cannot be imported; the message names it and says why."""


@dataclass(frozen=True)
class MeshSource:
    """One mesh file found in an import folder and the object name it gives."""

    name: str
    path: Path


@dataclass
class ImportedMesh:
    """A loaded, repaired mesh in metres (file frame, not yet recentred).

    Attributes:
        mesh: the repaired surface; watertight unless ``watertight`` is False.
        watertight: whether repair produced a closed surface.
        units: the units applied ("m", "cm", "mm").
        warnings: notes to keep in the metadata.
    """

    mesh: trimesh.Trimesh
    watertight: bool
    units: str
    warnings: list[str]


def slugify(text: str) -> str:
    """Lowercase letters, digits and underscores only (a folder-safe object name)."""
    s = re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")
    return s or "mesh"


def _object_dir(path: Path, root: Path) -> Path:
    d = path.parent
    while d != root and d.name.lower() in LAYOUT_DIRS:
        d = d.parent
    return d


def _layout_rank(path: Path) -> tuple[int, int, str]:
    parts = [p.lower() for p in path.parts]
    layout = min((LAYOUT_DIRS.index(p) for p in parts if p in LAYOUT_DIRS), default=len(LAYOUT_DIRS))
    return (layout, MESH_SUFFIXES.index(path.suffix.lower()), str(path))


def find_mesh_files(folder: str | Path) -> list[MeshSource]:
    """Mesh files under ``folder`` (recursive) and their object names, sorted by name.

    Raises:
        MeshImportError: the folder does not exist or holds no .obj/.stl/.ply file.
    """
    root = Path(folder)
    if not root.is_dir():
        raise MeshImportError(f"{root}: import folder not found (objects.import_dirs)")
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES
                   and not any(part.startswith(".") for part in p.relative_to(root).parts))
    if not files:
        raise MeshImportError(f"{root}: no mesh files ({', '.join(MESH_SUFFIXES)}) in this folder")
    stems_per_dir: dict[Path, set[str]] = {}
    for p in files:
        stems_per_dir.setdefault(_object_dir(p, root), set()).add(p.stem.lower())
    by_name: dict[str, list[Path]] = {}
    for p in files:
        d = _object_dir(p, root)
        if d == root:
            name = p.stem
        elif p.stem.lower() in GENERIC_STEMS or len(stems_per_dir[d]) == 1:
            name = d.name
        else:
            name = f"{d.name}_{p.stem}"
        by_name.setdefault(slugify(name), []).append(p)
    return [MeshSource(name, min(paths, key=_layout_rank)) for name, paths in sorted(by_name.items())]


def detect_units(longest: float, min_extent: float, max_extent: float) -> str | None:
    """The unit that makes a longest side of ``longest`` file units plausible, or None."""
    for unit in AUTO_UNIT_ORDER:
        if min_extent <= longest * UNIT_SCALES[unit] <= max_extent:
            return unit
    return None


def _read(path: Path) -> trimesh.Trimesh:
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as e:  # noqa: BLE001 - any loader failure is the file's fault
        raise MeshImportError(f"{path}: cannot read mesh ({type(e).__name__}: {e})") from e
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshImportError(f"{path}: cannot read mesh (loader returned {type(loaded).__name__})")
    v = np.asarray(loaded.vertices, dtype=float)
    f = np.asarray(loaded.faces, dtype=np.int64)
    if len(v) == 0 or len(f) == 0:
        raise MeshImportError(f"{path}: mesh has no faces (empty, or not a valid {path.suffix} file)")
    if not np.isfinite(v).all():
        raise MeshImportError(f"{path}: mesh has non-finite vertex coordinates")
    return trimesh.Trimesh(v, f, process=True)  # process merges exactly duplicated vertices


def repair(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Merge vertices, drop degenerate/duplicate faces, fix winding and normals, fill holes."""
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    trimesh.repair.fix_normals(mesh)
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
        trimesh.repair.fix_normals(mesh)
    return mesh


def load_mesh_file(path: str | Path, units: str = "auto", min_extent: float = 0.03,
                   max_extent: float = 0.25) -> ImportedMesh:
    """Read, scale to metres and repair one mesh file.

    Args:
        path: a .obj, .stl or .ply file.
        units: "auto", "m", "cm" or "mm" (``objects.import_units``).
        min_extent, max_extent: allowed longest side in metres (``objects.min_extent`` /
            ``objects.max_extent``).
    Raises:
        MeshImportError: unreadable, empty, non-finite, degenerate after repair, or a size
            out of range after unit conversion; the message names the file.
    """
    path = Path(path)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshImportError(f"{path}: not a mesh file (expected {', '.join(MESH_SUFFIXES)})")
    mesh = _read(path)
    longest = float(mesh.extents.max())
    if units == "auto":
        unit = detect_units(longest, min_extent, max_extent)
        if unit is None:
            sizes = ", ".join(f"{longest * UNIT_SCALES[u]:.3g} m as {u}" for u in AUTO_UNIT_ORDER)
            raise MeshImportError(f"{path}: size out of range: longest side {longest:.4g} file units is "
                                  f"{sizes}; allowed {min_extent}-{max_extent} m (set objects.import_units "
                                  "or objects.min_extent/max_extent)")
    elif units in UNIT_SCALES:
        unit = units
        size = longest * UNIT_SCALES[unit]
        if not min_extent <= size <= max_extent:
            raise MeshImportError(f"{path}: size out of range: longest side {size:.4g} m in {unit}, allowed "
                                  f"{min_extent}-{max_extent} m (check objects.import_units)")
    else:
        raise MeshImportError(f"{path}: unknown units {units!r} (objects.import_units: auto, m, cm, mm)")
    mesh.apply_scale(UNIT_SCALES[unit])
    mesh = repair(mesh)
    if len(mesh.faces) == 0:
        raise MeshImportError(f"{path}: no faces left after removing degenerate ones")
    warnings: list[str] = []
    watertight = bool(mesh.is_watertight and mesh.volume > 0)
    if not watertight:
        warnings.append(NOT_WATERTIGHT_WARNING)
        log.warning("%s: %s", path, NOT_WATERTIGHT_WARNING)
        if mesh.convex_hull.volume <= 0:
            raise MeshImportError(f"{path}: mesh is flat (its convex hull has no volume)")
    return ImportedMesh(mesh=mesh, watertight=watertight, units=unit, warnings=warnings)
