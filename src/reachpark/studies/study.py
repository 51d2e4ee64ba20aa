"""Study files: batches of simulations over scenarios, parameters and seeds.

A study file is TOML. Its top-level keys:

``name``, ``description``
    Labels (``name`` defaults to the file's stem).
``plugins``
    Modules or ``.py`` files (relative to the study file) that register a controller,
    estimator, disturbance profile or planner of one's own (:mod:`reachpark.plugins`);
    loaded before anything else, and by every worker process.
``scenarios``
    Built-in scenario names (``"7m-bottom"``) or scenario TOML paths (relative to the
    study file), at least one.
``seeds``
    Disturbance seeds per parameter point: a count ``n`` (seeds ``seed_start`` ..
    ``seed_start + n - 1``) or a list of integers. Default 1.
``seed_start``
    First seed when ``seeds`` is a count (default 0).
``metrics``
    Metrics to collect (default: every metric a run reports).
``mode``
    ``"grid"`` (default): every combination of the parameter values; ``"zip"``: the
    i-th values of all parameters together (all parameters must have as many values;
    a value may repeat, a point may not: e.g. each axis varied alone from a base
    point, as ``examples/robustness.toml`` does).
``[overrides]``
    Fixed dotted-name overrides of every scenario (``"planner.reachable.resolution_x"
    = 0.3``); nested tables work too (``[overrides.controller.mpc]``).
``[parameters]``
    Varied parameters by dotted name, each one of::

        "controller.mpc.horizon" = [10, 20, 30]                     # grid values
        "vehicle.max_steer_rate" = {low = 0.3, high = 0.7, num = 5}  # linspace (log: geomspace)
        "controller.mpc.q_lat" = {low = 10, high = 50, step = 10}    # arange incl. high
        "controller.mpc.r_rate" = {low = 0.1, high = 10, samples = 8, seed = 1, log = true}
        "disturbance.profile" = ["mild", "noisy"]

    Integer fields get integer values (rounded, duplicates removed).
``[tune]``
    Optuna tuning (see :mod:`reachpark.studies.tune`): ``sampler`` (``"tpe"`` default,
    ``"random"``), ``seed``, ``n_startup_trials``, ``baseline`` (enqueue the scenario's
    own values as the first trial, default true), ``holdout_seeds`` (``"START:STOP"``:
    the seeds ``reachpark holdout`` evaluates the tuned values on, disjoint from
    ``seeds``; default 25 seeds from the first multiple of 1000 above them, e.g.
    ``"1000:1025"``), ``[tune.parameters]`` with
    ``{low, high[, log][, step][, type]}`` or ``{choices = [...]}`` per dotted name and
    ``[tune.objective]`` with ``weights`` (metric -> weight; default
    ``{rmse_lat_m = 1.0, rmse_psi_rad = 1.0}``), ``failure_penalty`` and
    ``collision_penalty``.

Every error is a :class:`reachpark.errors.ConfigError` naming the file, the key and the
value; a misspelt parameter name lists the closest valid ones.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark._validate import MAX_SEED, check_seed, short_repr
from reachpark.config import check_names, flatten, unknown_name
from reachpark.errors import ConfigError
from reachpark.limits import read_input_text
from reachpark.plugins import load_plugins
from reachpark.scenario import Scenario, load_scenario, with_plugins
from reachpark.simulation.config import DEPRECATED_PROFILES, DISTURBANCE_PROFILES
from reachpark.studies.definition import (
    HOLDOUT_SEEDS,
    KNOWN_METRICS,
    MAX_VALUES,
    ParameterSpec,
    RunSpec,
    Study,
    TuneConfig,
    TuneParameter,
    default_holdout_seeds,
    holdout_seed_range,
    parameter_names,
    parameter_value,
    run_key,
    seeds_text,
)

__all__ = [
    "HOLDOUT_SEEDS",
    "KNOWN_METRICS",
    "ParameterSpec",
    "RunSpec",
    "Study",
    "TuneConfig",
    "TuneParameter",
    "default_holdout_seeds",
    "holdout_seed_range",
    "load_study",
    "parameter_names",
    "parameter_value",
    "run_key",
    "seeds_text",
    "study_from_mapping",
]


_TOP_KEYS = (
    "name",
    "plugins",
    "description",
    "scenarios",
    "seeds",
    "seed_start",
    "metrics",
    "mode",
    "overrides",
    "parameters",
    "tune",
)
_SPEC_KEYS = ("values", "low", "high", "num", "step", "samples", "seed", "log")
_TUNE_KEYS = (
    "parameters",
    "objective",
    "sampler",
    "seed",
    "n_startup_trials",
    "baseline",
    "holdout_seeds",
)
_TUNE_PARAM_KEYS = ("low", "high", "log", "step", "type", "choices")
_OBJECTIVE_KEYS = ("weights", "failure_penalty", "collision_penalty")
_SAMPLERS = ("tpe", "random")


def _closest(name: str, choices: list[str] | tuple[str, ...]) -> str:
    """``did you mean ...?`` (or the valid names) for the unknown key ``name``."""
    return str(unknown_name(name, choices)).split("; ", 1)[1]


def _is_int_field(scenario: Scenario, name: str) -> bool:
    v = parameter_value(scenario, name)
    return isinstance(v, int) and not isinstance(v, bool)


def _clean_float(v: float) -> float:
    """Round away float noise of ranges (``0.30000000000000004`` -> ``0.3``)."""
    return float(f"{v:.12g}")


# --------------------------------------------------------------------- loading
def _is_table(scenario: Scenario, name: str) -> bool:
    try:
        return isinstance(parameter_value(scenario, name), Mapping)
    except AttributeError:  # below an optional section that is not set
        return False


class _Leaves:
    """The dotted names that are values, not tables, in a study's sections: the
    parameters, and the keys of free-form tables (``controller.params.k_lat``)."""

    def __init__(self, valid: list[str], scenario: Scenario) -> None:
        self.valid = set(valid)
        self.tables = {n for n in valid if _is_table(scenario, n)}

    def __contains__(self, name: object) -> bool:
        return name in self.valid or str(name).rpartition(".")[0] in self.tables


def _check_name(label: str, section: str, name: str, valid: list[str], scenario: Scenario) -> None:
    if name in ("seed", "source", "name"):
        raise ConfigError(
            f"{label}: {section}.{name}: cannot be set here; use the study's 'seeds' for "
            "disturbance seeds"
            if name == "seed"
            else f"{label}: {section}.{name}: not a parameter of the run"
        )
    if name not in valid:
        try:
            check_names(scenario, [name])
        except ConfigError as exc:
            raise ConfigError(f"{label}: {section}: {exc}") from None
        if isinstance(parameter_value(scenario, name.rsplit(".", 1)[0]), Mapping):
            return  # a key of a free-form table (controller.params.k_lat)
        raise ConfigError(f"{label}: {section}.{name}: not a parameter of the run")


def _num(label: str, where: str, value: Any, *, integer: bool = False) -> float:
    ok = not isinstance(value, bool) and isinstance(value, int | float)
    if ok and integer:
        ok = float(value).is_integer()
    if not ok or not math.isfinite(float(value)):
        what = "an integer" if integer else "a finite number"
        raise ConfigError(f"{label}: {where} = {value!r}: expected {what}")
    return float(value)


def _seed(label: str, where: str, value: Any, *, maximum: int = MAX_SEED) -> int:
    """A seed of the study file: an exact integer in ``0 .. maximum``."""
    try:
        return check_seed("", where, value, maximum=maximum)
    except ConfigError:
        raise ConfigError(
            f"{label}: {where} = {short_repr(value)}: expected an integer seed from 0 to {maximum}"
        ) from None


def _range_values(
    label: str, where: str, spec: Mapping[str, Any], is_int: bool
) -> tuple[list[Any], str]:
    """The values of a range spec ``{low, high, num | step | samples[, seed][, log]}``."""
    for k in ("low", "high"):
        if k not in spec:
            raise ConfigError(f"{label}: {where} = {dict(spec)!r}: missing '{k}'")
    lo = _num(label, f"{where}.low", spec["low"])
    hi = _num(label, f"{where}.high", spec["high"])
    if hi < lo:
        raise ConfigError(f"{label}: {where} = {dict(spec)!r}: expected low <= high")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise ConfigError(f"{label}: {where}.log = {log!r}: expected true or false")
    if log and lo <= 0:
        raise ConfigError(f"{label}: {where}.low = {spec['low']!r}: log needs low > 0")
    how = [k for k in ("num", "step", "samples") if k in spec]
    if len(how) != 1:
        raise ConfigError(
            f"{label}: {where} = {dict(spec)!r}: give exactly one of 'num' (evenly "
            "spaced), 'step' (a step) or 'samples' (random)"
        )
    if "seed" in spec and how[0] != "samples":
        raise ConfigError(f"{label}: {where}.seed: only with 'samples'")
    if how[0] == "num":
        n = int(_num(label, f"{where}.num", spec["num"], integer=True))
        if not 1 <= n <= MAX_VALUES:
            raise ConfigError(f"{label}: {where}.num = {spec['num']!r}: expected 1 to {MAX_VALUES}")
        arr = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
        kind = "range"
    elif how[0] == "step":
        if log:
            raise ConfigError(f"{label}: {where}: 'log' does not combine with 'step'")
        st = _num(label, f"{where}.step", spec["step"])
        if st <= 0:
            raise ConfigError(f"{label}: {where}.step = {spec['step']!r}: expected > 0")
        n = int(math.floor((hi - lo) / st + 1e-9)) + 1
        if n > MAX_VALUES:
            raise ConfigError(f"{label}: {where}.step = {st!r}: {n} values, too many")
        arr = lo + st * np.arange(n)
        kind = "range"
    else:
        n = int(_num(label, f"{where}.samples", spec["samples"], integer=True))
        if not 1 <= n <= MAX_VALUES:
            raise ConfigError(
                f"{label}: {where}.samples = {spec['samples']!r}: expected 1 to {MAX_VALUES}"
            )
        seed = _seed(label, f"{where}.seed", spec.get("seed", 0))
        rng = np.random.default_rng(seed)
        if log:
            arr = np.exp(rng.uniform(math.log(lo), math.log(hi), n))
        else:
            arr = rng.uniform(lo, hi, n)
        kind = "random"
    if is_int:
        values = list(dict.fromkeys(int(round(v)) for v in arr))
    else:
        values = [_clean_float(float(v)) for v in arr]
    return values, kind


def _spec_values(
    label: str, name: str, spec: Any, is_int: bool, repeats: bool = False
) -> tuple[tuple[Any, ...], str]:
    """The values of one varied parameter; ``repeats``: a value may come more than once
    (mode "zip", whose points must differ instead)."""
    where = f"parameters.{name}"
    if isinstance(spec, list):
        values, kind = list(spec), "grid"
    elif isinstance(spec, Mapping):
        unknown = [k for k in spec if k not in _SPEC_KEYS]
        if unknown:
            raise ConfigError(
                f"{label}: {where}.{unknown[0]}: unknown key; {_closest(unknown[0], _SPEC_KEYS)}"
            )
        if "values" in spec:
            if len(spec) > 1 or not isinstance(spec["values"], list):
                raise ConfigError(
                    f"{label}: {where} = {dict(spec)!r}: 'values' takes a list and no other key"
                )
            values, kind = list(spec["values"]), "grid"
        else:
            values, kind = _range_values(label, where, spec, is_int)
    else:
        raise ConfigError(
            f"{label}: {where} = {spec!r}: expected a list of values or a table "
            "{low, high, num | step | samples}; fixed values belong in [overrides]"
        )
    if not values:
        raise ConfigError(f"{label}: {where} = {spec!r}: no values")
    for v in values:
        if isinstance(v, Mapping):
            raise ConfigError(f"{label}: {where} = {spec!r}: values must be scalars or lists")
    if not repeats and len({repr(v) for v in values}) != len(values):
        raise ConfigError(f"{label}: {where} = {spec!r}: duplicate values")
    return tuple(values), kind


def _tune_parameter(label: str, name: str, spec: Any, base: Scenario) -> TuneParameter:
    """One entry of ``[tune.parameters]``: ``{low, high[, log][, step][, type]}`` or
    ``{choices = [...]}``."""
    where = f"tune.parameters.{name}"
    if not isinstance(spec, Mapping):
        raise ConfigError(
            f"{label}: {where} = {spec!r}: expected a table {{low, high[, log][, step]}} "
            "or {choices = [...]}"
        )
    for k in spec:
        if k not in _TUNE_PARAM_KEYS:
            raise ConfigError(f"{label}: {where}.{k}: unknown key; {_closest(k, _TUNE_PARAM_KEYS)}")
    if "choices" in spec:
        ch = spec["choices"]
        if not isinstance(ch, list) or not ch or len(spec) > 1 + ("type" in spec):
            raise ConfigError(
                f"{label}: {where} = {dict(spec)!r}: 'choices' takes a non-empty list and no bounds"
            )
        return TuneParameter(name, "categorical", choices=tuple(ch))
    for k in ("low", "high"):
        if k not in spec:
            raise ConfigError(f"{label}: {where} = {dict(spec)!r}: missing '{k}'")
    kind = spec.get("type", "int" if _is_int_field(base, name) else "float")
    if kind not in ("float", "int"):
        raise ConfigError(f"{label}: {where}.type = {kind!r}: expected 'float' or 'int'")
    lo = _num(label, f"{where}.low", spec["low"], integer=kind == "int")
    hi = _num(label, f"{where}.high", spec["high"], integer=kind == "int")
    if hi <= lo:
        raise ConfigError(f"{label}: {where} = {dict(spec)!r}: expected low < high")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise ConfigError(f"{label}: {where}.log = {log!r}: expected true or false")
    if log and lo <= 0:
        raise ConfigError(f"{label}: {where}.low = {spec['low']!r}: log needs low > 0")
    step = spec.get("step")
    if step is not None:
        step = _num(label, f"{where}.step", step, integer=kind == "int")
        if step <= 0 or log:
            raise ConfigError(
                f"{label}: {where}.step = {spec['step']!r}: expected > 0 and no 'log'"
            )
    return TuneParameter(name, kind, lo, hi, log, step)


def _objective_section(label: str, obj: Any) -> dict[str, Any]:
    """``[tune.objective]`` as keyword arguments of :class:`TuneConfig`."""
    if not isinstance(obj, Mapping):
        raise ConfigError(f"{label}: tune.objective = {obj!r}: expected a table")
    for k in obj:
        if k not in _OBJECTIVE_KEYS:
            raise ConfigError(
                f"{label}: tune.objective.{k}: unknown key; {_closest(k, _OBJECTIVE_KEYS)}"
            )
    out: dict[str, Any] = {}
    if "weights" in obj:
        w = obj["weights"]
        if not isinstance(w, Mapping) or not w:
            raise ConfigError(
                f"{label}: tune.objective.weights = {w!r}: expected a table metric = weight"
            )
        for m, v in w.items():
            if m not in KNOWN_METRICS:
                raise ConfigError(
                    f"{label}: tune.objective.weights.{m}: unknown metric; "
                    f"{_closest(m, KNOWN_METRICS)}"
                )
            if _num(label, f"tune.objective.weights.{m}", v) < 0:
                raise ConfigError(
                    f"{label}: tune.objective.weights.{m} = {v!r}: expected a weight >= 0 "
                    "(the objective is minimised: a negative weight rewards a worse metric)"
                )
        if not any(float(v) > 0 for v in w.values()):
            raise ConfigError(
                f"{label}: tune.objective.weights = {dict(w)!r}: expected at least one "
                "weight > 0 (with every weight 0 each trial costs the same)"
            )
        out["weights"] = tuple((str(m), float(v)) for m, v in w.items())
    for k in ("failure_penalty", "collision_penalty"):
        if k in obj:
            out[k] = _num(label, f"tune.objective.{k}", obj[k])
            if out[k] < 0:
                raise ConfigError(f"{label}: tune.objective.{k} = {obj[k]!r}: expected >= 0")
    return out


def _tune_section(
    label: str, data: Any, valid: list[str], base: Scenario, seeds: tuple[int, ...]
) -> TuneConfig:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{label}: tune = {data!r}: expected a table")
    for k in data:
        if k not in _TUNE_KEYS:
            raise ConfigError(f"{label}: tune.{k}: unknown key; {_closest(k, _TUNE_KEYS)}")
    params_tbl = data.get("parameters")
    if not isinstance(params_tbl, Mapping) or not params_tbl:
        raise ConfigError(f"{label}: tune.parameters: expected a table of at least one parameter")
    params: list[TuneParameter] = []
    for name, spec in flatten(params_tbl, _Leaves(valid, base)).items():
        _check_name(label, "tune.parameters", name, valid, base)
        params.append(_tune_parameter(label, name, spec, base))
    objective = _objective_section(label, data.get("objective", {}))
    sampler = data.get("sampler", "tpe")
    if sampler not in _SAMPLERS:
        raise ConfigError(
            f"{label}: tune.sampler = {sampler!r}: expected one of "
            f"{', '.join(map(repr, _SAMPLERS))}"
        )
    # Optuna's samplers take seeds of numpy's RandomState: 32 bits
    seed = _seed(label, "tune.seed", data.get("seed", 0), maximum=2**32 - 1)
    nst = int(_num(label, "tune.n_startup_trials", data.get("n_startup_trials", 10), integer=True))
    if nst < 0:
        raise ConfigError(f"{label}: tune.n_startup_trials = {nst!r}: expected >= 0")
    baseline = data.get("baseline", True)
    if not isinstance(baseline, bool):
        raise ConfigError(f"{label}: tune.baseline = {baseline!r}: expected true or false")
    if "holdout_seeds" in data:
        try:
            holdout = holdout_seed_range(data["holdout_seeds"], seeds)
        except ConfigError as exc:
            raise ConfigError(f"{label}: {exc}") from None
    else:
        holdout = default_holdout_seeds(seeds)
    return TuneConfig(
        parameters=tuple(params),
        sampler=sampler,
        seed=seed,
        n_startup_trials=nst,
        baseline=baseline,
        holdout_seeds=holdout,
        **objective,
    )


def _labels(label: str, data: Mapping[str, Any], source: str) -> tuple[str, str]:
    """The study's ``name`` and ``description``."""
    for k in data:
        if k not in _TOP_KEYS:
            raise ConfigError(f"{label}: {k}: unknown key; {_closest(k, _TOP_KEYS)}")
    name = data.get("name", FsPath(source).stem if source else "study")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{label}: name = {name!r}: expected a non-empty string")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise ConfigError(f"{label}: description = {desc!r}: expected a string")
    return name, desc


def _load_scenarios(label: str, scen_names: Any, base: FsPath) -> tuple[list[str], list[Scenario]]:
    """The ``scenarios`` list loaded, with a label unique within the study each."""
    if isinstance(scen_names, str):
        scen_names = [scen_names]
    if not isinstance(scen_names, list) or not scen_names:
        raise ConfigError(
            f"{label}: scenarios = {scen_names!r}: expected a list of scenario names or TOML paths"
        )
    labels: list[str] = []
    scenarios: list[Scenario] = []
    for i, s in enumerate(scen_names):
        if not isinstance(s, str):
            raise ConfigError(f"{label}: scenarios[{i}] = {s!r}: expected a string")
        ref: str | FsPath = s
        if s.endswith(".toml") or "/" in s:
            p = FsPath(s)
            ref = p if p.is_absolute() else base / p
        try:
            scen = load_scenario(ref)
        except ConfigError as exc:
            raise ConfigError(f"{label}: scenarios[{i}] = {s!r}: {exc}") from None
        lab = scen.name if scen.name and scen.name != "custom" else s
        if lab in labels:
            lab = s
        if lab in labels:
            raise ConfigError(f"{label}: scenarios: {s!r} is listed twice")
        labels.append(lab)
        scenarios.append(scen)
    return labels, scenarios


def _check_zip(label: str, params: Sequence[ParameterSpec]) -> None:
    """Mode "zip": every parameter has as many values, and no point comes twice."""
    if len({len(p.values) for p in params}) > 1:
        lens = {p.name: len(p.values) for p in params}
        raise ConfigError(f"{label}: mode = 'zip': every parameter needs as many values ({lens})")
    seen: dict[str, int] = {}
    for i, point in enumerate(zip(*(p.values for p in params), strict=True)):
        j = seen.setdefault(repr(point), i)
        if j != i:
            raise ConfigError(
                f"{label}: mode = 'zip': point {i} {point!r} repeats point {j}: "
                "expected distinct points"
            )


def _parameters_section(
    label: str,
    par_tbl: Any,
    valid: list[str],
    overrides: Mapping[str, Any],
    base: Scenario,
    mode: str = "grid",
) -> tuple[ParameterSpec, ...]:
    if not isinstance(par_tbl, Mapping):
        raise ConfigError(f"{label}: parameters = {par_tbl!r}: expected a table")
    params: list[ParameterSpec] = []
    for key, spec in flatten(par_tbl, _Leaves(valid, base)).items():
        _check_name(label, "parameters", key, valid, base)
        if key in overrides:
            raise ConfigError(f"{label}: parameters.{key}: also set in [overrides]")
        values, kind = _spec_values(label, key, spec, _is_int_field(base, key), mode == "zip")
        if key == "disturbance.profile":
            for v in values:
                if v not in DISTURBANCE_PROFILES and v not in DEPRECATED_PROFILES:
                    raise ConfigError(
                        f"{label}: parameters.{key} = {v!r}: {DISTURBANCE_PROFILES.expected()}"
                    )
        params.append(ParameterSpec(key, values, kind))
    return tuple(params)


def _seeds(label: str, data: Mapping[str, Any]) -> tuple[int, ...]:
    seeds_raw = data.get("seeds", 1)
    start = _seed(label, "seed_start", data.get("seed_start", 0))
    if isinstance(seeds_raw, list):
        if not seeds_raw or "seed_start" in data:
            raise ConfigError(
                f"{label}: seeds = {seeds_raw!r}: expected a non-empty list (without seed_start)"
            )
        seeds = tuple(_seed(label, f"seeds[{i}]", s) for i, s in enumerate(seeds_raw))
        if len(set(seeds)) != len(seeds):
            raise ConfigError(f"{label}: seeds = {seeds_raw!r}: duplicate seeds")
        return seeds
    n = _num(label, "seeds", seeds_raw, integer=True)
    if not 1 <= n <= MAX_VALUES:
        raise ConfigError(f"{label}: seeds = {seeds_raw!r}: expected 1 to {MAX_VALUES}")
    if start + int(n) - 1 > MAX_SEED:
        raise ConfigError(
            f"{label}: seed_start = {start}: with {int(n)} seeds the last is above the "
            f"largest seed {MAX_SEED}"
        )
    return tuple(range(start, start + int(n)))


def _metrics(label: str, metrics: Any) -> tuple[str, ...] | None:
    if metrics is None:
        return None
    if not isinstance(metrics, list) or not metrics:
        raise ConfigError(f"{label}: metrics = {metrics!r}: expected a list of metric names")
    for i, m in enumerate(metrics):
        if m not in KNOWN_METRICS:
            raise ConfigError(
                f"{label}: metrics[{i}] = {m!r}: unknown metric; {_closest(str(m), KNOWN_METRICS)}"
            )
    return tuple(dict.fromkeys(metrics))


def _plugins(label: str, specs: Any, base: FsPath, extra: Sequence[str]) -> tuple[str, ...]:
    """Load the study's ``plugins`` (and ``extra`` ones, e.g. the CLI's ``--plugin``)."""
    if isinstance(specs, str):
        specs = [specs]
    if not isinstance(specs, list):
        raise ConfigError(
            f"{label}: plugins = {specs!r}: expected a list of module names or .py files"
        )
    try:
        return load_plugins([*extra, *specs], base)
    except ConfigError as exc:
        raise ConfigError(f"{label}: {exc}") from None


def study_from_mapping(
    data: Mapping[str, Any],
    *,
    source: str = "",
    base_dir: str | FsPath | None = None,
    plugins: Sequence[str] = (),
) -> Study:
    """Build and validate a :class:`Study` from a parsed study file.

    Parameters
    ----------
    data : mapping
        The parsed TOML.
    source : str
        Label used in error messages (the file name).
    base_dir : path, optional
        Directory that relative scenario and plugin paths are resolved against.
    plugins : sequence of str
        Plugins to load besides the file's ``plugins`` (:mod:`reachpark.plugins`);
        every scenario of the study records both, so that worker processes load them.

    Raises
    ------
    ConfigError
        Naming the file, the key and the value.
    """
    label = source or "<study>"
    name, desc = _labels(label, data, source)
    base = FsPath(base_dir) if base_dir is not None else FsPath(".")
    loaded = _plugins(label, data.get("plugins", []), base, plugins)
    labels, raw = _load_scenarios(label, data.get("scenarios"), base)
    raw = [with_plugins(s, loaded) for s in raw]
    valid = parameter_names(raw[0])
    ov_tbl = data.get("overrides", {})
    if not isinstance(ov_tbl, Mapping):
        raise ConfigError(f"{label}: overrides = {ov_tbl!r}: expected a table")
    overrides = flatten(ov_tbl, _Leaves(valid, raw[0]))
    for key in overrides:
        _check_name(label, "overrides", key, valid, raw[0])
    scenarios: list[Scenario] = []
    for lab, scen in zip(labels, raw, strict=True):
        try:
            scenarios.append(scen.with_overrides(overrides) if overrides else scen)
        except ConfigError as exc:
            raise ConfigError(f"{label}: overrides (scenario {lab}): {exc}") from None
    mode = data.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise ConfigError(f"{label}: mode = {mode!r}: expected 'grid' or 'zip'")
    par_tbl = data.get("parameters", {})
    params = _parameters_section(label, par_tbl, valid, overrides, scenarios[0], mode)
    if mode == "zip":
        _check_zip(label, params)
    seeds = _seeds(label, data)
    metrics = _metrics(label, data.get("metrics"))
    tune = (
        _tune_section(label, data["tune"], valid, scenarios[0], seeds) if "tune" in data else None
    )
    return Study(
        name=name,
        scenario_labels=tuple(labels),
        scenarios=tuple(scenarios),
        parameters=params,
        seeds=seeds,
        metrics=metrics,
        mode=mode,
        overrides=overrides,
        tune=tune,
        description=desc,
        path=source,
    )


def load_study(path: str | FsPath, *, plugins: Sequence[str] = ()) -> Study:
    """Read and validate a study file.

    Parameters
    ----------
    path : path
        A TOML study file (see the module documentation for the schema).
    plugins : sequence of str
        Plugins to load besides the file's own ``plugins`` (:mod:`reachpark.plugins`).

    Returns
    -------
    Study

    Raises
    ------
    ConfigError
        Unreadable file, invalid TOML, or invalid content; the message names the file,
        the key and the value, and for a misspelt parameter the closest valid names.

    Examples
    --------
    >>> study = load_study("examples/sweep_horizon_rate.toml")  # doctest: +SKIP
    >>> study.n_runs  # 2 scenarios x 4 horizons x 3 rate limits x 10 seeds  # doctest: +SKIP
    240
    """
    p = FsPath(path)
    try:
        text = read_input_text(p)
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read study file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not a UTF-8 text file (byte {exc.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: invalid TOML ({exc})") from None
    return study_from_mapping(data, source=str(p), base_dir=p.parent, plugins=plugins)
