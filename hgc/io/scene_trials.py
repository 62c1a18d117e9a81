"""In-scene grasp trials on disk: one Parquet file per scene batch, beside the views.

Layout under the data root::

    scenes/<split>/trials-<k:05d>.parquet   every grasp executed in the scenes of batch k

Written (temporary name, then rename) before the batch's view table, which marks the batch
finished (``hgc.io.scenes``): a finished batch always has its trials.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from hgc.io.grasps import NUM_JOINTS, table_from_columns
from hgc.io.scenes import SPLITS, TMP_PREFIX, split_dir

SCENE_TRIAL_SCHEMA = pa.schema([
    pa.field("scene_id", pa.string()),
    pa.field("object_index", pa.int16()),  # index into the scene's objects
    pa.field("object_id", pa.string()),
    pa.field("source", pa.string()),  # "store" (a kept single-object grasp moved in) or "scene" (a new candidate)
    pa.field("point_id", pa.int32()),  # surface point of the object's grasp store
    pa.field("type", pa.int8()),
    pa.field("depth", pa.float32()),  # m, closing point beyond the surface point, as reached
    pa.field("angle", pa.float32()),  # rad, in-plane angle about the approach (object frame)
    pa.field("position", pa.list_(pa.float64(), 3)),  # m, palm at the stall, object frame
    pa.field("quaternion", pa.list_(pa.float64(), 4)),  # [w, x, y, z], palm at the stall, object frame
    pa.field("joints", pa.list_(pa.float32(), NUM_JOINTS)),  # rad, at the stall
    # the pose the execution was sent to (palm, object frame at rest, before the approach began):
    # what a proposer would output; a collision's stall pose is not recorded. Null in tables
    # written before the columns existed.
    pa.field("aim_position", pa.list_(pa.float64(), 3)),
    pa.field("aim_quaternion", pa.list_(pa.float64(), 4)),
    pa.field("success", pa.bool_()),  # lifted > 0.2 m
    pa.field("outcome", pa.string()),  # lifted / dropped / no_contact / collision / unstable
    pa.field("lift", pa.float32()),  # m the object rose
    pa.field("steps", pa.int32()),
    # share of the label's executions that lifted, perturbed re-executions included
    # (hgc.labels.robustness); null for trials that are not labels, without robustness trials,
    # or in tables written before the column existed
    pa.field("robustness", pa.float32()),
])


def trials_path(root: str | Path, split: str, batch: int) -> Path:
    return split_dir(root, split) / f"trials-{batch:05d}.parquet"


def scene_trials_table(columns: dict[str, np.ndarray]) -> pa.Table:
    """An Arrow table in ``SCENE_TRIAL_SCHEMA`` from numpy columns (vectors as (K, n) arrays)."""
    return table_from_columns(SCENE_TRIAL_SCHEMA, columns)


def write_scene_trials(root: str | Path, split: str, batch: int, table: pa.Table) -> Path:
    """Write the trials of one batch atomically (temporary file, then rename); hold the batch's
    ``hgc.io.scenes.batch_lock``."""
    final = trials_path(root, split, batch)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.parent / f"{TMP_PREFIX}trials-{batch:05d}-{uuid.uuid4().hex}.parquet"
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return final


def read_scene_trials(root: str | Path, split: str | None = None) -> pa.Table:
    """Every in-scene trial of ``split`` (None = all splits), with a ``split`` column added."""
    tables = []
    for s in (SPLITS if split is None else (split,)):
        folder = split_dir(root, s)
        for p in sorted(folder.glob("trials-*.parquet")) if folder.is_dir() else []:
            t = pq.read_table(p, schema=SCENE_TRIAL_SCHEMA)
            tables.append(t.append_column("split", pa.array([s] * len(t), type=pa.string())))
    if not tables:
        raise FileNotFoundError(f"{Path(root) / 'scenes'}: no scene trials; run `python -m flows.scenes`")
    return pa.concat_tables(tables)


def has_robustness(root: str | Path, split: str) -> bool:
    """Whether the scene trials of ``split`` carry robustness scores (``scenes.robustness_trials`` > 0).

    False when the split has no trial table at all.
    """
    try:
        col = read_scene_trials(root, split)["robustness"].to_numpy(zero_copy_only=False)
    except FileNotFoundError:
        return False
    return bool(np.any(np.isfinite(col.astype(float))))
