"""Parameter sweeps: every point x seed of a study as an independent simulation.

:func:`run_sweep` runs a :class:`~reachpark.studies.study.Study` on any
:class:`concurrent.futures.Executor` (a local process pool, a Dask
``distributed.Client(...).get_executor()``, or none: in this process), one row per
run. The reachable set of each lot is computed once, in this process, and shared with
the workers (as a cache file the workers load once each, or as a bit-packed copy in the
task when the workers may sit on other machines). Rows are written to a CSV file (or a
Parquet file through a CSV journal) as they arrive, so an interrupted sweep loses no
finished run, and a re-run skips every run already recorded (by ``run_key``).

The pieces live beside this module: :mod:`~reachpark.studies.shared_sets` (the sets
sent to the workers), :mod:`~reachpark.studies.pool` (executors),
:mod:`~reachpark.studies.results_file` (columns, CSV and Parquet) and
:mod:`~reachpark.studies.journal` (row-by-row writing and resuming); their public names
are importable from here as before.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import logging
import math
import socket
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.dataframe import dataframe
from reachpark.errors import ConfigError
from reachpark.io import output_lock
from reachpark.limits import MAX_RUNS, check_runs
from reachpark.scenario import Scenario
from reachpark.simulation import run as _run
from reachpark.simulation.run import METRIC_KEYS
from reachpark.studies.definition import RunSpec, Study
from reachpark.studies.journal import Journal, check_results_file, read_results
from reachpark.studies.pool import InlineExecutor, process_pool, stop_pool, worker_init
from reachpark.studies.results_file import (
    HEAD_COLUMNS,
    LABEL_COLUMNS,
    PLAN_COLUMNS,
    STATUS_COLUMNS,
    TAIL_COLUMNS,
    arrow_table,
    as_float,
    column_order,
    write_results,
)
from reachpark.studies.shared_sets import SetStore, resolve_set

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

_SHARE_MODES = ("auto", "file", "object")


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
        rs = resolve_set(task.rs)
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
        fixed = {*HEAD_COLUMNS, *STATUS_COLUMNS, *TAIL_COLUMNS, *self.parameters}
        return tuple(c for c in self.columns if c not in fixed)

    def column(self, name: str) -> list[Any]:
        """The values of one column, row by row."""
        if name not in self.columns:
            raise ConfigError(f"column {name!r}: not in the results")
        return [r.get(name) for r in self.rows]

    def to_arrow(self):
        """The rows as a :class:`pyarrow.Table`."""
        return arrow_table(self.rows, self.columns)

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


def _share_mode(executor: cf.Executor | None, share: str) -> str:
    if share not in _SHARE_MODES:
        raise ConfigError(f"share = {share!r}: expected one of {', '.join(_SHARE_MODES)}")
    if executor is None or isinstance(executor, InlineExecutor | cf.ThreadPoolExecutor):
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
    ex: cf.Executor = executor if executor is not None else InlineExecutor()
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

    with output_lock(out):
        journal = Journal(FsPath(out), study=study)
        return _run_sweep(
            study, journal, t0, executor, progress, cache_dir, share, retry_errors, max_in_flight
        )


def _todo(
    specs: Sequence[RunSpec], journal: Journal | None, retry_errors: bool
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
    journal: Journal | None,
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
    return new


def _run_sweep(
    study: Study,
    journal: Journal | None,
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
    if journal is not None:  # the file's rows in the study's order (point, seed)
        journal.finish(order=[s.run_key for s in specs])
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
        columns=tuple(column_order(rows, study.parameter_names)),
        out=str(out) if out is not None else None,
        stats=stats,
    )
