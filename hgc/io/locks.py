"""Unit locks: at most one writer per unit of a store (a chunk of grasp trials, a batch of scenes).

A unit's writer holds an exclusive lock on a small file beside the unit (``filelock.FileLock``:
``flock`` on Linux) from "is the unit finished?" through compute, write and rename, so a second
run on the same data directory waits for the unit instead of computing it again, and finds it
finished. The kernel drops the lock when its process dies, even by SIGKILL, so a killed run never
leaves a stale lock behind. Lock files stay on disk (empty, dot-named, so readers and
``pyarrow.dataset`` ignore them): removing them on release would let two writers lock two
different files of the same name.

Cleaning up temporary files takes the unit's lock without waiting and leaves a unit alone when its
lock is held: those temporary files belong to a live writer.

The data directory must be on a local (or flock-capable) file system; elsewhere filelock falls
back to marker files.

Lock files are created group-writable (``LOCK_MODE``, whatever the umask), so that several
users of one group can run on a shared data directory; the folders and data files follow the
writer's umask (``umask 002`` for a shared directory).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from filelock import FileLock, Timeout

LOCK_SUFFIX = ".lock"
LOCK_MODE = 0o664  # rw for the owner and the group: another user of the group can take the lock


@contextmanager
def unit_lock(path: str | Path, wait: bool = True, on_wait: Callable[[], None] | None = None) -> Iterator[bool]:
    """Hold the lock file ``path`` (created with its folder if missing) for the ``with`` block.

    Args:
        path: the unit's lock file.
        wait: when another writer holds the lock, wait for it (True) or give up at once (False).
        on_wait: called once before waiting, e.g. to log that another run holds the unit.
    Yields:
        True when the lock is held; False only with ``wait=False`` when another writer holds it
        (the block must then leave the unit alone).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = FileLock(path, mode=LOCK_MODE)
    try:
        lock.acquire(timeout=0)
        held = True
    except Timeout:
        held = False
    if not held and wait:
        if on_wait is not None:
            on_wait()
        lock.acquire()  # no timeout: the holder either finishes the unit or dies, which frees the lock
        held = True
    try:
        yield held
    finally:
        if held:
            lock.release()
