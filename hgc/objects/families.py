"""The 14 procedural household families, by name (``hgc.config.FAMILIES``).

``FAMILY_BUILDERS[name](rng, cfg)`` returns a :class:`~hgc.objects.shapes.FamilyShape` in
the construction frame; :func:`make_family_shape` adds the size clamp to
``objects.min_extent .. objects.max_extent``. Size ranges and part counts are listed in
``docs/objects.md``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hgc.config import FAMILIES, ObjectsConfig
from hgc.objects import families_basic as basic
from hgc.objects import families_composite as composite
from hgc.objects.shapes import FamilyShape

FamilyBuilder = Callable[[np.random.Generator, ObjectsConfig], FamilyShape]

FAMILY_BUILDERS: dict[str, FamilyBuilder] = {
    "box": basic.box,
    "cylinder": basic.cylinder,
    "bottle": composite.bottle,
    "mug": composite.mug,
    "bowl": composite.bowl,
    "ball": basic.ball,
    "ellipsoid": basic.ellipsoid,
    "capsule": basic.capsule,
    "torus": composite.torus,
    "cone": basic.cone,
    "tool": composite.tool,
    "banana": composite.banana,
    "superquadric": basic.superquadric,
    "blob": basic.blob,
}
assert tuple(FAMILY_BUILDERS) == FAMILIES, "FAMILY_BUILDERS must list hgc.config.FAMILIES in order"


def make_family_shape(family: str, rng: np.random.Generator, cfg: ObjectsConfig) -> FamilyShape:
    """Draw one object of ``family`` and scale it into the configured extent range.

    The longest side (axis-aligned, construction frame) is clamped to
    [cfg.min_extent, cfg.max_extent] by a uniform scale about the origin, applied to the
    mesh and its parts alike; ``params["scale"]`` records the factor (1.0 when unscaled).

    Raises:
        KeyError: unknown family (the message lists the known ones).
    """
    if family not in FAMILY_BUILDERS:
        raise KeyError(f"unknown object family {family!r}; known: {', '.join(FAMILIES)}")
    shape = FAMILY_BUILDERS[family](rng, cfg)
    longest = float(shape.mesh.extents.max())
    target = min(max(longest, cfg.min_extent), cfg.max_extent)
    scale = target / longest
    if scale != 1.0:
        shape.mesh.apply_scale(scale)
        for p in shape.parts or []:
            p.apply_scale(scale)
    shape.params["scale"] = scale
    return shape
