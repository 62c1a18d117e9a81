"""What an object is: its plan entry (:class:`ObjectSpec`) and its built form (:class:`ObjectRecord`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import trimesh

IMPORTED_FAMILY = "imported"  # family name of objects read from ``objects.import_dirs``
SPLITS = ("train", "test")
# Where an object's mass comes from (``ObjectRecord.mass_source``, ``mass_source`` in meta.json).
MASS_FROM_MASS = "declared mass"  # a mass table row gave kg; inertia = the shape's at mass / volume
MASS_FROM_DENSITY = "declared density"  # a mass table row gave kg/m^3: mass = density x volume
MASS_FROM_DEFAULT = "default density"  # objects.density x volume (unlisted meshes; procedural with masses: uniform)
MASS_FROM_FAMILY = "household density"  # a density drawn from the family's range (hgc.objects.household)
MASS_SOURCES = (MASS_FROM_MASS, MASS_FROM_DENSITY, MASS_FROM_DEFAULT, MASS_FROM_FAMILY)


@dataclass(frozen=True)
class ObjectSpec:
    """One planned object.

    Attributes:
        object_id: folder-safe id, e.g. ``mug_001`` or ``ycb_003_cracker_box``.
        family: a name in ``hgc.config.FAMILIES`` or ``"imported"``.
        seed: 64-bit seed of this object's shape (``derive_seed(run seed, "objects", id)``).
        split: "train" or "test".
        source: the mesh file of an imported object, else None.
    """

    object_id: str
    family: str
    seed: int
    split: str
    source: str | None = None


@dataclass(frozen=True, eq=False)
class ObjectRecord:
    """A built object in its object frame: origin at the centre of mass, metres, kilograms.

    Attributes:
        object_id, family, split, seed, source: as in :class:`ObjectSpec`.
        mesh: the visual and sampling surface (watertight unless ``warnings`` says otherwise).
        convex_parts: closed convex meshes whose union is the collision shape (same frame).
        mass: kg: declared in the import folder's mass table, else density x volume.
        inertia: (3, 3) float, kg m^2, about the centre of mass, object-frame axes (uniform
            density mass / volume).
        volume: m^3.
        extents: (3,) float, m, axis-aligned size in the object frame.
        decomposition: "exact" (parts built with the shape) or the method that made them.
        warnings: notes for the user (e.g. "not watertight: mass from the convex hull").
        params: drawn shape parameters (procedural) or import details (units, scale), plus
            ``density`` (kg/m^3, mass / volume) and, for a mass table entry, ``mass_table``
            (the table and its line).
        mass_source: one of ``MASS_SOURCES``.
    Do not modify the meshes of a record returned by ``ObjectLibrary.get`` (it is cached):
    copy them first.
    """

    object_id: str
    family: str
    split: str
    mesh: trimesh.Trimesh
    convex_parts: list[trimesh.Trimesh]
    mass: float
    inertia: np.ndarray
    volume: float
    extents: np.ndarray
    seed: int
    source: str | None = None
    decomposition: str = "exact"
    warnings: tuple[str, ...] = ()
    params: dict[str, Any] = field(default_factory=dict)
    mass_source: str = MASS_FROM_DEFAULT

    @property
    def num_parts(self) -> int:
        return len(self.convex_parts)

    def meta(self) -> dict[str, Any]:
        """JSON-ready metadata (the content of ``meta.json``)."""
        return {
            "object_id": self.object_id,
            "family": self.family,
            "split": self.split,
            "seed": int(self.seed),
            "source": self.source,
            "mass": float(self.mass),
            "mass_source": self.mass_source,
            "volume": float(self.volume),
            "inertia": [[float(x) for x in row] for row in np.asarray(self.inertia)],
            "extents": [float(x) for x in self.extents],
            "num_parts": self.num_parts,
            "num_faces": int(len(self.mesh.faces)),
            "decomposition": self.decomposition,
            "warnings": list(self.warnings),
            "params": _plain(self.params),
        }


def _plain(value: Any) -> Any:
    """numpy scalars and arrays -> Python floats/ints/lists, recursively (for JSON)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_plain(v) for v in value]
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating | float):
        return float(value)
    return value


def record_from_meta(meta: dict[str, Any], mesh: trimesh.Trimesh, parts: list[trimesh.Trimesh]) -> ObjectRecord:
    """Rebuild a record from ``meta.json`` content and the meshes read next to it."""
    return ObjectRecord(
        object_id=meta["object_id"], family=meta["family"], split=meta["split"], mesh=mesh,
        convex_parts=parts, mass=float(meta["mass"]), inertia=np.asarray(meta["inertia"], dtype=float),
        volume=float(meta["volume"]), extents=np.asarray(meta["extents"], dtype=float), seed=int(meta["seed"]),
        source=meta.get("source"), decomposition=meta.get("decomposition", "exact"),
        warnings=tuple(meta.get("warnings", ())), params=dict(meta.get("params", {})),
        mass_source=meta.get("mass_source", MASS_FROM_DEFAULT),  # libraries built before mass tables
    )
