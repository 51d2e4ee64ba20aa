"""The full start-to-goal plan (paper Sec. III-C, Fig. 7).

Reachable set (cached) -> ranked intermediate poses -> Hybrid A* from the start to the
best reachable one -> clothoid rollout to the goal -> one verified :class:`Plan`.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.config import config_hash, to_mapping
from reachpark.errors import CacheMismatchError, ConfigError
from reachpark.lot import Lot
from reachpark.path import Path
from reachpark.planning.clothoid import RolloutResult, rollout
from reachpark.planning.hybrid_astar import HybridAStar, HybridAStarResult
from reachpark.planning.reachable import (
    ReachableSet,
    compute_reachable_set_for_lot,
    reachable_params,
)
from reachpark.planning.selection import rank_candidates
from reachpark.planning.smoother import smooth_global_stage
from reachpark.planning.verify import Verification, verify_path
from reachpark.scenario import Scenario

__all__ = ["Plan", "Planner", "new_timing", "plan", "with_start"]

logger = logging.getLogger(__name__)

PLAN_FORMAT = "reachpark.plan/1"

#: Circle covers Hybrid A* falls back to when the configured one collides at an end pose.
_FALLBACK_BODIES = ("circles3", "circles2", "circles6", "circles8")


def with_start(scenario: Scenario, start: ArrayLike | None) -> Scenario:
    """The scenario with another start pose ``(x, y, psi)`` (parking frame), validated."""
    if start is None:
        return scenario
    p = np.asarray(start, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"start = {start!r}: expected three finite numbers (x, y, psi)")
    return scenario.with_start_pose(p)


def new_timing() -> dict[str, float]:
    """Seconds per planning stage, all zero."""
    return dict.fromkeys(
        ("reachable_set", "selection", "global", "smoothing", "local", "verification", "total"),
        0.0,
    )


@dataclass(frozen=True, eq=False)
class Plan:
    """A start-to-goal parking plan.

    Attributes
    ----------
    success, status, message
        Outcome. ``status`` is ``"planned"``, ``"empty_reachable_set"``,
        ``"start_in_collision"``, ``"no_candidate_reachable"``.
    path : Path or None
        The joined path (global stage, then the local reverse maneuver).
    stage : ndarray of str or None
        ``"global"`` or ``"local"`` per sample.
    start, intermediate, goal : ndarray
        Poses ``(x, y, psi)``.
    gear_shifts : int
        Direction changes along the whole path (the one at the intermediate pose
        included).
    candidates_tried : int
        How many ranked intermediate poses were tried.
    timing_s : dict
        Seconds per stage: ``reachable_set``, ``selection``, ``global``, ``smoothing``
        (:mod:`reachpark.planning.smoother`), ``local``, ``verification``, ``total``.
    method : str
        ``"reachable"`` (the paper's pipeline) or ``"direct"`` (Hybrid A* straight to
        the goal, :mod:`reachpark.planning.direct`).
    frame : str
        ``"parking"`` (as planned) or ``"world"`` (a copy made by :meth:`in_frame`).
    """

    success: bool
    status: str
    message: str
    scenario: Scenario
    lot: Lot
    path: Path | None
    stage: NDArray[np.str_] | None
    start: NDArray[np.float64]
    intermediate: NDArray[np.float64] | None
    goal: NDArray[np.float64]
    gear_shifts: int
    candidates_tried: int
    timing_s: dict[str, float]
    reachable_set: ReachableSet | None = None
    global_result: HybridAStarResult | None = None
    local_result: RolloutResult | None = None
    verification: Verification | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    method: str = "reachable"
    frame: str = "parking"

    @property
    def vehicle(self):
        """The vehicle of the plan's scenario."""
        return self.scenario.vehicle

    @property
    def local_start(self) -> int | None:
        """Index of the first sample of the local (clothoid) stage."""
        if self.stage is None:
            return None
        idx = np.flatnonzero(self.stage == "local")
        return int(idx[0]) if len(idx) else None

    @property
    def body_model(self) -> str:
        """Body model of the reachable set's collision test (of the Hybrid A* search
        for a direct plan)."""
        if self.method == "direct":
            return self.scenario.planner.hybrid_astar.body_model
        return self.scenario.planner.reachable.body

    def in_frame(self, frame: str) -> Plan:
        """This plan with poses, path and lot in ``frame`` (``"world"`` or
        ``"parking"``); see :func:`reachpark.world.plan_in_frame`."""
        from reachpark.world import plan_in_frame

        return plan_in_frame(self, frame)

    def to_dict(self, frame: str | None = None) -> dict[str, Any]:
        """The ``reachpark.plan/1`` JSON document (SI units, radians).

        Parameters
        ----------
        frame : {"parking", "world"}, optional
            Frame of every pose, path and polygon; default the plan's own
            (``"parking"`` as planned). The document's ``"frame"`` key names it.
        """
        if frame is not None and frame != self.frame:
            return self.in_frame(frame).to_dict()
        path: dict[str, Any] = {
            "s": [],
            "x": [],
            "y": [],
            "psi": [],
            "kappa": [],
            "direction": [],
            "stage": [],
        }
        if self.path is not None and self.stage is not None:
            path = {**self.path.to_dict(), "stage": [str(s) for s in self.stage]}
        t = {
            k: float(self.timing_s.get(k, 0.0))
            for k in ("reachable_set", "selection", "global", "smoothing", "local", "total")
        }
        return {
            "format": PLAN_FORMAT,
            "frame": self.frame,
            "method": self.method,
            "scenario": self.scenario.name,
            "success": bool(self.success),
            "status": self.status,
            "message": self.message,
            "vehicle": self.scenario.vehicle.to_dict(),
            "body_model": self.body_model,
            "global_body_model": self.scenario.planner.hybrid_astar.body_model,
            "restricted_areas": self.lot.to_dict()["restricted_areas"],
            "lot": self.lot.to_dict(),
            "start": [float(v) for v in self.start],
            "intermediate": None
            if self.intermediate is None
            else [float(v) for v in self.intermediate],
            "goal": [float(v) for v in self.goal],
            "gear_shifts": int(self.gear_shifts),
            "candidates_tried": int(self.candidates_tried),
            "timing_s": t,
            "stats": to_mapping(self.stats),
            "parameters": self.scenario.to_dict(),
            "path": path,
        }

    def plot(self, ax: Any = None, **kwargs: Any):
        """Plot like the paper's Fig. 7 (delegates to :mod:`reachpark.reports.plots`)."""
        from reachpark.reports import plots

        return plots.plot_plan(self, ax=ax, **kwargs)


class Planner:
    """The planning pipeline bound to one scenario's lot and vehicle.

    Reuse one instance for many queries on the same lot: the reachable set, the
    collision tables and the Hybrid A* heuristics are computed once.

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
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        reachable_set: ReachableSet | None = None,
        cache_dir: str | FsPath | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> None:
        self.scenario = scenario
        self.lot = scenario.build_lot()
        self.vehicle = scenario.vehicle
        self.cache_dir = FsPath(cache_dir) if cache_dir is not None else None
        self._progress = progress
        cfg = scenario.planner
        self.key = config_hash(
            reachable_params(self.lot, self.vehicle, cfg.clothoid, cfg.reachable)
        )
        if reachable_set is not None and reachable_set.key != self.key:
            raise CacheMismatchError(
                "reachable_set: computed for other parameters than this scenario's "
                f"(key {reachable_set.key}, expected {self.key})"
            )
        self._rs = reachable_set
        self.rs_seconds = 0.0
        self.rs_source = "given" if reachable_set is not None else ""
        self._hastar: HybridAStar | None = None
        self._fallback: dict[str, HybridAStar] = {}

    @property
    def reachable_set(self) -> ReachableSet:
        """The scenario's reachable set (from the cache when it matches, else computed)."""
        if self._rs is None:
            t0 = time.perf_counter()
            path = self.cache_dir / f"{self.key}.npz" if self.cache_dir else None
            if path is not None and path.is_file():
                try:
                    self._rs = ReachableSet.load(str(path), expected_key=self.key)
                    self.rs_source = "cache"
                except (CacheMismatchError, ConfigError) as exc:
                    logger.warning("ignoring cache file %s: %s", path, exc)
            if self._rs is None:
                cfg = self.scenario.planner
                self._rs = compute_reachable_set_for_lot(
                    self.lot, self.vehicle, cfg.clothoid, cfg.reachable, progress=self._progress
                )
                self.rs_source = "computed"
                if path is not None:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    tmp = path.with_suffix(".tmp.npz")
                    self._rs.save(str(tmp))
                    tmp.replace(path)
            self.rs_seconds = time.perf_counter() - t0
        return self._rs

    @property
    def hybrid_astar(self) -> HybridAStar:
        """The Hybrid A* planner of this lot."""
        if self._hastar is None:
            self._hastar = HybridAStar(self.lot, self.vehicle, self.scenario.planner.hybrid_astar)
        return self._hastar

    def _global(self, start: NDArray[np.float64], goal: NDArray[np.float64]) -> HybridAStarResult:
        """Hybrid A* to ``goal``.

        When the circle cover of the configured body model collides at the start or goal
        although the exact footprint is free (a pose close to a wall or a parked car), the
        search is retried with the other covers (fewer circles overhang less at the ends,
        more circles less at the sides). Paths are verified with the exact footprint in
        any case.
        """
        res = self.hybrid_astar.plan(start, goal)
        if res.status not in ("start_in_collision", "goal_in_collision"):
            return res
        for model in _FALLBACK_BODIES:
            if model == self.scenario.planner.hybrid_astar.body_model:
                continue
            if model not in self._fallback:
                cfg = replace(self.scenario.planner.hybrid_astar, body_model=model)
                self._fallback[model] = HybridAStar(self.lot, self.vehicle, cfg)
            alt = self._fallback[model].plan(start, goal)
            if alt.status not in ("start_in_collision", "goal_in_collision") and (
                alt.success or alt.status != "no_path"
            ):
                return alt
        if res.status == "start_in_collision":
            return self._escape(start, goal, res)
        return res

    def _escape(
        self, start: NDArray[np.float64], goal: NDArray[np.float64], res: HybridAStarResult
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
                    alt = ha.plan(end, goal)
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

    def _join_verify(self, gpath: Path | None, lpath: Path) -> tuple[Path, int, Verification]:
        """The global and local stages joined, and their verification."""
        cfg = self.scenario.planner
        path = Path.concatenate([gpath, lpath] if gpath is not None else [lpath])
        n_global = len(path) - len(lpath)
        ver = verify_path(
            path,
            self.lot,
            self.vehicle,
            step=cfg.verify_step,
            goal=(0.0, 0.0, 0.0),
            eps_xy=math.hypot(cfg.clothoid.eps_y, cfg.clothoid.x_stop),
            eps_psi=cfg.clothoid.eps_psi,
            local_start=n_global,
        )
        return path, n_global, ver

    def plan(self, start: ArrayLike | None = None, *, psi_pref_deg: float | None = None) -> Plan:
        """Plan from ``start`` (default: the scenario's) to the goal.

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
            scen = replace(
                scen,
                planner=replace(
                    scen.planner,
                    selection=replace(scen.planner.selection, psi_pref_deg=float(psi_pref_deg)),
                ),
            )
        scen = with_start(scen, start)
        start_pose = scen.start_pose
        goal = np.zeros(3)
        cfg = scen.planner
        timing = new_timing()
        rs = self.reachable_set
        timing["reachable_set"] = self.rs_seconds
        self.rs_seconds = 0.0
        stats: dict[str, Any] = {
            "reachable_set_source": self.rs_source,
            "n_reachable": rs.n_reachable,
            "n_collision_free": rs.n_collision_free,
            "hybrid_astar": [],
        }

        def fail(status: str, message: str, tried: int, inter=None, ga=None) -> Plan:
            timing["total"] = time.perf_counter() - t_all
            return Plan(
                False,
                status,
                message,
                scen,
                self.lot,
                None,
                None,
                start_pose,
                inter,
                goal,
                0,
                tried,
                timing,
                rs,
                ga,
                None,
                None,
                stats,
            )

        if not (
            self.lot.contains_pose(start_pose)
            and self.lot.footprint_free(start_pose[None], self.vehicle)[0]
        ):
            return fail(
                "start_in_collision",
                "the start pose collides with a restricted area or lies outside the lot",
                0,
            )
        if rs.n_collision_free == 0:
            why = (
                "the corridor is too narrow for a single reverse maneuver with this vehicle"
                if rs.n_reachable > 0
                else "no grid pose reaches the goal with a single reverse maneuver"
            )
            return fail(
                "empty_reachable_set", f"S_cfr is empty (|S_r| = {rs.n_reachable}): {why}", 0
            )
        t0 = time.perf_counter()
        cands = rank_candidates(rs.poses(), start_pose, cfg.selection, goal)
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
            t0 = time.perf_counter()
            loc = rollout(inter, self.vehicle, cfg.clothoid)
            v_loc = (
                verify_path(loc.path, self.lot, self.vehicle, step=cfg.verify_step)
                if loc.success
                else None
            )
            timing["local"] += time.perf_counter() - t0
            if not loc.success or (v_loc is not None and not v_loc.ok):
                why = loc.message if not loc.success else v_loc.failures[0]  # type: ignore[union-attr]
                reasons.append(f"candidate {tried}: local path: {why}")
                failed.append(inter)
                continue
            t0 = time.perf_counter()
            if np.allclose(start_pose, inter, atol=1e-9):
                ga = None
                gpath = None
            else:
                ga = self._global(start_pose, inter)
                stats["hybrid_astar"].append(to_mapping(ga.stats))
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
            gpath = ga.path if ga is not None else None
            # ---- smoothing of the global stage (reachpark.planning.smoother) ----
            lpath = loc.path
            if gpath is not None:
                sm = smooth_global_stage(
                    gpath, self.lot, self.vehicle, cfg.smoother, local=lpath,
                    verify_step=cfg.verify_step,
                )  # fmt: skip
                gpath, lpath = sm.path, sm.local  # the junction may move onto the clothoid
                timing["smoothing"] += sm.seconds
                stats["smoother"] = sm.summary()
            # ---- end of smoothing ----
            t0 = time.perf_counter()
            path, n_global, ver = self._join_verify(gpath, lpath)
            if not ver.ok and ga is not None and gpath is not ga.path:
                # ---- the smoothed stage failed the joined verification: raw path ----
                stats["smoother"]["status"] = "raw"
                stats["smoother"]["message"] = f"raw path used: {ver.failures[0]}"
                path, n_global, ver = self._join_verify(ga.path, loc.path)
            stage = np.array(["global"] * n_global + ["local"] * (len(path) - n_global))
            timing["verification"] += time.perf_counter() - t0
            if not ver.ok:
                logger.error("plan failed its own verification: %s", "; ".join(ver.failures))
                reasons.append(f"candidate {tried}: verification: {ver.failures[0]}")
                failed.append(inter)
                continue
            timing["total"] = time.perf_counter() - t_all
            shifts = path.n_direction_changes
            msg = (
                f"planned: {shifts} gear shift(s), {path.length:.2f} m, intermediate pose "
                f"({inter[0]:.2f}, {inter[1]:.2f}, {math.degrees(inter[2]):.0f} deg), "
                f"candidate {tried}"
            )
            return Plan(
                True,
                "planned",
                msg,
                scen,
                self.lot,
                path,
                stage,
                start_pose,
                inter,
                goal,
                shifts,
                tried,
                timing,
                rs,
                ga,
                loc,
                ver,
                stats,
            )
        detail = "; ".join(reasons[:3])
        return fail(
            "no_candidate_reachable",
            f"none of the {tried} best intermediate poses of S_cfr "
            f"(|S_cfr| = {rs.n_collision_free}) could be reached: {detail}",
            tried,
            None,
            last_ga,
        )


def plan(
    scenario: Scenario,
    *,
    start: ArrayLike | None = None,
    reachable_set: ReachableSet | None = None,
    psi_pref_deg: float | None = None,
    cache_dir: str | FsPath | None = None,
) -> Plan:
    """Plan a scenario from its (or a given) start pose to the goal.

    A convenience function over :class:`Planner`.

    Examples
    --------
    >>> import reachpark
    >>> p = reachpark.plan(reachpark.load_scenario("7m-free"))  # doctest: +SKIP
    >>> p.success, p.gear_shifts  # doctest: +SKIP
    (True, 1)
    """
    return Planner(scenario, reachable_set=reachable_set, cache_dir=cache_dir).plan(
        start, psi_pref_deg=psi_pref_deg
    )
