"""The segmentation section: how objects are found in a cloud alone.

The table plane by RANSAC, DBSCAN on what stands on it, long clusters cut by k-means
(``hgc.perception.segmentation``): what ``hgc predict`` runs on a robot's depth image without a
given segmentation, and what the evaluation runs with ``evaluate.segmentation: clusters`` (the
benchmark's choice of where objects come from stays in the ``evaluate`` section). Every setting
carries its meaning and range (``hgc settings segmentation`` prints them); docs/segmentation.md
has the figures behind the defaults.
"""

from __future__ import annotations

from typing import Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section


class SegmentationConfig(_Section):
    """Objects from the cloud alone (``hgc.perception.segmentation``): the table plane, the
    clusters, the cut of clusters that hold touching objects."""

    table_distance: float = Field(0.006, ge=0.001, le=0.05,
                                  description="m above the fitted table plane below which a point is the table")
    cluster_radius: float = Field(0.006, ge=0.002, le=0.05, description="m, DBSCAN's neighbourhood")
    cluster_split: float = Field(0.14, ge=0.0, le=1.0, description="m: a cluster longer than this across the table "
                                 "is cut by k-means (touching objects share a cluster); 0 = never")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.cluster_split == 0 or self.cluster_split >= 0.03, "segmentation.cluster_split",
                 "must be 0 (never cut) or in [0.03, 1] m")
        return self
