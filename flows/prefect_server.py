"""Prefect's temporary API server, made to die with the command that started it.

Without ``PREFECT_API_URL`` (in the environment or the active profile) Prefect starts a
temporary server at a flow's first run, as a child process that it stops at a normal exit
(``atexit``). A flow killed with SIGKILL never gets there, and the server stays (about
230 MB each: two kills of ``flows.grasps`` in an afternoon left two). The flows' command
line (``flows.cli.run_main``) calls :func:`servers_die_with_this_process` first: Prefect
then starts that child with Linux's ``PR_SET_PDEATHSIG``, so the kernel terminates it
when the command dies, however it dies. The server is still started only when a flow
runs (a bad input fails before, at no cost), and it is Prefect's own.
"""

from __future__ import annotations

import ctypes
import importlib.abc
import os
import signal
import subprocess
import sys
import threading

PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h)
_lock = threading.Lock()


def _die_with_parent() -> None:
    """In the child before exec: receive SIGTERM when the parent dies (Linux; elsewhere a no-op)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


SERVER_MODULE = "prefect.server.api.server"  # imported by Prefect only when it starts a temporary server (~2-7 s)


def servers_die_with_this_process() -> None:
    """Prefect's temporary servers started by this process get ``PR_SET_PDEATHSIG``.

    The server module is patched (:func:`_patch`) when Prefect first imports it, not now:
    importing it costs seconds, and a command that fails on its input never needs it.
    """
    if SERVER_MODULE in sys.modules:
        _patch(sys.modules[SERVER_MODULE])
    elif not any(isinstance(f, _PatchOnImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _PatchOnImport())


class _PatchOnImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself; wraps the loader of :data:`SERVER_MODULE` to patch it once loaded."""

    def find_spec(self, fullname, path, target=None):
        if fullname != SERVER_MODULE:
            return None
        for finder in sys.meta_path:
            if finder is self:
                continue
            spec = finder.find_spec(fullname, path, target) if hasattr(finder, "find_spec") else None
            if spec is not None and spec.loader is not None and hasattr(spec.loader, "exec_module"):
                run = spec.loader.exec_module

                def exec_and_patch(module, run=run):
                    run(module)
                    _patch(module)
                spec.loader.exec_module = exec_and_patch
                return spec
        return None


# The server setting that turns off its telemetry service (Prefect 3's
# prefect.server.services.telemetry): offline, each temporary server printed one
# "ERROR | prefect.server.services.telemetry - Failed to send telemetry" line.
ANALYTICS_SETTING = "PREFECT_SERVER_ANALYTICS_ENABLED"


def without_telemetry(env: dict | None = None) -> dict:
    """``env`` (None: this process's environment) with the server's telemetry off, unless the
    user set ``PREFECT_SERVER_ANALYTICS_ENABLED`` themselves."""
    out = dict(os.environ if env is None else env)
    out.setdefault(ANALYTICS_SETTING, "false")
    return out


def _patch(server) -> bool:
    """Wrap the one method that spawns the server (``SubprocessASGIServer._run_uvicorn_command``)
    so that its ``subprocess.Popen`` call passes a ``preexec_fn`` and an environment without
    telemetry (:func:`without_telemetry`). False, changing nothing, if
    this Prefect version has no such method (its servers then behave as before)."""
    cls = getattr(server, "SubprocessASGIServer", None)
    spawn = getattr(cls, "_run_uvicorn_command", None)
    if spawn is None or getattr(spawn, "_dies_with_parent", False):
        return spawn is not None

    def spawn_dying_with_parent(self):
        with _lock:  # subprocess.Popen is swapped for the duration of this one call
            popen = subprocess.Popen

            def popen_with_deathsig(*args, **kwargs):
                kwargs.setdefault("preexec_fn", _die_with_parent)
                kwargs["env"] = without_telemetry(kwargs.get("env"))
                return popen(*args, **kwargs)

            subprocess.Popen = popen_with_deathsig
            try:
                return spawn(self)
            finally:
                subprocess.Popen = popen

    spawn_dying_with_parent._dies_with_parent = True
    cls._run_uvicorn_command = spawn_dying_with_parent
    return True
