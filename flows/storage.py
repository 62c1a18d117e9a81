"""The flows' side of a data directory given as a URL (``hgc.io.location``).

A flow resolves its ``data_dir`` with :func:`pulled` at its start (for a remote URL the
stores it reads are pulled into the local mirror), works on ``location.local`` as on any
local folder, and pushes each unit when it is finished (:func:`push`). For a local
path or a ``file://`` URL both are no-ops.
"""

from __future__ import annotations

import os
from pathlib import Path

from prefect import get_run_logger
from prefect.exceptions import MissingContextError

from hgc.io.location import DataLocation


def _log(message: str) -> None:
    try:
        get_run_logger().info(message)
    except MissingContextError:  # called outside a flow run (a command line's checks)
        pass


def pulled(data_dir: str | os.PathLike, *stores: str) -> DataLocation:
    """``data_dir`` resolved, with the remote's ``stores`` (sub-folders; all when none is named) pulled."""
    location = DataLocation.of(data_dir)
    n = location.pull(list(stores) or None)
    if n:
        _log(f"pulled {n} files of {', '.join(stores) or 'every store'} from {location.remote} into {location.local}")
    return location


def push(location: DataLocation, *paths: str | os.PathLike | None) -> int:
    """Push those of ``paths`` that lie in the data directory's local folder; the others (e.g. an
    ``--out`` elsewhere, a temporary folder) stay where they are. Returns the files uploaded."""
    inside = [p for p in paths if p is not None and Path(p).is_relative_to(location.local)]
    n = location.push(*inside) if inside else 0
    if n:
        _log(f"pushed {n} files to {location.remote}")
    return n
