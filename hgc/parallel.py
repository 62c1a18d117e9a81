"""Worker processes for the CPU-bound stages (grasp trials, scene trials).

Threads cannot scale simulation in Python: each trial runs Python between ``mj_step``
calls and holds the GIL there (measured: 2 threads gave 1.42x one). Stages therefore send
each unit of work (one object's trials, one batch of scenes) to a pool of worker
processes; the caller (a Prefect task on a thread) just waits for its result.

The pool starts workers with ``forkserver`` (never ``fork``: the flows run threads, and
forking a threaded process can deadlock), once per process and size, and keeps them: a
worker imports MuJoCo and the library once and serves many units. ``workers <= 1`` runs
the work inline, in the calling process.

Nothing outlives the process that owns a pool, however it dies (SIGKILL included): each
worker runs a daemon thread (:func:`_exit_with_owner`) that ends the worker as soon as the
owner is gone. The fork server and multiprocessing's resource tracker then exit by
themselves: each waits for end-of-file on a pipe whose write ends only the owner and the
workers hold. A worker killed while it starts up (it first imports the owner's main module,
e.g. ``flows.grasps`` and Prefect: a few seconds) goes once its start-up is done, and one in
a long call that holds the GIL once the call returns: after a SIGKILL of ``flows.grasps`` all
were gone within about 6 s here (``tests/test_killed_flow.py``). (``PR_SET_PDEATHSIG`` would not
do: it fires when the *thread* that started a process exits, and pools are started from
Prefect task threads that end long before the process; the workers are children of the fork
server, not of the owner.)
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

_LOCK = threading.Lock()
_POOLS: dict[int, ProcessPoolExecutor] = {}
_PRELOAD = ["hgc.grasps.synthesis", "hgc.labels.views"]  # imported once in the fork server
OWNER_GONE_EXIT = 70  # exit status of a worker whose pool's owner died (EX_SOFTWARE); nobody is left to read it


def _exit_when_closed(sentinel: int) -> None:
    """Block until ``sentinel`` (a pipe's read end) is readable, i.e. at end-of-file, then end
    this process at once (``os._exit``: the unit in flight is lost, as the owner that wanted it is)."""
    multiprocessing.connection.wait([sentinel])
    os._exit(OWNER_GONE_EXIT)


def _exit_with_owner() -> None:
    """Worker initializer: end this worker when the process that owns its pool is gone.

    multiprocessing gives every process it starts a sentinel of its parent (the process that
    called ``Process.start``, here the pool's owner, even though the fork server forked it):
    the read end of a pipe whose write end only the owner keeps, so it reaches end-of-file the
    moment the owner exits or is killed. A daemon thread waits on it (no polling; the wait
    holds no lock and the GIL is released, so it costs the worker nothing).
    """
    owner = multiprocessing.parent_process()
    if owner is None or owner.sentinel is None:  # not started by multiprocessing: nothing to watch
        return
    threading.Thread(target=_exit_when_closed, args=(owner.sentinel,), name="hgc-exit-with-owner",
                     daemon=True).start()


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """The process pool of this size (created on first use, shared by every caller)."""
    with _LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(_PRELOAD)
            pool = _POOLS[workers] = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                                            initializer=_exit_with_owner)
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
