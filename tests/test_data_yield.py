"""benchmarks/data_yield.py: missing stores are named with their command; grasp figures add up."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def data_yield():
    spec = importlib.util.spec_from_file_location("data_yield", REPO / "benchmarks" / "data_yield.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_empty_data_dir_names_every_command(data_yield, tmp_path, capsys):
    from hgc.config import load_config

    figs = data_yield.measure(tmp_path, load_config(REPO / "conf" / "smoke.yaml"), log=lambda _: None)
    missing = " ".join(figs["missing"])
    for cmd in ("flows.objects", "flows.grasps", "flows.scenes"):
        assert cmd in missing
    assert data_yield.main([str(tmp_path), "--config", str(REPO / "conf" / "smoke.yaml")]) == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert json.loads(last)["missing"] == figs["missing"]
    assert data_yield.main([str(tmp_path / "absent")]) == 1


def test_grasp_figures_without_scenes(data_yield, grasp_library, tmp_path):
    import shutil

    shared, cfg = grasp_library
    root = tmp_path / "data"  # the library and its grasps only (other tests add scenes to the shared one)
    for part in ("objects", "grasps"):
        shutil.copytree(shared / part, root / part)
    figs = data_yield.measure(root, cfg, pen_samples=3, lift_samples=5, log=lambda _: None)
    assert len(figs["missing"]) == 1 and "flows.scenes" in figs["missing"][0]
    assert figs["objects_with_trials"] == figs["objects_in_library"] == 4
    assert sum(figs["trial_outcomes"].values()) == figs["trials"] > 0
    per_type = figs["objects_with_kept_grasp_per_type"]
    assert figs["worst_type_objects"] == min(per_type.values())
    assert 0 < figs["penetration_samples"] <= 3 * 4
    assert figs["penetration_median_mm"] <= figs["penetration_p95_mm"]
    assert 0.0 <= figs["finger_overlap_fcl_share"] <= 1.0
