"""The grasps section: single-object candidates and their MuJoCo trials.

Every setting carries its meaning and range (``hgc settings grasps`` prints them).
"""

from __future__ import annotations

from typing import Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section


class GraspsConfig(_Section):
    """Single-object grasp synthesis (candidates and MuJoCo trials)."""

    points_per_object: int = Field(256, ge=1, description="surface points per object, evenly spaced (paper: 512, "
                                   "conf/paper.yaml)")
    depths: tuple[float, ...] = Field(
        (0.03, 0.05, 0.07), min_length=1, description="m, each within +-0.1: how far beyond the surface point, into "
        "the object, the type's closing point would go; the guarded approach (hgc.sim.execution) stops earlier "
        "where the hand is blocked")
    angles: int = Field(6, ge=1, description="in-plane angles evenly spread over [-pi, pi) (conf/paper.yaml: 8)")
    types: tuple[int, ...] = Field((0, 1, 2, 3, 4), min_length=1, description="grasp-type indices to try, each in "
                                   "0..4 (the hand's type order)")
    max_trials_per_object: int = Field(
        800, ge=0, description="simulate at most this many (seeded, even over types) of ~23k candidates, after the "
        "FCL pre-filter (~9 min for the default 36 objects); 0 = all (conf/paper.yaml)")
    trials_per_chunk: int = Field(500, ge=1, description="trials per stored part (the unit lost if a run is killed)")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(all(abs(d) <= 0.1 for d in self.depths), "grasps.depths", "each depth must be within +-0.1 m")
        _require(all(0 <= t <= 4 for t in self.types), "grasps.types", "must list type indices in 0..4")
        return self
