"""Bad inputs to the predictor and the checkpoint loader: one clear error naming the argument or the file."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch

from hgc.model.checkpoint import SHIPPED_CHECKPOINT, load_checkpoint
from hgc.model.predictor import MIN_POINTS, GraspPredictor

N = 20000  # points of a default view


@pytest.fixture(scope="module")
def predictor():
    return GraspPredictor.from_checkpoint(device="cpu")  # the shipped model


def _cloud(n: int = N) -> np.ndarray:
    return np.random.default_rng(0).uniform(-0.2, 0.2, (n, 3)).astype(np.float32)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_rows_are_counted_and_named(predictor, value):
    points = _cloud()
    points[np.arange(12) * 7, np.arange(12) % 3] = value
    with pytest.raises(ValueError, match=rf"points: 12 of {N} rows are not finite \(NaN or inf\); drop them before "
                                         "predict"):
        predictor.predict(points)


def test_a_float64_cloud_beyond_float32_range_is_not_finite(predictor):
    points = _cloud().astype(np.float64)
    points[0, 0] = 1e300  # inf once cast to float32
    with pytest.raises(ValueError, match=rf"points: 1 of {N} rows are not finite"):
        predictor.predict(points)


@pytest.mark.parametrize("n", [0, MIN_POINTS - 1])
def test_too_few_points(predictor, n):
    with pytest.raises(ValueError, match=rf"points has {n} rows; a cloud needs at least {MIN_POINTS} points"):
        predictor.predict(np.zeros((n, 3), np.float32))
    with pytest.raises(ValueError, match="points has 0 rows"):
        predictor.predict(torch.zeros(0, 3))


@pytest.mark.parametrize("bad, match", [(np.zeros(30), "shape"), (np.zeros((100, 3, 1)), "shape"),
                                        ([["a", "b", "c"]] * 40, "numbers")])
def test_wrong_shapes_and_types(predictor, bad, match):
    with pytest.raises((ValueError, TypeError), match=rf"predict: points must .*{match}"):
        predictor.predict(bad)


def test_missing_checkpoint_names_the_path_and_how_to_get_one(tmp_path):
    missing = tmp_path / "models" / "hgc-net.pt"
    for load in (load_checkpoint, GraspPredictor.from_checkpoint):
        with pytest.raises(FileNotFoundError, match=r"models/hgc-net\.pt: checkpoint not found; train one with "
                                                    r"`python -m flows\.train`.*shipped model"):
            load(missing)
    with pytest.raises(FileNotFoundError, match=r"is a folder, not a checkpoint file"):
        load_checkpoint(tmp_path)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_unreadable_checkpoint_names_the_file(tmp_path):
    f = tmp_path / "locked.pt"
    f.write_bytes(SHIPPED_CHECKPOINT.read_bytes())
    f.chmod(0)
    with pytest.raises(PermissionError, match=r"locked\.pt: checkpoint is not readable"):
        load_checkpoint(f)


@pytest.mark.parametrize("keep", [0, 100, 0.5])
def test_truncated_checkpoint_is_a_value_error_naming_the_file(tmp_path, keep):
    data = SHIPPED_CHECKPOINT.read_bytes()
    f = tmp_path / "cut.pt"
    f.write_bytes(data[:int(len(data) * keep) if isinstance(keep, float) else keep])
    for load in (load_checkpoint, GraspPredictor.from_checkpoint):
        with pytest.raises(ValueError, match=r"cut\.pt: not a readable checkpoint \(truncated, corrupt") as e:
            load(f)
        assert "weights_only" not in str(e.value) and "--checkpoint" in str(e.value)  # no torch advice to follow
