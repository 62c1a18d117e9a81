"""Real household weights for the procedural families: a density range per family, with its sources.

A procedural object is a solid of the family's shape; its mass is that volume times a
density drawn log-uniformly from the family's range below (``make_rng(seed, "mass")``),
then held within ``HOUSEHOLD_MASS`` (a hand of ~10 N fingertips carries a full litre
bottle, not a brick of soup cans). The ranges are effective densities of the objects as
modelled: a full can is a solid cylinder of the can's size, a mug is its walls.

References (masses and sizes as published; density = mass / the modelled volume):

- YCB object set (Calli et al., "The YCB object and model set", IEEE RAM 2015, Table 1):
  cracker box 411 g in 16 x 21.3 x 7.2 cm (~170 kg/m^3), sugar box 514 g in 9.2 x 17.5 x
  4.5 cm (~710), pudding box 187 g (~550), gelatin box 97 g (~560), foam brick 28 g
  (~150); tomato soup can 349 g, 6.6 x 10.1 cm (~1010), coffee can 414 g, 10.2 x 13.9 cm
  (~360), tuna can 171 g (~910), potted meat can 370 g (~750); mustard bottle 603 g
  (~850 as a solid of its outline); plastic mug 118 g, bowl 147 g; baseball 148 g,
  tennis ball 58 g, racquetball 41 g, golf ball 46 g, softball 191 g; hammer 665 g,
  wrench 252 g, screwdrivers 97-98 g.
- USDA FoodData Central, standard portions: a medium banana 118 g, apple 182 g, orange
  131 g; fruit flesh is 800-1000 kg/m^3 (apples float).
- Material densities (engineering tables): PET / polypropylene 900-1400 kg/m^3,
  stoneware and porcelain 2000-2400, soap ~1050, dry sponge 30-100, granite 2600-2700,
  potato 1050-1100.

``objects.masses: uniform`` keeps the library before these ranges: one density,
``objects.density``, for every object (0.03-0.16 kg at 500 kg/m^3).
"""

from __future__ import annotations

import math

import numpy as np

from hgc.rng import make_rng

# kg/m^3, (low, high) effective density of each family as modelled (module docstring).
FAMILY_DENSITY: dict[str, tuple[float, float]] = {
    "box": (150.0, 750.0),  # cereal / cracker boxes (~170) to sugar and pudding boxes (~700)
    "cylinder": (350.0, 1000.0),  # full cans: coffee (~360) to soup (~1010)
    "bottle": (300.0, 900.0),  # part-full to full bottles, as a solid of their outline
    "mug": (1000.0, 2400.0),  # the walls: plastic (~1100) to stoneware (~2400)
    "bowl": (1000.0, 2400.0),  # the walls, as mugs
    "ball": (350.0, 1100.0),  # tennis / softball (~370-400) to baseball (~680) and golf (~1100)
    "ellipsoid": (750.0, 1000.0),  # fruit: apples (~800) to oranges and lemons (~950)
    "capsule": (400.0, 1000.0),  # rolls, tubes and pill bottles: wood to full plastic
    "torus": (500.0, 1200.0),  # tape rolls, rubber rings
    "cone": (200.0, 700.0),  # funnels and cups (hollow in reality, solid here) to solid cones
    "tool": (800.0, 3000.0),  # handles of wood and plastic with steel heads, averaged
    "banana": (900.0, 1000.0),  # banana flesh and peel (a 118 g medium banana)
    "superquadric": (100.0, 1100.0),  # sponges (~50-100) to soap bars (~1050)
    "blob": (900.0, 2600.0),  # potatoes (~1080) to stones (~2650)
}
# kg: every procedural object's mass is held within this (a full 1 l bottle is ~1.05 kg).
HOUSEHOLD_MASS = (0.02, 1.0)


def household_density(family: str, volume: float, seed: int) -> float:
    """kg/m^3: the density of one object of ``family`` with ``volume`` (m^3), drawn from ``seed``.

    Log-uniform in ``FAMILY_DENSITY[family]``, then moved so that density x volume lies in
    ``HOUSEHOLD_MASS``. KeyError names the known families.
    """
    if family not in FAMILY_DENSITY:
        raise KeyError(f"no household density range for family {family!r}; known: {', '.join(FAMILY_DENSITY)}")
    if not volume > 0:
        raise ValueError(f"volume must be > 0 m^3, got {volume}")
    lo, hi = FAMILY_DENSITY[family]
    u = float(make_rng(seed, "mass").uniform())
    density = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
    return float(np.clip(density * volume, *HOUSEHOLD_MASS) / volume)
