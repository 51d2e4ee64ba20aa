"""Hybrid A*: a kinematically feasible path from a start pose to a goal pose.

The search runs over a grid of ``(x, y, psi)`` cells (Dolgov et al., 2008). Each
expansion drives constant-curvature *motion primitives* (arcs of a fixed length, a few
steering angles, forward and reverse) from the node's continuous pose; a child survives
if its body clears the restricted areas at every collision sample. The cost counts the
travelled length (reverse weighted), direction changes, steering magnitude and steering
changes. The heuristic is the larger of the obstacle-free Reeds-Shepp distance and the
obstacle-aware 2-D grid distance (Dijkstra over free cells from the goal). Every
``rs_interval`` expansions, and at every expansion once the Reeds-Shepp distance to the
goal is small, an *analytic expansion* tries the Reeds-Shepp words from the node to the
goal (cheapest first under the same cost model); the first collision-free one ends the
search, so the path reaches the goal exactly.

Collision checking uses :mod:`reachpark.planning.collision`: the exact rectangular
footprint by default (or a circle cover, ``circles2`` being the paper's model), grown by
``safety_margin``; every arc is checked in sub-steps of at most ``collision_step``, each
at its midpoint with the body grown by what the sub-step sweeps, so the continuous
motion is collision-free, not only the samples. The output is sampled exactly (arcs) at
``path_step``. Every returned path is finally checked with the exact rectangular
footprint (:meth:`Lot.footprint_free`, shapely).

The search stops on counted work: a solution, an exhausted search space, or
``max_expansions`` node expansions, so that the same query gives the same result at any
machine load. ``wall_time_limit_s`` adds an optional wall-clock guard (off by default);
a query it stops says so (status ``"time_limit"``).

Examples
--------
>>> from reachpark.lot import CorridorLotParams, Lot
>>> from reachpark.vehicle import VehicleParams
>>> veh = VehicleParams()
>>> lot = Lot.corridor_lot(CorridorLotParams(), veh)
>>> res = plan_hybrid_astar(lot, veh, (8.15, -4.5, np.pi / 2), (8.0, 2.5, 0.9))
>>> res.success, str(res.status)
(True, 'solved')
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.errors import ConfigError
from reachpark.lot import Lot
from reachpark.path import Path
from reachpark.planning._grid_heuristic import GridHeuristic
from reachpark.planning.arcs import pose_clear, sample_arcs
from reachpark.planning.collision import BodyModel, collision_model
from reachpark.planning.config import HybridAStarConfig
from reachpark.planning.goal_set import GoalSet
from reachpark.planning.reeds_shepp import reeds_shepp_distances, shortest_length
from reachpark.planning.search import (
    EXHAUSTED,
    EXP_LIMIT,
    GROW,
    SOLVED,
    SearchState,
    cell_key,
    search_pose_chunk,
    search_set_chunk,
)
from reachpark.planning.search_result import HybridAStarResult, HybridAStarStats, SearchStatus
from reachpark.vehicle import VehicleParams

__all__ = [
    "BodyModel",
    "HybridAStar",
    "HybridAStarConfig",
    "HybridAStarResult",
    "HybridAStarStats",
    "SearchStatus",
    "plan_hybrid_astar",
]

logger = logging.getLogger(__name__)

_TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------- the planner
def _as_pose(name: str, pose: ArrayLike) -> tuple[float, float, float]:
    try:
        a = np.asarray(pose, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} = {pose!r}: expected a pose (x, y, psi)") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} = {pose!r}: expected a finite pose (x, y, psi)")
    return float(a[0]), float(a[1]), float(a[2])


class HybridAStar:
    """Hybrid A* planner bound to one lot and vehicle.

    Construction precomputes what every query on the lot reuses: the distance field
    and circle cover for the collision test, the motion primitives and their costs, and
    the free cells of the 2-D grid heuristic (whose Dijkstra table is cached per goal
    cell).

    Parameters
    ----------
    lot : reachpark.lot.Lot
        The parking lot (restricted areas and workspace).
    vehicle : VehicleParams
        The ego vehicle.
    config : HybridAStarConfig, optional
        Planner parameters; defaults if omitted.
    """

    def __init__(
        self, lot: Lot, vehicle: VehicleParams, config: HybridAStarConfig | None = None
    ) -> None:
        if config is None:
            config = HybridAStarConfig()
        if not isinstance(config, HybridAStarConfig):
            raise ConfigError(f"config = {config!r}: expected a HybridAStarConfig")
        if not isinstance(vehicle, VehicleParams):
            raise ConfigError(f"vehicle = {vehicle!r}: expected a VehicleParams")
        self.lot = lot
        self.vehicle = vehicle
        self.config = config
        cfg = config
        self.collision = collision_model(
            lot, vehicle, cfg.body, cfg.safety_margin, cfg.distance_field_resolution
        )
        self._col = self.collision.arrays
        self.max_steer = vehicle.max_steer * cfg.steer_fraction
        self.max_curvature = math.tan(self.max_steer) / vehicle.wheelbase
        self.turning_radius = 1.0 / self.max_curvature
        steer = np.linspace(-1.0, 1.0, cfg.n_steer)
        kap = np.tan(steer * self.max_steer) / vehicle.wheelbase
        kap[cfg.n_steer // 2] = 0.0
        dirs = np.concatenate([np.ones(cfg.n_steer), -np.ones(cfg.n_steer)])
        self._prims = np.ascontiguousarray(
            np.column_stack([np.concatenate([kap, kap]), dirs * cfg.motion_length])
        )
        steer2 = np.concatenate([steer, steer])
        base = cfg.motion_length * (
            np.where(dirs < 0, cfg.reverse_cost, 1.0) + cfg.steer_cost * np.abs(steer2)
        )

        def transitions(dir_cost: float) -> NDArray[np.float64]:
            m = len(dirs)
            trans = np.empty((m + 1, m))
            trans[0] = base
            for p in range(m):
                trans[p + 1] = (
                    base
                    + dir_cost * (dirs != dirs[p])
                    + cfg.steer_change_cost * np.abs(steer2 - steer2[p])
                )
            return trans

        self._trans = transitions(cfg.direction_change_cost)
        self._trans_set = transitions(cfg.set_direction_change_cost)
        self._dirs = dirs.astype(int)
        self._probes = np.ascontiguousarray(np.column_stack([self._prims[:, 0], dirs]))
        xmin, ymin, xmax, ymax = lot.bounds
        self._kx0, self._ky0 = float(xmin), float(ymin)
        self._nkx = max(1, math.ceil((xmax - xmin) / cfg.xy_resolution))
        self._nky = max(1, math.ceil((ymax - ymin) / cfg.xy_resolution))
        self._nyaw = max(1, round(_TWO_PI / cfg.yaw_resolution))
        self._yres = _TWO_PI / self._nyaw
        self.grid = GridHeuristic(
            lot, cfg.xy_resolution, min(vehicle.width / 2, vehicle.rear_overhang)
        )

    # -------------------------------------------------------------- helpers
    def pose_free(self, pose: ArrayLike) -> bool:
        """Whether the search's body model clears the lot at ``pose``."""
        return bool(pose_clear(_as_pose("pose", pose), self._col))

    def _fail(self, status: str, message: str, t0: float, **stats: Any) -> HybridAStarResult:
        st = HybridAStarStats(time_s=time.perf_counter() - t0, **stats)
        logger.info("hybrid A*: %s (%s)", status, message)
        return HybridAStarResult(False, SearchStatus(status), message, None, st, self.config.body)

    # ----------------------------------------------------------------- query
    def plan(
        self,
        start: ArrayLike,
        goal: ArrayLike | GoalSet,
        *,
        accept: Callable[[Path], bool] | None = None,
        tie_break: tuple[float, ...] | None = None,
        final_direction: int = 0,
    ) -> HybridAStarResult:
        """Plan from ``start`` to ``goal`` (a pose, or any pose of a goal set).

        Parameters
        ----------
        start : array_like, shape (3,)
            Rear-axle pose ``(x, y, psi)`` in the parking frame.
        goal : array_like, shape (3,) or GoalSet
            A goal pose (reached exactly by an analytic Reeds-Shepp expansion), or a
            :class:`~reachpark.planning.goal_set.GoalSet`: the search then ends at the
            pose of the set with the smallest path cost plus terminal cost (see
            :meth:`_plan_set`).
        accept : callable, optional
            Goal sets only: ``accept(path) -> bool`` decides on the path the search
            found (it ends at ``path.end``; its heading may differ from the set pose's by
            a multiple of 2 pi); a refused end
            pose is dropped and the search goes on, at most ``max_rejections`` times.
            Given ``accept``, the caller checks the path (the exact-footprint check of
            ``verify_footprint`` is left to it).
        tie_break : tuple, optional
            Goal sets only: ``(a1, a2, a3, a4, psi_pref, weight)``, the paper's cost J
            of the end pose times ``weight`` is added to its terminal cost.
        final_direction : {0, -1, 1}
            Goal poses only: the driving direction the path is to end in (0: either).
            A connection that ends in the other direction costs one more
            ``direction_change_cost`` (the paper's pipeline: -1, its final stage
            reverses into the slot).

        Returns
        -------
        HybridAStarResult
            Failures on valid input (no path, budgets exhausted, start or goal in
            collision) are reported through ``status`` and ``message``, not raised.
        """
        if isinstance(goal, GoalSet):
            return self._plan_set(start, goal, accept, tie_break)
        return self._plan_pose(start, goal, final_direction)

    def _plan_pose(
        self, start: ArrayLike, goal: ArrayLike, final_direction: int
    ) -> HybridAStarResult:
        """Search towards a goal pose (see :meth:`plan`)."""
        t0 = time.perf_counter()
        cfg = self.config
        s = _as_pose("start", start)
        g = _as_pose("goal", goal)
        model = cfg.body
        early = self._check_start(s, t0)
        if early is not None:
            return early
        if not pose_clear(g, self._col):
            exact = bool(self.lot.footprint_free(np.array([g]), self.vehicle, cfg.safety_margin)[0])
            extra = (
                " (its exact footprint is free: the circle cover is conservative there)"
                if exact and model != BodyModel.EXACT
                else ""
            )
            return self._fail(
                "goal_in_collision",
                f"the goal pose {g} is in collision under the body model {model}{extra}",
                t0,
            )
        hgrid = self.grid.distances(g[0], g[1])
        h_rs0 = float(shortest_length(s, g, self.turning_radius))
        c0 = self.grid.cell(s[0], s[1])
        h_grid0 = float(hgrid[c0]) if c0 is not None else math.inf
        st = self._new_state(s, max(h_rs0, h_grid0), h_rs0, h_grid0)
        if final_direction not in (-1, 0, 1):
            raise ConfigError(f"final_direction = {final_direction!r}: expected -1, 0 or 1")
        problem = self._problem(hgrid, g, to_set=False, final_direction=final_direction)
        # a zero-length chunk compiles (or loads) the kernel before the clock of the
        # optional wall-clock guard starts: a guard on search time, not on JIT compilation
        search_pose_chunk(st.nodes, st.heap, st.cells, problem, 0)
        t_search = time.perf_counter()
        while True:
            code = search_pose_chunk(st.nodes, st.heap, st.cells, problem, 64)
            status = self._status(code, st, t_search)
            if status is not None:
                break
        stats = st.stats()
        if status != "solved":
            extra = ""
            if status == "no_path" and not math.isfinite(h_grid0):
                extra = " (the 2-D grid of free cells has no route from the start to the goal)"
            return self._fail(status, self._why(status, stats, extra), t0, **stats)
        node = int(st.counters[4])
        kap, lens = st.rs_out[0].copy(), st.rs_out[1].copy()
        path = self._path(s, st, node, kap, lens, g)
        cost = float(st.g_a[node] + st.rs_out[2, 0])
        return self._finish(path, cost, stats, t0)

    def _plan_set(
        self,
        start: ArrayLike,
        goal: GoalSet,
        accept: Callable[[Path], bool] | None,
        tie_break: tuple[float, ...] | None,
    ) -> HybridAStarResult:
        """Search towards a goal set.

        Goal test at every expansion: the node's pose lies in a cell of the set's grid
        whose eight corners are in the set, or an analytic Reeds-Shepp word reaches a
        set pose at one of ``set_shot_offsets`` ahead of or behind the node (the one
        with the heading closest to the node's), or one found on the arcs of the
        primitives' curvatures driven ``set_probe_length`` from the node (single grid
        poses where the set is thin in heading). Each success is a goal record with
        cost ``g + word cost + terminal cost (+ a direction change into the reverse
        final stage after a forward move) + tie-break J``. The heuristic is the grid
        distance to the set's cells plus their smallest terminal cost.
        """
        t0 = time.perf_counter()
        cfg = self.config
        s = _as_pose("start", start)
        early = self._check_start(s, t0)
        if early is not None:
            return early
        if goal.n_poses == 0:
            return self._fail("no_path", f"the goal set {goal.name} is empty", t0)
        cells, costs = goal.xy_costs(
            self.grid.x0, self.grid.y0, self.grid.resolution, (self.grid.nx, self.grid.ny)
        )
        hgrid = self.grid.distances_to_set(goal.key, cells, costs)
        c0 = self.grid.cell(s[0], s[1])
        h_grid0 = float(hgrid[c0]) if c0 is not None else math.inf
        reps, rep_term = self._representatives(s, goal)
        st = self._new_state(s, h_grid0, math.nan, h_grid0)
        problem = self._problem(hgrid, s, to_set=True)
        a1, a2, a3, a4, psi_pref, jw = tie_break or (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        mask = goal.mask.copy()
        gset = (
            mask, goal.terminal_cost, goal.axes, (*s, a1, a2, a3, a4, psi_pref, jw),
            np.asarray(cfg.set_shot_offsets, dtype=float), cfg.set_patience,
            cfg.set_max_heading_error, goal.min_terminal_cost, reps, rep_term,
            self._probes, (float(cfg.set_probe_length), min(goal.resolution[:2]),
                          float(cfg.set_probe_heading_tolerance), *goal.xy_bounds),
            goal.heading_ranges,
        )  # fmt: skip
        rejected = 0
        search_set_chunk(st.nodes, st.heap, st.cells, problem, gset, st.recs, 0)  # compile
        t_search = time.perf_counter()
        while True:
            code = search_set_chunk(st.nodes, st.heap, st.cells, problem, gset, st.recs, 64)
            status = self._status(code, st, t_search)
            if status is None:
                continue
            if status != "solved":
                break
            rec = int(st.counters[4])
            node = int(st.rec_node[rec])
            end = st.rec_end[rec].copy()
            path = self._path(s, st, node, st.rec_kap[rec].copy(), st.rec_len[rec].copy(), end)
            if accept is not None:
                ok = bool(accept(path))
            else:
                ok = not cfg.verify_footprint or bool(
                    self.lot.footprint_free(path.poses, self.vehicle, cfg.safety_margin).all()
                )
            if ok:
                cost = float(st.rec_cost[rec])
                return self._finish(path, cost, st.stats(rejected=rejected), t0, check=False)
            rejected += 1
            if rejected >= cfg.max_rejections:
                status = "rejected"
                break
            st.reject(rec, goal, mask)
        stats = st.stats(rejected=rejected)
        extra = f"; {rejected} end pose(s) refused" if rejected else ""
        if status == "rejected":
            msg = f"every end pose found in {goal.name} was refused ({rejected})"
            return self._fail("no_path", msg, t0, **stats)
        return self._fail(status, self._why(status, stats, extra, target=goal.name), t0, **stats)

    # ---------------------------------------------------------- query parts
    def _representatives(
        self, s: tuple[float, float, float], goal: GoalSet
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The ``set_representatives`` representative poses of the goal set closest to
        ``s`` in Reeds-Shepp distance plus terminal cost (targets of the search's
        Reeds-Shepp heuristic and shots)."""
        reps, term = goal.representatives()
        d = reeds_shepp_distances(reps, s, self.turning_radius) + term
        keep = np.argsort(d, kind="stable")[: self.config.set_representatives]
        return np.ascontiguousarray(reps[keep]), np.ascontiguousarray(term[keep])

    def _check_start(self, s: tuple[float, float, float], t0: float) -> HybridAStarResult | None:
        if not pose_clear(s, self._col):
            return self._fail(
                "start_in_collision",
                f"the start pose {s} is in collision under the body model {self.config.body}",
                t0,
            )
        if cell_key(s, self._keyinfo) < 0:
            return self._fail("no_path", f"the start pose {s} lies outside the lot", t0)
        return None

    def _new_state(
        self, s: tuple[float, float, float], h0: float, h_rs0: float, h_grid0: float
    ) -> SearchState:
        """The storage of one query started at ``s`` (heap key ``w h0``)."""
        cells, w = self._cells(), self.config.heuristic_weight
        return SearchState(s, h0, h_rs0, h_grid0, cells, self._keyinfo, w)

    @property
    def _keyinfo(self) -> tuple[Any, ...]:
        return (
            self._kx0, self._ky0, self.config.xy_resolution, self._nkx, self._nky,
            self._yres, self._nyaw,
        )  # fmt: skip

    def _problem(
        self, hgrid: NDArray[np.float64], goal: Any, *, to_set: bool, final_direction: int = 0
    ) -> tuple:
        cfg = self.config
        dir_cost = cfg.set_direction_change_cost if to_set else cfg.direction_change_cost
        return (
            self._col, self._keyinfo, hgrid, (self.grid.x0, self.grid.y0, self.grid.resolution),
            goal, self.turning_radius, self._prims, self._trans_set if to_set else self._trans,
            self._dirs, float(cfg.heuristic_weight), cfg.rs_interval,
            float(cfg.rs_near_distance),
            (float(cfg.collision_step), cfg.rs_max_candidates, float(cfg.reverse_cost),
             float(dir_cost), float(cfg.steer_cost)),
            cfg.max_expansions, cfg.goal_patience, final_direction,
        )  # fmt: skip

    def _status(self, code: int, st: SearchState, t0: float) -> str | None:
        """The outcome of a search chunk, or None to go on (after growing storage).

        The search stops on counted work (the kernel's codes); the wall clock is read
        only when the optional guard ``wall_time_limit_s`` is set."""
        if code == SOLVED:
            return "solved"
        if code == EXHAUSTED:
            return "no_path"
        if code == EXP_LIMIT:
            return "expansion_limit"
        if code == GROW:
            st.grow()
            return None
        guard = self.config.wall_time_limit_s
        if guard is not None and time.perf_counter() - t0 > guard:
            return "time_limit"
        return None

    def _why(self, status: str, stats: dict[str, Any], extra: str, target: str = "goal") -> str:
        cfg = self.config
        messages = {
            "time_limit": (
                f"wall-clock guard wall_time_limit_s = {cfg.wall_time_limit_s} s fired "
                "(a result that depends on machine load)"
            ),
            "expansion_limit": f"expansion limit of {cfg.max_expansions} reached",
            "no_path": "the search space reachable from the start is exhausted",
        }
        return (
            f"{messages[status]}{extra} after {stats['expansions']} expansions without a "
            f"collision-free connection to the {target}; closest approach "
            f"{stats['closest_approach_m']:.3f} m (body model {cfg.body})"
        )

    def _path(
        self,
        s: tuple[float, float, float],
        st: SearchState,
        node: int,
        kap: NDArray[np.float64],
        lens: NDArray[np.float64],
        end: Any,
    ) -> Path:
        """The sampled path to ``node`` and on along the arcs ``kap, lens`` to ``end``."""
        prims = self._prims
        ni = node
        chain: list[int] = []
        while ni > 0:
            chain.append(int(st.prim_a[ni]))
            ni = int(st.parent_a[ni])
        chain.reverse()
        kappas = np.concatenate([prims[chain, 0], kap]) if chain else kap
        lengths = np.concatenate([prims[chain, 1], lens]) if chain else lens
        rows = sample_arcs(
            s, np.ascontiguousarray(kappas), np.ascontiguousarray(lengths), self.config.path_step
        )
        rows[-1, 1] = end[0]
        rows[-1, 2] = end[1]
        rows[-1, 3] = end[2] + _TWO_PI * round((rows[-1, 3] - end[2]) / _TWO_PI)
        if len(rows) > 1 and rows[-2, 0] == rows[-1, 0]:
            rows[-2, 1:4] = rows[-1, 1:4]
        return Path(
            rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4],
            rows[:, 5].astype(np.int8),
        )  # fmt: skip

    def _finish(
        self, path: Path, cost: float, stats: dict[str, Any], t0: float, check: bool = True
    ) -> HybridAStarResult:
        cfg = self.config
        model = cfg.body
        if check and cfg.verify_footprint:
            free = np.asarray(
                self.lot.footprint_free(path.poses, self.vehicle, cfg.safety_margin), dtype=bool
            )
            if not free.all():
                bad = int(np.flatnonzero(~free)[0])
                return self._fail(
                    "verification_failed",
                    f"the found path collides under the exact footprint at sample {bad} "
                    f"(s = {path.s[bad]:.3f} m); the body model {model} with "
                    f"collision_step {cfg.collision_step} m and path_step {cfg.path_step} m "
                    "did not cover it",
                    t0,
                    **stats,
                )
        st = HybridAStarStats(time_s=time.perf_counter() - t0, **stats)
        msg = (
            f"solved after {st.expansions} expansions and {st.rs_attempts} Reeds-Shepp "
            f"attempts: length {path.length:.2f} m, {path.n_direction_changes} direction "
            f"changes (body model {model})"
        )
        logger.debug("hybrid A*: %s in %.1f ms", msg, 1e3 * st.time_s)
        return HybridAStarResult(True, SearchStatus.SOLVED, msg, path, st, model, cost)

    def _cells(self) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Fresh per-cell tables (best cost so far, closed flag)."""
        n = self._nkx * self._nky * self._nyaw
        return np.full(n, np.inf), np.zeros(n, dtype=np.bool_)


def plan_hybrid_astar(
    lot: Lot,
    vehicle: VehicleParams,
    start: ArrayLike,
    goal: ArrayLike,
    config: HybridAStarConfig | None = None,
) -> HybridAStarResult:
    """Plan one query with a fresh :class:`HybridAStar` (use the class to reuse its
    precomputation across queries on one lot).

    Parameters
    ----------
    lot : reachpark.lot.Lot
        The parking lot.
    vehicle : VehicleParams
        The ego vehicle.
    start, goal : array_like, shape (3,)
        Rear-axle poses ``(x, y, psi)``.
    config : HybridAStarConfig, optional
        Planner parameters.

    Returns
    -------
    HybridAStarResult
    """
    return HybridAStar(lot, vehicle, config).plan(start, goal)
