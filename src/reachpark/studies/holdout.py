"""Tuned parameters against the scenarios' own on seeds the tuner never used.

A tuning study (:mod:`reachpark.studies.tune`) picks the parameters that minimise its
objective on its tuning seeds; that value is biased low (the best of many trials on
the same disturbance draws). :func:`run_holdout` measures both parameter sets, the
scenarios' own values ("defaults") and the tuned ones, on the study's held-out seeds
(``[tune] holdout_seeds``, disjoint from ``seeds``), through :func:`run_sweep`: the same
scenarios, fixed overrides and objective as the tuning, two parameter points, one row
per run (workers, progress and a resumable results file as for any sweep).

:func:`write_holdout` writes the comparison of several studies (one row per study and
parameter set) as CSV; :func:`read_holdout` reads it back for the report.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.config import flatten
from reachpark.errors import ConfigError
from reachpark.io import write_text
from reachpark.limits import read_input_text
from reachpark.studies.study import (
    ParameterSpec,
    Study,
    default_holdout_seeds,
    parameter_value,
    seeds_text,
)
from reachpark.studies.sweep import as_float, run_sweep
from reachpark.studies.tune import StoredBest, run_cost

__all__ = [
    "HOLDOUT_COLUMNS",
    "HoldoutResult",
    "HoldoutStatus",
    "VariantStats",
    "best_from_toml",
    "holdout_study",
    "objective_text",
    "read_holdout",
    "run_holdout",
    "variant_stats",
    "write_holdout",
]

#: Metrics the held-out runs record (besides those of the study's objective).
_METRICS = (
    "rmse_lat_m",
    "rmse_psi_rad",
    "max_lat_m",
    "final_long_m",
    "final_lat_m",
    "final_psi_rad",
    "collision_free",
)


class HoldoutStatus(StrEnum):
    """Outcome of a held-out evaluation."""

    COMPLETED = "completed"
    #: Some runs raised (they count as failures in the objective).
    COMPLETED_WITH_ERRORS = "completed_with_errors"


@dataclass(frozen=True)
class VariantStats:
    """One parameter set on the held-out seeds (every scenario and seed).

    Attributes
    ----------
    n_runs, n_completed, n_failed, n_errors, n_collisions : int
        Runs; completed; not completed (planning or tracking failed); raised;
        completed with a collision.
    objective : float
        The tuning objective: mean per-run cost (:func:`reachpark.studies.tune.run_cost`).
    rmse_lat_p50_m, rmse_lat_p95_m, rmse_psi_p50_rad, rmse_psi_p95_rad : float
        Median and 95th percentile over the completed runs of the lateral and heading
        RMSE.
    max_lat_m : float
        Largest lateral error of any completed run.
    final_pos_p95_m, final_psi_p95_rad : float
        95th percentile of the final position error (distance of the rear axle from
        the goal) and of the absolute final heading error.
    """

    n_runs: int
    n_completed: int
    n_failed: int
    n_errors: int
    n_collisions: int
    objective: float
    rmse_lat_p50_m: float
    rmse_lat_p95_m: float
    rmse_psi_p50_rad: float
    rmse_psi_p95_rad: float
    max_lat_m: float
    final_pos_p95_m: float
    final_psi_p95_rad: float


def _finite(rows: Sequence[Mapping[str, Any]], key: str) -> list[float]:
    vals = (as_float(r.get(key)) for r in rows)
    return [v for v in vals if v is not None and math.isfinite(v)]


def _quantile(vals: Sequence[float], q: float) -> float:
    return float(np.percentile(vals, q)) if len(vals) else math.nan


def variant_stats(rows: Sequence[Mapping[str, Any]], study: Study) -> VariantStats:
    """Statistics of one parameter set's rows (see :class:`VariantStats`).

    Examples
    --------
    >>> from reachpark.studies.study import TuneConfig
    >>> st = Study("s", ("a",), (None,), tune=TuneConfig(parameters=()))
    >>> rows = [{"status": "completed", "rmse_lat_m": v, "rmse_psi_rad": 0.0,
    ...          "collision_free": True} for v in (0.01, 0.03)]
    >>> s = variant_stats(rows + [{"status": "diverged"}], st)
    >>> s.n_runs, s.n_failed, round(s.objective, 6), s.rmse_lat_p50_m
    (3, 1, 0.346667, 0.02)
    """
    tune = study.tune
    if tune is None:
        raise ConfigError(f"{study.path or study.name}: no [tune] section")
    done = [r for r in rows if r.get("status") == "completed"]
    statuses = [r.get("status") for r in rows]
    pos = [
        math.hypot(lo, la)
        for lo, la in (
            (as_float(r.get("final_long_m")), as_float(r.get("final_lat_m"))) for r in done
        )
        if lo is not None and la is not None
    ]
    lat, psi = _finite(done, "rmse_lat_m"), _finite(done, "rmse_psi_rad")
    maxlat = _finite(done, "max_lat_m")
    return VariantStats(
        n_runs=len(rows),
        n_completed=len(done),
        n_failed=len(rows) - len(done) - statuses.count("error"),
        n_errors=statuses.count("error"),
        n_collisions=sum(r.get("collision_free") is False for r in done),
        objective=float(np.mean([run_cost(r, tune) for r in rows])) if rows else math.nan,
        rmse_lat_p50_m=_quantile(lat, 50),
        rmse_lat_p95_m=_quantile(lat, 95),
        rmse_psi_p50_rad=_quantile(psi, 50),
        rmse_psi_p95_rad=_quantile(psi, 95),
        max_lat_m=max(maxlat) if maxlat else math.nan,
        final_pos_p95_m=_quantile(pos, 95),
        final_psi_p95_rad=_quantile([abs(v) for v in _finite(done, "final_psi_rad")], 95),
    )


@dataclass(frozen=True, eq=False)
class HoldoutResult:
    """Defaults and tuned parameters of one tuning study on its held-out seeds.

    Attributes
    ----------
    success : bool
        No run raised.
    status : HoldoutStatus
    message : str
        One line: the objectives and the change.
    study : str
        The tuning study's name.
    controller : str
        ``controller.type`` of its scenarios.
    profile : str
        Their disturbance profile(s).
    scenarios : tuple of str
    tuning_seeds, holdout_seeds : tuple of int
    best : StoredBest
        The tuned parameters and where they come from (trials, best trial).
    defaults_params : dict
        The scenarios' own values of the tuned parameters.
    defaults, tuned : VariantStats
        The two parameter sets on the held-out seeds.
    objective_terms : str
        The objective in words (:func:`objective_text`).
    n_pairs, n_better : int
        Runs of the same scenario and seed with both parameter sets, and those of them
        where the tuned run cost less (a paired comparison: the same disturbance).
    stats : dict
        The held-out sweep's statistics (:attr:`SweepResult.stats`).
    """

    success: bool
    status: HoldoutStatus
    message: str
    study: str
    controller: str
    profile: str
    scenarios: tuple[str, ...]
    tuning_seeds: tuple[int, ...]
    holdout_seeds: tuple[int, ...]
    best: StoredBest
    defaults_params: dict[str, Any]
    defaults: VariantStats
    tuned: VariantStats
    objective_terms: str = ""
    n_pairs: int = 0
    n_better: int = 0
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def improvement(self) -> float:
        """Relative decrease of the held-out objective, tuned against defaults (NaN if
        the defaults' objective is not positive)."""
        d, t = self.defaults.objective, self.tuned.objective
        return 1.0 - t / d if math.isfinite(d) and d > 0 else math.nan

    def rows(self) -> list[dict[str, Any]]:
        """The comparison as two rows (defaults, tuned) of :data:`HOLDOUT_COLUMNS`."""
        head = {
            "study": self.study,
            "controller": self.controller,
            "profile": self.profile,
            "scenarios": " ".join(self.scenarios),
            "tuning_seeds": seeds_text(self.tuning_seeds),
            "n_tuning_seeds": len(self.tuning_seeds),
            "n_trials": self.best.n_trials,
            "best_trial": self.best.best_trial,
            "tuning_best": self.best.best_value,
            "tuning_baseline": self.best.baseline_value,
            "holdout_seeds": seeds_text(self.holdout_seeds),
            "n_holdout_seeds": len(self.holdout_seeds),
            "objective_terms": self.objective_terms,
            "n_pairs": self.n_pairs,
            "n_better": self.n_better,
        }
        out = []
        for variant, params, st in (
            ("defaults", self.defaults_params, self.defaults),
            ("tuned", self.best.params, self.tuned),
        ):
            row = {**head, "variant": variant, **dataclasses.asdict(st)}
            row["params"] = json.dumps(params, sort_keys=True)
            out.append({c: row.get(c) for c in HOLDOUT_COLUMNS})
        return out


#: Columns of the comparison file, in order.
HOLDOUT_COLUMNS: tuple[str, ...] = (
    "study",
    "controller",
    "variant",
    "profile",
    "scenarios",
    "tuning_seeds",
    "n_tuning_seeds",
    "n_trials",
    "best_trial",
    "tuning_best",
    "tuning_baseline",
    "holdout_seeds",
    "n_holdout_seeds",
    "objective_terms",
    "n_pairs",
    "n_better",
    *(f.name for f in dataclasses.fields(VariantStats)),
    "params",
)


def objective_text(study: Study) -> str:
    """The tuning objective of a study in words.

    Examples
    --------
    >>> from reachpark.studies.study import TuneConfig
    >>> objective_text(Study("s", ("a",), (None,), tune=TuneConfig(parameters=())))
    'mean of 1 rmse_lat_m + 1 rmse_psi_rad; failed run 1, collision +1'
    """
    tune = study.tune
    if tune is None:
        return ""
    terms = " + ".join(f"{w:g} {m}" for m, w in tune.weights)
    return (
        f"mean of {terms}; failed run {tune.failure_penalty:g}, "
        f"collision +{tune.collision_penalty:g}"
    )


def best_from_toml(study: Study, path: str | FsPath) -> StoredBest:
    """Tuned values from a TOML fragment of ``reachpark tune --out`` (every key a tuned
    parameter of ``study``; those it leaves out keep the scenarios' values).

    Raises
    ------
    ConfigError
        Unreadable file, invalid TOML, or a key that is not a tuned parameter.
    """
    import tomllib

    p = FsPath(path)
    try:
        data = tomllib.loads(read_input_text(p))
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{p}: invalid TOML ({exc})") from None
    names = [q.name for q in study.tune.parameters] if study.tune is not None else []
    data.pop("plugins", None)  # the study's own (tune --out writes them)
    params = flatten(data)
    for k, v in list(params.items()):
        if k not in names and k in study.overrides and study.overrides[k] == v:
            del params[k]  # a fixed override of the study, as tune --out writes it
    for k in params:
        if k not in names:
            raise ConfigError(
                f"{p}: {k}: not a tuned parameter of {study.path or study.name} "
                f"(expected {', '.join(names)})"
            )
    if not params:
        raise ConfigError(f"{p}: no parameters (expected those of 'reachpark tune --out')")
    for q in study.tune.parameters if study.tune is not None else ():
        if q.name in params:
            _check_tuned_value(p, q, params[q.name])
    return StoredBest(params=params, source=str(p))


def _check_tuned_value(where: FsPath, q: Any, v: Any) -> None:
    """A tuned value of ``--best``: a finite number of the parameter's type inside its
    tuning range (a value the tuner could not have chosen is no tuning result)."""
    if q.kind == "categorical":
        if v not in q.choices:
            raise ConfigError(f"{where}: {q.name} = {v!r}: expected one of {list(q.choices)!r}")
        return
    ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
    if ok and q.kind == "int":
        ok = float(v).is_integer()
    if not ok:
        what = "an integer" if q.kind == "int" else "a finite number"
        raise ConfigError(f"{where}: {q.name} = {v!r}: expected {what}")
    if not q.contains(v):
        raise ConfigError(
            f"{where}: {q.name} = {v!r}: expected a value of the tuning range "
            f"[{q.low!r}, {q.high!r}] of the study"
        )


def holdout_study(
    study: Study, params: Mapping[str, Any], seeds: Sequence[int] | None = None
) -> Study:
    """The held-out sweep: the study's scenarios on ``seeds`` (default the study's
    ``holdout_seeds``) at two points, the scenarios' own values of ``params``' names
    (point 0) and ``params`` (point 1)."""
    tune = study.tune
    if tune is None:
        raise ConfigError(f"{study.path or study.name}: no [tune] section")
    if seeds is None:
        seeds = tune.holdout_seeds or default_holdout_seeds(study.seeds)
    seeds = tuple(int(s) for s in seeds)
    common = sorted(set(seeds).intersection(study.seeds))
    if not seeds or common:
        raise ConfigError(
            f"holdout seeds = {seeds_text(seeds)!r}: "
            + (
                f"overlap the tuning seeds ({common[0]} to {common[-1]} of "
                f"{seeds_text(study.seeds)}); expected seeds the tuner never used"
                if common
                else "expected at least one seed"
            )
        )
    specs = tuple(
        ParameterSpec(k, (parameter_value(study.scenarios[0], k), v)) for k, v in params.items()
    )
    metrics = tuple(dict.fromkeys((*(m for m, _ in tune.weights), *_METRICS)))
    return dataclasses.replace(
        study,
        name=f"{study.name}-holdout",
        parameters=specs,
        mode="zip",
        seeds=seeds,
        metrics=metrics,
    )


def _paired(rows: Sequence[Mapping[str, Any]], study: Study) -> tuple[int, int]:
    """Pairs of runs (same scenario and seed) and those where the tuned one cost less."""
    assert study.tune is not None
    cost: dict[tuple[Any, Any, Any], float] = {
        (r["scenario"], r["seed"], r["point"]): run_cost(r, study.tune) for r in rows
    }
    pairs = [(k[0], k[1]) for k in cost if k[2] == 0 and (k[0], k[1], 1) in cost]
    better = sum(cost[(sc, sd, 1)] < cost[(sc, sd, 0)] for sc, sd in pairs)
    return len(pairs), better


def run_holdout(
    study: Study,
    best: StoredBest | Mapping[str, Any],
    *,
    seeds: Sequence[int] | None = None,
    executor: cf.Executor | None = None,
    out: str | FsPath | None = None,
    progress: bool = True,
    cache_dir: str | FsPath | None = None,
) -> HoldoutResult:
    """Run the scenarios' own and the tuned parameters on the held-out seeds.

    Parameters
    ----------
    study : Study
        The tuning study (with a ``[tune]`` section).
    best : StoredBest or mapping
        The tuned values (:func:`reachpark.studies.tune.stored_best`,
        :func:`best_from_toml`, or a dict of dotted names).
    seeds : sequence of int, optional
        Held-out seeds (default ``study.tune.holdout_seeds``); refused if they share a
        seed with ``study.seeds``.
    executor, out, progress, cache_dir
        As for :func:`reachpark.studies.run_sweep` (``out``: the runs' results file,
        resumable).

    Returns
    -------
    HoldoutResult

    Raises
    ------
    ConfigError
        No ``[tune]`` section, no tuned value, or seeds that overlap the tuning seeds.
    """
    if not isinstance(best, StoredBest):
        best = StoredBest(dict(best), "parameters")
    if not best.params:
        raise ConfigError(f"{study.path or study.name}: no tuned parameters to evaluate")
    hs = holdout_study(study, best.params, seeds)
    res = run_sweep(hs, executor=executor, out=out, progress=progress, cache_dir=cache_dir)
    defaults = variant_stats([r for r in res.rows if r["point"] == 0], study)
    tuned_st = variant_stats([r for r in res.rows if r["point"] == 1], study)
    n_pairs, n_better = _paired(res.rows, study)
    controllers = dict.fromkeys(s.controller.type for s in study.scenarios)
    profiles = dict.fromkeys(s.disturbance.name for s in study.scenarios)
    change = tuned_st.objective / defaults.objective - 1 if defaults.objective > 0 else math.nan
    msg = (
        f"{study.name} on {len(hs.seeds)} held-out seeds ({seeds_text(hs.seeds)}): objective "
        f"{defaults.objective:.5g} (defaults) -> {tuned_st.objective:.5g} (tuned), "
        f"{100 * change:+.1f} %" + ("" if res.success else f"; {res.message}")
    )
    return HoldoutResult(
        success=res.success,
        status=HoldoutStatus.COMPLETED if res.success else HoldoutStatus.COMPLETED_WITH_ERRORS,
        message=msg,
        study=study.name,
        controller="/".join(controllers),
        profile="/".join(profiles),
        scenarios=tuple(study.scenario_labels),
        tuning_seeds=tuple(study.seeds),
        holdout_seeds=tuple(hs.seeds),
        best=best,
        defaults_params={s.name: s.values[0] for s in hs.parameters},
        defaults=defaults,
        tuned=tuned_st,
        objective_terms=objective_text(study),
        n_pairs=n_pairs,
        n_better=n_better,
        stats=dict(res.stats),
    )


def write_holdout(results: Sequence[HoldoutResult], path: str | FsPath) -> FsPath:
    """Write the comparison (two rows per study) to a ``.csv`` file, atomically."""

    p = FsPath(path)
    if p.suffix.lower() != ".csv":
        raise ConfigError(f"out = {str(p)!r}: expected a .csv file")
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=HOLDOUT_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in results:
        w.writerows(r.rows())
    write_text(p, buf.getvalue(), fsync=True)
    return p


_INT_COLUMNS = frozenset(
    ("n_tuning_seeds", "n_trials", "best_trial", "n_holdout_seeds", "n_pairs", "n_better")
    + tuple(f.name for f in dataclasses.fields(VariantStats) if f.type == "int")
)
_FLOAT_COLUMNS = frozenset(
    ("tuning_best", "tuning_baseline")
    + tuple(f.name for f in dataclasses.fields(VariantStats) if f.type == "float")
)


def _cell(column: str, text: str, where: str) -> Any:
    if column == "params":
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = None
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: params = {text[:40]!r}: expected a JSON object")
        return value
    if column not in _INT_COLUMNS and column not in _FLOAT_COLUMNS:
        return text
    if text == "":
        return None
    try:
        return int(text) if column in _INT_COLUMNS else float(text)
    except ValueError:
        raise ConfigError(f"{where}: {column} = {text[:40]!r}: expected a number") from None


def read_holdout(path: str | FsPath) -> list[dict[str, Any]]:
    """The rows of a comparison file of :func:`write_holdout` (numbers parsed,
    ``params`` as a dict).

    Raises
    ------
    ConfigError
        Unreadable file, missing columns, a bad value, or no row.
    """
    p = FsPath(path)
    try:
        text = read_input_text(p, "MAX_DATA_BYTES")
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{p}: not a UTF-8 text file") from None
    reader = csv.DictReader(io.StringIO(text, newline=""))
    missing = [c for c in HOLDOUT_COLUMNS if c not in (reader.fieldnames or ())]
    if missing:
        raise ConfigError(
            f"{p}: not a comparison file of 'reachpark holdout' (no column "
            f"{', '.join(missing[:3])}{', ...' if len(missing) > 3 else ''})"
        )
    rows = []
    for i, raw in enumerate(reader, start=2):
        if None in raw or any(v is None for v in raw.values()):
            raise ConfigError(f"{p}: line {i}: expected {len(reader.fieldnames or ())} fields")
        rows.append({c: _cell(c, raw[c], f"{p}: line {i}") for c in HOLDOUT_COLUMNS})
    if not rows:
        raise ConfigError(f"{p}: no rows")
    return rows
