"""Where the stores live: a local folder, or an fsspec URL mirrored into a local folder.

The stores work on local paths only: they rename temporary files into place for atomic units
and hold ``flock`` locks (``hgc.io.locks``), which object stores do not offer. So
:meth:`DataLocation.of` maps a data directory (``--data-dir``, a flow's ``data_dir``) to the
folder the stages read and write, :attr:`DataLocation.local`:

- a plain path, or a ``file://`` URL: that folder itself; pull and push do nothing;
- any other fsspec URL (``s3://bucket/prefix`` with s3fs installed, ``gcs://bucket/prefix``
  with gcsfs, ``memory://name`` in tests): a mirror folder
  ``$HGC_CACHE/mirrors/<sha1 of the URL>`` (``HGC_CACHE`` defaults to ``~/.cache/hgc``).
  A stage pulls what it reads into the mirror first (:meth:`DataLocation.pull`) and pushes
  each unit once it is finished (:meth:`DataLocation.push`).

Both directions skip temporary names (a path part starting with ``.`` or ``_tmp``: the
stores' ``.tmp-*`` and ``.old-*`` entries and ``.*.lock`` files) and files the other side
already holds with the same size, and move the files that mark a unit finished last
(:data:`FINISH_MARKERS`), so a reader of a half-done transfer sees an unfinished unit, never
a half one. Credentials and options come from the fsspec package's usual sources (e.g. the
AWS environment variables for s3fs) or fsspec's ``FSSPEC_<PROTOCOL>_<OPTION>`` variables.
"""

from __future__ import annotations

import fnmatch
import hashlib
import os
import posixpath
import tempfile
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from hgc.io.objects import INDEX_FILE

CACHE_ENV = "HGC_CACHE"  # the cache root; mirrors go to <root>/mirrors/
DEFAULT_CACHE = "~/.cache/hgc"
MIRRORS_DIR = "mirrors"
LOCAL_PROTOCOLS = ("file", "local")
TEMP_PREFIXES = (".", "_tmp")  # a path part starting with one of these is never transferred
# Moved after every other file, in this order: what marks a unit finished. "*.json": an object's
# meta.json (hgc.io.objects), an evaluation's results; then a scene batch's view table
# (hgc.io.scenes: batch-<k>.parquet is written after its group and its trials); then the library's
# index, rebuilt from the meta files.
FINISH_MARKERS = ("*.json", "batch-*.parquet", INDEX_FILE)
STAGING_DIR = ".tmp-pull"  # in the mirror: downloads land here, then are renamed into place
UPLOAD_PREFIX = ".tmp-upload-"  # beside the remote file while it is uploaded


def is_temporary(relpath: str) -> bool:
    """A path (relative to the data directory) holds a part that marks it temporary."""
    return any(part.startswith(TEMP_PREFIXES) for part in PurePosixPath(relpath).parts)


def in_finish_order(relpaths: Iterable[str]) -> list[str]:
    """``relpaths`` with the :data:`FINISH_MARKERS` files moved to the end (stable otherwise)."""

    def rank(rel: str) -> int:
        name = posixpath.basename(rel)
        return next((k + 1 for k, pattern in enumerate(FINISH_MARKERS) if fnmatch.fnmatch(name, pattern)), 0)

    return sorted(relpaths, key=rank)


def _filesystem_class(protocol: str, url: str) -> type:
    """The fsspec class of ``protocol``; one line naming the package to install when it is missing."""
    import fsspec
    from fsspec.registry import known_implementations

    try:
        return fsspec.get_filesystem_class(protocol)
    except ImportError:
        known = known_implementations.get(protocol, {})
        package = known.get("class", "").split(".")[0]
        if package and package != "fsspec":
            raise ImportError(f"data directory {url}: the {protocol}:// protocol needs the fsspec package "
                              f"{package} (pip install {package})") from None
        raise ImportError(f"data directory {url}: {known.get('err', f'{protocol}:// is not installed')}") from None
    except ValueError:
        raise ValueError(f"data directory {url}: unknown protocol {protocol!r}; give a local path, a file:// URL "
                         f"or an fsspec URL such as s3://bucket/prefix") from None


def mirror_dir(url: str) -> Path:
    """The local mirror folder of a remote data directory ``url``."""
    root = Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE).expanduser().absolute()
    return root / MIRRORS_DIR / hashlib.sha1(url.encode()).hexdigest()


@dataclass(frozen=True)
class DataLocation:
    """A data directory: the local folder the stages use and, for a remote URL, where it is mirrored from.

    Attributes:
        local: the folder the stages read and write.
        remote: the remote URL (without a trailing slash); None for a local data directory.
    """

    local: Path
    remote: str | None = None
    _fs: Any = field(default=None, repr=False, compare=False)
    _root: str = field(default="", repr=False, compare=False)  # the remote folder, in the filesystem's terms
    _made: set[str] = field(default_factory=set, repr=False, compare=False)  # remote folders made so far

    @classmethod
    def of(cls, url_or_path: str | os.PathLike) -> DataLocation:
        """The location of a local path, a ``file://`` URL or any fsspec URL.

        Raises:
            ImportError: the URL's fsspec implementation is not installed (names the package).
            ValueError: fsspec does not know the URL's protocol.
        """
        from fsspec.core import split_protocol

        text = os.fspath(url_or_path)
        protocol, path = split_protocol(text)
        if protocol is None or protocol in LOCAL_PROTOCOLS:
            return cls(Path(path))
        url = text.rstrip("/")
        fs = _filesystem_class(protocol, url)()
        return cls(mirror_dir(url), url, fs, fs._strip_protocol(url).rstrip("/"))

    def _relative(self, path: str | os.PathLike) -> str:
        """``path`` (relative to the data directory, or a path under :attr:`local`) as a relative POSIX path."""
        p = Path(path)
        if p.is_absolute():
            try:
                p = p.relative_to(self.local)
            except ValueError:
                raise ValueError(f"{path}: not inside the data directory's folder {self.local}") from None
        rel = p.as_posix()
        return "" if rel == "." else rel

    def _remote_path(self, rel: str) -> str:
        return f"{self._root}/{rel}" if rel else self._root

    def _remote_files(self, rel: str) -> dict[str, int]:
        """Relative path -> size of every remote file at or under ``rel``."""
        try:
            found = self._fs.find(self._remote_path(rel), detail=True)
        except FileNotFoundError:
            return {}
        files = {}
        for path, info in found.items():
            if info.get("type", "file") != "file":
                continue
            size = info.get("size")
            files[posixpath.relpath(path, self._root)] = self._fs.size(path) if size is None else int(size)
        return files

    def _local_files(self, rel: str) -> list[str]:
        """Finished (non-temporary) local files at or under ``rel``, sorted."""
        base = self.local / rel
        if base.is_file():
            return [rel]
        out = []
        for folder, dirs, files in os.walk(base):
            dirs[:] = [d for d in dirs if not d.startswith(TEMP_PREFIXES)]
            prefix = self._relative(folder)
            out += [posixpath.join(prefix, f) for f in files if not f.startswith(TEMP_PREFIXES)]
        return sorted(p for p in out if not is_temporary(p))

    def pull(self, subpaths: Sequence[str | os.PathLike] | None = None) -> int:
        """Download the remote files (all, or those under ``subpaths``) that the mirror lacks.

        A file already in the mirror with the remote's size is skipped; one of another size is
        replaced by the remote's. Each file is downloaded beside the mirror and renamed into
        place, markers last. Does nothing for a local data directory.

        Returns:
            The number of files downloaded.
        """
        if self.remote is None:
            return 0
        self.local.mkdir(parents=True, exist_ok=True)
        todo = {}
        for sub in [""] if subpaths is None else subpaths:
            for rel, size in self._remote_files(self._relative(sub)).items():
                target = self.local / rel
                if not is_temporary(rel) and not (target.is_file() and target.stat().st_size == size):
                    todo[rel] = size
        if not todo:
            return 0
        staging = self.local / STAGING_DIR
        staging.mkdir(parents=True, exist_ok=True)
        for rel in in_finish_order(todo):
            target = self.local / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=staging)
            os.close(fd)
            try:
                self._fs.get_file(self._remote_path(rel), tmp)
                os.replace(tmp, target)
            finally:
                Path(tmp).unlink(missing_ok=True)
        return len(todo)

    def push(self, *subpaths: str | os.PathLike) -> int:
        """Upload the finished files under ``subpaths`` (relative, or paths under :attr:`local`).

        Temporary names are never uploaded, nor files the remote holds with the same size.
        Each file goes to a temporary name beside its target and is then moved into place when
        the filesystem can move files (else it is put in place directly), markers last. Does
        nothing for a local data directory.

        Returns:
            The number of files uploaded.
        """
        if self.remote is None:
            return 0
        todo = []
        for sub in subpaths:
            rel = self._relative(sub)
            files = self._local_files(rel)
            remote = self._remote_files(rel) if files else {}
            todo += [f for f in files if remote.get(f) != (self.local / f).stat().st_size]
        todo = in_finish_order(dict.fromkeys(todo))  # once each, even when subpaths overlap
        for rel in todo:
            self._upload(rel)
        return len(todo)

    def _upload(self, rel: str) -> None:
        target = self._remote_path(rel)
        folder = posixpath.dirname(target)
        if folder not in self._made:
            self._fs.makedirs(folder, exist_ok=True)
            self._made.add(folder)
        source = str(self.local / rel)
        tmp = f"{folder}/{UPLOAD_PREFIX}{uuid.uuid4().hex}-{posixpath.basename(target)}"
        self._fs.put_file(source, tmp)
        try:
            self._fs.mv(tmp, target)
        except NotImplementedError:  # no copy or move on this filesystem: put the file in place
            self._fs.rm_file(tmp)
            self._fs.put_file(source, target)
