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


@pytest.mark.slow  # in `pytest -m slow`; the default run keeps the suite under 10 min
def test_scenes_flow_builds_views_then_skips(repo_root, grasp_library):
    root, cfg = grasp_library
    first = _run(repo_root, root)
    assert first.returncode == 0, first.stderr[-3000:]
    assert "positive points per type" in first.stdout
    store = SceneStore(root, split="train")
    assert store.num_views == cfg.scenes.train_scenes * cfg.scenes.num_views
    check_executed_points(root, store, cfg.scenes.label_radius)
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


def check_executed_points(root, store, radius):
    """The executed-grasp mask (hgc.train.executed) from the stored trials covers every
    positive label, lies on objects only, and leaves most labelled negatives out."""
    from hgc.train.executed import ExecutedPoints

    executed = ExecutedPoints(root, "train", radius)
    kept = total = 0
    for i in range(store.num_views):
        v = store.view(i)
        m = executed.mask(v)
        assert not (v.graspable & ~m).any(), f"view {i}: a positive without an executed grasp of its type"
        assert not m[v.object_index < 0].any()
        neg = v.labelled[:, None] & ~v.graspable & (v.object_index >= 0)[:, None]
        kept, total = kept + (neg & m).sum(), total + neg.sum()
    assert 0 < kept < total
