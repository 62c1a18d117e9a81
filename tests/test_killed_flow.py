"""Nothing outlives a killed flow: ``python -m flows.grasps`` with 2 worker processes, killed
with SIGKILL while its workers run, leaves no process behind (workers, fork server, resource
tracker) within a bounded wait (``hgc.parallel``). The flow talks to the session's Prefect
server (a temporary server of its own took ~15 s more to start here; that it dies with a killed
flow is tested in tests/flows/test_prefect_servers.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hgc.config import load_config
from hgc.objects import build_library

pytestmark = pytest.mark.usefixtures("prefect_api")  # one real local Prefect server per session

START_S = 120  # s for the flow to reach its worker processes (~6 s here: imports, the fork server's preload)
GONE_S = 15  # s its processes get to exit after the kill (~5 s here: a worker killed while it starts up
# exits once its start-up is done and hgc.parallel's watch runs)
POLL_S = 0.05  # s between looks at the process table
WORKERS = 2  # run.workers of the flow: it is killed once its whole pool exists
# Two small objects, more trials than the flow can run before the kill: it is killed mid-stage.
SETTINGS = [f"run.workers={WORKERS}", "objects.num_objects=2", "objects.families=[ball, cylinder]",
            "objects.test_fraction=0.0", "grasps.max_trials_per_object=2000", "grasps.trials_per_chunk=500"]
FORK_SERVER = b"multiprocessing.forkserver"  # in the command line of the fork server and of its workers


def _session(sid: int) -> dict[int, tuple[int, bytes]]:
    """Live (not zombie) processes of session ``sid``: pid -> (parent pid, command line); Linux /proc."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            state, ppid, _, session = open(f"/proc/{d}/stat").read().rsplit(")", 1)[1].split()[:4]
            cmd = open(f"/proc/{d}/cmdline", "rb").read().replace(b"\0", b" ")
        except (OSError, ValueError):
            continue  # gone meanwhile
        if int(session) == sid and state != "Z":
            out[int(d)] = (int(ppid), cmd)
    return out


def _workers(procs: dict[int, tuple[int, bytes]]) -> list[int]:
    """The pool's workers among ``procs``: children of the fork server."""
    servers = {pid for pid, (_, cmd) in procs.items() if FORK_SERVER in cmd}
    return [pid for pid, (ppid, _) in procs.items() if ppid in servers]


def test_a_killed_flow_leaves_no_worker_fork_server_or_tracker(repo_root: Path, tmp_path: Path):
    data = tmp_path / "data"
    build_library(load_config(repo_root / "conf" / "smoke.yaml", SETTINGS), data, seed=0)
    cmd = [sys.executable, "-m", "flows.grasps", "--config", "conf/smoke.yaml", "--data-dir", str(data),
           "--tracking-uri", f"sqlite:///{tmp_path / 'mlflow.db'}", *(a for s in SETTINGS for a in ("--set", s))]
    proc = subprocess.Popen(cmd, cwd=repo_root, env=dict(os.environ), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    sid = proc.pid  # every process the flow starts, and theirs, share its session id
    try:
        deadline = time.time() + START_S
        while len(_workers(_session(sid))) < WORKERS:
            assert proc.poll() is None, f"the flow ended (exit {proc.returncode}) before its workers were seen"
            assert time.time() < deadline, f"not {WORKERS} worker processes within {START_S} s"
            time.sleep(POLL_S)
        proc.kill()
        proc.wait(timeout=30)
        deadline = time.time() + GONE_S
        while (left := _session(sid)) and time.time() < deadline:
            time.sleep(POLL_S)
        assert not left, "left running after the flow was killed: " + "; ".join(
            f"{pid} {cmd[:120]!r}" for pid, (_, cmd) in left.items())
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
        for pid in _session(sid):  # a failing run cleans up after itself
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
