"""The main job, ``python -m flows.pipeline``, end to end at smoke size: every contract holds and
the train stage leaves its MLflow run."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session


def test_pipeline_smoke_end_to_end(repo_root, tmp_path):
    uri = f"sqlite:///{tmp_path}/mlruns/mlflow.db"
    r = subprocess.run([sys.executable, "-m", "flows.pipeline", "--config", "conf/smoke.yaml", "--data-dir",
                        str(tmp_path), "--tracking-uri", uri], cwd=repo_root, env=dict(os.environ),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "built 6" in r.stdout and "positive points per type" in r.stdout
    from hgc.io import SceneStore

    store = SceneStore(tmp_path)
    views = [store.view(i) for i in range(store.num_views)]
    assert views and all(v.graspable.any() for v in views), "a smoke view without any positive label"
    check_training_run(uri, r.stdout)
    check_evaluation(repo_root, tmp_path, uri)
    contract = repo_root.parent / "shared" / "checks" / "contract.py"
    if not contract.is_file():
        pytest.skip("contract checker not available")
    checkpoint = tmp_path / "models" / "hgc-net.pt"
    for what, arg in (("hand", tmp_path), ("grasps", tmp_path), ("scenes", tmp_path), ("model", checkpoint)):
        c = subprocess.run([sys.executable, str(contract), what, str(arg)], cwd=repo_root, capture_output=True,
                           text=True)
        assert c.returncode == 0, f"{what}: {c.stderr[-2000:]}"


def check_training_run(uri: str, out: str) -> None:
    """The train stage left one MLflow run with params, per-epoch metrics, both checkpoints
    as artifacts, curves, and the best checkpoint registered as model hgc-net."""
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=uri)
    exp = client.get_experiment_by_name("hgc-train")
    runs = client.search_runs([exp.experiment_id])
    assert len(runs) == 1 and runs[0].info.status == "FINISHED"
    run = runs[0]
    assert run.data.params["train.epochs"] == "2" and run.data.params["model.rotation"] == "bins"
    assert len(client.get_metric_history(run.info.run_id, "train/total")) == 2
    assert "val/ap/mean" in run.data.metrics or "val/loss/total" in run.data.metrics
    names = {a.path for a in client.list_artifacts(run.info.run_id, "checkpoints/best")}
    names |= {a.path for a in client.list_artifacts(run.info.run_id, "checkpoints/last")}
    assert names == {"checkpoints/best/hgc-net.pt", "checkpoints/last/hgc-net-last.pt"}
    assert "curves.png" in {a.path for a in client.list_artifacts(run.info.run_id)}
    versions = client.search_model_versions("name='hgc-net'")
    assert [v.version for v in versions] == ["1"] or [int(v.version) for v in versions] == [1]
    assert "train: 2 epochs" in out


def check_evaluation(repo_root, root, uri: str) -> None:
    """flows.evaluate runs the trained model and the oracle on the smoke test scene and
    writes the contract's JSON; the oracle's labels lift (they were kept because they did)."""
    import json

    for method, extra in (("hgc", ["--checkpoint", str(root / "models" / "hgc-net.pt")]), ("oracle", [])):
        out = root / f"eval-{method}.json"
        r = subprocess.run([sys.executable, "-m", "flows.evaluate", "--method", method, "--data-dir", str(root),
                            "--tracking-uri", uri, "--out", str(out), *extra], cwd=repo_root, env=dict(os.environ),
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-3000:]
        res = json.loads(out.read_text())
        for key in ("method", "success_rate", "completion_rate", "interpenetration_cm3", "time_per_view_s",
                    "attempts", "objects", "scenes"):
            assert key in res, key
        assert res["method"] == method and res["scenes"] == 1 and 0 <= res["success_rate"] <= 1
        if method == "oracle":
            assert res["attempts"] > 0 and res["success_rate"] >= 0.9
