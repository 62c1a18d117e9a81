"""The runner choice (``flows.runners``). That ``run.runner=dask`` stores the same data as one local run
is tested end to end in tests/flows/test_resume.py."""

from __future__ import annotations

import sys

import pytest
from prefect.settings import PREFECT_API_URL, temporary_settings
from prefect.task_runners import ThreadPoolTaskRunner

from flows.runners import task_runner, unit_workers
from hgc.config import load_config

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


def test_the_stages_of_one_job_share_one_local_cluster():
    """The main job's fan-out stages connect to one cluster started for the job, which is gone after."""
    pytest.importorskip("prefect_dask", reason='needs prefect-dask: pip install -e ".[dask]"')
    from distributed import Client

    from flows.runners import stage_runners

    cfg = load_config(None, ["run.runner=dask", "run.workers=1"])
    with stage_runners(cfg) as runner:
        first, second = runner(), runner()
        assert first.address is not None and first.address == second.address
        with Client(first.address, timeout=30) as client:
            assert len(client.scheduler_info()["workers"]) == 1
    with pytest.raises(OSError), Client(first.address, timeout=3):
        pass  # closed with the job
    with stage_runners(cfg.replace(run=cfg.run.replace(runner="local"))) as runner:
        assert isinstance(runner(), ThreadPoolTaskRunner)


def test_dask_runner_without_prefect_dask_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "prefect_dask", None)  # import fails as if not installed
    with pytest.raises(RuntimeError, match=r'run\.runner.*pip install -e "\.\[dask\]"'):
        task_runner(load_config(None, ["run.runner=dask"]))
