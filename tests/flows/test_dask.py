"""``run.runner=dask`` (a local Dask cluster through prefect-dask) stores the same data as ``local``."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from prefect.settings import PREFECT_API_URL, temporary_settings
from prefect.task_runners import ThreadPoolTaskRunner

from flows.runners import task_runner, unit_workers
from hgc.config import load_config
from hgc.io import SceneStore, read_object_grasps
from hgc.objects import ObjectLibrary, build_library

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session

TIMEOUT_S = 300
OVERRIDES = ["objects.num_objects=3", "objects.families=[ball, mug, cylinder]", "objects.test_fraction=0.0",
             "grasps.max_trials_per_object=60", "grasps.trials_per_chunk=30",
             "scenes.train_scenes=2", "scenes.test_scenes=0", "scenes.scenes_per_batch=1",
             "scenes.objects_per_scene=2", "scenes.trials_per_object=30", "run.workers=2"]
TRIAL_KEY = [("point_id", "ascending"), ("type", "ascending"), ("depth", "ascending"), ("angle", "ascending")]
VIEW_ARRAYS = ("points", "graspable", "labelled", "positions", "quaternions", "joints", "object_index", "camera_pose")


def test_local_runner_is_a_thread_pool_over_worker_processes():
    cfg = load_config(None, ["run.workers=3"])
    runner = task_runner(cfg)
    assert isinstance(runner, ThreadPoolTaskRunner) and runner._max_workers == 3
    assert unit_workers(cfg) == 3


def test_dask_runner_runs_units_inline_on_the_named_scheduler():
    pytest.importorskip("prefect_dask", reason='needs prefect-dask: pip install -e ".[dask]"')
    cfg = load_config(None, ["run.runner=dask", "run.dask_address=tcp://10.0.0.5:8786", "run.workers=4"])
    with temporary_settings({PREFECT_API_URL: "http://10.0.0.5:4200/api"}):
        assert task_runner(cfg).address == "tcp://10.0.0.5:8786"
    with temporary_settings(restore_defaults={PREFECT_API_URL}), pytest.raises(RuntimeError, match="PREFECT_API_URL"):
        task_runner(cfg)  # remote workers could not reach the flow's temporary server
    assert unit_workers(cfg) == 1  # the Dask worker process is the parallelism
    local = task_runner(cfg.replace(run=cfg.run.replace(dask_address="")))
    assert local.address is None and local.cluster_kwargs == {"n_workers": 4, "threads_per_worker": 1,
                                                              "processes": True}


def test_dask_runner_without_prefect_dask_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "prefect_dask", None)  # import fails as if not installed
    with pytest.raises(RuntimeError, match=r'run\.runner.*pip install -e "\.\[dask\]"'):
        task_runner(load_config(None, ["run.runner=dask"]))


@pytest.fixture(scope="module")
def library(tmp_path_factory, repo_root):
    root = tmp_path_factory.mktemp("dask_lib") / "library"
    build_library(load_config(repo_root / "conf" / "smoke.yaml", OVERRIDES), root, seed=0)
    return root


def _stage(repo_root, module: str, data_dir, runner: str, *extra: str) -> tuple[str, float]:
    """Run ``python -m module`` under ``run.runner=runner``; its output (INFO logs included) and wall time."""
    sets = [a for o in [*OVERRIDES, f"run.runner={runner}"] for a in ("--set", o)]
    cmd = [sys.executable, "-m", module, "--config", "conf/smoke.yaml", "--data-dir", str(data_dir), *sets, *extra]
    start = time.perf_counter()
    r = subprocess.run(cmd, cwd=repo_root, env={**os.environ, "PREFECT_LOGGING_LEVEL": "INFO"},
                       capture_output=True, text=True, timeout=TIMEOUT_S)
    seconds = time.perf_counter() - start
    assert r.returncode == 0, f"{module} ({runner}): {r.stderr[-3000:]}"
    return r.stdout + r.stderr, seconds


def test_dask_runner_stores_what_the_local_runner_stores(repo_root, library, tmp_path):
    pytest.importorskip("prefect_dask", reason='needs prefect-dask: pip install -e ".[dask]"')
    roots = {runner: tmp_path / runner for runner in ("local", "dask")}
    logs, seconds = {}, {}
    for runner, root in roots.items():
        shutil.copytree(library, root)
        grasps_log, grasps_s = _stage(repo_root, "flows.grasps", root, runner)
        scenes_log, scenes_s = _stage(repo_root, "flows.scenes", root, runner, "--split", "train")
        logs[runner], seconds[runner] = grasps_log + scenes_log, (grasps_s, scenes_s)
    print(f"wall s (grasps, scenes): local {seconds['local'][0]:.1f}, {seconds['local'][1]:.1f}; "
          f"dask {seconds['dask'][0]:.1f}, {seconds['dask'][1]:.1f}")

    # the dask run's units ran in Dask workers (flows.runners.placement), the local run's did not
    assert logs["dask"].count("on dask worker tcp://") == 3 + 2, logs["dask"][-3000:]  # 3 objects + 2 batches
    assert "on dask worker" not in logs["local"]

    ids = ObjectLibrary(library).ids()
    assert len(ids) == 3
    for oid in ids:
        local = read_object_grasps(roots["local"], oid).sort_by(TRIAL_KEY)
        dask = read_object_grasps(roots["dask"], oid).sort_by(TRIAL_KEY)
        assert local.num_rows > 0 and local.column_names == dask.column_names
        for column in local.column_names:
            assert local[column].equals(dask[column]), f"{oid}: column {column} differs"

    local, dask = SceneStore(roots["local"]), SceneStore(roots["dask"])
    assert local.num_views == dask.num_views == 2 * load_config(repo_root / "conf" / "smoke.yaml").scenes.num_views
    positives = 0
    for i in range(local.num_views):
        a, b = local.view(i), dask.view(i)
        for name in VIEW_ARRAYS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"view {i}: {name}")
        assert [oid for oid, _ in a.objects] == [oid for oid, _ in b.objects]
        np.testing.assert_array_equal([p for _, p in a.objects], [p for _, p in b.objects])
        positives += int(a.graspable.sum())
    assert positives > 0  # the labels compared are not all empty
