"""Reachable sets shared with a sweep's workers: computed once in this process, sent as a
cache file (workers on this machine or a shared filesystem) or as a bit-packed copy in the
task (workers on other machines), and loaded at most once per worker process.
"""

from __future__ import annotations

import json
import logging
import tempfile
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.config import config_hash
from reachpark.planning.pipeline import Planner
from reachpark.planning.reachable import ReachableSet
from reachpark.scenario import Scenario

__all__ = ["SetStore", "resolve_set"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class _PackedSet:
    """A reachable set with bit-packed masks (8x smaller to send to remote workers)."""

    key: str
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    reachable: np.ndarray
    collision_free: np.ndarray
    params: str
    stats: str

    @classmethod
    def pack(cls, rs: ReachableSet) -> _PackedSet:
        return cls(
            rs.key,
            rs.x,
            rs.y,
            rs.psi,
            np.packbits(rs.reachable.ravel()),
            np.packbits(rs.collision_free.ravel()),
            json.dumps(rs.params),
            json.dumps(rs.stats),
        )

    def unpack(self) -> ReachableSet:
        shape = (len(self.x), len(self.y), len(self.psi))
        n = int(np.prod(shape))
        return ReachableSet(
            self.x,
            self.y,
            self.psi,
            np.unpackbits(self.reachable, count=n).astype(bool).reshape(shape),
            np.unpackbits(self.collision_free, count=n).astype(bool).reshape(shape),
            json.loads(self.params),
            self.key,
            json.loads(self.stats),
        )


@dataclass(frozen=True)
class _FileSet:
    """A reachable set by cache file (workers on this machine or a shared filesystem)."""

    key: str
    path: str


_WORKER_SETS: OrderedDict[str, ReachableSet] = OrderedDict()


_WORKER_LOCK = threading.Lock()


_WORKER_CACHE_SIZE = 8


def resolve_set(ref: Any) -> ReachableSet | None:
    """The reachable set of a task, loaded at most once per worker process."""
    if ref is None or isinstance(ref, ReachableSet):
        return ref
    with _WORKER_LOCK:
        rs = _WORKER_SETS.get(ref.key)
        if rs is not None:
            _WORKER_SETS.move_to_end(ref.key)
            return rs
    rs = (
        ref.unpack()
        if isinstance(ref, _PackedSet)
        else ReachableSet.load(ref.path, expected_key=ref.key)
    )
    with _WORKER_LOCK:
        _WORKER_SETS[ref.key] = rs
        while len(_WORKER_SETS) > _WORKER_CACHE_SIZE:
            _WORKER_SETS.popitem(last=False)
    return rs


class SetStore:
    """Reachable sets of a sweep, one per lot (``Planner(scenario).key``)."""

    def __init__(self, cache_dir: str | FsPath | None) -> None:
        self.cache_dir = FsPath(cache_dir) if cache_dir is not None else None
        self._keys: dict[str, str] = {}
        self._sets: dict[str, ReachableSet] = {}
        self._errors: dict[str, str] = {}
        self._refs: dict[tuple[str, str], Any] = {}
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self.seconds: dict[str, float] = {}
        self.sources: dict[str, str] = {}

    def lot_key(self, scen: Scenario) -> str:
        """``Planner(scen).key``, memoised on the parameters the key depends on."""
        sub = config_hash([scen.lot, scen.vehicle, scen.planner.clothoid, scen.planner.reachable])
        key = self._keys.get(sub)
        if key is None:
            key = Planner(scen).key
            self._keys[sub] = key
        return key

    def get(self, key: str, scen: Scenario) -> ReachableSet:
        """The set (computed or read from the cache directory on first use)."""
        if key in self._errors:
            raise RuntimeError(self._errors[key])
        rs = self._sets.get(key)
        if rs is None:
            t0 = time.perf_counter()
            try:
                pl = Planner(scen, cache_dir=self.cache_dir)
                rs = pl.reachable_set
            except Exception as exc:
                self._errors[key] = f"reachable set: {type(exc).__name__}: {exc}"
                raise RuntimeError(self._errors[key]) from exc
            self.seconds[key] = time.perf_counter() - t0
            self.sources[key] = pl.rs_source
            logger.info(
                "reachable set %s of %s: %s in %.2f s (|S_cfr| = %d)",
                key,
                scen.name,
                pl.rs_source,
                self.seconds[key],
                rs.n_collision_free,
            )
            self._sets[key] = rs
        return rs

    def ref(self, key: str, scen: Scenario, share: str) -> Any:
        """What a task carries: the set itself, a packed copy, or a file reference."""
        cached = self._refs.get((key, share))
        if cached is not None:
            return cached
        rs = self.get(key, scen)
        if share == "inline":
            ref: Any = rs
        elif share == "object":
            ref = _PackedSet.pack(rs)
        else:
            path = self.cache_dir / f"{key}.npz" if self.cache_dir is not None else None
            if path is None or not path.is_file():
                if self._tmp is None:
                    self._tmp = tempfile.TemporaryDirectory(prefix="reachpark-sweep-")
                path = FsPath(self._tmp.name) / f"{key}.npz"
                rs.save(str(path))
            ref = _FileSet(key, str(path))
        self._refs[(key, share)] = ref
        return ref

    def stats(self) -> dict[str, dict[str, Any]]:
        """Per lot key: seconds to get the set and where it came from."""
        return {
            k: {"seconds": self.seconds[k], "source": self.sources.get(k, "")} for k in self.seconds
        }

    def close(self) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None
