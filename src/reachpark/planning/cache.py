"""The reachable-set cache: one ``<key>.npz`` per parameter set in a directory.

The key is the hash of everything that determines a set
(:func:`reachpark.planning.reachable.reachable_params`), so a file is only ever read
for the parameters it was computed for. The cache never makes a run fail:

* a file that cannot be read (cut, empty, not a zip archive, a damaged array, axes
  that do not match the masks, another key inside, parameters that do not hash to
  the key) is logged, removed and the set is recomputed;
* files are written through a unique temporary file renamed into place, so processes
  that compute the same set at once never see each other's partial file (the last
  rename wins; both files are the same set);
* a directory that cannot be written (read-only, not a directory) is logged and the
  run goes on without the cache.
"""

from __future__ import annotations

import logging
import os
import zipfile
from pathlib import Path as FsPath

from reachpark.atomic import atomic_path
from reachpark.config import config_hash
from reachpark.errors import CacheMismatchError, ReachparkError
from reachpark.planning.reachable import ReachableSet

__all__ = ["cache_path", "load_cached", "store_cached"]

logger = logging.getLogger(__name__)

#: Everything reading a damaged ``.npz`` can raise (numpy, zipfile, json, our checks).
_READ_ERRORS = (
    zipfile.BadZipFile,
    EOFError,
    IndexError,
    KeyError,
    ValueError,
    TypeError,
    OSError,
    ReachparkError,
)


def cache_path(directory: str | os.PathLike[str], key: str) -> FsPath:
    """The file of the set with ``key`` in the cache ``directory``."""
    return FsPath(directory) / f"{key}.npz"


def _check(rs: ReachableSet, key: str) -> None:
    shape = (len(rs.x), len(rs.y), len(rs.psi))
    if rs.x.ndim != 1 or rs.y.ndim != 1 or rs.psi.ndim != 1 or min(shape) < 1:
        raise ValueError(f"axes of shapes {rs.x.shape}, {rs.y.shape}, {rs.psi.shape}")
    if rs.reachable.shape != shape or rs.collision_free.shape != shape:
        raise ValueError(
            f"masks of shape {rs.reachable.shape} / {rs.collision_free.shape}, axes {shape}"
        )
    if rs.key != key:
        raise CacheMismatchError(f"key {rs.key}, expected {key}")
    # the key is the hash of the parameters: damaged or edited ones no longer match it
    if not isinstance(rs.params, dict) or config_hash(rs.params) != key:
        raise ValueError(f"parameters that do not hash to the key {key}")
    if not isinstance(rs.stats, dict):
        raise ValueError(f"statistics of type {type(rs.stats).__name__}, expected a mapping")


def load_cached(directory: str | os.PathLike[str], key: str) -> ReachableSet | None:
    """The cached set with ``key``, or None (no file, or a file that cannot be used:
    logged and removed)."""
    path = cache_path(directory, key)
    if not path.is_file():
        return None
    try:
        rs = ReachableSet.load(str(path), expected_key=key)
        _check(rs, key)
    except _READ_ERRORS as exc:
        logger.warning(
            "reachable-set cache %s cannot be read (%s: %s); removed, recomputing",
            path,
            type(exc).__name__,
            str(exc).splitlines()[0] if str(exc) else "",
        )
        try:
            path.unlink(missing_ok=True)
        except OSError as err:
            logger.warning("cannot remove %s (%s)", path, err.strerror)
        return None
    return rs


def store_cached(directory: str | os.PathLike[str], rs: ReachableSet) -> FsPath | None:
    """Write ``rs`` into the cache (atomically); None when the directory is not
    writable (logged: the run goes on without the cache)."""
    path = cache_path(directory, rs.key)
    try:
        with atomic_path(path) as tmp:
            rs.save(str(tmp))
    except OSError as exc:
        logger.warning(
            "reachable-set cache %s not written (%s); running without the cache",
            path,
            exc.strerror or exc,
        )
        return None
    return path
