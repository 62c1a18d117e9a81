"""The run and hand sections: seed, workers, runner; which hand.

Every setting carries its meaning and range (``hgc settings run hand`` prints them).
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section


class RunConfig(_Section):
    """Settings shared by every stage."""

    seed: int = Field(0, ge=0, description="root of every random choice; stage seeds are derived from it")
    workers: int = Field(2, ge=1, description="worker processes per flow on one machine (a local Dask cluster: its "
                         "workers)")
    runner: Literal["local", "dask"] = Field(
        "local", description="where the fan-out stages (grasps, scenes) run their units: local (worker processes of "
        "this machine) or dask (a Dask cluster through prefect-dask, pip install -e .[dask])")
    dask_address: str = Field(
        "", description="the Dask scheduler for runner dask, a URL like tcp://10.0.0.5:8786; empty = a local cluster "
        "of run.workers single-threaded worker processes for the flow's duration")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(not self.dask_address or "://" in self.dask_address, "run.dask_address",
                 f"must be a scheduler URL like tcp://host:8786 (or empty), got {self.dask_address!r}")
        return self


class HandConfig(_Section):
    """Which hand description to load (see ``hgc.hand``)."""

    name: str = Field("hit_dlr2", description="the hand (hgc.hand.load_hand, its grasp-type presets in "
                      "conf/hands/NAME.yaml); only hit_dlr2, the HIT-DLR-II-like five-finger hand")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.name == "hit_dlr2", "hand.name", f"unknown hand {self.name!r}; known: 'hit_dlr2'")
        return self
