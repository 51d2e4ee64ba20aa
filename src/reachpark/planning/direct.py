"""The direct baseline: Hybrid A* from the start straight to the goal.

No reachable set, no intermediate pose, no clothoid: one Hybrid A* query from the start
pose to the goal ``(0, 0, 0)`` of the parking frame; its analytic Reeds-Shepp
expansion connects exactly to the final pose. The result is the same
:class:`~reachpark.planning.pipeline.Plan` type (``method = "direct"``, every sample of
stage ``"global"``), verified the same way (exact footprint at ``planner.verify_step``,
curvature limit, final pose within the local planner's tolerances), so that a report
can set the two methods side by side (:func:`plan_metrics`).

The search uses the scenario's ``planner.hybrid_astar`` parameters, its budget
included: ``max_expansions`` node expansions (20000 by default), counted work, so that a
plan does not depend on machine load. (The former budget, ``time_limit_s *
max_candidates`` = 8 s, did not bind on an idle machine: ``max_expansions`` stopped a
query long before, so the plans are those of before.) A wall-clock guard
(``wall_time_limit_s``) is off unless the scenario or the caller sets one.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from reachpark.path import Path
from reachpark.planning.context import lot_context
from reachpark.planning.hybrid_astar import HybridAStar, HybridAStarConfig
from reachpark.planning.plan import Plan, PlanStatus, check_endpoints, new_timing, with_start
from reachpark.planning.smoother import smooth_global_stage
from reachpark.planning.verify import Verification, verify_plan
from reachpark.scenario import Scenario

__all__ = ["DirectPlanner", "plan_direct", "plan_metrics", "steering_smoothness"]

logger = logging.getLogger(__name__)


class DirectPlanner:
    """Hybrid A* straight to the goal, bound to one scenario's lot and vehicle.

    Parameters
    ----------
    scenario : Scenario
        Lot, vehicle and planner parameters.
    config : HybridAStarConfig, optional
        Search parameters; default the scenario's ``planner.hybrid_astar``.
    max_expansions : int, optional
        Overrides the expansion budget of the query.
    wall_time_limit_s : float, optional
        An outer wall-clock guard of the query [s] (default: the configuration's,
        off unless set); a query it stops fails with status ``"time_limit"``.
    time_limit_s : float, optional
        Deprecated name of ``wall_time_limit_s`` (a :class:`FutureWarning`).
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        config: HybridAStarConfig | None = None,
        max_expansions: int | None = None,
        wall_time_limit_s: float | None = None,
        time_limit_s: float | None = None,
    ) -> None:
        self.scenario = scenario
        self.context = lot_context(scenario)
        self.lot = self.context.lot
        self.vehicle = scenario.vehicle
        cfg = config or scenario.planner.hybrid_astar
        if time_limit_s is not None:
            warnings.warn(
                "DirectPlanner(time_limit_s=...) is deprecated: it is the optional "
                "wall-clock guard wall_time_limit_s",
                FutureWarning,
                stacklevel=2,
            )
            wall_time_limit_s = time_limit_s if wall_time_limit_s is None else wall_time_limit_s
        changes: dict[str, Any] = {}
        if max_expansions is not None:
            changes["max_expansions"] = max_expansions
        if wall_time_limit_s is not None:
            changes["wall_time_limit_s"] = wall_time_limit_s
        self.config = dataclasses.replace(cfg, **changes) if changes else cfg

    @property
    def hybrid_astar(self) -> HybridAStar:
        """The Hybrid A* planner of this lot (shared through :func:`lot_context`)."""
        return self.context.hybrid_astar(self.config)

    def plan(self, start: ArrayLike | None = None) -> Plan:
        """Plan from ``start`` (parking frame; default the scenario's) to the goal."""
        t_all = time.perf_counter()
        scen = self.scenario
        scen = with_start(scen, start)
        start_pose = scen.start_pose
        goal = np.zeros(3)
        timing = new_timing()
        stats: dict[str, Any] = {"method": "direct", "hybrid_astar": []}

        def result(
            ok: bool, status: str, msg: str, path: Path | None = None, ga=None, ver=None
        ) -> Plan:
            timing["total"] = time.perf_counter() - t_all
            stage = np.array(["global"] * len(path)) if path is not None else None
            shifts = path.n_direction_changes if path is not None else 0
            if path is not None:
                stats["final_segment"] = steering_smoothness(path)
            return Plan(
                ok,
                status,
                msg,
                scen,
                self.lot,
                path,
                stage,
                start_pose,
                None,
                goal,
                shifts,
                0,
                timing,
                None,
                ga,
                None,
                ver,
                stats,
                method="direct",
            )

        lot, veh = self.lot, self.vehicle
        pre = check_endpoints(scen, lot, veh)
        if pre is not None:
            status, message, path0 = pre
            return result(status == PlanStatus.ALREADY_PARKED, status, message, path0)
        t0 = time.perf_counter()
        ga = self.hybrid_astar.plan(start_pose, goal)
        timing["global"] = time.perf_counter() - t0
        stats["hybrid_astar"].append({**ga.stats.to_dict(), "status": str(ga.status)})
        if not ga.success or ga.path is None:
            failed = PlanStatus.TIME_LIMIT if ga.status == "time_limit" else PlanStatus.NO_PATH
            return result(False, failed, f"Hybrid A*: {ga.status}: {ga.message}", ga=ga)
        raw = ga.path
        ver = self._verify(raw, timing)
        if not ver.ok:
            logger.error("direct plan failed its verification: %s", "; ".join(ver.failures))
            return result(
                False,
                PlanStatus.VERIFICATION_FAILED,
                f"verification: {ver.failures[0]}",
                ga=ga,
                ver=ver,
            )
        path, ver = self._smoothed(raw, ver, timing, stats)
        msg = (
            f"planned (direct Hybrid A*): {path.n_direction_changes} gear shift(s), "
            f"{path.length:.2f} m, {ga.stats.expansions} expansions"
        )
        return result(True, PlanStatus.PLANNED, msg, path, ga, ver)

    def _verify(self, path: Path, timing: dict[str, float]) -> Verification:
        t0 = time.perf_counter()
        ver = verify_plan(path, self.lot, self.vehicle, self.scenario.planner)
        timing["verification"] += time.perf_counter() - t0
        return ver

    def _smoothed(
        self, raw: Path, ver: Verification, timing: dict[str, float], stats: dict[str, Any]
    ) -> tuple[Path, Verification]:
        """The verified raw path smoothed like the reachable method's global stage
        (:func:`~reachpark.planning.smoother.smooth_global_stage`, the car stopping at
        the goal), or the raw path where smoothing is off, fails or does not verify
        (``stats["smoother"]`` says which)."""
        cfg = self.scenario.planner
        if not cfg.smoother.enabled:
            return raw, ver
        sm = smooth_global_stage(
            raw, self.lot, self.vehicle, cfg.smoother,
            verify_step=cfg.verify_step, margin=cfg.safety_margin,
        )  # fmt: skip
        timing["smoothing"] += sm.seconds
        stats["smoother"] = sm.summary()
        if sm.path is raw:
            return raw, ver
        ver2 = self._verify(sm.path, timing)
        if not ver2.ok:
            stats["smoother"]["status"] = "raw"
            stats["smoother"]["message"] = f"raw path used: {ver2.failures[0]}"
            return raw, ver
        return sm.path, ver2


def plan_direct(
    scenario: Scenario,
    *,
    start: ArrayLike | None = None,
    max_expansions: int | None = None,
    wall_time_limit_s: float | None = None,
) -> Plan:
    """Plan a scenario with Hybrid A* straight to the goal (:class:`DirectPlanner`;
    ``max_expansions`` and ``wall_time_limit_s`` as there).

    Examples
    --------
    >>> import reachpark
    >>> p = plan_direct(reachpark.load_scenario("7m-free"))  # doctest: +SKIP
    >>> p.method, set(p.stage.tolist())  # doctest: +SKIP
    ('direct', {'global'})
    """
    return DirectPlanner(
        scenario, max_expansions=max_expansions, wall_time_limit_s=wall_time_limit_s
    ).plan(start)


def steering_smoothness(path: Path, jump: float = 0.05) -> dict[str, float]:
    """Curvature smoothness of the last driving segment (the final approach).

    Returns
    -------
    dict
        ``max_dkappa_ds`` (largest ``|d kappa / d s|`` between consecutive samples
        [1/m^2]; a curvature step shows as ``step / sample spacing``),
        ``kappa_jumps`` (steps larger than ``jump`` [1/m] between consecutive samples),
        ``max_abs_kappa`` [1/m] and ``length_m`` of that segment.
    """
    segs = path.segments()
    if not segs:
        return {"max_dkappa_ds": 0.0, "kappa_jumps": 0, "max_abs_kappa": 0.0, "length_m": 0.0}
    seg = segs[-1]
    ds = np.diff(seg.s)
    dk = np.diff(seg.kappa)
    ok = ds > 1e-9
    rate = np.abs(dk[ok] / ds[ok]) if ok.any() else np.zeros(0)
    return {
        "max_dkappa_ds": float(rate.max()) if len(rate) else 0.0,
        "kappa_jumps": int(np.sum(np.abs(dk) > jump)),
        "max_abs_kappa": float(np.abs(seg.kappa).max()) if len(seg) else 0.0,
        "length_m": float(seg.length),
    }


def plan_metrics(plan: Plan) -> dict[str, Any]:
    """Comparison figures of a plan of either method.

    Keys: ``method``, ``success``, ``status``, ``plan_time_s`` (total),
    ``planning_time_s`` (total minus the reachable-set computation or cache load, the
    per-query cost once a lot's set exists), ``gear_shifts``, ``path_length_m``, and the
    final segment's ``max_dkappa_ds``, ``kappa_jumps``, ``max_abs_kappa``.
    """
    t = plan.timing_s
    out: dict[str, Any] = {
        "method": plan.method,
        "success": bool(plan.success),
        "status": plan.status,
        "plan_time_s": float(t.get("total", math.nan)),
        "planning_time_s": float(t.get("total", math.nan)) - float(t.get("reachable_set", 0.0)),
        "gear_shifts": int(plan.gear_shifts) if plan.success else None,
        "path_length_m": float(plan.path.length) if plan.path is not None else None,
    }
    sm = steering_smoothness(plan.path) if plan.path is not None else {}
    for k in ("max_dkappa_ds", "kappa_jumps", "max_abs_kappa"):
        out[k] = sm.get(k)
    return out
