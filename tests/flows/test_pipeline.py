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
    """flows.evaluate runs the trained model, the planner and the oracle on the smoke test
    scene (the oracle also in the paper's placed mode) and on new scenes of a folder of
    meshes; it writes the contract's JSON, the grasp triples and one MLflow run each; the
    oracle's labels lift (they were kept because they did)."""
    import json

    import numpy as np
    import trimesh
    from mlflow.tracking import MlflowClient

    meshes = root / "user-meshes"
    meshes.mkdir()
    cup = trimesh.creation.cylinder(radius=35.0, height=90.0, sections=24)  # millimetres, open at the top
    cup.update_faces(cup.face_normals[:, 2] < 0.9)
    cup.export(meshes / "cup.stl")
    trimesh.creation.box((0.05, 0.07, 0.04)).export(meshes / "box.obj")
    runs = (("hgc", ["--checkpoint", str(root / "models" / "hgc-net.pt")]), ("graspit", []), ("oracle", []),
            ("oracle", ["--mode", "placed"]), ("hgc", ["--objects-dir", str(meshes), "--scenes", "1"]))
    for n, (method, extra) in enumerate(runs):
        out = root / f"eval-{n}-{method}.json"
        r = subprocess.run([sys.executable, "-m", "flows.evaluate", "--config", "conf/smoke.yaml", "--method", method,
                            "--data-dir", str(root), "--tracking-uri", uri, "--out", str(out), *extra],
                           cwd=repo_root, env=dict(os.environ), capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-3000:]
        res = json.loads(out.read_text())
        for key in ("method", "success_rate", "completion_rate", "interpenetration_cm3", "time_per_view_s",
                    "attempts", "objects", "scenes", "max_penetration_mm", "epsilon", "per_type"):
            assert key in res, key
        assert res["method"] == method and res["scenes"] == 1 and 0 <= res["success_rate"] <= 1
        triples = np.load(res["grasps_file"])
        assert triples["grasp_qpos"].shape == (res["attempts"], 27) and len(triples["success"]) == res["attempts"]
        if method == "oracle" and not extra:
            assert res["attempts"] > 0 and res["success_rate"] >= 0.9 and res["max_penetration_mm"] < 2.0
        if method == "oracle" and extra:  # placed at the stored stall poses, no approach: most still lift
            assert res["mode"] == "placed" and res["attempts"] > 0 and res["success_rate"] >= 0.5
        if "--objects-dir" in extra:
            assert res["objects"] >= 2 and "benchmarks" in res["scene_root"]
    out = root / "eval-clearing.json"
    r = subprocess.run([sys.executable, "-m", "flows.evaluate", "--config", "conf/smoke.yaml", "--clearing",
                        "--data-dir", str(root), "--tracking-uri", uri, "--out", str(out)],
                       cwd=repo_root, env=dict(os.environ), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads(out.read_text())["rows"]
    assert [(row["layout"], row["objects_per_scene"]) for row in rows] == [("structured", 2), ("dense", 2)]
    assert all(0 <= row["clearing_rate"] <= 1 and 1 <= row["attempts"] <= 3 for row in rows)  # cap ceil(1.5 * 2)
    client = MlflowClient(tracking_uri=uri)
    exp = client.get_experiment_by_name("hgc-evaluate")
    assert len(client.search_runs([exp.experiment_id])) == len(runs) + 1
