"""The main job, ``python -m flows.pipeline``, end to end at smoke size: every contract holds."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session


def test_pipeline_smoke_end_to_end(repo_root, tmp_path):
    r = subprocess.run([sys.executable, "-m", "flows.pipeline", "--config", "conf/smoke.yaml", "--data-dir",
                        str(tmp_path)], cwd=repo_root, env=dict(os.environ), capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "built 6" in r.stdout and "positive points per type" in r.stdout
    from hgc.io import SceneStore

    store = SceneStore(tmp_path)
    views = [store.view(i) for i in range(store.num_views)]
    assert views and all(v.graspable.any() for v in views), "a smoke view without any positive label"
    contract = repo_root.parent / "shared" / "checks" / "contract.py"
    if not contract.is_file():
        pytest.skip("contract checker not available")
    for what in ("hand", "grasps", "scenes"):
        c = subprocess.run([sys.executable, str(contract), what, str(tmp_path)], cwd=repo_root, capture_output=True,
                           text=True)
        assert c.returncode == 0, f"{what}: {c.stderr[-2000:]}"
