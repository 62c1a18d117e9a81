"""The run and hand sections: seed, workers, runner; which hand."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import model_validator

from hgc.config.base import _require, _Section


class RunConfig(_Section):
    """Settings shared by every stage."""

    seed: int = 0  # root of every random choice; stage seeds are derived from it
    workers: int = 2  # worker processes per flow on one machine (a local Dask cluster: its workers)
    # Where the fan-out stages (grasps, scenes) run their units: "local" (worker processes
    # of this machine) or "dask" (a Dask cluster through prefect-dask, `pip install -e .[dask]`).
    runner: Literal["local", "dask"] = "local"
    # The Dask scheduler for runner "dask", e.g. "tcp://10.0.0.5:8786"; "" starts a local
    # cluster of run.workers single-threaded worker processes for the flow's duration.
    dask_address: str = ""

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.seed >= 0, "run.seed", "must be >= 0")
        _require(self.workers >= 1, "run.workers", "must be >= 1")
        _require(not self.dask_address or "://" in self.dask_address, "run.dask_address",
                 f"must be a scheduler URL like tcp://host:8786 (or empty), got {self.dask_address!r}")
        return self


class HandConfig(_Section):
    """Which hand description to load (see ``hgc.hand``)."""

    name: str = "hit_dlr2"

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.name == "hit_dlr2", "hand.name", f"unknown hand {self.name!r}; known: 'hit_dlr2'")
        return self
