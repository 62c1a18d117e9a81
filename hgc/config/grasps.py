"""The grasps section: single-object candidates and their MuJoCo trials."""

from __future__ import annotations

from typing import Self

from pydantic import model_validator

from hgc.config.base import _require, _Section


class GraspsConfig(_Section):
    """Single-object grasp synthesis (candidates and MuJoCo trials)."""

    points_per_object: int = 256  # surface points per object, evenly spaced (paper: 512, conf/paper.yaml)
    # m: how far beyond the surface point, into the object, the type's closing point would go; the
    # guarded approach (hgc.sim.execution) stops earlier where the hand is blocked
    depths: tuple[float, ...] = (0.03, 0.05, 0.07)
    angles: int = 6  # in-plane angles evenly spread over [-pi, pi) (conf/paper.yaml: 8)
    types: tuple[int, ...] = (0, 1, 2, 3, 4)  # grasp-type indices to try
    # simulate at most this many (seeded, even over types) of ~23k candidates, after the FCL
    # pre-filter (~9 min for the default 36 objects); 0 = all (conf/paper.yaml)
    max_trials_per_object: int = 800
    trials_per_chunk: int = 500  # trials per stored part (the unit lost if a run is killed)

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.points_per_object >= 1, "grasps.points_per_object", "must be >= 1")
        _require(len(self.depths) >= 1, "grasps.depths", "must hold at least one depth")
        _require(all(abs(d) <= 0.1 for d in self.depths), "grasps.depths", "each depth must be within +-0.1 m")
        _require(self.max_trials_per_object >= 0, "grasps.max_trials_per_object", "must be >= 0 (0 = all)")
        _require(self.trials_per_chunk >= 1, "grasps.trials_per_chunk", "must be >= 1")
        _require(self.angles >= 1, "grasps.angles", "must be >= 1")
        _require(len(self.types) >= 1 and all(0 <= t <= 4 for t in self.types), "grasps.types",
                 "must list type indices in 0..4")
        return self
