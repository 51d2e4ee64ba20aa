"""What a study is: its runs (scenario, parameter point, seed), its varied and tuned
parameters and its seeds, as frozen types; :mod:`reachpark.studies.study` reads them
from a study file.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from reachpark._validate import MAX_SEED
from reachpark.config import config_hash, dotted_fields
from reachpark.errors import ConfigError
from reachpark.metric_table import known_metrics
from reachpark.scenario import Scenario, event_parameters

__all__ = [
    "HOLDOUT_SEEDS",
    "KNOWN_METRICS",
    "MAX_VALUES",
    "ParameterSpec",
    "RunSpec",
    "Study",
    "TuneConfig",
    "TuneParameter",
    "default_holdout_seeds",
    "holdout_seed_range",
    "parameter_names",
    "parameter_value",
    "run_key",
    "seeds_text",
]

#: Parameters addressed by name that are not leaves of the scenario tree.
_EXTRA_PARAMETERS = ("disturbance.profile",)


#: Metric names a study may select (the run's, per-stage variants, planning figures).
KNOWN_METRICS: tuple[str, ...] = known_metrics()


#: Values of one varied parameter at most.
MAX_VALUES = 100_000


#: Held-out seeds of a tuning study by default.
HOLDOUT_SEEDS = 25


def parameter_names(scenario: Scenario) -> list[str]:
    """Dotted names a study may vary or override for ``scenario``.

    Every leaf of the scenario tree (:func:`reachpark.config.dotted_fields`) except
    ``seed``, ``source`` and ``name`` plus ``disturbance.profile`` (a profile name).
    """
    names = [
        n
        for n in dotted_fields(scenario)
        if n not in ("seed", "source", "name", "plugins", "events")
    ]
    extra = [*_EXTRA_PARAMETERS, *event_parameters(scenario.events)]
    return names + [n for n in extra if n not in names]


def parameter_value(scenario: Scenario, name: str) -> Any:
    """The value of the dotted parameter ``name`` in ``scenario``
    (``disturbance.profile``: the profile's name)."""
    if name == "disturbance.profile":
        return scenario.disturbance.name
    obj: Any = scenario
    for part in name.split("."):
        if isinstance(obj, tuple) and part.isdigit():  # events.0.t
            obj = obj[int(part)]
            continue
        if isinstance(obj, Mapping):  # a free-form table (controller.params): None if unset
            return obj.get(part)
        obj = getattr(obj, part)
    return obj


def seeds_text(seeds: Sequence[int]) -> str:
    """Seeds as ``"START:STOP"`` when they are consecutive, else comma-separated.

    Examples
    --------
    >>> seeds_text(range(1000, 1025)), seeds_text([3, 1])
    ('1000:1025', '3,1')
    """
    seeds = [int(s) for s in seeds]
    if seeds and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}:{seeds[0] + len(seeds)}"
    return ",".join(map(str, seeds))


def default_holdout_seeds(tuning_seeds: Sequence[int], n: int = HOLDOUT_SEEDS) -> tuple[int, ...]:
    """``n`` consecutive seeds from the first multiple of 1000 above the tuning seeds.

    Examples
    --------
    >>> seeds_text(default_holdout_seeds(range(10)))
    '1000:1025'
    >>> seeds_text(default_holdout_seeds([5, 1999], n=3))
    '2000:2003'
    """
    start = 1000 * (max(tuning_seeds, default=-1) // 1000 + 1)
    return tuple(range(start, start + n))


def holdout_seed_range(
    value: Any, tuning_seeds: Sequence[int], *, where: str = "tune.holdout_seeds"
) -> tuple[int, ...]:
    """Parse held-out seeds ``"START:STOP"`` (STOP excluded) and check that they are
    disjoint from the tuning seeds.

    Raises
    ------
    ConfigError
        Naming ``where``, the value and what was expected.

    Examples
    --------
    >>> holdout_seed_range("1000:1003", range(10))
    (1000, 1001, 1002)
    >>> holdout_seed_range("5:20", range(10))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: tune.holdout_seeds = '5:20': overlaps the tuning seeds ...
    """
    m = re.fullmatch(r"\s*(\d+)\s*:\s*(\d+)\s*", value) if isinstance(value, str) else None
    if m is None or int(m[2]) <= int(m[1]):
        raise ConfigError(
            f'{where} = {value!r}: expected "START:STOP" with integers 0 <= START < STOP '
            "(seeds START to STOP - 1)"
        )
    start, stop = int(m[1]), int(m[2])
    if stop - 1 > MAX_SEED:
        raise ConfigError(f"{where} = {value!r}: expected seeds at most {MAX_SEED}")
    if stop - start > MAX_VALUES:
        raise ConfigError(f"{where} = {value!r}: expected at most {MAX_VALUES} seeds")
    common = sorted(set(range(start, stop)).intersection(tuning_seeds))
    if common:
        raise ConfigError(
            f"{where} = {value!r}: overlaps the tuning seeds ({common[0]} to {common[-1]} "
            f"of {seeds_text(tuning_seeds)}); expected seeds the tuner never used"
        )
    return tuple(range(start, stop))


@dataclass(frozen=True)
class ParameterSpec:
    """One varied parameter of a sweep.

    Attributes
    ----------
    name : str
        Dotted name in the scenario tree (``controller.mpc.horizon``).
    values : tuple
        The values it takes.
    kind : {"grid", "range", "random"}
        How the values were given.
    """

    name: str
    values: tuple[Any, ...]
    kind: str = "grid"

    def __post_init__(self) -> None:
        if not self.values:
            raise ConfigError(f"parameters.{self.name}: no values")


@dataclass(frozen=True)
class TuneParameter:
    """One tuned parameter.

    Attributes
    ----------
    name : str
        Dotted name.
    kind : {"float", "int", "categorical"}
        Optuna distribution.
    low, high : float or None
        Bounds (float and int).
    log : bool
        Log-uniform sampling.
    step : float or None
        Discretisation step (float and int).
    choices : tuple
        Values of a categorical parameter.
    """

    name: str
    kind: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: tuple[Any, ...] = ()

    def contains(self, value: Any) -> bool:
        """Whether ``value`` lies in the search space (used for the baseline trial)."""
        if self.kind == "categorical":
            return value in self.choices
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        assert self.low is not None and self.high is not None
        return self.low <= value <= self.high


@dataclass(frozen=True)
class TuneConfig:
    """The ``[tune]`` section of a study.

    Attributes
    ----------
    parameters : tuple of TuneParameter
        Search space.
    weights : tuple of (metric, weight)
        Per-run cost ``sum(weight * metric)``; the trial's value is its mean over
        scenarios and seeds. Default ``rmse_lat_m + 1.0 * rmse_psi_rad`` (1 rad of
        heading error weighs like 1 m of lateral error).
    failure_penalty : float
        Cost of a run that does not complete (planning or tracking failed, or raised).
    collision_penalty : float
        Added to the cost of a completed run that collides.
    sampler : {"tpe", "random"}
        Optuna sampler.
    seed : int
        Sampler seed (offset by the number of trials already in the study, so a
        continued study does not repeat its first random trials; unseeded when another
        process is running trials of the same study).
    n_startup_trials : int
        Random trials before TPE models the space.
    baseline : bool
        Enqueue the scenario's own values as the first trial of a new study.
    holdout_seeds : tuple of int
        Seeds of the held-out evaluation (:mod:`reachpark.studies.holdout`), disjoint
        from the study's tuning seeds; empty: :func:`default_holdout_seeds`.
    """

    parameters: tuple[TuneParameter, ...]
    weights: tuple[tuple[str, float], ...] = (("rmse_lat_m", 1.0), ("rmse_psi_rad", 1.0))
    failure_penalty: float = 1.0
    collision_penalty: float = 1.0
    sampler: str = "tpe"
    seed: int = 0
    n_startup_trials: int = 10
    baseline: bool = True
    holdout_seeds: tuple[int, ...] = ()


@dataclass(frozen=True)
class RunSpec:
    """One simulation of a sweep (a parameter point and a seed on one scenario).

    Attributes
    ----------
    run_key : str
        Hash of the run's full configuration and seed.
    scenario : str
        Scenario label.
    point : int
        Index of the parameter point.
    params : dict
        The varied parameters' values.
    seed : int
        Disturbance seed.
    config : Scenario or None
        The run's scenario (None when the overrides failed validation).
    error : str
        Why ``config`` is None.
    """

    run_key: str
    scenario: str
    point: int
    params: dict[str, Any]
    seed: int
    config: Scenario | None
    error: str = ""


def run_key(scenario: Scenario, seed: int) -> str:
    """The key of a run: hash of ``config_hash(scenario.to_dict())`` and the seed.

    The scenario's ``source`` (where it was read from) and ``seed`` fields are not part
    of the key, so the key does not depend on the working directory.
    """
    scen = dataclasses.replace(scenario, source="", seed=0)
    return config_hash([config_hash(scen.to_dict()), int(seed)])


@dataclass(frozen=True)
class Study:
    """A validated study.

    Attributes
    ----------
    name, description : str
        Labels.
    path : str
        The study file ("" when built from a mapping).
    scenario_labels : tuple of str
        Label of each scenario (its name, unique within the study).
    scenarios : tuple of Scenario
        The scenarios with the study's fixed overrides applied.
    parameters : tuple of ParameterSpec
        Varied parameters.
    seeds : tuple of int
        Disturbance seeds per point.
    metrics : tuple of str or None
        Selected metrics (None: all).
    mode : {"grid", "zip"}
        How parameter values combine into points.
    overrides : dict
        The fixed overrides (dotted names).
    tune : TuneConfig or None
        The ``[tune]`` section.
    """

    name: str
    scenario_labels: tuple[str, ...]
    scenarios: tuple[Scenario, ...]
    parameters: tuple[ParameterSpec, ...] = ()
    seeds: tuple[int, ...] = (0,)
    metrics: tuple[str, ...] | None = None
    mode: str = "grid"
    overrides: dict[str, Any] = field(default_factory=dict)
    tune: TuneConfig | None = None
    description: str = ""
    path: str = ""

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the varied parameters."""
        return tuple(p.name for p in self.parameters)

    def points(self) -> list[dict[str, Any]]:
        """The parameter points (one dict of dotted-name values each)."""
        if not self.parameters:
            return [{}]
        names = self.parameter_names
        if self.mode == "zip":
            combos = zip(*(p.values for p in self.parameters), strict=True)
        else:
            combos = itertools.product(*(p.values for p in self.parameters))
        return [dict(zip(names, c, strict=True)) for c in combos]

    @property
    def n_points(self) -> int:
        """Number of parameter points (counted, not built)."""
        if not self.parameters:
            return 1
        if self.mode == "zip":
            return len(self.parameters[0].values)
        return math.prod(len(p.values) for p in self.parameters)

    @property
    def n_runs(self) -> int:
        """Number of simulations (scenarios x points x seeds)."""
        return len(self.scenarios) * self.n_points * len(self.seeds)

    def runs(self, points: list[dict[str, Any]] | None = None) -> Iterator[RunSpec]:
        """Every run, scenario by scenario, point by point, seed by seed.

        A point whose overrides fail validation yields runs with ``config=None`` and
        the error message (recorded as failed rows, not raised).
        """
        pts = self.points() if points is None else points
        for label, base in zip(self.scenario_labels, self.scenarios, strict=True):
            for i, point in enumerate(pts):
                try:
                    cfg: Scenario | None = base.with_overrides(point) if point else base
                    err = ""
                except (ConfigError, TypeError, ValueError) as exc:
                    cfg, err = None, f"{type(exc).__name__}: {exc}"
                for seed in self.seeds:
                    if cfg is not None:
                        key = run_key(cfg, seed)
                    else:
                        key = config_hash(
                            [run_key(base, seed), {k: repr(v) for k, v in point.items()}]
                        )
                    yield RunSpec(key, label, i, dict(point), int(seed), cfg, err)
