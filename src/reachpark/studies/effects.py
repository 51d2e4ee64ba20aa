"""Which real-car effect costs what: each effect of the "production" profile alone.

The "production" disturbance profile (:data:`~reachpark.simulation.config.PRODUCTION`)
stacks every plant effect a series car has. This study takes them apart: on the "mild"
profile (process disturbances and calibration errors only), each group of
:data:`EFFECTS` is set to its "production" value alone, then all of them together
(the "production" profile itself). Every scenario is planned once; every effect runs
the closed loop on the same seeds through :func:`reachpark.simulate`, the controller
told nothing (the scenario's controller, its default estimator ``"auto"``, the dead
time identified online). :func:`effect_rows` returns one row per case and effect:
percentiles over the seeds of the loop's own metrics, collisions and runs not parked.

Examples
--------
>>> [label for label, _ in effect_profiles()][:2]
['none added (mild)', 'wheel ticks 2 cm']
>>> summarise_runs([{"rmse_lat_m": 0.01, "rmse_psi_rad": 0.002, "max_lat_m": 0.02,
...                  "final_long_m": 0.03, "final_lat_m": 0.04, "final_psi_rad": 0.0,
...                  "status": "parked"}])["p95_final_pos_m"]
0.05
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.errors import ConfigError
from reachpark.planning.pipeline import Plan, plan
from reachpark.scenario import Scenario, load_scenario
from reachpark.simulation.config import DisturbanceConfig
from reachpark.simulation.run import simulate

__all__ = [
    "EFFECTS",
    "EFFECT_COLUMNS",
    "case_effect_rows",
    "effect_profiles",
    "effect_rows",
    "status_counts",
    "summarise_runs",
]

#: The effects of the "production" profile: a label and the disturbance fields that
#: make it (set to their "production" values on top of "mild").
EFFECTS: dict[str, tuple[str, ...]] = {
    "wheel ticks 2 cm": ("odometry_resolution",),
    "EPS dead time 80 ms (unknown)": ("steer_dead_time",),
    "localisation 10 Hz, 80 ms late, noise": (
        "pose_rate",
        "pose_latency",
        "pose_std_xy",
        "pose_std_psi",
    ),
    "localisation bias 2 cm / 0.2 deg": ("pose_bias_xy", "pose_bias_psi"),
    "wheelbase +2 %, steering gain -3 %, play 0.2 deg": (
        "wheelbase_error",
        "steer_gain_error",
        "backlash",
    ),
}

#: Columns of an :func:`effect_rows` row, in order.
EFFECT_COLUMNS: tuple[str, ...] = (
    "case",
    "effect",
    "n",
    "p50_rmse_lat_m",
    "p95_rmse_lat_m",
    "p95_rmse_psi_rad",
    "max_lat_m",
    "p95_final_pos_m",
    "p95_final_psi_deg",
    "max_final_pos_m",
    "max_final_psi_deg",
    "collisions",
    "not_parked",
    "statuses",
)


def effect_profiles(
    base: DisturbanceConfig | None = None, full: DisturbanceConfig | None = None
) -> list[tuple[str, DisturbanceConfig]]:
    """``(label, profile)``: ``base``, each effect of ``full`` alone on it, then ``full``.

    Parameters
    ----------
    base, full : DisturbanceConfig, optional
        Default the "mild" and the "production" profiles.

    Returns
    -------
    list of (str, DisturbanceConfig)
        ``2 + len(EFFECTS)`` profiles; the effects' fields taken from ``full``.
    """
    base = base if base is not None else DisturbanceConfig.profile("mild")
    full = full if full is not None else DisturbanceConfig.profile("production")
    out = [(f"none added ({base.name})", base)]
    for label, keys in EFFECTS.items():
        out.append((label, dataclasses.replace(base, **{k: getattr(full, k) for k in keys})))
    out.append((f"all together ({full.name})", full))
    return out


def summarise_runs(runs: Sequence[Mapping[str, Any]]) -> dict[str, float | int]:
    """Percentiles over runs of their metrics (``rmse_lat_m``, ``rmse_psi_rad``,
    ``max_lat_m``, ``final_long_m``, ``final_lat_m``, ``final_psi_rad``, ``status``).

    The final position error is ``hypot(final_long_m, final_lat_m)``; ``not_parked``
    counts runs that neither parked nor collided; ``statuses`` names each status with
    its count (``"parked"`` when all parked, ``"parked 2, off_goal 1"``).
    """
    if not runs:
        raise ConfigError("summarise_runs: no runs to summarise")

    def col(k: str) -> np.ndarray:
        return np.array([float(r[k]) for r in runs])

    pos = np.hypot(col("final_long_m"), col("final_lat_m"))
    psi = np.degrees(np.abs(col("final_psi_rad")))
    lat = col("rmse_lat_m")
    status = [str(r["status"]) for r in runs]
    return {
        "n": len(runs),
        "p50_rmse_lat_m": float(np.percentile(lat, 50)),
        "p95_rmse_lat_m": float(np.percentile(lat, 95)),
        "p95_rmse_psi_rad": float(np.percentile(col("rmse_psi_rad"), 95)),
        "max_lat_m": float(np.max(col("max_lat_m"))),
        "p95_final_pos_m": float(np.percentile(pos, 95)),
        "p95_final_psi_deg": float(np.percentile(psi, 95)),
        "max_final_pos_m": float(np.max(pos)),
        "max_final_psi_deg": float(np.max(psi)),
        "collisions": sum(s == "collision" for s in status),
        "not_parked": sum(s not in ("parked", "completed", "collision") for s in status),
        "statuses": status_counts(status),
    }


def status_counts(statuses: Iterable[str]) -> str:
    """Each status with its count, most frequent first (alone: its name).

    Examples
    --------
    >>> status_counts(["parked", "off_goal", "parked"]), status_counts(["parked"] * 3)
    ('parked 2, off_goal 1', 'parked')
    """
    counts: dict[str, int] = {}
    for s in statuses:
        counts[s] = counts.get(s, 0) + 1
    if len(counts) == 1:
        return next(iter(counts))
    ranked = sorted(counts.items(), key=lambda kv: -kv[1])
    return ", ".join(f"{k} {n}" for k, n in ranked)


def _one(scenario: Scenario, planned: Plan, dist: DisturbanceConfig, seed: int) -> dict[str, Any]:
    """One closed loop of an effect: the metrics it is summarised by."""
    r = simulate(scenario, seed=seed, disturbance=dist, plan=planned)
    m = r.metrics
    keys = ("rmse_lat_m", "rmse_psi_rad", "max_lat_m", "final_long_m", "final_lat_m")
    out: dict[str, Any] = {k: m.get(k, math.nan) for k in (*keys, "final_psi_rad")}
    out["status"] = str(r.tracking.status) if r.tracking is not None else str(r.status)
    return out


def case_effect_rows(
    case: str | Scenario,
    seeds: Iterable[int],
    *,
    executor: cf.Executor | None = None,
    profiles: Sequence[tuple[str, DisturbanceConfig]] | None = None,
    cache_dir: str | FsPath | None = None,
) -> list[dict[str, Any]]:
    """The rows of one case (see :func:`effect_rows`): planned once, every profile on
    the same seeds."""
    seeds = list(seeds)
    if not seeds:
        raise ConfigError("effect_rows: seeds is empty: expected at least one seed")
    profiles = list(profiles) if profiles is not None else effect_profiles()
    scen = load_scenario(case) if isinstance(case, str) else case
    planned = plan(scen, cache_dir=cache_dir)
    if not planned.success:
        raise ConfigError(f"effect_rows: case {scen.name!r} could not be planned")
    rows = []
    for label, dist in profiles:
        args = [(scen, planned, dist, s) for s in seeds]
        if executor is None:
            runs = [_one(*a) for a in args]
        else:
            runs = list(executor.map(_one, *zip(*args, strict=True)))
        rows.append({"case": scen.name, "effect": label, **summarise_runs(runs)})
    return rows


def effect_rows(
    cases: Iterable[str | Scenario] = ("7m-bottom", "6m-bottom"),
    seeds: Iterable[int] = range(5),
    *,
    executor: cf.Executor | None = None,
    profiles: Sequence[tuple[str, DisturbanceConfig]] | None = None,
    cache_dir: str | FsPath | None = None,
) -> list[dict[str, Any]]:
    """Rows of the table "which real-car effect costs what".

    Parameters
    ----------
    cases : iterable of str or Scenario
        Built-in scenario names or scenarios; each is planned once.
    seeds : iterable of int
        Disturbance seeds (the same for every effect).
    executor : concurrent.futures.Executor, optional
        Where the runs execute (e.g. a ``ProcessPoolExecutor``); default this process.
    profiles : sequence of (str, DisturbanceConfig), optional
        Default :func:`effect_profiles`.
    cache_dir : path, optional
        Reachable-set cache of the planning.

    Returns
    -------
    list of dict
        One row per case and profile with the :data:`EFFECT_COLUMNS`.
    """
    seeds = list(seeds)
    if not seeds:
        raise ConfigError("effect_rows: seeds is empty: expected at least one seed")
    return [
        row
        for case in cases
        for row in case_effect_rows(
            case, seeds, executor=executor, profiles=profiles, cache_dir=cache_dir
        )
    ]
