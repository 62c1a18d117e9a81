"""Where the fan-out stages (grasps, scenes) run their units: this machine or a Dask cluster.

``run.runner`` picks the engine (``hgc.config.RunConfig``):

- ``"local"``: a Prefect ``ThreadPoolTaskRunner`` of ``run.workers`` threads; each task sends
  its unit to one of ``run.workers`` worker processes of this machine (``hgc.parallel``).
- ``"dask"``: a ``prefect_dask.DaskTaskRunner``; each task runs in a Dask worker process and
  runs its unit inline there (the Dask workers are the parallelism: a process pool inside a
  Dask worker would oversubscribe its cores). ``run.dask_address`` names the scheduler
  (``tcp://host:8786``); empty starts a ``distributed.LocalCluster`` of ``run.workers``
  single-threaded worker processes for the flow's duration.

See docs/scaling.md ("Running on a Dask cluster") for what a remote cluster's workers need.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from prefect.settings import PREFECT_API_URL
from prefect.task_runners import TaskRunner, ThreadPoolTaskRunner

from hgc.config import Config

__all__ = ["task_runner", "stage_runners", "local_cluster", "unit_workers", "placement"]


def task_runner(cfg: Config) -> TaskRunner:
    """The Prefect task runner for a fan-out stage under ``cfg.run`` (a new, unstarted one per call).

    Raises:
        RuntimeError: ``run.runner`` is "dask" and prefect-dask is not installed, or
            ``run.dask_address`` names a cluster while no Prefect server is configured
            (PREFECT_API_URL): remote workers cannot reach the flow's temporary local server.
    """
    if cfg.run.runner == "local":
        return ThreadPoolTaskRunner(max_workers=cfg.run.workers)
    try:
        from prefect_dask import DaskTaskRunner
    except ImportError:
        raise RuntimeError('run.runner is "dask" but prefect-dask is not installed: pip install -e ".[dask]" '
                           '(or --set run.runner=local)') from None
    if cfg.run.dask_address:
        if not PREFECT_API_URL.value():
            raise RuntimeError(f"run.dask_address={cfg.run.dask_address} needs a Prefect server its workers can reach: "
                               "set PREFECT_API_URL (see docs/scaling.md, Running on a Dask cluster)")
        return DaskTaskRunner(address=cfg.run.dask_address)
    return DaskTaskRunner(cluster_class=local_cluster,
                          cluster_kwargs={"n_workers": cfg.run.workers, "threads_per_worker": 1, "processes": True})


@contextmanager
def stage_runners(cfg: Config) -> Iterator[Callable[[], TaskRunner]]:
    """For a job of several fan-out stages (the main job): yields a function giving each stage
    its task runner, all on one Dask cluster.

    With ``run.runner=dask`` and no ``run.dask_address`` each stage's runner would start its
    own ``LocalCluster`` (~6 s each); here one is started for the block and every stage's
    runner connects to it; it is closed when the block ends. Otherwise: :func:`task_runner`.
    """
    if cfg.run.runner != "dask" or cfg.run.dask_address:
        yield lambda: task_runner(cfg)
        return
    task_runner(cfg)  # the same checks (prefect-dask installed) before a cluster is started
    from prefect_dask import DaskTaskRunner

    cluster = local_cluster(n_workers=cfg.run.workers, threads_per_worker=1, processes=True)
    try:
        yield lambda: DaskTaskRunner(address=cluster.scheduler_address)
    finally:
        cluster.close()


def local_cluster(**kwargs):
    """A ``distributed.LocalCluster(**kwargs)`` whose workers report to the flow's Prefect API.

    The DaskTaskRunner creates it inside the flow run (at the first task). Without
    PREFECT_API_URL the flow runs on a temporary local server, which the worker processes
    would not know about: each would start its own (measured on the 3-object test config:
    47 s instead of 31 s for the grasps flow). So the workers get the URL the flow talks to.
    """
    from distributed import LocalCluster
    from prefect.context import FlowRunContext

    ctx = FlowRunContext.get()
    if ctx is not None and ctx.client is not None:
        kwargs["env"] = {**kwargs.get("env", {}), "PREFECT_API_URL": str(ctx.client.api_url).rstrip("/")}
    return LocalCluster(**kwargs)


def unit_workers(cfg: Config) -> int:
    """The ``workers`` a task passes to ``hgc.parallel.submit``: 1 (inline) under Dask, else ``run.workers``."""
    return 1 if cfg.run.runner == "dask" else cfg.run.workers


def placement(cfg: Config) -> str:
    """Where the calling task runs its unit, for its log: a Dask worker, a process pool or inline."""
    distributed = sys.modules.get("distributed")  # imported in every Dask worker; not imported here otherwise
    if distributed is not None:
        try:
            return f"dask worker {distributed.get_worker().address}"
        except ValueError:  # not inside a Dask worker
            pass
    n = unit_workers(cfg)
    return f"a pool of {n} worker processes" if n > 1 else f"process {os.getpid()}"
