"""End-to-end closed-loop simulation of a scenario: plan, then track the plan."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from reachpark import limits
from reachpark._validate import check_bool, check_int, check_scenario, check_type
from reachpark.errors import ConfigError
from reachpark.planning.pipeline import Plan, Planner
from reachpark.planning.reachable import ReachableSet
from reachpark.planning.verify import check_plan_scenario
from reachpark.scenario import Scenario
from reachpark.simulation.disturbance import DisturbanceConfig
from reachpark.simulation.tracking import TrackingResult, track

__all__ = ["SimulationResult", "simulate"]

#: Metric keys every simulation reports (``metrics.json``, ``metrics.csv``).
METRIC_KEYS = (
    "rmse_lat_m",
    "rmse_psi_rad",
    "max_lat_m",
    "max_psi_rad",
    "final_long_m",
    "final_lat_m",
    "final_psi_rad",
    "gear_shifts",
    "collision_free",
    "max_steer_rate_rad_s",
    "duration_s",
    "mpc_solve_ms_median",
    "mpc_solve_ms_p99",
    "mpc_failures",
    "wall_s",
    "stops_not_at_cusps",
    "max_ref_steer_jump_rad",
    "max_ref_steer_rate_rad_s",
    "steer_rate_rms_rad_s",
    "final_steer_rad",
    "time_to_park_s",
)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A planned and tracked parking maneuver.

    Attributes
    ----------
    success, status, message
        Outcome: planning failed (``status`` from the plan), or tracking failed (the
        :class:`~reachpark.simulation.outcome.TrackingStatus`: off the goal, collision,
        timeout, ...), or ``"completed"``: the car is parked (at rest within
        ``simulation.goal_tolerance`` of the goal, no collision). ``success`` is True
        only then.
    scenario : Scenario
        Every parameter of the run.
    plan : Plan
        The plan that was tracked.
    tracking : TrackingResult or None
        The closed-loop log and metrics (None when planning failed).
    metrics : dict
        Tracking metrics plus planning figures (``plan_gear_shifts``, plan timing,
        ``n_reachable``, ``n_collision_free``) and ``wall_s`` of the whole run.
    """

    success: bool
    status: str
    message: str
    scenario: Scenario
    plan: Plan
    tracking: TrackingResult | None
    metrics: dict[str, Any] = field(default_factory=dict)

    def plot(self, kind: str = "tracking", **kwargs: Any):
        """Figures of the run (delegates to :mod:`reachpark.reports.plots`)."""
        from reachpark.reports import plots

        return plots.plot_simulation(self, kind=kind, **kwargs)


def _check_arguments(
    scenario: Any, seed: Any, disturbance: Any, plan: Any, standstill: Any, planner: Any
) -> None:
    """Misuse of :func:`simulate` is a ConfigError naming the argument (no coercion:
    ``seed="5"``, ``seed=5.9``, ``seed=True``, ``standstill_steering="no"`` are refused)."""
    check_scenario(scenario)
    if seed is not None:
        check_int("", "seed", seed)
    if disturbance is not None:
        check_type(
            "disturbance",
            disturbance,
            (str, DisturbanceConfig),
            f"a profile name ({', '.join(map(repr, DisturbanceConfig.PROFILES))}) or a "
            "DisturbanceConfig",
        )
    if plan is not None:
        check_type("plan", plan, Plan, "a Plan of this scenario or None")
    if standstill is not None:
        check_bool("", "standstill_steering", standstill)
    if planner is not None and not callable(getattr(planner, "plan", None)):
        raise ConfigError(
            f"planner = {planner!r}: expected a planner of reachpark.planning.registry "
            "(an object with .plan()) or None"
        )
    limits.check_tracking(scenario)  # the plant's steps, the MPC's horizon


def simulate(
    scenario: Scenario,
    *,
    seed: int | None = None,
    disturbance: str | DisturbanceConfig | None = None,
    plan: Plan | None = None,
    standstill_steering: bool | None = None,
    reachable_set: ReachableSet | None = None,
    cache_dir: str | FsPath | None = None,
    planner: Planner | None = None,
) -> SimulationResult:
    """Plan a scenario (or take a plan) and run the closed loop to the goal.

    Parameters
    ----------
    scenario : Scenario
        All parameters of the run.
    seed : int, optional
        Disturbance seed (default: the scenario's ``seed``).
    disturbance : str or DisturbanceConfig, optional
        ``"paper"``, ``"noisy"``, ``"none"`` or a config; default the scenario's.
    plan : Plan, optional
        A plan of this scenario to track instead of planning.
    standstill_steering : bool, optional
        Override ``controller.standstill_steering``.
    reachable_set, cache_dir, planner
        Reuse of planning work (see :class:`reachpark.planning.pipeline.Planner`).

    Examples
    --------
    >>> import reachpark
    >>> r = reachpark.simulate(reachpark.load_scenario("7m-bottom"))  # doctest: +SKIP
    >>> r.metrics["rmse_lat_m"] < 0.01  # doctest: +SKIP
    True
    """
    t0 = time.perf_counter()
    _check_arguments(scenario, seed, disturbance, plan, standstill_steering, planner)
    scen = scenario
    if seed is not None:
        scen = dataclasses.replace(scen, seed=seed)
    if disturbance is not None:
        dist = (
            DisturbanceConfig.profile(disturbance) if isinstance(disturbance, str) else disturbance
        )
        scen = dataclasses.replace(scen, disturbance=dist)
    if standstill_steering is not None:
        scen = dataclasses.replace(
            scen,
            controller=dataclasses.replace(
                scen.controller, standstill_steering=standstill_steering
            ),
        )
    if plan is not None:
        check_plan_scenario(plan, scen)
    else:
        pl = planner or Planner(scen, reachable_set=reachable_set, cache_dir=cache_dir)
        plan = pl.plan()
    base = {
        "plan_success": plan.success,
        "plan_gear_shifts": plan.gear_shifts,
        "candidates_tried": plan.candidates_tried,
        "n_reachable": plan.stats.get("n_reachable"),
        "n_collision_free": plan.stats.get("n_collision_free"),
        **{f"plan_time_{k}_s": v for k, v in plan.timing_s.items()},
        "path_length_m": plan.path.length if plan.path is not None else None,
    }
    if not plan.success or plan.path is None:
        base["wall_s"] = time.perf_counter() - t0
        return SimulationResult(
            False, plan.status, f"planning failed: {plan.message}", scen, plan, None, base
        )
    lot = scen.build_lot()  # the run's own lot, never the plan's
    vehicle = scen.vehicle

    def collision_check(poses):
        return lot.footprint_free(poses, vehicle)

    tr = track(
        plan.path,
        vehicle=vehicle,
        controller=scen.controller,
        plant=scen.plant,
        disturbance=scen.disturbance,
        seed=scen.seed,
        local_start=plan.local_start,
        collision_check=collision_check,
        goal=tuple(float(g) for g in plan.goal),
        goal_tolerance=scen.simulation.goal_tolerance,
    )
    metrics = {**base, **tr.metrics}
    metrics["wall_s"] = time.perf_counter() - t0
    metrics["tracking_wall_s"] = tr.metrics.get("wall_s")
    status = "completed" if tr.success else tr.status
    return SimulationResult(tr.success, status, tr.message, scen, plan, tr, metrics)
