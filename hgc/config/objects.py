"""The objects section: the household library (families, sizes, collision parts, imports, split)."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import model_validator

from hgc.config.base import _require, _Section

FAMILIES = (
    "box",
    "cylinder",
    "bottle",
    "mug",
    "bowl",
    "ball",
    "ellipsoid",
    "capsule",
    "torus",
    "cone",
    "tool",
    "banana",
    "superquadric",
    "blob",
)


class ObjectsConfig(_Section):
    """The object library: procedural families plus optional imported mesh folders."""

    num_objects: int = 36  # procedural objects, families taken round-robin
    families: tuple[str, ...] = FAMILIES
    test_fraction: float = 0.2  # share of each family held out as novel (test) objects
    min_extent: float = 0.03  # m, smallest allowed longest side of an object
    max_extent: float = 0.25  # m, largest allowed longest side of an object
    # Procedural objects' masses: household = a density per object from its family's real range
    # (hgc.objects.household, sources named there); uniform = objects.density for every object.
    masses: Literal["household", "uniform"] = "household"
    density: float = 500.0  # kg/m^3: imported meshes not in a mass table (and every object with masses: uniform)
    decomposition: Literal["coacd", "vhacd", "hull"] = "vhacd"
    max_convex_parts: int = 12  # upper bound on convex collision parts per object
    max_hull_vertices: int = 128  # per convex part; contact/FCL cost grows with it (1 mm error on a 4 cm ball)
    import_dirs: tuple[str, ...] = ()  # folders of .obj/.stl/.ply meshes to add to the library
    import_units: Literal["auto", "m", "cm", "mm"] = "auto"
    import_split: Literal["train", "test", "auto"] = "auto"  # auto: test_fraction of them

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.num_objects >= 0, "objects.num_objects", "must be >= 0")
        _require(len(self.families) > 0, "objects.families", "must name at least one family")
        for fam in self.families:
            _require(fam in FAMILIES, "objects.families", f"unknown family {fam!r}; known: {', '.join(FAMILIES)}")
        _require(0.0 <= self.test_fraction < 1.0, "objects.test_fraction", "must be in [0, 1)")
        _require(0.005 <= self.min_extent < self.max_extent, "objects.min_extent",
                 "must be >= 0.005 m and below objects.max_extent")
        _require(self.max_extent <= 1.0, "objects.max_extent", "must be <= 1.0 m")
        _require(self.density > 0, "objects.density", "must be > 0")
        _require(1 <= self.max_convex_parts <= 64, "objects.max_convex_parts", "must be in [1, 64]")
        _require(8 <= self.max_hull_vertices <= 4096, "objects.max_hull_vertices", "must be in [8, 4096]")
        return self
