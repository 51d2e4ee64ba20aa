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
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from reachpark.errors import ConfigError, MissingDependencyError
from reachpark.io import write_text
from reachpark.studies.study import Study, TuneConfig, TuneParameter, parameter_value
from reachpark.studies.sweep import SetStore, as_float, iter_rows
from reachpark.studies.tune_storage import (
    StoredBest,
    default_storage,
    fail_orphans,
    import_optuna,
    load_or_create,
    open_storage,
    session_mark,
    stored_best,
    study_definition,
)
from reachpark.studies.tuned_config import (
    best_config_toml,
    config_toml,
    fixed_config,
    overrides_to_toml,
)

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

        write_text(path, self.to_toml())


def _trial_dict(t: Any) -> dict[str, Any]:
    return {
        "number": t.number,
        "state": t.state.name,
        "value": t.value,
        "params": dict(t.params),
        **{k: v for k, v in t.user_attrs.items()},
    }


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
    optuna = import_optuna()
    t0 = time.perf_counter()
    url = storage if storage is not None else default_storage(study)
    storage_obj = open_storage(optuna, url)
    name = study_name or study.name
    ostudy, n_before = _prepare_study(optuna, study, tune, storage_obj, name, force_new, url)
    store = SetStore(cache_dir)
    metric_names = tuple(dict.fromkeys((*(m for m, _ in tune.weights), "collision_free")))
    interrupted: list[int] = []
    objective = _objective(optuna, study, tune, executor, store, metric_names, interrupted)
    session_mark(ostudy, storage_obj, open_=True)
    try:
        _optimize(ostudy, objective, n_trials, timeout, name if progress else None)
    except KeyboardInterrupt:  # outside a trial's runs (in Optuna's bookkeeping)
        interrupted.append(-1)
        fail_orphans(ostudy, storage_obj, pid=os.getpid())
    finally:
        store.close()
        session_mark(ostudy, storage_obj, open_=False)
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
    probe = load_or_create(optuna, study, storage_obj, name, force_new, url)
    fail_orphans(probe, storage_obj)
    trials0 = probe.get_trials(deepcopy=False)
    n_before = len(trials0)
    # Seeded, offset by the trials already stored, so that a continued study does not
    # repeat its first random trials. When another process is working on the same
    # study right now, a fixed seed would repeat its samples: draw from OS entropy.
    busy = any(t.state.name == "RUNNING" for t in trials0)
    if busy:
        logger.info("study %r has running trials (another process): sampler not seeded", name)
    # (modulo 2**32: Optuna's samplers take 32-bit seeds)
    sampler = _sampler(optuna, tune, None if busy else (tune.seed + n_before) % 2**32)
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
