"""Build objects from their specs: shape, collision parts, object frame, mass properties.

Mass: a declared mass or density from the import folder's mass table
(``hgc.objects.importer.read_mass_table``); for procedural objects a density drawn from the
family's household range (``hgc.objects.household``, ``objects.masses``); else
``objects.density``. The record carries it (``mass``, ``mass_source``) to meta.json, the
library and the MJCF.

:func:`build_object` is pure (same spec and config -> the same record, to the byte once
written); :func:`build_library` builds a whole plan into a store without any workflow
engine (the Prefect flow ``flows.objects`` runs the same steps one task per object).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from hgc.config import Config, ObjectsConfig
from hgc.io.objects import (
    OBJ_DECIMALS,
    object_exists,
    object_lock,
    read_object_meta,
    write_object,
    write_object_index,
)
from hgc.objects.decompose import DecompositionError, cap_hull_vertices, decompose, is_nearly_convex
from hgc.objects.families import make_family_shape
from hgc.objects.household import household_density
from hgc.objects.importer import (
    MAX_DECLARED_DENSITY,
    MIN_DECLARED_DENSITY,
    DeclaredMass,
    MeshImportError,
    declared_mass,
    load_mesh_file,
)
from hgc.objects.plan import objects_config, plan_library
from hgc.objects.record import (
    IMPORTED_FAMILY,
    MASS_FROM_DEFAULT,
    MASS_FROM_DENSITY,
    MASS_FROM_FAMILY,
    MASS_FROM_MASS,
    ObjectRecord,
    ObjectSpec,
)
from hgc.objects.shapes import MIN_PART_VOLUME, ShapeError
from hgc.rng import make_rng

DECOMPOSITION_FALLBACK_WARNING = "convex decomposition failed ({}); collision uses the convex hull"

log = logging.getLogger(__name__)


def _quantize(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """A copy with vertices rounded to the store's precision, so files round-trip exactly."""
    return trimesh.Trimesh(np.round(np.asarray(mesh.vertices, dtype=float), OBJ_DECIMALS) + 0.0,
                           np.asarray(mesh.faces, dtype=np.int64), process=False)


def _check_solid(mesh: trimesh.Trimesh, what: str) -> None:
    if not mesh.is_watertight or mesh.volume <= MIN_PART_VOLUME:
        raise ShapeError(f"{what} is not a closed solid (watertight={mesh.is_watertight}, volume={mesh.volume:.3g})")


def mass_density(declared: DeclaredMass | None, volume: float, default_density: float,
                 what: str) -> tuple[float, str]:
    """The uniform density that gives an object its mass, and where that mass comes from.

    Args:
        declared: the mesh's mass table entry (``hgc.objects.importer.declared_mass``), or None.
        volume: m^3, the volume the mass properties use (the convex hull's when not watertight).
        default_density: kg/m^3 (``objects.density``).
        what: the mesh, for messages.
    Returns:
        (density kg/m^3, one of ``hgc.objects.record.MASS_SOURCES``); for a declared mass the
        density is mass / volume.
    Raises:
        MeshImportError: a declared mass implies a density outside MIN_DECLARED_DENSITY ..
            MAX_DECLARED_DENSITY (names the table row, the mass, the volume, the density and the mesh).
    """
    if declared is None:
        return default_density, MASS_FROM_DEFAULT
    if declared.mass is None:
        return float(declared.density), MASS_FROM_DENSITY
    density = declared.mass / volume
    if not MIN_DECLARED_DENSITY <= density <= MAX_DECLARED_DENSITY:
        raise MeshImportError(f"{declared.where}, field mass: {declared.mass:g} kg in the {volume:.4g} m^3 of {what} "
                              f"is a density of {density:.4g} kg/m^3, outside {MIN_DECLARED_DENSITY:g}-"
                              f"{MAX_DECLARED_DENSITY:g} kg/m^3; check the mass (kg) and the mesh's units "
                              "(objects.import_units)")
    return density, MASS_FROM_MASS


def build_object(spec: ObjectSpec, cfg: Config | ObjectsConfig) -> ObjectRecord:
    """Build one object in its object frame (origin at the centre of mass, metres, kg).

    Procedural families draw their shape from ``make_rng(spec.seed, "shape")``; imported
    objects are read from ``spec.source``. Collision parts are the family's exact parts
    when it has them within ``objects.max_convex_parts``, else ``objects.decomposition``
    of the mesh. Mass: an imported mesh listed in its folder's mass table gets the declared
    mass (inertia of its shape at density mass / volume) or density x volume; a procedural
    object its family's household density (``objects.masses: household``, drawn from
    ``spec.seed``) x volume; every other object ``objects.density`` x volume
    (``mass_source`` says which). Inertia is about the centre of mass.

    Raises:
        MeshImportError: an imported mesh or its mass table entry cannot be used (names the file).
        ShapeError: a procedural shape came out invalid (a bug: names the object).
    """
    ocfg = objects_config(cfg)
    warnings: list[str] = []
    declared, what = None, spec.object_id
    if spec.family == IMPORTED_FAMILY:
        if not spec.source:
            raise ValueError(f"{spec.object_id}: an imported object needs a source file")
        imported = load_mesh_file(spec.source, ocfg.import_units, ocfg.min_extent, ocfg.max_extent)
        mesh, parts, params = imported.mesh, None, {"units": imported.units}
        warnings += imported.warnings
        solid = mesh if imported.watertight else mesh.convex_hull
        declared = declared_mass(spec.source, ocfg.import_dirs)
        what = spec.source if imported.watertight else f"the convex hull of {spec.source}"
    else:
        shape = make_family_shape(spec.family, make_rng(spec.seed, "shape"), ocfg)
        mesh, parts, params = shape.mesh, shape.parts, shape.params
        solid = mesh
        _check_solid(mesh, f"{spec.object_id} mesh")
    decomposition = "exact"
    if parts is None or len(parts) > ocfg.max_convex_parts:
        decomposition = "hull" if is_nearly_convex(mesh) else ocfg.decomposition
        try:
            parts = decompose(mesh, decomposition, ocfg.max_convex_parts, seed=spec.seed)
        except DecompositionError as e:
            warnings.append(DECOMPOSITION_FALLBACK_WARNING.format(e))
            parts, decomposition = decompose(mesh, "hull", 1), "hull"
    parts = [cap_hull_vertices(p, ocfg.max_hull_vertices) for p in parts]
    com = np.asarray(solid.center_mass, dtype=float)
    solid_is_mesh = solid is mesh
    mesh = _quantize(mesh.copy().apply_translation(-com))
    parts = [_quantize(p.copy().apply_translation(-com)) for p in parts]
    solid = mesh if solid_is_mesh else _quantize(solid.copy().apply_translation(-com))
    for i, p in enumerate(parts):
        _check_solid(p, f"{spec.object_id} convex part {i}")
    if spec.family != IMPORTED_FAMILY and ocfg.masses == "household":
        density, mass_source = household_density(spec.family, float(solid.volume), spec.seed), MASS_FROM_FAMILY
    else:
        density, mass_source = mass_density(declared, float(solid.volume), ocfg.density, what)
    props = solid.copy()
    props.density = density
    mass = declared.mass if mass_source == MASS_FROM_MASS else float(props.mass)
    if declared is not None:
        params = {**params, "mass_table": declared.where}
    elif spec.family == IMPORTED_FAMILY:
        log.info("%s: not in a mass table, mass from objects.density (%g kg/m^3)", spec.source, density)
    return ObjectRecord(
        object_id=spec.object_id, family=spec.family, split=spec.split, mesh=mesh, convex_parts=parts,
        mass=float(mass), inertia=np.asarray(props.moment_inertia, dtype=float),
        volume=float(solid.volume), extents=np.asarray(mesh.extents, dtype=float), seed=spec.seed,
        source=spec.source, decomposition=decomposition, warnings=tuple(warnings),
        params={**params, "density": float(density)}, mass_source=mass_source,
    )


def build_to_store(spec: ObjectSpec, cfg: Config | ObjectsConfig, root: str | Path,
                   replace: bool = False) -> dict[str, Any]:
    """Build one object and write its folder atomically; returns its metadata.

    Under the object's lock (:func:`hgc.io.objects.object_lock`): a second run building the
    same library at once waits for it and reads the finished object instead of building it
    again (``replace=True`` rebuilds a finished object).
    """
    with object_lock(root, spec.object_id):
        if not replace and object_exists(root, spec.object_id):
            return read_object_meta(root, spec.object_id)
        record = build_object(spec, cfg)
        meta = record.meta()
        write_object(root, spec.object_id, record.mesh, record.convex_parts, meta)
        return meta


@dataclass
class LibraryBuild:
    """What :func:`build_library` did."""

    built: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    seconds: float = 0.0
    seconds_per_object: dict[str, float] = field(default_factory=dict)
    metas: list[dict[str, Any]] = field(default_factory=list)


def build_library(cfg: Config | ObjectsConfig, root: str | Path, seed: int,
                  skip_existing: bool = True, progress: Callable[[str], None] | None = None) -> LibraryBuild:
    """Build every planned object into ``root/objects/`` (sequentially) and write the index.

    Args:
        cfg: the full config or its objects section.
        root: data directory.
        seed: run seed (``run.seed``).
        skip_existing: keep objects whose folder is complete instead of rebuilding them.
        progress: called with one line per finished object ("k/N object_id ...").
    """
    t0 = time.perf_counter()
    out = LibraryBuild()
    specs = plan_library(cfg, seed)
    for k, spec in enumerate(specs, 1):
        if skip_existing and object_exists(root, spec.object_id):
            out.skipped.append(spec.object_id)
            out.metas.append(read_object_meta(root, spec.object_id))
            continue
        t = time.perf_counter()
        meta = build_to_store(spec, cfg, root, replace=not skip_existing)
        out.seconds_per_object[spec.object_id] = time.perf_counter() - t
        out.built.append(spec.object_id)
        out.metas.append(meta)
        if progress is not None:
            progress(f"{k}/{len(specs)} {spec.object_id} ({meta['num_parts']} parts, "
                     f"{out.seconds_per_object[spec.object_id]:.2f} s)")
    write_object_index(root)
    out.seconds = time.perf_counter() - t0
    return out
