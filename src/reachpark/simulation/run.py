"""End-to-end closed-loop simulation of a scenario: plan, then track the plan."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark import limits
from reachpark._validate import check_bool, check_int, check_type
from reachpark.control.lateral import LateralController
from reachpark.dataframe import dataframe
from reachpark.errors import ConfigError
from reachpark.metric_table import names
from reachpark.planning.pipeline import Plan, Planner
from reachpark.planning.plan import PlannerLike
from reachpark.planning.reachable import ReachableSet
from reachpark.planning.replan import Replanner
from reachpark.planning.verify import check_plan_scenario, check_same_problem
from reachpark.plugins import load_plugins
from reachpark.scenario import Scenario, check_scenario
from reachpark.simulation.disturbance import DisturbanceConfig
from reachpark.simulation.tracking import TrackingResult, track
from reachpark.simulation.watch import Watch

__all__ = ["SimulationResult", "simulate", "watch_for"]

#: Metric keys every simulation reports (``metrics.json``, ``metrics.csv``).
METRIC_KEYS: tuple[str, ...] = names("run")


#: Metrics shown by ``repr(SimulationResult)``.
_REPR_METRICS = ("rmse_lat_m", "rmse_psi_rad", "final_lat_m", "final_psi_rad", "wall_s")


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
        Tracking metrics plus planning figures (``plan_method``: the stage that
        planned, ``plan_fallback``: whether that stage is a fallback,
        ``plan_gear_shifts``, plan timing, ``n_reachable``, ``n_collision_free``) and
        ``wall_s`` of the whole run.
    """

    success: bool
    status: str
    message: str
    scenario: Scenario
    plan: Plan
    tracking: TrackingResult | None
    metrics: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        """One line: outcome, scenario, controller, seed and the headline metrics.

        Examples
        --------
        >>> r = SimulationResult(True, "completed", "ok", Scenario(name="7m-free"), None,
        ...                      None, {"controller": "mpc", "rmse_lat_m": 0.0046})
        >>> r
        <SimulationResult completed: 7m-free, controller mpc, seed 0, rmse_lat_m 0.0046>
        """
        m = self.metrics
        shown = [f"{k} {m[k]:.4g}" for k in _REPR_METRICS if isinstance(m.get(k), int | float)]
        head = (
            f"{self.status}: {self.scenario.name}, controller "
            f"{m.get('controller', self.scenario.controller.type)}, seed {self.scenario.seed}"
        )
        return f"<SimulationResult {', '.join([head, *shown])}>"

    __str__ = __repr__

    def to_pandas(self):
        """The closed-loop log as a :class:`pandas.DataFrame`, one row per plant step
        (columns :data:`reachpark.simulation.tracking.LOG_COLUMNS`; needs pandas, the
        ``dataframe`` extra). A run whose planning failed has no log (an empty frame).
        """
        return dataframe(self.tracking.log_table() if self.tracking is not None else {})

    to_dataframe = to_pandas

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
    if planner is not None and isinstance(getattr(planner, "scenario", None), Scenario):
        check_same_problem(planner.scenario, scenario, what="planner")
    limits.check_tracking(scenario)  # the plant's steps, the MPC's horizon


def _with_controller(
    scenario: Scenario, controller: str | LateralController | None
) -> tuple[Scenario, LateralController | None, str]:
    """The scenario, the controller object (None: built from the scenario) and the
    controller's label for ``simulate(controller=...)``."""
    if controller is None:
        return scenario, None, scenario.controller.type
    if isinstance(controller, str):
        scen = scenario.with_overrides({"controller.type": controller})
        return scen, None, controller
    if not isinstance(controller, LateralController):
        raise ConfigError(
            f"controller = {controller!r}: expected a registered controller name or an object "
            "with dt, horizon, reset() and command(request) (reachpark.control.lateral."
            "LateralController)"
        )
    label = getattr(controller, "name", None)
    return scenario, controller, str(label) if label else type(controller).__name__


def simulate(
    scenario: Scenario,
    *,
    seed: int | None = None,
    disturbance: str | DisturbanceConfig | None = None,
    plan: Plan | None = None,
    standstill_steering: bool | None = None,
    reachable_set: ReachableSet | None = None,
    cache_dir: str | FsPath | None = None,
    planner: PlannerLike | None = None,
    controller: str | LateralController | None = None,
) -> SimulationResult:
    """Plan a scenario (or take a plan) and run the closed loop to the goal.

    Parameters
    ----------
    scenario : Scenario
        All parameters of the run.
    seed : int, optional
        Disturbance seed (default: the scenario's ``seed``).
    disturbance : str or DisturbanceConfig, optional
        A profile name (``"mild"``, ``"noisy"``, ``"none"``, ...: see
        :attr:`~reachpark.simulation.disturbance.DisturbanceConfig.PROFILES`) or a
        config; default the scenario's.
    plan : Plan, optional
        A plan of this scenario to track instead of planning.
    standstill_steering : bool, optional
        Override ``controller.standstill_steering``.
    reachable_set, cache_dir
        Reuse of planning work (see :class:`reachpark.planning.pipeline.Planner`).
    planner : PlannerLike, optional
        A planner of this scenario's lot and vehicle (any method of
        :func:`reachpark.planning.registry.make_planner`); refused when it was made
        for another lot or vehicle.
    controller : str or LateralController, optional
        The lateral controller: a registered name (sets ``controller.type``) or an
        object with the :class:`~reachpark.control.lateral.LateralController`
        interface (its ``name`` attribute, else its class name, labels the run in
        ``metrics["controller"]``). Default the scenario's ``controller.type``.

    The scenario's ``plugins`` are loaded first (:mod:`reachpark.plugins`), so a
    controller of one's own is known in any process that runs it.

    Examples
    --------
    >>> import reachpark
    >>> r = reachpark.simulate(reachpark.load_scenario("7m-bottom"))  # doctest: +SKIP
    >>> r.metrics["rmse_lat_m"] < 0.01  # doctest: +SKIP
    True
    """
    t0 = time.perf_counter()
    _check_arguments(scenario, seed, disturbance, plan, standstill_steering, planner)
    load_plugins(scenario.plugins)
    scen, lateral, label = _with_controller(scenario, controller)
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
        "controller": label,
        "plan_success": plan.success,
        "plan_method": plan.method,
        "plan_fallback": bool(plan.fallback),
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
    tr = _track(scen, plan, lateral, cache_dir)
    metrics = {**base, **tr.metrics, "controller": label}
    metrics["wall_s"] = time.perf_counter() - t0
    metrics["tracking_wall_s"] = tr.metrics.get("wall_s")
    status = "completed" if tr.success else tr.status
    return SimulationResult(tr.success, status, tr.message, scen, plan, tr, metrics)


def _track(
    scen: Scenario, plan: Plan, lateral: LateralController | None, cache_dir: Any
) -> TrackingResult:
    """The closed loop of a planned scenario (its events and its lot watched)."""
    lot = scen.build_lot()  # the run's own lot, never the plan's
    vehicle = scen.vehicle

    def collision_check(poses):  # a non-finite pose (a controller's NaN) is nowhere free
        ok = np.isfinite(poses).all(axis=-1)
        return lot.footprint_free(np.where(ok[..., None], poses, 0.0), vehicle) & ok

    return track(
        plan.path,
        vehicle=vehicle,
        controller=scen.controller,
        plant=scen.plant,
        disturbance=scen.disturbance,
        seed=scen.seed,
        local_start=plan.local_start,
        collision_check=collision_check,
        lateral=lateral,
        goal=tuple(float(g) for g in plan.goal),
        goal_tolerance=scen.simulation.goal_tolerance,
        watch=watch_for(scen, cache_dir, lot),
    )


def watch_for(
    scen: Scenario, cache_dir: str | FsPath | None = None, lot: Any = None
) -> Watch | None:
    """The watch of a run of ``scen``: its events and, with ``simulation.monitor.
    watch_lot``, the lot's obstacles (``lot``: the run's lot, built from the scenario
    when None); None when there is nothing to watch or the monitor is off."""
    events = scen.parking_events()
    mon = scen.simulation.monitor
    if not mon.enabled or not (events or mon.watch_lot):
        return None
    replanner = Replanner(
        scen,
        clearance=mon.margin,
        cache_dir=cache_dir,
        lot_clearance=mon.lot_margin if mon.watch_lot else 0.0,
    )
    if events and mon.replan:
        replanner.prepare()  # the kept set's swept regions, before the objects appear
    obstacles = None
    if mon.watch_lot:
        obstacles = (lot if lot is not None else scen.build_lot()).obstacles
    return Watch(
        events, scen.vehicle, scen.simulation.perception, mon, replanner, lot=obstacles
    )
