"""Worker processes for the CPU-bound stages (grasp trials, scene trials).

Threads cannot scale simulation in Python: each trial runs Python between ``mj_step``
calls and holds the GIL there (measured: 2 threads gave 1.42x one). Stages therefore send
each unit of work (one object's trials, one batch of scenes) to a pool of worker
processes; the caller (a Prefect task on a thread) just waits for its result.

The pool starts workers with ``forkserver`` (never ``fork``: the flows run threads, and
forking a threaded process can deadlock), once per process and size, and keeps them: a
worker imports MuJoCo and the library once and serves many units. ``workers <= 1`` runs
the work inline, in the calling process.
"""

from __future__ import annotations

import multiprocessing
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

_LOCK = threading.Lock()
_POOLS: dict[int, ProcessPoolExecutor] = {}
_PRELOAD = ["hgc.grasps.synthesis", "hgc.labels.views"]  # imported once in the fork server


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """The process pool of this size (created on first use, shared by every caller)."""
    with _LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(_PRELOAD)
            pool = _POOLS[workers] = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
        return pool


def submit(fn: Callable[..., Any], *args: Any, workers: int = 1, **kwargs: Any) -> Future:
    """Run ``fn(*args, **kwargs)`` in a worker process (inline when ``workers`` <= 1).

    ``fn`` must be a module-level function and its arguments picklable.
    """
    if workers <= 1:
        f: Future = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001 - handed to the caller through the future
            f.set_exception(e)
        return f
    return worker_pool(workers).submit(fn, *args, **kwargs)


def shutdown() -> None:
    """Stop every pool's workers (tests; the interpreter also does this at exit)."""
    with _LOCK:
        for pool in _POOLS.values():
            pool.shutdown(wait=True, cancel_futures=True)
        _POOLS.clear()
