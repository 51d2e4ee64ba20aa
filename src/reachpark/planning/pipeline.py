"""The full start-to-goal plan (paper Sec. III-C, Fig. 7), with its fallbacks.

Reachable set (cached) -> global stage (Hybrid A*) from the start into S_cfr ->
clothoid rollout to the goal (one reverse maneuver) -> one verified :class:`Plan`.

Where the global stage ends is chosen by ``planner.selection.mode``:

* ``"goal_set"`` (default): Hybrid A* ends at *any* pose of S_cfr
  (:class:`~reachpark.planning.goal_set.GoalSet`), at the least path cost plus the
  clothoid stage's estimated cost from there (the paper's J breaks ties);
* ``"cost_j"``: the paper's rule: the argmin of J over S_cfr is the goal of Hybrid A*,
  falling back to the next best candidate when it cannot be reached.

When that stage cannot plan (S_cfr empty, nothing of it reachable), the stages named in
``planner.selection.fallbacks`` are tried in order (default ``("extended", "direct")``):

1. ``"extended"`` -- a two-maneuver final approach: S_cfr on a grid that reaches
   ``extended_depth`` metres further into the slot mouth than the paper's bounds (poses
   with the car partly in the slot), as the goal set of Hybrid A*. Narrow aisles, where
   no pose of the paper's grid has a collision-free single reverse maneuver, still get
   "reverse partly in, straighten forward, one clothoid maneuver";
2. ``"direct"`` -- Hybrid A* straight to the goal (:mod:`reachpark.planning.direct`).

The plan records the stage that produced it (``method``), whether it is a fallback and
why the earlier stages failed (``fallback_reasons``). A start or goal in collision and a
start already parked are reported as such before any stage runs.

:class:`Planner` caches what depends only on the lot and the vehicle (the lot's
geometry, the Hybrid A* tables, reachable sets, goal sets) in a bounded LRU shared by
every planner on the same lot (:func:`lot_context`), so that :func:`plan` called
repeatedly on one scenario costs about as much as a reused :class:`Planner`.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark._validate import check_finite, check_type
from reachpark.config import config_hash, to_mapping
from reachpark.errors import CacheMismatchError, ConfigError
from reachpark.geometry import wrap_angle
from reachpark.limits import check_planning
from reachpark.lot import Lot
from reachpark.notices import reachable_set_notice
from reachpark.path import Path
from reachpark.planning.cache import load_cached, store_cached
from reachpark.planning.clothoid import RolloutResult, rollout
from reachpark.planning.context import (
    LOT_CACHE_SIZE,
    LotContext,
    clear_lot_cache,
    lot_context,
    remember_vehicle_set,
    remembered_vehicle_set,
)
from reachpark.planning.hybrid_astar import HybridAStar, HybridAStarResult
from reachpark.planning.plan import (
    PLAN_FORMAT,
    Plan,
    PlanStatus,
    check_endpoints,
    new_timing,
    with_start,
)
from reachpark.planning.reachable import (
    ReachableConfig,
    ReachableSet,
    check_reachable,
    compute_reachable_set_for_lot,
    compute_vehicle_reachable_set,
    grid_axes,
    on_vehicle_grid,
    vehicle_grid_axes,
    vehicle_reachable_params,
)
from reachpark.planning.selection import rank_candidates
from reachpark.planning.smoother import smooth_global_stage
from reachpark.planning.verify import Verification, min_clearance, verify_path, verify_plan
from reachpark.scenario import Scenario, check_scenario

__all__ = [
    "LOT_CACHE_SIZE",
    "PLAN_FORMAT",
    "LotContext",
    "Plan",
    "PlanStatus",
    "Planner",
    "check_endpoints",
    "clear_lot_cache",
    "lot_context",
    "new_timing",
    "plan",
    "vehicle_reachable_set",
    "with_start",
]

logger = logging.getLogger(__name__)


#: Circle covers Hybrid A* falls back to when the configured one collides at an end pose.
_FALLBACK_BODIES = ("circles3", "circles2", "circles6", "circles8")


def _query_stats(ga: HybridAStarResult) -> dict[str, Any]:
    """One Hybrid A* query's entry of ``Plan.stats["hybrid_astar"]``."""
    return {**to_mapping(ga.stats), "status": str(ga.status)}


def _failed_status(ctx: _StageContext) -> PlanStatus:
    """A failed reachable stage's status: ``TIME_LIMIT`` if the wall-clock guard stopped
    one of its Hybrid A* queries, else ``NO_CANDIDATE_REACHABLE``."""
    hit = any(q.get("status") == "time_limit" for q in ctx.stats.get("hybrid_astar", ()))
    return PlanStatus.TIME_LIMIT if hit else PlanStatus.NO_CANDIDATE_REACHABLE


def vehicle_reachable_set(
    vehicle: Any, clothoid: Any, config: ReachableConfig, cache_dir: FsPath | None
) -> ReachableSet | None:
    """The vehicle's S_r (:func:`~reachpark.planning.reachable.compute_vehicle_reachable_set`),
    from memory, the cache directory, or computed (and then stored in both): every
    new lot of this vehicle runs only the collision pass. None without a cache
    directory when it is not in memory (a single lot computes its own, smaller S_r)."""
    key = config_hash(vehicle_reachable_params(vehicle, clothoid, config))
    vs = remembered_vehicle_set(key)
    if vs is None and cache_dir is not None:
        vs = load_cached(cache_dir, key)
    if vs is None and cache_dir is None:
        return None
    if vs is None:
        n = math.prod(len(a) for a in vehicle_grid_axes(config))
        reachable_set_notice("the vehicle (once; every later lot runs the collision pass only)", n)
        vs = compute_vehicle_reachable_set(vehicle, clothoid, config)
        if cache_dir is not None:
            store_cached(cache_dir, vs)
    remember_vehicle_set(key, vs)
    return vs


def _extended_config(lot: Lot, vehicle: Any, cfg: ReachableConfig, depth: float):
    """The reachable-set configuration of the ``extended`` stage: the paper's grid
    reaching ``depth`` metres further into the slot (None if the grid is empty)."""
    try:
        xs, ys, _ = grid_axes(lot, vehicle, cfg)
    except ConfigError:
        return None
    lo = max(vehicle.rear_overhang, float(xs[0]) - depth)
    return replace(cfg, x_range=(lo, float(xs[-1])), y_range=(float(ys[0]), float(ys[-1])))


class Planner:
    """The planning pipeline bound to one scenario's lot and vehicle.

    Reuse one instance for many queries on the same lot: the reachable set, the
    collision tables and the Hybrid A* heuristics are computed once (and shared with
    other planners on the same lot, :func:`lot_context`).

    Parameters
    ----------
    scenario : Scenario
        Lot, vehicle and planner parameters.
    reachable_set : ReachableSet, optional
        A precomputed set; it must match the scenario's parameters.
    cache_dir : path, optional
        Directory of cached reachable sets (``<key>.npz``); computed sets are written
        there.
    progress : callable, optional
        ``progress(done, total)`` for the reachable-set sweep.
    method : {"reachable", "extended"}
        The first stage; the fallbacks of ``planner.selection.fallbacks`` follow.
    fallbacks : tuple of str, optional
        Overrides ``planner.selection.fallbacks`` (``()``: none).
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        reachable_set: ReachableSet | None = None,
        cache_dir: str | FsPath | None = None,
        progress: Callable[[int, int], None] | None = None,
        method: str = "reachable",
        fallbacks: tuple[str, ...] | None = None,
    ) -> None:
        if method not in ("reachable", "extended"):
            raise ConfigError(f"method = {method!r}: expected 'reachable' or 'extended'")
        # ---- argument checks (misuse is a ConfigError naming the argument)
        check_scenario(scenario)
        if reachable_set is not None:
            check_type("reachable_set", reachable_set, ReachableSet, "a ReachableSet or None")
        if cache_dir is not None:
            check_type("cache_dir", cache_dir, (str, os.PathLike), "a directory path or None")
        if progress is not None and not callable(progress):
            raise ConfigError(f"progress = {progress!r}: expected a callable or None")
        # ----
        self.scenario = scenario
        self.method = method
        self.fallbacks = tuple(
            scenario.planner.selection.fallbacks if fallbacks is None else fallbacks
        )
        self.context = lot_context(scenario)
        self.lot = self.context.lot
        check_planning(scenario, self.lot)  # steps, grids: before any work
        self.vehicle = scenario.vehicle
        self.cache_dir = FsPath(cache_dir) if cache_dir is not None else None
        self._progress = progress
        cfg = scenario.planner
        self.key = self.context.reachable_key(cfg.clothoid, cfg.reachable)
        if reachable_set is not None and reachable_set.key != self.key:
            raise CacheMismatchError(
                "reachable_set: computed for other parameters than this scenario's "
                f"(key {reachable_set.key}, expected {self.key})"
            )
        if reachable_set is not None:
            self.context.reachable_sets.setdefault(self.key, reachable_set)
        self.rs_seconds = 0.0
        self.rs_source = "given" if reachable_set is not None else ""
        self._direct: Any = None

    # ------------------------------------------------------------ lot data
    @property
    def reachable_set(self) -> ReachableSet:
        """The scenario's reachable set (from memory, the cache when it matches, or
        computed)."""
        cfg = self.scenario.planner
        return self._reachable(self.key, cfg.reachable)

    def _reachable(self, key: str, config: ReachableConfig) -> ReachableSet:
        rs = self.context.reachable_sets.get(key)
        if rs is not None:
            if not self.rs_source:
                self.rs_source = "memory"
            return rs
        t0 = time.perf_counter()
        # the cache (reachpark.planning.cache): unreadable files are recomputed, writes atomic
        if self.cache_dir is not None:
            rs = load_cached(self.cache_dir, key)
            if rs is not None:
                self.rs_source = "cache"
        if rs is None:
            cl = self.scenario.planner.clothoid
            check_reachable(self.lot, self.vehicle, config)  # size preflight
            vs = None
            if on_vehicle_grid(self.lot, self.vehicle, config):  # S_r: once per vehicle
                vs = vehicle_reachable_set(self.vehicle, cl, config, self.cache_dir)
            n = math.prod(len(a) for a in grid_axes(self.lot, self.vehicle, config))
            reachable_set_notice(self.scenario.name, n, collision_only=vs is not None)
            rs = compute_reachable_set_for_lot(
                self.lot, self.vehicle, cl, config, progress=self._progress, vehicle_set=vs
            )
            self.rs_source = "computed"
            if self.cache_dir is not None:
                store_cached(self.cache_dir, rs)
        self.rs_seconds += time.perf_counter() - t0
        self.context.reachable_sets[key] = rs
        return rs

    def extended_reachable_set(self) -> ReachableSet | None:
        """S_r and S_cfr on the grid of the ``extended`` stage (None if empty)."""
        cfg = self.scenario.planner
        ext = _extended_config(self.lot, self.vehicle, cfg.reachable, cfg.selection.extended_depth)
        if ext is None:
            return None
        return self._reachable(self.context.reachable_key(cfg.clothoid, ext), ext)

    @property
    def hybrid_astar(self) -> HybridAStar:
        """The Hybrid A* planner of this lot."""
        return self.context.hybrid_astar(self.scenario.planner.hybrid_astar)

    # -------------------------------------------------------- global stage
    def _global(self, start: NDArray[np.float64], goal: Any, **kw: Any) -> HybridAStarResult:
        """Hybrid A* to ``goal`` (a pose or a goal set; ``kw`` go to
        :meth:`HybridAStar.plan`).

        When the circle cover of the configured body model collides at the start or goal
        although the exact footprint is free (a pose close to a wall or a parked car), the
        search is retried with the other covers (fewer circles overhang less at the ends,
        more circles less at the sides). Paths are verified with the exact footprint in
        any case.
        """
        res = self.hybrid_astar.plan(start, goal, **kw)
        if res.status not in ("start_in_collision", "goal_in_collision"):
            return res
        base = self.scenario.planner.hybrid_astar
        for model in _FALLBACK_BODIES:
            if model == base.body:
                continue
            alt = self.context.hybrid_astar(replace(base, body=model)).plan(start, goal, **kw)
            if alt.status not in ("start_in_collision", "goal_in_collision") and (
                alt.success or alt.status != "no_path"
            ):
                return alt
        if res.status == "start_in_collision":
            return self._escape(start, goal, res, kw)
        return res

    def _escape(
        self, start: NDArray[np.float64], goal: Any, res: HybridAStarResult, kw: dict[str, Any]
    ) -> HybridAStarResult:
        """Leave a start pose that no circle cover clears (closer to an obstacle than the
        covers' overhang) by a short straight or full-lock move, checked with the exact
        footprint, then search from there; the escape move is prepended to the path."""
        ha = self.hybrid_astar
        step = 0.05
        k = ha.max_curvature
        for length in (0.25, 0.5, 1.0, 1.5, 2.0):
            for direction in (1, -1):
                for kappa in (0.0, 0.5 * k, -0.5 * k, k, -k):
                    s = np.arange(0.0, length + 1e-9, step)
                    th = start[2] + direction * kappa * s
                    if kappa == 0.0:
                        x = start[0] + direction * s * np.cos(start[2])
                        y = start[1] + direction * s * np.sin(start[2])
                    else:
                        x = start[0] + (np.sin(th) - np.sin(start[2])) / kappa
                        y = start[1] - (np.cos(th) - np.cos(start[2])) / kappa
                    poses = np.column_stack([x, y, th])
                    end = poses[-1]
                    if not ha.pose_free(end):
                        continue
                    if not self.lot.footprint_free(poses, self.vehicle).all():
                        continue
                    alt = ha.plan(end, goal, **kw)
                    if not alt.success or alt.path is None:
                        continue
                    esc = Path(
                        s, x, y, th, np.full(len(s), kappa), np.full(len(s), direction, np.int8)
                    )
                    path = Path.concatenate([esc, alt.path])
                    return replace(
                        alt,
                        path=path,
                        message=(
                            f"{alt.message}; after a {length:.2f} m "
                            f"{'forward' if direction > 0 else 'reverse'} escape move from a "
                            "start closer to an obstacle than the circle cover allows"
                        ),
                    )
        return res

    # ---------------------------------------------------------------- plan
    def plan(self, start: ArrayLike | None = None, *, psi_pref_deg: float | None = None) -> Plan:
        """Plan from ``start`` (default: the scenario's) to the goal.

        Runs the planner's method, then its fallbacks in order, until one plans.

        Parameters
        ----------
        start : array_like (x, y, psi [rad]), optional
            Start pose; default the scenario's.
        psi_pref_deg : float, optional
            Overrides the scenario's preferred intermediate heading.
        """
        t_all = time.perf_counter()
        scen = self.scenario
        if psi_pref_deg is not None:
            check_finite("", "psi_pref_deg", psi_pref_deg)
            sel = replace(scen.planner.selection, psi_pref_deg=float(psi_pref_deg))
            scen = replace(scen, planner=replace(scen.planner, selection=sel))
        scen = with_start(scen, start)
        pre = self._precheck(scen, t_all)
        if pre is not None:
            return pre
        reasons: list[dict[str, str]] = []
        first: Plan | None = None
        for name in (self.method, *(f for f in self.fallbacks if f != self.method)):
            p = self._stage(name, scen)
            if p.success:
                timing = dict(p.timing_s)
                timing["total"] = time.perf_counter() - t_all
                guarded = [r["method"] for r in reasons if r["status"] == PlanStatus.TIME_LIMIT]
                msg = p.message
                if guarded:
                    msg += (
                        f"; fallback after the wall-clock guard stopped {', '.join(guarded)} "
                        "(a result that depends on machine load)"
                    )
                return replace(
                    p, message=msg, timing_s=timing, fallback=bool(reasons),
                    fallback_reasons=tuple(reasons),
                )  # fmt: skip
            reasons.append({"method": name, "status": str(p.status), "message": p.message})
            first = first or p
        assert first is not None  # the method itself always runs
        timing = dict(first.timing_s)
        timing["total"] = time.perf_counter() - t_all
        msg = first.message
        if len(reasons) > 1:
            msg += "; fallbacks failed: " + "; ".join(
                f"{r['method']}: {r['message']}" for r in reasons[1:]
            )
        return replace(first, message=msg, timing_s=timing, fallback_reasons=tuple(reasons))

    def _precheck(self, scen: Scenario, t_all: float) -> Plan | None:
        """A failed or trivial plan when the start or goal collides, or the start is
        already at the goal; else None (see :func:`check_endpoints`)."""
        pre = check_endpoints(scen, self.lot, self.vehicle)
        if pre is None:
            return None
        status, message, path = pre
        stage = np.array(["local"]) if path is not None else None
        return self._result(
            scen, status, message, path=path, stage=stage, t_all=t_all,
            success=status == PlanStatus.ALREADY_PARKED,
        )  # fmt: skip

    def _result(
        self,
        scen: Scenario,
        status: PlanStatus,
        message: str,
        *,
        t_all: float | None = None,
        timing: dict[str, float] | None = None,
        success: bool = False,
        method: str | None = None,
        **fields: Any,
    ) -> Plan:
        """A :class:`Plan` of this planner (failures have no path)."""
        timing = timing if timing is not None else new_timing()
        if t_all is not None:
            timing["total"] = time.perf_counter() - t_all
        path = fields.pop("path", None)
        return Plan(
            success=success,
            status=status,
            message=message,
            scenario=scen,
            lot=self.lot,
            path=path,
            stage=fields.pop("stage", None),
            start=scen.start_pose,
            intermediate=fields.pop("intermediate", None),
            goal=np.zeros(3),
            gear_shifts=path.n_direction_changes if path is not None else 0,
            candidates_tried=fields.pop("candidates_tried", 0),
            timing_s=timing,
            method=method or self.method,
            **fields,
        )

    def _stage(self, name: str, scen: Scenario) -> Plan:
        """Run one stage of the chain."""
        if name == "direct":
            from reachpark.planning.direct import DirectPlanner

            if self._direct is None:
                self._direct = DirectPlanner(self.scenario)
            return self._direct.plan(scen.start_pose)
        if name == "extended":
            return self._plan_reachable(scen, extended=True)
        if name == "reachable":
            return self._plan_reachable(scen, extended=False)
        raise ConfigError(
            f"planner.selection.fallbacks: {name!r}: expected 'reachable', 'extended' or 'direct'"
        )

    # --------------------------------------------------- the reachable stage
    def _plan_reachable(self, scen: Scenario, *, extended: bool) -> Plan:
        """The reachable-set stage (``extended``: on the grid reaching into the slot)."""
        t_all = time.perf_counter()
        timing = new_timing()
        name = "extended" if extended else "reachable"
        rs = self.extended_reachable_set() if extended else self.reachable_set
        timing["reachable_set"] = self.rs_seconds
        self.rs_seconds = 0.0
        if rs is None:
            return self._result(
                scen, PlanStatus.EMPTY_REACHABLE_SET,
                "the extended grid is empty: the corridor is narrower than the vehicle",
                timing=timing, t_all=t_all, method=name,
            )  # fmt: skip
        stats: dict[str, Any] = {
            "reachable_set_source": self.rs_source,
            "n_reachable": rs.n_reachable,
            "n_collision_free": rs.n_collision_free,
            "hybrid_astar": [],
        }
        if rs.n_collision_free == 0:
            why = (
                "no grid pose has a collision-free single reverse maneuver to the goal "
                "(the corridor is too narrow for it with this vehicle)"
                if rs.n_reachable > 0
                else "no grid pose reaches the goal with a single reverse maneuver"
            )
            where = " on the extended grid" if extended else ""
            return self._result(
                scen, PlanStatus.EMPTY_REACHABLE_SET,
                f"S_cfr{where} is empty (|S_r| = {rs.n_reachable}): {why}",
                timing=timing, t_all=t_all, method=name, reachable_set=rs, stats=stats,
            )  # fmt: skip
        ctx = _StageContext(scen, rs, timing, stats, t_all, name)
        if not extended and scen.planner.selection.mode == "cost_j":
            return self._plan_cost_j(ctx)
        return self._plan_goal_set(ctx)

    def _local(
        self, scen: Scenario, pose: NDArray[np.float64], timing: dict[str, float], verify=True
    ) -> tuple[RolloutResult, str | None]:
        """The clothoid stage from ``pose`` (``verify``: checked alone with the exact
        footprint): ``(rollout, failure or None)``."""
        t0 = time.perf_counter()
        cfg = scen.planner
        loc = rollout(pose, self.vehicle, cfg.clothoid)
        why = None if loc.success else loc.message
        if loc.success and verify:
            v = verify_path(
                loc.path, self.lot, self.vehicle, step=cfg.verify_step,
                margin=cfg.safety_margin, clearance=False,
            )  # fmt: skip
            why = None if v.ok else v.failures[0]
        timing["local"] += time.perf_counter() - t0
        return loc, why

    def _plan_goal_set(self, ctx: _StageContext) -> Plan:
        """Hybrid A* into the whole S_cfr, then the clothoid stage from where it ends.

        The search hands every path it finds to ``accept``, which rolls the clothoid
        stage out from its end and verifies the joined plan; a refused end pose is
        dropped and the search goes on.
        """
        scen, rs = ctx.scenario, ctx.rs
        cfg = scen.planner
        sel = cfg.selection
        label = "S_cfr" if ctx.method == "reachable" else "S_cfr (extended grid)"
        gs = self.context.goal_set(rs, cfg.hybrid_astar.reverse_cost, label)
        found: dict[int, Plan] = {}
        reasons: list[str] = []

        def accept(gpath: Path) -> bool:
            end = np.array([gpath.end[0], gpath.end[1], float(wrap_angle(gpath.end[2]))])
            loc, why = self._local(scen, end, ctx.timing, verify=False)
            out = why if why is not None else self._assemble(ctx, gpath, loc, end, 0)
            if isinstance(out, Plan):
                found[id(gpath)] = out
                return True
            reasons.append(
                f"end pose ({end[0]:.2f}, {end[1]:.2f}, {math.degrees(end[2]):.0f} deg): {out}"
            )
            return False

        tie = (sel.a1, sel.a2, sel.a3, sel.a4, sel.psi_pref, sel.tie_break)
        t0 = time.perf_counter()
        t_inner0 = ctx.timing["local"] + ctx.timing["verification"]
        ga = self._global(scen.start_pose, gs, accept=accept, tie_break=tie)
        inner = ctx.timing["local"] + ctx.timing["verification"] - t_inner0
        ctx.timing["global"] += time.perf_counter() - t0 - inner
        ctx.stats["hybrid_astar"].append(_query_stats(ga))
        tried = 1 + ga.stats.rejected
        if ga.success and ga.path is not None:
            p = found.get(id(ga.path))
            if p is None:  # the path grew an escape move in front: verify it again
                last = list(found.values())[-1] if found else None
                end = last.intermediate if last is not None else ga.path.end
                loc, why = self._local(scen, end, ctx.timing, verify=False)
                p = why if why is not None else self._assemble(ctx, ga.path, loc, end, tried)
            if isinstance(p, Plan):
                return replace(p, global_result=ga, candidates_tried=tried)
            reasons.append(str(p))
        detail = f"Hybrid A*: {ga.status}: {ga.message}"
        if reasons:
            detail += "; " + "; ".join(reasons[:2])
        return self._result(
            scen, _failed_status(ctx),
            f"no pose of {label} (|S_cfr| = {rs.n_collision_free}) could be reached: {detail}",
            timing=ctx.timing, t_all=ctx.t_all, method=ctx.method, reachable_set=rs,
            global_result=ga, stats=ctx.stats, candidates_tried=tried,
        )  # fmt: skip

    def _plan_cost_j(self, ctx: _StageContext) -> Plan:
        """The paper's rule: Hybrid A* to the argmin of J, then to the next best
        candidates while the previous ones cannot be reached."""
        scen, rs, timing = ctx.scenario, ctx.rs, ctx.timing
        start_pose = scen.start_pose
        cfg = scen.planner
        t0 = time.perf_counter()
        cands = rank_candidates(rs.poses(), start_pose, cfg.selection, np.zeros(3))
        timing["selection"] = time.perf_counter() - t0
        tried = 0
        failed: list[NDArray[np.float64]] = []
        last_ga: HybridAStarResult | None = None
        reasons: list[str] = []
        for inter in cands.poses:
            if tried >= cfg.selection.max_candidates:
                break
            if any(
                np.hypot(*(inter[:2] - f[:2])) < cfg.selection.min_separation
                and abs(inter[2] - f[2]) < math.radians(5)
                for f in failed
            ):
                continue
            tried += 1
            loc, why = self._local(scen, inter, timing)
            if why is not None:
                reasons.append(f"candidate {tried}: local path: {why}")
                failed.append(inter)
                continue
            t0 = time.perf_counter()
            ga = None
            if not np.allclose(start_pose, inter, atol=1e-9):
                ga = self._global(start_pose, inter, final_direction=-1)
                ctx.stats["hybrid_astar"].append(_query_stats(ga))
                last_ga = ga
            timing["global"] += time.perf_counter() - t0
            if ga is not None and not ga.success:
                reasons.append(f"candidate {tried}: Hybrid A*: {ga.status}: {ga.message}")
                failed.append(inter)
                if ga.status == "start_in_collision":
                    reasons[-1] = (
                        "the start pose is free with the exact footprint, but every circle "
                        "cover of the global planner collides there (it is closer to an "
                        "obstacle than the covers' overhang: 0.36 m at the ends, 0.14 m at "
                        "the sides with four circles)"
                    )
                    break  # the same for every candidate
                continue
            out = self._assemble(ctx, ga.path if ga is not None else None, loc, inter, tried)
            if isinstance(out, Plan):
                return replace(out, global_result=ga)
            reasons.append(f"candidate {tried}: verification: {out}")
            failed.append(inter)
        return self._result(
            scen, _failed_status(ctx),
            f"none of the {tried} best intermediate poses of S_cfr "
            f"(|S_cfr| = {rs.n_collision_free}) could be reached: {'; '.join(reasons[:3])}",
            timing=timing, t_all=ctx.t_all, method=ctx.method, reachable_set=rs,
            global_result=last_ga, stats=ctx.stats, candidates_tried=tried,
        )  # fmt: skip

    def _assemble(
        self,
        ctx: _StageContext,
        gpath: Path | None,
        loc: RolloutResult,
        inter: NDArray[np.float64],
        tried: int,
    ) -> Plan | str:
        """Join the global stage's path and the local stage and verify the whole path;
        then smooth the global stage (kept only if the smoothed plan verifies too).
        The plan (without ``global_result``), or the first verification failure of the
        raw plan."""
        scen = ctx.scenario
        gpath = gpath if gpath is not None and len(gpath) > 1 else None
        lpath = loc.path
        if gpath is not None:
            # keep the heading continuous where the stages join (the global path's end
            # heading may be the intermediate pose's plus a multiple of 2 pi)
            turns = round((gpath.end[2] - lpath.psi[0]) / (2 * math.pi))
            if turns:
                lpath = replace(lpath, psi=lpath.psi + 2 * math.pi * turns)
        # the raw plan's clearance is measured only if it stands (the smoothed one's
        # replaces it otherwise)
        smooth = gpath is not None and scen.planner.smoother.enabled
        path, n_global, ver = self._join_verify(ctx, gpath, lpath, clearance=not smooth)
        if not ver.ok:
            logger.error("plan failed its own verification: %s", "; ".join(ver.failures))
            return ver.failures[0]
        if gpath is not None:
            smoothed = self._smoothed(ctx, gpath, lpath)
            if smoothed is not None:
                path, n_global, ver = smoothed
            elif smooth:
                ver = self._with_clearance(ctx, path, ver)
        stage = np.array(["global"] * n_global + ["local"] * (len(path) - n_global))
        shifts = path.n_direction_changes
        # the ranked candidate's number in the paper's rule; the goal set has no ranking
        which = f", candidate {tried}" if scen.planner.selection.mode == "cost_j" else ""
        msg = (
            f"planned{'' if ctx.method == 'reachable' else f' ({ctx.method})'}: {shifts} gear "
            f"shift(s), {path.length:.2f} m, intermediate pose ({inter[0]:.2f}, "
            f"{inter[1]:.2f}, {math.degrees(inter[2]):.0f} deg){which}"
        )
        if _failed_status(ctx) == PlanStatus.TIME_LIMIT:
            msg += (
                "; the wall-clock guard stopped an earlier Hybrid A* query (a result that "
                "depends on machine load)"
            )
        return self._result(
            scen, PlanStatus.PLANNED, msg, success=True, path=path, stage=stage,
            intermediate=np.asarray(inter, dtype=float), candidates_tried=tried,
            timing=ctx.timing, t_all=ctx.t_all, method=ctx.method, reachable_set=ctx.rs,
            local_result=loc, verification=ver, stats=ctx.stats,
        )  # fmt: skip

    def _join_verify(
        self, ctx: _StageContext, gpath: Path | None, lpath: Path, *, clearance: bool = True
    ) -> tuple[Path, int, Verification]:
        """The global and local stages joined, and their verification (``clearance``:
        with the minimum clearance)."""
        cfg = ctx.scenario.planner
        path = Path.concatenate([gpath, lpath] if gpath is not None else [lpath])
        n_global = len(path) - len(lpath)
        t0 = time.perf_counter()
        ver = verify_plan(
            path, self.lot, self.vehicle, cfg, local_start=n_global, clearance=clearance
        )
        ctx.timing["verification"] += time.perf_counter() - t0
        return path, n_global, ver

    def _with_clearance(self, ctx: _StageContext, path: Path, ver: Verification) -> Verification:
        """``ver`` of ``path`` with its minimum clearance (as :func:`verify_plan`
        measures it)."""
        cfg = ctx.scenario.planner
        t0 = time.perf_counter()
        d = min_clearance(
            path, self.lot, self.vehicle, step=cfg.verify_step, margin=cfg.safety_margin
        )
        ctx.timing["verification"] += time.perf_counter() - t0
        return replace(ver, min_clearance_m=d)

    def _smoothed(
        self, ctx: _StageContext, gpath: Path, lpath: Path
    ) -> tuple[Path, int, Verification] | None:
        """The plan with its global stage smoothed (:mod:`reachpark.planning.smoother`;
        the junction may move onto the first metres of the clothoid stage), or None
        where smoothing is off, failed, or the joined plan does not verify (the raw
        plan stands; ``stats["smoother"]`` says why)."""
        cfg = ctx.scenario.planner
        sm = smooth_global_stage(
            gpath, self.lot, self.vehicle, cfg.smoother, local=lpath,
            verify_step=cfg.verify_step, margin=cfg.safety_margin,
        )  # fmt: skip
        ctx.timing["smoothing"] += sm.seconds
        ctx.stats["smoother"] = sm.summary()
        if sm.path is gpath:
            return None
        out = self._join_verify(ctx, sm.path, sm.local if sm.local is not None else lpath)
        if not out[2].ok:
            ctx.stats["smoother"]["status"] = "raw"
            ctx.stats["smoother"]["message"] = f"raw path used: {out[2].failures[0]}"
            return None
        return out


@dataclass
class _StageContext:
    """What one run of the reachable stage carries along."""

    scenario: Scenario
    rs: ReachableSet
    timing: dict[str, float]
    stats: dict[str, Any]
    t_all: float
    method: str


def plan(
    scenario: Scenario,
    *,
    start: ArrayLike | None = None,
    reachable_set: ReachableSet | None = None,
    psi_pref_deg: float | None = None,
    cache_dir: str | FsPath | None = None,
    method: str = "reachable",
) -> Plan:
    """Plan a scenario from its (or a given) start pose to the goal.

    A convenience function over the planning methods
    (:data:`reachpark.planning.registry.METHODS`); the lot's precomputed structures are
    reused across calls (:func:`lot_context`).

    Examples
    --------
    >>> import reachpark
    >>> p = reachpark.plan(reachpark.load_scenario("7m-free"))  # doctest: +SKIP
    >>> p.success, p.gear_shifts  # doctest: +SKIP
    (True, 1)
    """
    check_scenario(scenario)
    from reachpark.planning.registry import plan as plan_with

    return plan_with(
        scenario,
        method=method,
        start=start,
        reachable_set=reachable_set,
        psi_pref_deg=psi_pref_deg,
        cache_dir=cache_dir,
    )
