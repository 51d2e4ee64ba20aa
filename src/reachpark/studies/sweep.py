"""Parameter sweeps: every point x seed of a study as an independent simulation.

:func:`run_sweep` runs a :class:`~reachpark.studies.study.Study` on any
:class:`concurrent.futures.Executor` (a local process pool, a Dask
``distributed.Client(...).get_executor()``, or none: in this process), one row per
run. The reachable set of each lot is computed once, in this process, and shared with
the workers (as a cache file the workers load once each, or as a bit-packed copy in the
task when the workers may sit on other machines). Rows are written to a CSV file (or a
Parquet file through a CSV journal) as they arrive, so an interrupted sweep loses no
finished run, and a re-run skips every run already recorded (by ``run_key``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import csv
import dataclasses
import io
import json
import logging
import math
import os
import re
import socket
import tempfile
import threading
import time
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.config import config_hash
from reachpark.dataframe import dataframe
from reachpark.errors import ConfigError, OutputError
from reachpark.limits import MAX_RUNS, check_runs, read_input_text
from reachpark.planning.pipeline import Planner
from reachpark.planning.reachable import ReachableSet
from reachpark.scenario import Scenario
from reachpark.simulation import run as _run
from reachpark.simulation.run import METRIC_KEYS
from reachpark.studies.study import KNOWN_METRICS, RunSpec, Study

__all__ = [
    "HEAD_COLUMNS",
    "LABEL_COLUMNS",
    "PLAN_COLUMNS",
    "STATUS_COLUMNS",
    "SetStore",
    "SweepResult",
    "as_float",
    "check_results_file",
    "execute_run",
    "iter_rows",
    "process_pool",
    "read_results",
    "run_sweep",
    "stop_pool",
    "worker_init",
    "write_results",
]

logger = logging.getLogger(__name__)

#: Columns that identify a run (then come the varied parameters).
HEAD_COLUMNS = ("run_key", "scenario", "point", "seed")
#: Outcome columns (then come the metrics, then ``run_wall_s`` and ``run_cpu_s``).
STATUS_COLUMNS = ("status", "success", "message")
_TAIL_COLUMNS = ("run_wall_s", "run_cpu_s")
_STRING_COLUMNS = frozenset(
    (
        "run_key",
        "scenario",
        "status",
        "message",
        "plan_method",
        "controller.type",
        "controller.estimator",
        "disturbance.profile",
    )
)
#: Columns every row carries whatever metrics the study selects: the planning stage
#: that planned the run and whether it is a fallback.
PLAN_COLUMNS = ("plan_method", "plan_fallback")
#: Parameters every row carries, varied or not, so that a results file says what its
#: runs were (a report of it labels them by these).
LABEL_COLUMNS = (
    "controller.type",
    "controller.estimator",
    "disturbance.profile",
    "disturbance.scale",
)
_SHARE_MODES = ("auto", "file", "object")


# ------------------------------------------------------------ shared reachable sets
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


def _resolve_set(ref: Any) -> ReachableSet | None:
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


# ------------------------------------------------------------------- the worker
@dataclass(frozen=True)
class _Task:
    spec: RunSpec
    rs: Any
    metrics: tuple[str, ...] | None
    error: str = ""


def _scalar(v: Any) -> Any:
    if v is None or isinstance(v, bool | int | float | str):
        return v
    if isinstance(v, np.generic):
        return v.item()
    try:
        return json.dumps(v, default=str)
    except (TypeError, ValueError):
        return str(v)


def _label_values(scen: Scenario | None) -> dict[str, Any]:
    """The :data:`LABEL_COLUMNS` of a run's configuration (empty if it has none)."""
    if scen is None:
        return {}
    return {
        "controller.type": scen.controller.type,
        "controller.estimator": scen.controller.estimator,
        "disturbance.profile": scen.disturbance.name,
        "disturbance.scale": scen.disturbance.scale,
    }


def _base_row(spec: RunSpec) -> dict[str, Any]:
    row = {
        "run_key": spec.run_key,
        "scenario": spec.scenario,
        "point": spec.point,
        "seed": spec.seed,
        **{k: _scalar(v) for k, v in spec.params.items()},
    }
    for k, v in _label_values(spec.config).items():
        row.setdefault(k, _scalar(v))
    return row


def _error_row(spec: RunSpec, message: str, metrics: Sequence[str] | None) -> dict[str, Any]:
    row = _base_row(spec)
    row.update(status="error", success=False, message=message)
    for m in dict.fromkeys((*PLAN_COLUMNS, *(metrics or ()))):
        row[m] = None
    row["run_wall_s"] = 0.0
    row["run_cpu_s"] = 0.0
    return row


def execute_run(task: _Task) -> dict[str, Any]:
    """Run one simulation of a sweep and return its row (never raises).

    This is the function the workers execute; it must stay importable at module level.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    spec = task.spec
    row = _base_row(spec)
    metrics: Mapping[str, Any] = {}
    try:
        if task.error:
            raise RuntimeError(task.error)
        if spec.config is None:
            raise ConfigError(spec.error or "invalid configuration")
        rs = _resolve_set(task.rs)
        res = _run.simulate(spec.config, seed=spec.seed, reachable_set=rs)
        row.update(status=str(res.status), success=bool(res.success), message=str(res.message))
        metrics = res.metrics
    except Exception as exc:
        logger.debug("run %s raised", spec.run_key, exc_info=True)
        row.update(status="error", success=False, message=f"{type(exc).__name__}: {exc}")
    if task.metrics is not None:
        for m in dict.fromkeys((*PLAN_COLUMNS, *task.metrics)):
            row[m] = _scalar(metrics.get(m))
    else:
        for m, v in metrics.items():
            if m not in row:
                row[m] = _scalar(v)
    row["run_wall_s"] = time.perf_counter() - t0
    row["run_cpu_s"] = time.process_time() - c0
    return row


class _InlineExecutor(cf.Executor):
    """Runs each task at submission, in this process (``executor=None``)."""

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        fut: cf.Future[Any] = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # pragma: no cover - execute_run never raises
            if isinstance(exc, KeyboardInterrupt):
                raise
            fut.set_exception(exc)
        return fut


# ------------------------------------------------------------------ file output
def _parse_cell(column: str, text: str) -> Any:
    if column in _STRING_COLUMNS:
        return text
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    if re.fullmatch(r"[+-]?\d+", text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def _read_csv(path: FsPath) -> tuple[list[dict[str, Any]], bool]:
    """Rows of a results CSV and whether its end was cut short (an interrupted write).

    Every row written ends with a line terminator, so text after the last newline is
    an incomplete row; a row with fewer fields than the header is dropped too.
    """
    text = read_input_text(path, "MAX_DATA_BYTES")
    cut = not text.endswith("\n")
    if cut:
        text = text[: text.rfind("\n") + 1]
    reader = csv.DictReader(io.StringIO(text, newline=""))
    rows = []
    for raw in reader:
        if not raw.get("run_key") or None in raw or any(v is None for v in raw.values()):
            cut = True
            continue
        rows.append({k: _parse_cell(k, v) for k, v in raw.items()})
    return rows, cut


def _column_order(rows: Iterable[Mapping[str, Any]], parameters: Sequence[str] = ()) -> list[str]:
    seen: dict[str, None] = {}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    fixed = set(HEAD_COLUMNS) | set(STATUS_COLUMNS) | set(_TAIL_COLUMNS)
    params = [p for p in parameters if p in seen] + [
        k for k in seen if k not in fixed and k not in KNOWN_METRICS and k not in parameters
    ]
    known = [m for m in KNOWN_METRICS if m in seen]
    others = [k for k in seen if k not in fixed and k not in params and k not in known]
    return [
        *(c for c in HEAD_COLUMNS if c in seen),
        *params,
        *(c for c in STATUS_COLUMNS if c in seen),
        *known,
        *others,
        *(c for c in _TAIL_COLUMNS if c in seen),
    ]


def _arrow_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]):
    import pyarrow as pa

    arrays = []
    for c in columns:
        vals = [r.get(c) for r in rows]
        try:
            arr = pa.array(vals)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            arr = pa.array([None if v is None else str(v) for v in vals], type=pa.string())
        arrays.append(arr)
    return pa.table(arrays, names=list(columns))


def write_results(rows: Sequence[Mapping[str, Any]], path: str | FsPath) -> None:
    """Write rows to ``path`` (``.csv`` or ``.parquet``), atomically."""
    from reachpark.io import atomic_path

    p = FsPath(path)
    cols = _column_order(rows)
    with atomic_path(p, fsync=True) as tmp:
        if p.suffix.lower() in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            pq.write_table(_arrow_table(rows, cols), tmp)
        else:
            with tmp.open("w", newline="", encoding="utf-8") as fh:
                w = csv.DictWriter(fh, fieldnames=cols)
                w.writeheader()
                w.writerows(rows)


def read_results(path: str | FsPath) -> list[dict[str, Any]]:
    """Rows of a results file (CSV or Parquet, plus a Parquet file's journal)."""
    p = FsPath(path)
    return _Journal(p, readonly=True).rows


def check_results_file(path: str | FsPath, study: Study) -> None:
    """Raise :class:`OutputError` unless ``path`` is missing, empty or a results file
    of ``study`` (read only: nothing is written)."""
    _Journal(FsPath(path), readonly=True, study=study)


def _not_results(path: FsPath, why: str) -> OutputError:
    return OutputError(
        f"{path}: not a results file of 'reachpark sweep' ({why}); refusing to overwrite "
        "it: choose another output"
    )


def _check_header(path: FsPath, columns: Sequence[str]) -> None:
    missing = [c for c in (*HEAD_COLUMNS, *STATUS_COLUMNS) if c not in columns]
    if missing:
        raise _not_results(path, f"no column {', '.join(missing)}")


class _Journal:
    """Results file with per-row flushing (CSV) or a CSV journal (Parquet).

    Opening checks that an existing file is a sweep's results file (else
    :class:`OutputError`: the file is never touched) and keeps one row per run key (the
    last one written; a duplicate is dropped and the file rewritten). With
    ``readonly``, nothing is ever written.
    """

    def __init__(self, out: FsPath, *, readonly: bool = False, study: Study | None = None) -> None:
        suffix = out.suffix.lower()
        if suffix not in (".csv", ".parquet", ".pq"):
            raise ConfigError(f"out = {str(out)!r}: expected a .csv or .parquet file")
        if out.is_dir():
            raise OutputError(f"{out}: is a directory; expected a .csv or .parquet file")
        self.out = out
        self.readonly = readonly
        self.parquet = suffix != ".csv"
        self.csv_path = out.with_name(out.name + ".journal.csv") if self.parquet else out
        self._prows: list[dict[str, Any]] = []
        if self.parquet and out.is_file():
            import pyarrow.parquet as pq

            try:
                table = pq.read_table(out)
            except Exception as exc:
                raise _not_results(out, f"not a readable Parquet file: {exc}") from None
            _check_header(out, table.column_names)
            self._prows = table.to_pylist()
        self._jrows: list[dict[str, Any]] = []
        self._header: list[str] | None = None
        self._fh: Any = None
        self._writer: Any = None
        cut = False
        if self.csv_path.is_file() and self.csv_path.stat().st_size > 0:
            try:
                with self.csv_path.open(newline="", encoding="utf-8") as fh:
                    header = next(csv.reader(fh), [])
                _check_header(self.csv_path, header)
                self._jrows, cut = _read_csv(self.csv_path)
            except (csv.Error, UnicodeDecodeError) as exc:
                raise _not_results(self.csv_path, f"not a readable CSV file: {exc}") from None
        n_p, n_j = len(self._prows), len(self._jrows)
        self._prows = list({r["run_key"]: r for r in self._prows}.values())
        self._jrows = list({r["run_key"]: r for r in self._jrows}.values())
        jkeys = {r["run_key"] for r in self._jrows}
        self._prows = [r for r in self._prows if r["run_key"] not in jkeys]
        if study is not None:
            self._check_study(study)
        if readonly:
            return
        if cut:
            logger.warning("%s: dropped an incomplete last row", self.csv_path)
        if len(self._prows) != n_p:
            logger.warning("%s: removed %d duplicate rows", self.out, n_p - len(self._prows))
            write_results(self._prows, self.out)
        if cut or len(self._jrows) != n_j:
            if len(self._jrows) != n_j:
                logger.warning(
                    "%s: removed %d duplicate rows", self.csv_path, n_j - len(self._jrows)
                )
            self._rewrite()

    def _check_study(self, study: Study) -> None:
        """Refuse a results file with rows that are no runs of ``study``."""
        rows = self.rows
        if not rows:
            return
        keys = {s.run_key for s in study.runs()}
        foreign = [r for r in rows if r["run_key"] not in keys]
        if foreign:
            raise OutputError(
                f"{self.out}: {len(foreign)} of its {len(rows)} rows are no runs of study "
                f"{study.name!r} (another study's results, or the study was edited); "
                "refusing to mix them: choose another output"
            )

    @property
    def rows(self) -> list[dict[str, Any]]:
        return self._prows + self._jrows

    def drop(self, keys: set[str]) -> None:
        """Forget rows by run key (rewrites the files)."""
        if not keys:
            return
        np_, nj = len(self._prows), len(self._jrows)
        self._prows = [r for r in self._prows if r.get("run_key") not in keys]
        self._jrows = [r for r in self._jrows if r.get("run_key") not in keys]
        if len(self._prows) != np_:
            write_results(self._prows, self.out)
        if len(self._jrows) != nj:
            self._rewrite()

    def _rewrite(self) -> None:
        self.close()
        if self._jrows:
            write_results(self._jrows, self.csv_path)
        else:
            self.csv_path.unlink(missing_ok=True)

    def append(self, row: dict[str, Any], parameters: Sequence[str]) -> None:
        self._jrows.append(row)
        if self._fh is None:
            exists = self.csv_path.is_file() and self.csv_path.stat().st_size > 0
            if exists and len(self._jrows) > 1:
                with self.csv_path.open(newline="", encoding="utf-8") as fh:
                    self._header = next(csv.reader(fh), None)
            else:
                self._header = None
        if self._header is None or any(k not in self._header for k in row):
            # New columns (or a new file): rewrite the file with the union header.
            self.close()
            self._header = _column_order(self._jrows, parameters)
            from reachpark.io import atomic_path

            with (
                atomic_path(self.csv_path, fsync=True) as tmp,
                tmp.open("w", newline="", encoding="utf-8") as fh,
            ):
                w = csv.DictWriter(fh, fieldnames=self._header)
                w.writeheader()
                w.writerows(self._jrows)
        else:
            if self._fh is None:
                _trim_cut_row(self.csv_path)
                self._fh = self.csv_path.open("a", newline="", encoding="utf-8")
                self._writer = csv.DictWriter(self._fh, fieldnames=self._header)
            end = os.fstat(self._fh.fileno()).st_size
            try:
                self._writer.writerow(row)
                self._fh.flush()
            except OSError:  # disk full: no part of the row may stay (or complete later)
                with contextlib.suppress(OSError):
                    self._fh.close()
                self._fh = self._writer = None
                with contextlib.suppress(OSError):
                    os.truncate(self.csv_path, end)
                raise

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
            self._writer = None

    def finish(self) -> None:
        """Close; a Parquet output is (re)written and its journal removed."""
        self.close()
        if self.parquet and (self._jrows or not self.out.is_file()):
            by_key = {r["run_key"]: r for r in self._prows}
            by_key.update({r["run_key"]: r for r in self._jrows})
            write_results(list(by_key.values()), self.out)
            self._prows, self._jrows = list(by_key.values()), []
            self.csv_path.unlink(missing_ok=True)


# ---------------------------------------------------------------------- result
@dataclass(frozen=True, eq=False)
class SweepResult:
    """The rows of a sweep.

    Attributes
    ----------
    success : bool
        True when no run raised (failed plans or tracking are data, not errors).
    status : str
        ``"completed"`` or ``"completed_with_errors"``.
    message : str
        One-line summary.
    study : Study
        The study that was run.
    rows : tuple of dict
        One per run, in the study's order: ``run_key, scenario, point, seed``, the
        varied parameters, ``status, success, message``, the metrics, ``run_wall_s`` and
        ``run_cpu_s`` (wall and CPU seconds of the run in its worker).
    columns : tuple of str
        Column order.
    out : str or None
        The results file.
    stats : dict
        ``n_runs``, ``n_new``, ``n_resumed``, ``n_completed``, ``n_failed``,
        ``n_errors``, ``wall_s``, ``runs_per_s`` (new runs), ``reachable_sets``
        (seconds and source per lot key).
    """

    success: bool
    status: str
    message: str
    study: Study
    rows: tuple[dict[str, Any], ...]
    columns: tuple[str, ...]
    out: str | None = None
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of the varied parameters."""
        return self.study.parameter_names

    @property
    def metrics(self) -> tuple[str, ...]:
        """Metric columns present in the rows."""
        fixed = {*HEAD_COLUMNS, *STATUS_COLUMNS, *_TAIL_COLUMNS, *self.parameters}
        return tuple(c for c in self.columns if c not in fixed)

    def column(self, name: str) -> list[Any]:
        """The values of one column, row by row."""
        if name not in self.columns:
            raise ConfigError(f"column {name!r}: not in the results")
        return [r.get(name) for r in self.rows]

    def to_arrow(self):
        """The rows as a :class:`pyarrow.Table`."""
        return _arrow_table(self.rows, self.columns)

    def to_pandas(self):
        """The rows as a :class:`pandas.DataFrame` (needs pandas: the ``dataframe``
        extra), in run order: scenario, point, seed."""
        return dataframe(list(self.rows), columns=list(self.columns))

    to_dataframe = to_pandas

    def write(self, path: str | FsPath) -> None:
        """Write the rows to a ``.csv`` or ``.parquet`` file."""
        write_results(self.rows, path)

    def summary(self, metrics: Sequence[str] | None = None) -> list[dict[str, Any]]:
        """Per scenario and point: the parameters, run counts (``runs``, ``completed``,
        ``failed``, ``errors``, ``fallbacks``: runs planned by a fallback stage) and the
        median and interquartile range over seeds of each metric, over the completed runs
        only (a run that failed, collided or raised would otherwise pull the medians)."""
        ms = (
            list(metrics)
            if metrics is not None
            else [m for m in self.metrics if m in METRIC_KEYS and m != "wall_s"]
        )
        groups: dict[tuple[str, int], list[dict[str, Any]]] = {}
        for r in self.rows:
            groups.setdefault((r["scenario"], r["point"]), []).append(r)
        out = []
        for (scen, point), rows in groups.items():
            entry: dict[str, Any] = {"scenario": scen, "point": point}
            entry.update({p: rows[0].get(p) for p in self.parameters})
            entry["runs"] = len(rows)
            entry["completed"] = sum(r.get("status") == "completed" for r in rows)
            entry["errors"] = sum(r.get("status") == "error" for r in rows)
            entry["failed"] = entry["runs"] - entry["completed"] - entry["errors"]
            entry["fallbacks"] = sum(r.get("plan_fallback") is True for r in rows)
            for m in ms:
                vals = [as_float(r.get(m)) for r in rows if r.get("status") == "completed"]
                vals = [v for v in vals if v is not None and math.isfinite(v)]
                if vals:
                    q1, med, q3 = np.percentile(vals, [25, 50, 75])
                    entry[m] = float(med)
                    entry[f"{m}_iqr"] = float(q3 - q1)
                else:
                    entry[m] = None
                    entry[f"{m}_iqr"] = None
            out.append(entry)
        return out


def as_float(v: Any) -> float | None:
    """A result cell as a float; None for empty, text or non-numeric cells.

    Examples
    --------
    >>> as_float(2), as_float("x"), as_float(None)
    (2.0, None, None)
    """
    if v is None or isinstance(v, str):
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


# ------------------------------------------------------------------------ sweep
#: Thread-count variables of the numerical libraries (OpenMP, OpenBLAS, MKL, numba).
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)


def process_pool(workers: int, *, threads_per_worker: int = 1) -> cf.ProcessPoolExecutor:
    """A local process pool for sweeps that does not oversubscribe the CPUs.

    ``workers`` fresh (spawned) processes whose numerical libraries use
    ``threads_per_worker`` threads each: a simulation is small linear algebra, where
    extra BLAS/OpenMP threads only compete with the other workers. The thread-count
    variables (:data:`THREAD_VARIABLES`) are set in ``os.environ`` where they are not
    set already (the spawned workers inherit them; this process's own libraries are
    initialised and keep their thread counts). As with every spawned pool, a script
    that creates one must guard its entry point with ``if __name__ == "__main__":``.

    Parameters
    ----------
    workers : int
        Number of processes (>= 1).
    threads_per_worker : int
        Threads per process of OpenMP, OpenBLAS, MKL and numba.
    """
    import multiprocessing

    if workers < 1 or threads_per_worker < 1:
        raise ConfigError(
            f"workers = {workers!r}, threads_per_worker = {threads_per_worker!r}: "
            "expected integers >= 1"
        )
    for var in THREAD_VARIABLES:
        os.environ.setdefault(var, str(threads_per_worker))
    return cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=worker_init,
        initargs=(os.getpid(),),
    )


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def worker_init(parent: int) -> None:
    """Initialiser of sweep worker processes: they die with their parent.

    A worker ignores SIGINT (Ctrl-C reaches the whole process group; the parent
    decides what to do with the runs in flight) and exits when ``parent`` dies, even by
    SIGKILL: ``PR_SET_PDEATHSIG`` on Linux, a thread watching the parent elsewhere. The
    multiprocessing resource tracker exits in turn when its last client is gone.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        if libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl")
    except (OSError, AttributeError):
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:  # the parent died before the death signal was set
        os._exit(1)


def stop_pool(executor: cf.Executor) -> None:
    """Stop a process pool now: queued runs cancelled, running workers terminated
    (after Ctrl-C, instead of waiting for the runs in flight)."""
    executor.shutdown(wait=False, cancel_futures=True)
    procs = getattr(executor, "_processes", None) or {}
    for proc in list(procs.values()):
        if proc.is_alive():
            proc.terminate()
    for proc in list(procs.values()):
        proc.join(timeout=5)


def _share_mode(executor: cf.Executor | None, share: str) -> str:
    if share not in _SHARE_MODES:
        raise ConfigError(f"share = {share!r}: expected one of {', '.join(_SHARE_MODES)}")
    if executor is None or isinstance(executor, _InlineExecutor | cf.ThreadPoolExecutor):
        return "inline" if share == "auto" else share
    if share == "auto":
        return "file" if isinstance(executor, cf.ProcessPoolExecutor) else "object"
    return share


def _default_window(executor: cf.Executor) -> int:
    n = getattr(executor, "_max_workers", None)
    if isinstance(n, int) and n > 0:
        return max(4, 4 * n)
    return 256


def _progress_bar(total: int, desc: str, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="run", dynamic_ncols=True, smoothing=0.05)


def iter_rows(
    specs: Sequence[RunSpec],
    *,
    executor: cf.Executor | None,
    store: SetStore,
    metrics: tuple[str, ...] | None,
    share: str = "auto",
    max_in_flight: int | None = None,
) -> Iterator[tuple[RunSpec, dict[str, Any]]]:
    """Submit runs in lot order with a bounded window and yield ``(spec, row)`` as
    they finish (internal; used by :func:`run_sweep` and the tuner)."""
    ex: cf.Executor = executor if executor is not None else _InlineExecutor()
    mode = _share_mode(executor, share)
    # In-process runs finish at submission: yield each one before starting the next.
    window = 1 if executor is None else (max_in_flight or _default_window(ex))
    # Group by lot so each worker's set cache hits; compute each set once, here.
    keyed: list[tuple[str, RunSpec]] = []
    for s in specs:
        k = ""
        if s.config is not None:
            try:
                k = store.lot_key(s.config)
            except Exception as exc:  # the lot itself is invalid: the run's error
                s = dataclasses.replace(s, config=None, error=f"lot: {type(exc).__name__}: {exc}")
        keyed.append((k, s))
    order = {k: i for i, k in enumerate(dict.fromkeys(k for k, _ in keyed))}
    keyed.sort(key=lambda ks: order[ks[0]])
    pending: dict[cf.Future[Any], RunSpec] = {}
    it = iter(keyed)
    exhausted = False
    try:
        while pending or not exhausted:
            while not exhausted and len(pending) < window:
                try:
                    k, s = next(it)
                except StopIteration:
                    exhausted = True
                    break
                if s.config is None:
                    yield s, _error_row(s, s.error or "invalid configuration", metrics)
                    continue
                ref, err = None, ""
                try:
                    ref = store.ref(k, s.config, mode)
                except RuntimeError as exc:
                    err = str(exc)
                task = _Task(s, ref, metrics, err)
                try:
                    fut = ex.submit(execute_run, task)
                except Exception as exc:
                    if isinstance(exc, RuntimeError) and "shutdown" in str(exc):
                        raise
                    yield s, _error_row(s, f"submit: {type(exc).__name__}: {exc}", metrics)
                    continue
                pending[fut] = s
            if not pending:
                continue
            done, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
            for fut in done:
                s = pending.pop(fut)
                try:
                    row = fut.result()
                except Exception as exc:
                    row = _error_row(s, f"worker: {type(exc).__name__}: {exc}", metrics)
                yield s, row
    finally:
        for fut in pending:
            fut.cancel()


def run_sweep(
    study: Study,
    *,
    executor: cf.Executor | None = None,
    out: str | FsPath | None = None,
    progress: bool = True,
    cache_dir: str | FsPath | None = None,
    share: str = "auto",
    retry_errors: bool = False,
    max_in_flight: int | None = None,
    max_runs: int | None = MAX_RUNS,
) -> SweepResult:
    """Run every point x seed of a study.

    Parameters
    ----------
    study : Study
        From :func:`reachpark.studies.load_study`.
    executor : concurrent.futures.Executor, optional
        Where runs execute: a ``ProcessPoolExecutor``, a Dask
        ``distributed.Client(...).get_executor()``, ... Default: in this process.
    out : path, optional
        Results file, ``.csv`` (appended and flushed per row) or ``.parquet`` (through
        a ``<out>.journal.csv`` converted at the end). Runs already in it (by
        ``run_key``) are skipped.
    progress : bool
        Show a tqdm progress bar (rate, ETA) on stderr.
    cache_dir : path, optional
        Reachable-set cache directory (``<key>.npz``), read and written.
    share : {"auto", "file", "object"}
        How workers get the reachable sets: ``"file"`` (a cache file each worker loads
        once; needs a filesystem the workers see), ``"object"`` (a bit-packed copy in
        each task). ``"auto"``: in-process for no executor or threads, file for a
        ``ProcessPoolExecutor``, object otherwise (workers may sit on other machines).
    retry_errors : bool
        Re-run recorded runs whose status is ``"error"`` instead of skipping them.
    max_in_flight : int, optional
        Runs submitted but not finished at most (default 4 per worker).
    max_runs : int or None
        Refuse a study of more runs (default :data:`MAX_RUNS`; None: no limit).

    Returns
    -------
    SweepResult
        One row per run. A run that raises is a row with status ``"error"`` and the
        exception in ``message``; the sweep goes on.

    Raises
    ------
    OutputError
        ``out`` is not a results file of this study (never touched), or another
        process is writing it.
    ConfigError
        The study has more than ``max_runs`` runs (the message gives the estimate).

    Examples
    --------
    >>> from concurrent.futures import ProcessPoolExecutor
    >>> from reachpark.studies import load_study, run_sweep
    >>> study = load_study("examples/sweep_horizon_rate.toml")  # doctest: +SKIP
    >>> with ProcessPoolExecutor(2) as ex:  # doctest: +SKIP
    ...     res = run_sweep(study, executor=ex, out="results.csv")
    """
    t0 = time.perf_counter()
    check_runs(study.n_runs, f"study {study.name!r}", max_runs=max_runs)
    if out is None:
        return _run_sweep(
            study, None, t0, executor, progress, cache_dir, share, retry_errors, max_in_flight
        )
    from reachpark.io import output_lock

    with output_lock(out):
        journal = _Journal(FsPath(out), study=study)
        return _run_sweep(
            study, journal, t0, executor, progress, cache_dir, share, retry_errors, max_in_flight
        )


def _todo(
    specs: Sequence[RunSpec], journal: _Journal | None, retry_errors: bool
) -> tuple[list[RunSpec], dict[str, dict[str, Any]]]:
    """The runs still to do (each key once) and the rows already recorded."""
    previous: dict[str, dict[str, Any]] = {}
    if journal is not None:
        if retry_errors:
            journal.drop({r["run_key"] for r in journal.rows if r.get("status") == "error"})
        previous = {r["run_key"]: r for r in journal.rows}
    todo: list[RunSpec] = []
    queued: set[str] = set()
    for s in specs:
        if s.run_key not in previous and s.run_key not in queued:
            todo.append(s)
            queued.add(s.run_key)
    return todo, previous


def _execute(
    study: Study,
    todo: Sequence[RunSpec],
    journal: _Journal | None,
    store: SetStore,
    *,
    executor: cf.Executor | None,
    progress: bool,
    share: str,
    max_in_flight: int | None,
) -> dict[str, dict[str, Any]]:
    """Run ``todo``, journal each row as it arrives; the new rows by run key."""
    bar = _progress_bar(len(todo), f"sweep {study.name}", progress)
    new: dict[str, dict[str, Any]] = {}
    n_err = 0
    try:
        for _, row in iter_rows(
            todo,
            executor=executor,
            store=store,
            metrics=study.metrics,
            share=share,
            max_in_flight=max_in_flight,
        ):
            new[row["run_key"]] = row
            if journal is not None:
                journal.append(row, study.parameter_names)
            if row.get("status") == "error":
                n_err += 1
                logger.warning(
                    "run %s (%s, point %s, seed %s): %s",
                    row["run_key"],
                    row["scenario"],
                    row["point"],
                    row["seed"],
                    row["message"],
                )
            if bar is not None:
                bar.update(1)
                if n_err:
                    bar.set_postfix(errors=n_err, refresh=False)
    finally:
        if bar is not None:
            bar.close()
        store.close()
        if journal is not None:
            journal.close()
    if journal is not None:
        journal.finish()
    return new


def _run_sweep(
    study: Study,
    journal: _Journal | None,
    t0: float,
    executor: cf.Executor | None,
    progress: bool,
    cache_dir: str | FsPath | None,
    share: str,
    retry_errors: bool,
    max_in_flight: int | None,
) -> SweepResult:
    out = journal.out if journal is not None else None
    specs = list(study.runs())
    todo, previous = _todo(specs, journal, retry_errors)
    n_resumed = sum(1 for s in specs if s.run_key in previous)
    if n_resumed:
        logger.info("%s: %d of %d runs already recorded, skipped", out, n_resumed, len(specs))
    store = SetStore(cache_dir)
    t_runs = time.perf_counter()
    new = _execute(
        study,
        todo,
        journal,
        store,
        executor=executor,
        progress=progress,
        share=share,
        max_in_flight=max_in_flight,
    )
    t_new = time.perf_counter() - t_runs
    rows: list[dict[str, Any]] = []
    for s in specs:
        r = new.get(s.run_key) or previous.get(s.run_key)
        if r is None:  # pragma: no cover - every todo run yields a row
            r = _error_row(s, "no result", study.metrics)
        if r["scenario"] != s.scenario or r["point"] != s.point:
            r = {**r, **_base_row(s)}
        rows.append(r)
    statuses = [r.get("status") for r in rows]
    n_ok = statuses.count("completed")
    n_errors = statuses.count("error")
    n_failed = len(rows) - n_ok - n_errors
    wall = time.perf_counter() - t0
    stats = {
        "n_runs": len(rows),
        "n_new": len(new),
        "n_resumed": n_resumed,
        "n_completed": n_ok,
        "n_failed": n_failed,
        "n_errors": n_errors,
        "wall_s": wall,
        "runs_wall_s": t_new,
        "runs_per_s": len(new) / t_new if new and t_new > 0 else 0.0,
        "reachable_sets": store.stats(),
        "host": socket.gethostname(),
    }
    msg = (
        f"{len(rows)} runs ({len(new)} new, {n_resumed} resumed): {n_ok} completed, "
        f"{n_failed} failed, {n_errors} raised; {wall:.1f} s"
        + (f" ({stats['runs_per_s']:.2f} runs/s)" if new else "")
    )
    return SweepResult(
        success=n_errors == 0,
        status="completed" if n_errors == 0 else "completed_with_errors",
        message=msg,
        study=study,
        rows=tuple(rows),
        columns=tuple(_column_order(rows, study.parameter_names)),
        out=str(out) if out is not None else None,
        stats=stats,
    )


def _trim_cut_row(path: FsPath) -> None:
    """Cut a row that a crash or a full disk left without its line end, before rows are
    appended after it (they would complete it into a line that reads as a run)."""
    size = path.stat().st_size
    with path.open("rb+") as fh:
        start = max(0, size - (1 << 16))
        fh.seek(start)
        tail = fh.read()
        if not tail or tail.endswith(b"\n"):
            return
        cut = tail.rfind(b"\n")
        if cut >= 0:
            fh.truncate(start + cut + 1)
