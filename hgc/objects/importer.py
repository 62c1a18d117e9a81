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

Masses: a table ``masses.csv`` or ``masses.yaml`` at the top of an import folder declares a
mass (kg) or a density (kg/m^3) per mesh (see :func:`read_mass_table`); unlisted meshes
take ``objects.density``. The table is checked whenever the folder is listed, so a bad row
fails the plan before anything is built.
"""

from __future__ import annotations

import csv
import logging
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import trimesh
import yaml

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
MASS_TABLE_NAMES = ("masses.csv", "masses.yaml", "masses.yml")  # looked up at the top of each import folder
MASS_TABLE_FIELDS = ("file", "mass", "density", "note")  # note: free text, ignored
# kg/m^3: a declared mass or density outside this range is a unit mistake (g for kg, g/cm^3 for
# kg/m^3) or a wrong mesh scale, not a household object (foam packaging ~15, tungsten ~19300).
MIN_DECLARED_DENSITY = 5.0
MAX_DECLARED_DENSITY = 20000.0
# What to do about a mesh file that cannot be used (ends the errors of :func:`load_mesh_file`).
FIX_MESH = "re-export the file, or move it out of the import folder (objects.import_dirs)"


class MeshImportError(ValueError):
    """A mesh file or folder that cannot be imported; the message names it and says why."""


@dataclass(frozen=True)
class DeclaredMass:
    """A mass or a density declared for one mesh in a folder's mass table (exactly one is set).

    Attributes:
        mass: kg, or None.
        density: kg/m^3, or None.
        where: the table and its row, e.g. ``"ycb/masses.csv line 3"`` (for messages and metadata).
    """

    mass: float | None
    density: float | None
    where: str


@dataclass(frozen=True)
class MeshSource:
    """One mesh file found in an import folder, the object name it gives, its declared mass if any."""

    name: str
    path: Path
    declared: DeclaredMass | None = None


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
    """Mesh files under ``folder`` (recursive), their object names and declared masses, sorted by name.

    Raises:
        MeshImportError: the folder does not exist or holds no .obj/.stl/.ply file, or its
            mass table is invalid (names the table, the row and the field).
    """
    root = Path(folder)
    sources = _find_sources(root)
    declared = read_mass_table(root, sources)
    return [replace(s, declared=declared.get(s.name)) for s in sources]


def _find_sources(root: Path) -> list[MeshSource]:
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
    if path.is_file() and path.stat().st_size == 0:
        raise MeshImportError(f"{path}: file is empty (0 bytes); {FIX_MESH}")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as e:  # noqa: BLE001 - any loader failure is the file's fault
        raise MeshImportError(f"{path}: cannot read mesh, corrupt or truncated; {FIX_MESH} "
                              f"({type(e).__name__}: {e})") from e
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshImportError(f"{path}: cannot read mesh (loader returned {type(loaded).__name__}); {FIX_MESH}")
    v = np.asarray(loaded.vertices, dtype=float)
    f = np.asarray(loaded.faces, dtype=np.int64)
    if len(v) == 0 or len(f) == 0:
        raise MeshImportError(f"{path}: mesh has no faces (empty, truncated or not a valid {path.suffix} file); "
                              f"{FIX_MESH}")
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        raise MeshImportError(f"{path}: {int(bad.sum())} of {len(v)} vertices have non-finite coordinates; "
                              f"{FIX_MESH}")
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
        raise MeshImportError(f"{path}: no faces left after removing degenerate ones; {FIX_MESH}")
    warnings: list[str] = []
    watertight = bool(mesh.is_watertight and mesh.volume > 0)
    if not watertight:
        warnings.append(NOT_WATERTIGHT_WARNING)
        log.warning("%s: %s", path, NOT_WATERTIGHT_WARNING)
        if mesh.convex_hull.volume <= 0:
            raise MeshImportError(f"{path}: mesh is flat (its convex hull has no volume); {FIX_MESH}")
    return ImportedMesh(mesh=mesh, watertight=watertight, units=unit, warnings=warnings)


# --------------------------------------------------------------------------- mass table


@dataclass(frozen=True)
class _Row:
    where: str  # "<table> line <n>"
    key: str
    mass: str
    density: str


def mass_table_path(folder: str | Path) -> Path | None:
    """The mass table at the top of an import folder (one of ``MASS_TABLE_NAMES``), or None.

    Raises:
        MeshImportError: the folder holds more than one (names them).
    """
    found = [Path(folder) / n for n in MASS_TABLE_NAMES if (Path(folder) / n).is_file()]
    if len(found) > 1:
        raise MeshImportError(f"{found[0]}: {len(found)} mass tables in one folder "
                              f"({', '.join(p.name for p in found)}); keep one")
    return found[0] if found else None


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise MeshImportError(f"{path}: cannot read mass table ({type(e).__name__}: {e})") from e


def _csv_rows(path: Path) -> list[_Row]:
    """Rows of ``file,mass,density[,note]`` (header first; blank lines and ``#`` lines skipped)."""
    header: list[str] | None = None
    rows = []
    for n, line in enumerate(_read_text(path).splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = [c.strip() for c in next(csv.reader([line]))]
        if header is None:
            header = [c.lower() for c in cells]
            unknown = [c for c in header if c not in MASS_TABLE_FIELDS]
            if unknown or len(set(header)) < len(header) or "file" not in header \
                    or not {"mass", "density"} & set(header):
                raise MeshImportError(f"{path} line {n}: header {','.join(cells)!r} must name a file column and "
                                      "a mass (kg) and/or density (kg/m^3) column, each once (optional: note)")
            continue
        if len(cells) > len(header):
            raise MeshImportError(f"{path} line {n}: {len(cells)} fields but the header has {len(header)}")
        row = dict(zip(header, cells + [""] * (len(header) - len(cells)), strict=True))
        rows.append(_Row(f"{path} line {n}", row["file"], row.get("mass", ""), row.get("density", "")))
    if header is None:
        raise MeshImportError(f"{path}: empty mass table (expected a header line such as file,mass,density)")
    return rows


def _yaml_rows(path: Path) -> list[_Row]:
    """Entries ``<file>: {mass: kg}`` or ``<file>: {density: kg/m^3}`` (keys kept as written)."""
    try:  # compose, not load: keys stay text (003_box, 011 are not numbers) and lines are known
        root = yaml.compose(_read_text(path), Loader=yaml.SafeLoader)
    except yaml.YAMLError as e:
        raise MeshImportError(f"{path}: cannot parse mass table ({e})") from e
    if root is None:
        return []
    if not isinstance(root, yaml.MappingNode):
        raise MeshImportError(f"{path}: expected a mapping of file names to {{mass: kg}} or {{density: kg/m^3}}")
    rows = []
    for key, value in root.value:
        where = f"{path} line {key.start_mark.line + 1}"
        if not isinstance(key, yaml.ScalarNode):
            raise MeshImportError(f"{where}, field file: expected a file name, got a {key.id}")
        if not isinstance(value, yaml.MappingNode):
            raise MeshImportError(f"{where}: expected {{mass: kg}} or {{density: kg/m^3}} after {key.value!r}")
        fields: dict[str, str] = {}
        for fk, fv in value.value:
            name = str(fk.value)
            if name not in MASS_TABLE_FIELDS[1:] or name in fields:
                raise MeshImportError(f"{where}, field {name}: unknown or repeated field (mass, density, note)")
            if not isinstance(fv, yaml.ScalarNode):
                raise MeshImportError(f"{where}, field {name}: expected a number, got a {fv.id}")
            fields[name] = "" if fv.tag == "tag:yaml.org,2002:null" else str(fv.value)
        rows.append(_Row(where, str(key.value), fields.get("mass", ""), fields.get("density", "")))
    return rows


def _positive(text: str, where: str, field: str, unit: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise MeshImportError(f"{where}, field {field}: {text!r} is not a number ({unit})") from None
    if not math.isfinite(x) or x <= 0:
        raise MeshImportError(f"{where}, field {field}: must be a positive number ({unit}), got {text}")
    return x


def _declared(row: _Row, key: str) -> DeclaredMass:
    mass, density = row.mass.strip(), row.density.strip()
    if bool(mass) == bool(density):
        which = "both" if mass else "neither"
        raise MeshImportError(f"{row.where}, fields mass, density: {which} given for {key!r}; give exactly one "
                              "(mass in kg or density in kg/m^3)")
    if mass:
        return DeclaredMass(_positive(mass, row.where, "mass", "kg"), None, row.where)
    d = _positive(density, row.where, "density", "kg/m^3")
    if not MIN_DECLARED_DENSITY <= d <= MAX_DECLARED_DENSITY:
        raise MeshImportError(f"{row.where}, field density: {d:g} kg/m^3 is outside {MIN_DECLARED_DENSITY:g}-"
                              f"{MAX_DECLARED_DENSITY:g} kg/m^3 (the unit is kg/m^3: water is 1000)")
    return DeclaredMass(None, d, row.where)


def read_mass_table(folder: str | Path, sources: list[MeshSource]) -> dict[str, DeclaredMass]:
    """The declared masses of an import folder's meshes, by object name ({} without a table).

    Table: ``masses.csv`` (header ``file,mass,density``, optional ``note`` column; one row
    per mesh with a mass in kg or a density in kg/m^3, the other cell empty) or
    ``masses.yaml`` (``<file>: {mass: 0.5}`` or ``<file>: {density: 700}``). ``file`` is,
    case-insensitively, the object's name (``035_power_drill``), the mesh path relative to
    the folder, its file name or its stem; it must pick out exactly one of ``sources``.

    Raises:
        MeshImportError: a malformed table, a file naming no mesh or several, a mesh listed
            twice, both or neither of mass and density, a value that is not a positive number,
            a density outside [MIN_DECLARED_DENSITY, MAX_DECLARED_DENSITY]; the message starts
            with the table and its line and names the field.
    """
    root = Path(folder)
    path = mass_table_path(root)
    if path is None:
        return {}
    rows = _csv_rows(path) if path.suffix == ".csv" else _yaml_rows(path)
    names_by_key: dict[str, set[str]] = {}
    for s in sources:
        for k in (s.name, s.path.relative_to(root).as_posix(), s.path.name, s.path.stem):
            names_by_key.setdefault(k.lower(), set()).add(s.name)
    out: dict[str, DeclaredMass] = {}
    for row in rows:
        key = row.key.strip().replace("\\", "/")
        names = sorted(names_by_key.get(key.lower(), ()))
        if len(names) != 1:
            what = (f"matches {len(names)} meshes ({', '.join(names[:4])}{', ...' if len(names) > 4 else ''})"
                    if names else f"matches no mesh in {root}")
            raise MeshImportError(f"{row.where}, field file: {key!r} {what}; give an object name (e.g. "
                                  f"{sources[0].name!r}) or a path relative to the folder")
        if names[0] in out:
            raise MeshImportError(f"{row.where}, field file: {key!r} is {names[0]!r}, already listed at "
                                  f"{out[names[0]].where}")
        out[names[0]] = _declared(row, key)
    return out


def declared_mass(source: str | Path, import_dirs: tuple[str, ...] | list[str]) -> DeclaredMass | None:
    """The mass table entry of one imported mesh file, or None (not listed, or no table).

    Args:
        source: the mesh file (an ``ObjectSpec.source``).
        import_dirs: the import folders (``objects.import_dirs``); the table of the folder
            that holds ``source`` is read.
    Raises:
        MeshImportError: that folder's mass table is invalid (see :func:`read_mass_table`).
    """
    src = Path(source).expanduser().resolve()
    for folder in import_dirs:
        root = Path(folder).expanduser()
        if not src.is_relative_to(root.resolve()) or mass_table_path(root) is None:
            continue
        for s in find_mesh_files(root):
            if s.declared is not None and s.path.resolve() == src:
                return s.declared
    return None

