"""`flows.evaluate --seed S` right after install: no data directory at all."""

import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.usefixtures("prefect_api")


@pytest.mark.slow  # a library, a scene and an evaluation from nothing: ~1 min
def test_evaluate_on_new_scenes_builds_the_library_it_needs(repo_root, tmp_path):
    """An empty data directory: the config's object library is built first (and said so), then
    the new scenes of its test objects, then the method runs on them."""
    data = tmp_path / "data"
    out = tmp_path / "r.json"
    r = subprocess.run([sys.executable, "-m", "flows.evaluate", "--config", "conf/smoke.yaml", "--method", "random",
                        "--seed", "5", "--scenes", "1", "--data-dir", str(data), "--tracking-uri",
                        f"sqlite:///{tmp_path}/mlflow.db", "--set", "evaluate.pictures=0",
                        "--set", "evaluate.replays=false", "--out", str(out)],
                       cwd=repo_root, env=dict(os.environ), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "no object library; building" in r.stdout
    assert (data / "objects").is_dir() and (data / "benchmarks").is_dir()
    res = json.loads(out.read_text())
    assert res["scenes"] == 1 and res["attempts"] > 0
