"""A temporary local Prefect API server that dies with the command that started it.

Without ``PREFECT_API_URL`` (in the environment or the active profile) Prefect starts a
temporary server for each flow run, as a child process that it stops at a normal exit. A
flow killed with SIGKILL never gets there, and the server stays (about 230 MB each). The
flows' command line (``flows.cli.run_main``) starts that server itself instead, as a child
the kernel terminates when the command dies, however it dies (Linux ``PR_SET_PDEATHSIG``),
and points ``PREFECT_API_URL`` at it for the command's flows.

The server is Prefect's own API app (``prefect.server.api.server:create_app`` under
uvicorn, UI off), the one Prefect's temporary server runs, on the same database
(``PREFECT_HOME``).
"""

from __future__ import annotations

import ctypes
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from flows.serve import healthy

START_TIMEOUT_S = 120  # a first start migrates the database (~20 s on a loaded 2-core machine)
STOP_TIMEOUT_S = 10
PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h)


def _die_with_parent() -> None:
    """In the child before exec: receive SIGTERM when the parent dies (Linux; elsewhere a no-op)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def api_configured() -> bool:
    """A Prefect API is named (environment or active profile): flows talk to it, nothing to start."""
    if os.environ.get("PREFECT_API_URL"):
        return True
    from prefect.settings import get_current_settings

    return bool(get_current_settings().api.url)


@contextmanager
def temporary_server(log=None) -> Iterator[str]:
    """Start the server, set ``PREFECT_API_URL`` for this process while the block runs; yield its URL.

    Stops the server when the block ends; if this process is killed the kernel stops it.
    """
    import prefect

    port = _free_port()
    url = f"http://127.0.0.1:{port}/api"
    env = {**os.environ, "PREFECT_UI_ENABLED": "0", "PREFECT__SERVER_EPHEMERAL": "1"}
    env.pop("PREFECT_API_URL", None)
    proc = subprocess.Popen([sys.executable, "-m", "uvicorn", "--app-dir", str(Path(prefect.__file__).parent.parent),
                             "--factory", "prefect.server.api.server:create_app", "--host", "127.0.0.1",
                             "--port", str(port), "--log-level", "error", "--lifespan", "on"],
                            env=env, stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)
    try:
        deadline = time.time() + START_TIMEOUT_S
        while not healthy(url):
            if proc.poll() is not None or time.time() > deadline:
                raise RuntimeError(f"the temporary Prefect server did not start at {url} (exit code "
                                   f"{proc.poll()}); set PREFECT_API_URL to a running server instead")
            time.sleep(0.2)
        if log is not None:
            log(f"temporary Prefect server at {url} (pid {proc.pid}); it stops with this command")
        from prefect.settings import PREFECT_API_URL, temporary_settings

        os.environ["PREFECT_API_URL"] = url  # child processes (worker pools, Dask) inherit it
        try:
            with temporary_settings(updates={PREFECT_API_URL: url}):  # this process: settings are read at import
                yield url
        finally:
            os.environ.pop("PREFECT_API_URL", None)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
