"""The objects section: the household library (families, sizes, collision parts, imports, split).

Every setting carries its meaning and range (``hgc settings objects`` prints them).
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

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

    # procedural objects (hgc.objects.plan, hgc.objects.build)
    num_objects: int = Field(36, ge=0, description="procedural objects, families taken round-robin")
    families: tuple[str, ...] = Field(FAMILIES, min_length=1, description="procedural families, each one of: "
                                      + ", ".join(FAMILIES))
    test_fraction: float = Field(0.2, ge=0.0, lt=1.0, description="share of each family held out as novel (test) "
                                 "objects")
    min_extent: float = Field(0.03, description="m, smallest allowed longest side of an object (at least 0.005, "
                              "below max_extent)")
    max_extent: float = Field(0.25, le=1.0, description="m, largest allowed longest side of an object")
    masses: Literal["household", "uniform"] = Field(
        "household", description="procedural objects' masses: household (a density per object from its family's "
        "real range, hgc.objects.household, sources named there) or uniform (objects.density for every object)")
    density: float = Field(500.0, gt=0.0, description="kg/m^3: imported meshes not in a mass table (and every "
                           "object with masses uniform)")

    # collision parts (hgc.objects.decompose)
    decomposition: Literal["coacd", "vhacd", "hull"] = Field(
        "vhacd", description="how meshes without exact parts (imported meshes, some families) are split into convex "
        "collision parts: coacd (CoACD), vhacd (V-HACD) or hull (the convex hull alone); a nearly convex mesh "
        "always gets its hull")
    max_convex_parts: int = Field(12, ge=1, le=64, description="upper bound on convex collision parts per object")
    max_hull_vertices: int = Field(128, ge=8, le=4096, description="vertices per convex part; contact and FCL cost "
                                   "grows with it (1 mm error on a 4 cm ball)")

    # imported meshes (hgc.objects.importer)
    import_dirs: tuple[str, ...] = Field((), description="folders of .obj/.stl/.ply meshes to add to the library")
    import_units: Literal["auto", "m", "cm", "mm"] = Field(
        "auto", description="units of the imported meshes: m, cm or mm, or auto (the first of m, mm, cm that puts "
        "a mesh's longest side within min_extent-max_extent)")
    import_split: Literal["train", "test", "auto"] = Field(
        "auto", description="split of the imported meshes: train or test (all of them), or auto (test_fraction of "
        "each folder held out as test)")

    @model_validator(mode="after")
    def _check(self) -> Self:
        for fam in self.families:
            _require(fam in FAMILIES, "objects.families", f"unknown family {fam!r}; known: {', '.join(FAMILIES)}")
        _require(0.005 <= self.min_extent < self.max_extent, "objects.min_extent",
                 "must be >= 0.005 m and below objects.max_extent")
        return self
