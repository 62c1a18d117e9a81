"""``python -m flows.scenes`` end to end on a small library with grasps: contract, resume."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hgc.io.scenes import SceneStore

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session
TIMEOUT_S = 300


def _run(repo_root, root, *extra):
    cmd = [sys.executable, "-m", "flows.scenes", "--config", "conf/smoke.yaml", "--data-dir", str(root),
           "--split", "train", *extra]
    return subprocess.run(cmd, cwd=repo_root, env=dict(os.environ), capture_output=True, text=True, timeout=TIMEOUT_S)


def test_scenes_flow_builds_views_then_skips(repo_root, grasp_library):
    root, cfg = grasp_library
    first = _run(repo_root, root)
    assert first.returncode == 0, first.stderr[-3000:]
    assert "positive points per type" in first.stdout
    store = SceneStore(root, split="train")
    assert store.num_views == cfg.scenes.train_scenes * cfg.scenes.num_views
    contract = repo_root.parent / "shared" / "checks" / "contract.py"
    if contract.is_file():
        r = subprocess.run([sys.executable, str(contract), "scenes", str(root)], cwd=repo_root,
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-2000:]
    again = _run(repo_root, root)
    assert again.returncode == 0
    assert "0 scenes / 0 views made now" in again.stdout


def test_scenes_flow_without_grasps_fails_with_one_line(repo_root, tmp_path):
    r = _run(repo_root, tmp_path)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1
