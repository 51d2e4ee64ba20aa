"""Controller (or any parameter) tuning with Optuna over a study's scenarios and seeds.

The study's ``[tune]`` section names the search space and the objective (see
:mod:`reachpark.studies.study`). Each trial runs every scenario x seed of the study with
the trial's values (and the study's fixed overrides) through the sweep machinery, so
the runs of a trial can execute on any :class:`concurrent.futures.Executor`, and the
reachable set of each lot is computed once for the whole tuning session.

The trial's value is the mean over its runs of the per-run cost::

    cost = sum(weight * metric)                  for a completed run
         + collision_penalty                     if it collided
    cost = failure_penalty                       if it did not complete (or raised)

Studies live in an Optuna storage: by default a SQLite file next to the study file
(``<study>.optuna.db``), so running again continues the same study; an RDB URL
(``postgresql://...``, ``mysql://...``) lets several processes share one study.

Optuna is an optional dependency (the ``study`` extra); it is imported on use.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import logging
import math
import os
import socket
import sqlite3
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from reachpark.errors import ConfigError, MissingDependencyError
from reachpark.studies.study import Study, TuneConfig, TuneParameter, parameter_value
from reachpark.studies.sweep import SetStore, as_float, iter_rows

__all__ = [
    "MissingDependencyError",
    "StoredBest",
    "TuningResult",
    "best_config_toml",
    "config_toml",
    "default_storage",
    "fixed_config",
    "overrides_to_toml",
    "run_cost",
    "run_tuning",
    "stored_best",
    "study_definition",
]

logger = logging.getLogger(__name__)


def _import_optuna():
    try:
        import optuna
    except ImportError:
        raise MissingDependencyError(
            "tuning needs optuna, which is not installed; install the 'study' extra: "
            "pip install 'reachpark[study]'"
        ) from None
    return optuna


def default_storage(study: Study) -> str | None:
    """``sqlite:///<study file without .toml>.optuna.db`` (None: in memory)."""
    if not study.path:
        return None
    p = FsPath(study.path).resolve()
    return f"sqlite:///{p.with_name(p.stem + '.optuna.db')}"


def run_cost(row: Mapping[str, Any], tune: TuneConfig) -> float:
    """The objective's cost of one run (see the module documentation)."""
    if row.get("status") != "completed":
        return float(tune.failure_penalty)
    total = 0.0
    for m, w in tune.weights:
        v = as_float(row.get(m))
        if v is None or not math.isfinite(v):
            return float(tune.failure_penalty)
        total += w * v
    if row.get("collision_free") is False:
        total += tune.collision_penalty
    return total


def _on_step(p: TuneParameter, value: Any) -> bool:
    if p.step is None or p.low is None:
        return True
    k = (float(value) - p.low) / p.step
    return abs(k - round(k)) < 1e-9


def _suggest(trial: Any, p: TuneParameter) -> Any:
    if p.kind == "categorical":
        return trial.suggest_categorical(p.name, list(p.choices))
    if p.kind == "int":
        return trial.suggest_int(
            p.name,
            int(p.low),
            int(p.high),
            step=int(p.step or 1),
            log=p.log,  # type: ignore[arg-type]
        )
    return trial.suggest_float(p.name, p.low, p.high, step=p.step, log=p.log)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class TuningResult:
    """Outcome of a tuning session.

    Attributes
    ----------
    success, status, message
        ``status`` is ``"completed"``, ``"interrupted"`` (Ctrl-C; the best so far) or
        ``"no_complete_trial"``.
    study_name, storage : str
        Where the Optuna study lives (``storage`` None: in memory).
    best_value : float
        Objective of the best trial (NaN without a completed trial).
    best_params : dict
        Its parameters (dotted names).
    best_trial : int
        Its number.
    baseline_value : float
        Objective of the baseline trial (the scenario's own values), NaN if none.
    n_trials : int
        Trials in the study (all sessions).
    n_new : int
        Trials run by this call.
    trials : tuple of dict
        ``number, state, value, params`` and the trial's user attributes per trial.
    stats : dict
        ``wall_s``, ``reachable_sets``.
    optuna_study : optuna.Study
        The study object (for plots).
    fixed : dict
        What every trial shares besides the tuned parameters (:func:`fixed_config`:
        the study's ``plugins`` and fixed overrides); :meth:`to_toml` writes it with
        the best parameters, so that the file reproduces the best trial.
    """

    success: bool
    status: str
    message: str
    study_name: str
    storage: str | None
    best_value: float
    best_params: dict[str, Any]
    best_trial: int
    baseline_value: float
    n_trials: int
    n_new: int
    trials: tuple[dict[str, Any], ...] = ()
    stats: dict[str, Any] = field(default_factory=dict)
    optuna_study: Any = None
    fixed: dict[str, Any] = field(default_factory=dict)

    @property
    def improvement(self) -> float:
        """Relative improvement of the best over the baseline objective (NaN if none)."""
        if not (math.isfinite(self.baseline_value) and self.baseline_value > 0):
            return math.nan
        return 1.0 - self.best_value / self.baseline_value

    def to_toml(self) -> str:
        """The complete configuration of the best trial as TOML (nested tables by dotted
        name): the study's plugins and fixed overrides, then the best parameters.

        ``reachpark simulate SCENARIO --config FILE`` with one of the study's scenarios
        and seeds runs exactly that trial's run (the same run key)."""
        head = [
            f"best trial {self.best_trial} of study {self.study_name!r}: "
            f"objective {self.best_value:.6g}",
        ]
        if math.isfinite(self.baseline_value):
            head.append(
                f"baseline (scenario values) objective {self.baseline_value:.6g}, "
                f"improvement {100 * self.improvement:.1f} %"
            )
        return config_toml({**self.fixed, **self.best_params}, comment="\n".join(head))

    def write_toml(self, path: str | FsPath) -> None:
        """Write :meth:`to_toml` to ``path`` (atomically)."""
        from reachpark.io import write_text

        write_text(path, self.to_toml())


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        import json

        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ConfigError(f"{v!r}: cannot be written as a TOML value")


def fixed_config(study: Study) -> dict[str, Any]:
    """What every trial of ``study`` shares besides its tuned parameters: ``plugins``
    (normalised, :mod:`reachpark.plugins`; only when there are any) and the fixed
    ``[overrides]``, by dotted name."""
    plugins = list(dict.fromkeys(p for s in study.scenarios for p in s.plugins))
    return {**({"plugins": plugins} if plugins else {}), **study.overrides}


def config_toml(config: Mapping[str, Any], *, comment: str = "") -> str:
    """A complete configuration (dotted names, ``plugins``) as a ``--config`` file.

    Examples
    --------
    >>> print(config_toml({"controller.type": "lqr", "controller.lqr.q_lat": 30.0}), end="")
    [controller]
    type = "lqr"
    <BLANKLINE>
    [controller.lqr]
    q_lat = 30.0
    """
    return overrides_to_toml(config, comment=comment)


def overrides_to_toml(overrides: Mapping[str, Any], *, comment: str = "") -> str:
    """Dotted-name overrides as TOML with nested tables.

    ``{"controller.mpc.horizon": 25}`` becomes ``[controller.mpc]`` / ``horizon = 25``,
    which ``reachpark simulate --config FILE`` reads back as the same overrides.
    """
    tables: dict[str, list[tuple[str, Any]]] = {}
    for name, value in overrides.items():
        table, _, key = name.rpartition(".")
        tables.setdefault(table, []).append((key, value))
    lines = [f"# {c}" if c else "#" for c in comment.splitlines()] if comment else []
    for key, value in tables.pop("", []):
        lines.append(f"{key} = {_toml_value(value)}")
    for table in sorted(tables):
        if lines:
            lines.append("")
        lines.append(f"[{table}]")
        for key, value in tables[table]:
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def _trial_dict(t: Any) -> dict[str, Any]:
    return {
        "number": t.number,
        "state": t.state.name,
        "value": t.value,
        "params": dict(t.params),
        **{k: v for k, v in t.user_attrs.items()},
    }


def study_definition(study: Study) -> dict[str, Any]:
    """What a tuning study's trials depend on: the scenarios (with the fixed
    overrides), the seeds, the search space and the objective, and its hash.

    Stored in the Optuna study's user attributes; continuing a study from a file that
    defines another one is refused (its trials would mean something else).
    """
    from reachpark.config import config_hash

    tune = study.tune
    assert tune is not None
    space = {
        p.name: {
            "kind": p.kind,
            "low": p.low,
            "high": p.high,
            "log": p.log,
            "step": p.step,
            "choices": list(p.choices),
        }
        for p in tune.parameters
    }
    body = {
        "scenarios": [
            config_hash(dataclasses.replace(s, source="").to_dict()) for s in study.scenarios
        ],
        "seeds": list(study.seeds),
        "space": space,
        "weights": [list(w) for w in tune.weights],
        "penalties": [tune.failure_penalty, tune.collision_penalty],
    }
    return {"hash": config_hash(body), "parameters": sorted(space)}


def _storage_error(url: str, exc: BaseException) -> ConfigError:
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    if len(first) > 160:
        first = first[:157] + "..."
    return ConfigError(f"storage = {url!r}: cannot open the Optuna storage ({first})")


def _check_sqlite(url: str) -> None:
    """Refuse an SQLite URL whose file cannot hold a database, before SQLAlchemy does
    (with a long traceback)."""
    path = FsPath(url.split(":///", 1)[1].split("?", 1)[0]) if ":///" in url else None
    if path is None or str(path) in ("", ":memory:"):
        return
    if path.is_dir():
        raise ConfigError(f"storage = {url!r}: {path} is a directory")
    if not path.parent.is_dir():
        raise ConfigError(f"storage = {url!r}: no directory {path.parent}")
    if path.is_file() and path.stat().st_size > 0:
        with path.open("rb") as fh:
            if fh.read(16) != b"SQLite format 3\x00":
                raise ConfigError(f"storage = {url!r}: {path} is not an SQLite database")
        _check_optuna_tables(url, path)
    elif not os.access(path.parent, os.W_OK):
        raise ConfigError(f"storage = {url!r}: directory {path.parent} is not writable")


def _check_optuna_tables(url: str, path: FsPath) -> None:
    """Refuse an SQLite database of another application: Optuna would add its tables
    to it (the database is opened read-only to look)."""
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            tables = {
                r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")
            }
        finally:
            con.close()
    except sqlite3.Error as exc:
        raise ConfigError(f"storage = {url!r}: {path}: cannot read the database ({exc})") from None
    if tables and "studies" not in tables:
        raise ConfigError(
            f"storage = {url!r}: {path} is a database of another application (tables "
            f"{', '.join(sorted(tables)[:5])}), not an Optuna storage; refusing to add "
            "Optuna's tables to it: choose another --storage"
        )


def _open_storage(optuna: Any, url: str | None) -> Any:
    """The storage object of a URL (None: in memory); every failure is one line."""
    if url is None:
        return None
    if not isinstance(url, str) or "://" not in url:
        raise ConfigError(f"storage = {url!r}: expected an SQLAlchemy URL such as sqlite:///x.db")
    if url.startswith("sqlite:"):
        _check_sqlite(url)
    try:
        return optuna.storages.RDBStorage(url)
    except (ImportError, ValueError, TypeError, OSError) as exc:
        raise _storage_error(url, exc) from None
    except Exception as exc:  # sqlalchemy.exc.SQLAlchemyError and driver errors
        if type(exc).__module__.split(".")[0] in ("sqlalchemy", "psycopg2", "pymysql", "optuna"):
            raise _storage_error(url, exc) from None
        raise


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _session_key(host: str, pid: int) -> str:
    return f"session {host} {pid}"


def _sessions(ostudy: Any) -> list[tuple[str, int]]:
    """The ``(host, pid)`` of every run working on the study that has not ended (a
    run closes its record when it ends; a killed one cannot)."""
    out = []
    for key, value in ostudy.user_attrs.items():
        parts = key.split(" ")
        if value is not None and len(parts) == 3 and parts[0] == "session" and parts[2].isdigit():
            out.append((parts[1], int(parts[2])))
    return out


def _session(ostudy: Any, storage: Any, *, open_: bool) -> None:
    """Open (before the first trial is asked for) or close this run's record on the
    study: a trial killed before it got its ``host`` and ``pid`` can then still be
    told from one of a live run."""
    if storage is not None:
        value = time.time() if open_ else None
        ostudy.set_user_attr(_session_key(socket.gethostname(), os.getpid()), value)


def _fail_orphans(ostudy: Any, storage: Any, *, pid: int | None = None) -> int:
    """Mark FAIL the RUNNING trials of this machine whose process is gone (a killed
    run), or those of ``pid``; returns how many. A RUNNING trial without ``host`` /
    ``pid`` (killed between Optuna's ask and the objective's first line) is failed
    when no run can still own it: every open run record of the study is of this
    machine and its process is gone."""
    if storage is None:
        return 0
    host = socket.gethostname()
    sessions = _sessions(ostudy)
    nobody = pid is None and all(h == host and not _pid_alive(p) for h, p in sessions)
    n = 0
    for t in ostudy.get_trials(deepcopy=False):
        if t.state.name != "RUNNING":
            continue
        tpid = t.user_attrs.get("pid")
        if "host" not in t.user_attrs and tpid is None:
            orphan = nobody
        elif t.user_attrs.get("host") != host or not isinstance(tpid, int):
            continue
        else:
            orphan = (pid is not None and tpid == pid) or (pid is None and not _pid_alive(tpid))
        if orphan:
            tid = storage.get_trial_id_from_study_id_trial_number(
                storage.get_study_id_from_name(ostudy.study_name), t.number
            )
            storage.set_trial_state_values(tid, state=t.state.__class__.FAIL)
            n += 1
    if n:
        logger.warning("study %r: %d trial(s) of a killed run marked failed", ostudy.study_name, n)
    return n


def _load_or_create(
    optuna: Any, study: Study, storage: Any, name: str, force_new: bool, url: str | None
) -> Any:
    """The Optuna study, checked against the study definition."""
    definition = study_definition(study)
    try:
        probe = optuna.create_study(
            storage=storage, study_name=name, direction="minimize", load_if_exists=True
        )
    except Exception as exc:
        if type(exc).__module__.split(".")[0] in ("sqlalchemy", "optuna"):
            raise _storage_error(str(url), exc) from None
        raise
    trials = probe.get_trials(deepcopy=False)
    stored = probe.user_attrs.get("reachpark_definition")
    if not trials and stored is None:
        return probe
    if stored is None:  # a study of an older version: compare the parameter names
        seen = sorted({k for t in trials for k in t.params})
        stored = {"hash": None, "parameters": seen}
        same = set(seen) <= set(definition["parameters"])
    else:
        same = stored.get("hash") == definition["hash"]
    if same:
        return probe
    if force_new:
        logger.warning("study %r: replaced (--force-new)", name)
        optuna.delete_study(study_name=name, storage=storage)
        return optuna.create_study(storage=storage, study_name=name, direction="minimize")
    raise ConfigError(
        f"study {name!r} in {url or 'memory'}: created from another study definition "
        f"(tunes {', '.join(stored.get('parameters') or []) or 'nothing'}; "
        f"{study.path or study.name} tunes {', '.join(definition['parameters'])}, or its "
        "scenarios, seeds or objective differ); use another --study-name or --force-new"
    )


def run_tuning(
    study: Study,
    n_trials: int,
    storage: str | None = None,
    study_name: str | None = None,
    *,
    executor: cf.Executor | None = None,
    progress: bool = True,
    cache_dir: str | FsPath | None = None,
    timeout: float | None = None,
    force_new: bool = False,
) -> TuningResult:
    """Tune the parameters of a study's ``[tune]`` section with Optuna.

    Parameters
    ----------
    study : Study
        With a ``[tune]`` section; its scenarios, seeds and fixed overrides define each
        trial's runs (its ``[parameters]`` are not used).
    n_trials : int
        Trials to run now (added to those already in the study).
    storage : str, optional
        Optuna storage URL. Default: SQLite next to the study file
        (:func:`default_storage`), or in memory for a study without a file.
    study_name : str, optional
        Default: the study's name. An existing study of that name is continued.
    executor : concurrent.futures.Executor, optional
        Where each trial's runs execute (default: in this process).
    progress : bool
        tqdm bar over the trials.
    cache_dir : path, optional
        Reachable-set cache directory.
    timeout : float, optional
        Stop starting trials after this many seconds.
    force_new : bool
        Replace a stored study of that name created from another study definition
        (default: refuse it, see :func:`study_definition`).

    Returns
    -------
    TuningResult
        ``status`` ``"interrupted"`` after Ctrl-C (the best of the trials completed so
        far; the interrupted trial is recorded as pruned).

    Raises
    ------
    ConfigError
        The study has no ``[tune]`` section, ``n_trials < 1``, the storage cannot be
        opened, or the stored study was created from another study definition.
    MissingDependencyError
        Optuna is not installed.
    """
    tune = study.tune
    if tune is None:
        raise ConfigError(f"{study.path or study.name}: no [tune] section")
    if isinstance(n_trials, bool) or not isinstance(n_trials, int) or n_trials < 1:
        raise ConfigError(f"n_trials = {n_trials!r}: expected an integer >= 1")
    optuna = _import_optuna()
    t0 = time.perf_counter()
    url = storage if storage is not None else default_storage(study)
    storage_obj = _open_storage(optuna, url)
    name = study_name or study.name
    ostudy, n_before = _prepare_study(optuna, study, tune, storage_obj, name, force_new, url)
    store = SetStore(cache_dir)
    metric_names = tuple(dict.fromkeys((*(m for m, _ in tune.weights), "collision_free")))
    interrupted: list[int] = []
    objective = _objective(optuna, study, tune, executor, store, metric_names, interrupted)
    _session(ostudy, storage_obj, open_=True)
    try:
        _optimize(ostudy, objective, n_trials, timeout, name if progress else None)
    except KeyboardInterrupt:  # outside a trial's runs (in Optuna's bookkeeping)
        interrupted.append(-1)
        _fail_orphans(ostudy, storage_obj, pid=os.getpid())
    finally:
        store.close()
        _session(ostudy, storage_obj, open_=False)
    stats = {"wall_s": time.perf_counter() - t0, "reachable_sets": store.stats()}
    res = _tuning_result(ostudy, name, url, n_before, bool(interrupted), stats)
    return dataclasses.replace(res, fixed=fixed_config(study))


def _sampler(optuna: Any, tune: TuneConfig, seed: int | None) -> Any:
    if tune.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    with warnings.catch_warnings():
        # constant_liar (parallel workers avoid one point) is "experimental" in optuna
        warnings.simplefilter("ignore")
        return optuna.samplers.TPESampler(
            seed=seed, n_startup_trials=tune.n_startup_trials, constant_liar=True
        )


def _prepare_study(
    optuna: Any,
    study: Study,
    tune: TuneConfig,
    storage_obj: Any,
    name: str,
    force_new: bool,
    url: str | None,
) -> tuple[Any, int]:
    """The Optuna study with its sampler, and the number of trials it had before;
    a new study records its definition and gets the baseline trial."""
    probe = _load_or_create(optuna, study, storage_obj, name, force_new, url)
    _fail_orphans(probe, storage_obj)
    trials0 = probe.get_trials(deepcopy=False)
    n_before = len(trials0)
    # Seeded, offset by the trials already stored, so that a continued study does not
    # repeat its first random trials. When another process is working on the same
    # study right now, a fixed seed would repeat its samples: draw from OS entropy.
    busy = any(t.state.name == "RUNNING" for t in trials0)
    if busy:
        logger.info("study %r has running trials (another process): sampler not seeded", name)
    sampler = _sampler(optuna, tune, None if busy else tune.seed + n_before)
    if storage_obj is not None:
        ostudy = optuna.load_study(study_name=name, storage=storage_obj, sampler=sampler)
    else:
        ostudy = probe
        ostudy.sampler = sampler
    if n_before == 0:
        ostudy.set_user_attr("reachpark_definition", study_definition(study))
        ostudy.set_user_attr("reachpark_study", study.name)
        ostudy.set_user_attr("scenarios", list(study.scenario_labels))
        ostudy.set_user_attr("seeds", list(study.seeds))
        if tune.baseline:
            _enqueue_baseline(ostudy, study, tune)
    return ostudy, n_before


def _enqueue_baseline(ostudy: Any, study: Study, tune: TuneConfig) -> None:
    base = {p.name: parameter_value(study.scenarios[0], p.name) for p in tune.parameters}
    outside = [
        f"{p.name} = {base[p.name]!r}"
        for p in tune.parameters
        if not (p.contains(base[p.name]) and _on_step(p, base[p.name]))
    ]
    if outside:
        logger.warning(
            "no baseline trial: the scenario's %s outside the search space", ", ".join(outside)
        )
    else:
        ostudy.enqueue_trial(base, user_attrs={"baseline": True})


def _objective(
    optuna: Any,
    study: Study,
    tune: TuneConfig,
    executor: cf.Executor | None,
    store: SetStore,
    metric_names: tuple[str, ...],
    interrupted: list[int],
) -> Callable[[Any], float]:
    """The Optuna objective; a trial interrupted by Ctrl-C is appended to
    ``interrupted``, pruned, and stops the study."""

    def objective(trial: Any) -> float:
        trial.set_user_attr("host", socket.gethostname())
        trial.set_user_attr("pid", os.getpid())
        try:
            return _trial_value(trial, study, tune, executor, store, metric_names)
        except KeyboardInterrupt:
            interrupted.append(trial.number)
            trial.study.stop()
            raise optuna.TrialPruned("interrupted") from None

    return objective


def _trial_value(
    trial: Any,
    study: Study,
    tune: TuneConfig,
    executor: cf.Executor | None,
    store: SetStore,
    metric_names: tuple[str, ...],
) -> float:
    """Run one trial's runs; its value is the mean cost (statistics as user attributes)."""
    params = {p.name: _suggest(trial, p) for p in tune.parameters}
    specs = list(study.runs(points=[params]))
    costs: list[float] = []
    n_err = n_fail = n_coll = 0
    per_scen: dict[str, list[float]] = {}
    sums: dict[str, list[float]] = {m: [] for m, _ in tune.weights}
    for s, row in iter_rows(specs, executor=executor, store=store, metrics=metric_names):
        c = run_cost(row, tune)
        costs.append(c)
        per_scen.setdefault(s.scenario, []).append(c)
        st = row.get("status")
        n_err += st == "error"
        n_fail += st not in ("completed", "error")
        n_coll += row.get("collision_free") is False
        if st == "completed":
            for m, vals in sums.items():
                v = as_float(row.get(m))
                if v is not None and math.isfinite(v):
                    vals.append(v)
        if st == "error":
            logger.warning("trial %d: run raised: %s", trial.number, row.get("message"))
    trial.set_user_attr("n_runs", len(costs))
    trial.set_user_attr("n_errors", n_err)
    trial.set_user_attr("n_failed", n_fail)
    trial.set_user_attr("n_collisions", n_coll)
    for sc, cs in per_scen.items():
        trial.set_user_attr(f"cost[{sc}]", sum(cs) / len(cs))
    for m, vs in sums.items():
        if vs:
            trial.set_user_attr(f"mean[{m}]", sum(vs) / len(vs))
    return sum(costs) / len(costs) if costs else float(tune.failure_penalty)


def _optimize(
    ostudy: Any,
    objective: Callable[[Any], float],
    n_trials: int,
    timeout: float | None,
    bar_name: str | None,
) -> None:
    """``ostudy.optimize`` with a progress bar over the trials (unless ``bar_name`` is
    None)."""
    bar = _trial_bar(n_trials, bar_name) if bar_name is not None else None
    try:
        ostudy.optimize(
            objective,
            n_trials=n_trials,
            timeout=timeout,
            callbacks=[bar[1]] if bar is not None else [],
            catch=(),
            gc_after_trial=False,
        )
    finally:
        if bar is not None:
            bar[0].close()


def _trial_bar(n_trials: int, name: str) -> tuple[Any, Any]:
    """A tqdm bar over the trials and the Optuna callback that advances it."""
    from tqdm import tqdm

    bar = tqdm(total=n_trials, desc=f"tune {name}", unit="trial", dynamic_ncols=True)

    def callback(st: Any, tr: Any) -> None:
        bar.update(1)
        with contextlib.suppress(ValueError):
            bar.set_postfix(best=f"{st.best_value:.5g}", refresh=False)

    return bar, callback


def _tuning_result(
    ostudy: Any,
    name: str,
    url: str | None,
    n_before: int,
    interrupted: bool,
    stats: dict[str, Any],
) -> TuningResult:
    trials = ostudy.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state.name == "COMPLETE"]
    baseline = [t for t in complete if t.user_attrs.get("baseline")]
    common = {
        "study_name": name,
        "storage": url,
        "n_trials": len(trials),
        "n_new": len(trials) - n_before,
        "trials": tuple(map(_trial_dict, trials)),
        "stats": stats,
        "optuna_study": ostudy,
    }
    if not complete:
        return TuningResult(
            success=False,
            status="interrupted" if interrupted else "no_complete_trial",
            message="interrupted before a trial completed" if interrupted else "no trial completed",
            best_value=math.nan,
            best_params={},
            best_trial=-1,
            baseline_value=math.nan,
            **common,
        )
    best = ostudy.best_trial
    base_v = float(baseline[0].value) if baseline else math.nan
    msg = f"best trial {best.number} of {len(trials)}: objective {best.value:.6g}" + (
        f" (baseline {base_v:.6g}, {100 * (1 - best.value / base_v):.1f} % better)"
        if baseline and base_v > 0
        else ""
    )
    return TuningResult(
        success=True,
        status="interrupted" if interrupted else "completed",
        message=f"interrupted; {msg}" if interrupted else msg,
        best_value=float(best.value),
        best_params=dict(best.params),
        best_trial=best.number,
        baseline_value=base_v,
        **common,
    )


@dataclass(frozen=True)
class StoredBest:
    """The best trial of a stored tuning study (what ``reachpark holdout`` evaluates).

    Attributes
    ----------
    params : dict
        The best trial's parameters (dotted names).
    source : str
        Where they come from (the storage URL, or a TOML fragment's path).
    n_trials : int or None
        Completed trials of the study (None: unknown, e.g. from a TOML fragment).
    best_trial : int or None
        Number of the best trial.
    best_value, baseline_value : float
        Tuning objective of the best and of the baseline trial (NaN: unknown).
    """

    params: dict[str, Any]
    source: str
    n_trials: int | None = None
    best_trial: int | None = None
    best_value: float = math.nan
    baseline_value: float = math.nan


def best_config_toml(study: Study, best: StoredBest) -> str:
    """The complete configuration of a stored best trial (:func:`fixed_config` and its
    parameters) as a ``--config`` file, as ``reachpark tune --out`` writes it."""
    head = f"best trial {best.best_trial} of study {study.name!r}: objective {best.best_value:.6g}"
    return config_toml({**fixed_config(study), **best.params}, comment=head)


def _sqlite_file(url: str) -> FsPath | None:
    if not url.startswith("sqlite:") or ":///" not in url:
        return None
    path = url.split(":///", 1)[1].split("?", 1)[0]
    return FsPath(path) if path not in ("", ":memory:") else None


def stored_best(
    study: Study, storage: str | None = None, study_name: str | None = None
) -> StoredBest:
    """The best trial of the tuning study stored for ``study``.

    Parameters
    ----------
    study : Study
        With a ``[tune]`` section.
    storage : str, optional
        Optuna storage URL (default :func:`default_storage`).
    study_name : str, optional
        Default: the study's name.

    Raises
    ------
    ConfigError
        No stored study (or no completed trial), or the stored study was created from
        another study definition (the study file was edited after tuning).
    """
    label = study.path or study.name
    if study.tune is None:
        raise ConfigError(f"{label}: no [tune] section")
    url = storage if storage is not None else default_storage(study)
    if url is None:
        raise ConfigError(f"{label}: a study without a file has no stored tuning study")
    run_hint = f"run 'reachpark tune {label} --trials N' first"
    db = _sqlite_file(url)
    if db is not None and not db.is_file():
        raise ConfigError(f"{label}: no tuning results ({db.name} does not exist); {run_hint}")
    optuna = _import_optuna()
    storage_obj = _open_storage(optuna, url)
    name = study_name or study.name
    try:
        ostudy = optuna.load_study(study_name=name, storage=storage_obj)
    except KeyError:
        raise ConfigError(f"{label}: no tuning study {name!r} in {url}; {run_hint}") from None
    stored = ostudy.user_attrs.get("reachpark_definition") or {}
    if stored.get("hash") != study_definition(study)["hash"]:
        raise ConfigError(
            f"{label}: tuning study {name!r} in {url} was created from another study "
            "definition (the file was edited after tuning); tune again (--force-new)"
        )
    complete = [t for t in ostudy.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    if not complete:
        raise ConfigError(f"{label}: tuning study {name!r} has no completed trial; {run_hint}")
    best = min(complete, key=lambda t: t.value)
    base = [t for t in complete if t.user_attrs.get("baseline")]
    return StoredBest(
        params=dict(best.params),
        source=url,
        n_trials=len(complete),
        best_trial=best.number,
        best_value=float(best.value),
        baseline_value=float(base[0].value) if base else math.nan,
    )
