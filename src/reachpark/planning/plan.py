"""The result of planning: :class:`Plan`, its :class:`PlanStatus` and the endpoint
checks of a plan (the public types of planning, apart from its machinery).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.config import to_mapping
from reachpark.errors import ConfigError
from reachpark.geometry import wrap_angle
from reachpark.path import Path

if TYPE_CHECKING:
    from reachpark.lot import Lot
    from reachpark.planning.clothoid import RolloutResult
    from reachpark.planning.hybrid_astar import HybridAStarResult
    from reachpark.planning.reachable import ReachableSet
    from reachpark.planning.verify import Verification
    from reachpark.scenario import Scenario

__all__ = [
    "FRAMES",
    "PLAN_FORMAT",
    "Plan",
    "PlanStatus",
    "PlannerLike",
    "check_endpoints",
    "new_timing",
    "with_start",
]


PLAN_FORMAT = "reachpark.plan/1"

#: Frames every output can be written in.
FRAMES = ("world", "parking")


def with_start(scenario: Scenario, start: ArrayLike | None) -> Scenario:
    """The scenario with another start pose ``(x, y, psi)`` (parking frame), validated."""
    if start is None:
        return scenario
    try:
        p = np.asarray(start, dtype=float)
    except (TypeError, ValueError):
        p = np.empty(0)
    if isinstance(start, str | bytes) or p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"start = {start!r}: expected three finite numbers (x, y, psi)")
    return scenario.with_start_pose(p)


def new_timing() -> dict[str, float]:
    """Seconds per planning stage, all zero."""
    return dict.fromkeys(
        ("reachable_set", "selection", "global", "smoothing", "local", "verification", "total"),
        0.0,
    )


class PlanStatus(StrEnum):
    """Outcome of a plan (a ``str``: JSON and comparisons see the value)."""

    PLANNED = "planned"
    ALREADY_PARKED = "already_parked"
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"
    EMPTY_REACHABLE_SET = "empty_reachable_set"
    NO_CANDIDATE_REACHABLE = "no_candidate_reachable"
    NO_PATH = "no_path"
    VERIFICATION_FAILED = "verification_failed"
    #: the optional wall-clock guard ``planner.hybrid_astar.wall_time_limit_s`` stopped
    #: a Hybrid A* query of the stage (off by default: searches stop on counted work)
    TIME_LIMIT = "time_limit"


@dataclass(frozen=True, eq=False)
class Plan:
    """A start-to-goal parking plan.

    Attributes
    ----------
    success, status, message
        Outcome; ``status`` is a :class:`PlanStatus`.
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
        The stage that produced the plan: ``"reachable"`` (the reachable-set
        pipeline), ``"extended"`` (its two-maneuver fallback) or ``"direct"`` (Hybrid A*
        straight to the goal, :mod:`reachpark.planning.direct`).
    fallback : bool
        The plan comes from a fallback stage, not from the method asked for.
    fallback_reasons : tuple of dict
        ``{"method", "status", "message"}`` of every stage that failed before.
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
    fallback: bool = False
    fallback_reasons: tuple[dict[str, str], ...] = ()

    def __repr__(self) -> str:
        """One line: status, method, scenario, path length and gear shifts."""
        length = f", {self.path.length:.2f} m" if self.path is not None else ""
        return (
            f"<Plan {self.status}: {self.scenario.name}, method {self.method}{length}, "
            f"{self.gear_shifts} gear shifts>"
        )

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
            return self.scenario.planner.hybrid_astar.body
        return self.scenario.planner.reachable.body

    @property
    def body_models(self) -> dict[str, str | None]:
        """Body model of every stage: ``reachable_set`` (S_cfr's collision test; None
        for a direct plan), ``global`` (the Hybrid A* search), ``local`` (the clothoid
        stage: the rollout S_cfr tested) and ``verification`` (always the exact
        footprint, :mod:`reachpark.planning.verify`)."""
        cfg = self.scenario.planner
        rs = None if self.method == "direct" else str(cfg.reachable.body)
        return {
            "reachable_set": rs,
            "global": str(cfg.hybrid_astar.body),
            "local": rs,
            "verification": "exact",
        }

    @property
    def selection_mode(self) -> str | None:
        """How the end of the global stage was chosen (None for a direct plan)."""
        if self.method == "direct":
            return None
        if self.method == "extended":
            return "goal_set"
        return self.scenario.planner.selection.mode

    def in_frame(self, frame: str) -> Plan:
        """This plan with every pose, path and polygon in ``frame`` (``"world"`` or
        ``"parking"``).

        A plan is computed in the parking frame; the world-frame copy carries the
        transformed path, lot, start, intermediate and goal poses, ``frame = "world"``
        and no reachable set (its grid lives in the parking frame).
        """
        if frame not in FRAMES:
            raise ConfigError(f"frame = {frame!r}: expected one of {', '.join(map(repr, FRAMES))}")
        if frame == self.frame:
            return self
        tf = self.scenario.world_transform
        if frame == "world":
            to_pose, to_path, to_lot = tf.poses_to_world, tf.path_to_world, tf.lot_to_world
        else:
            to_pose, to_path, to_lot = tf.poses_to_parking, tf.path_to_parking, tf.lot_to_parking
        return dataclasses.replace(
            self,
            lot=to_lot(self.lot),
            path=to_path(self.path) if self.path is not None else None,
            start=to_pose(self.start),
            intermediate=to_pose(self.intermediate) if self.intermediate is not None else None,
            goal=to_pose(self.goal),
            reachable_set=None if frame == "world" else self.reachable_set,
            frame=frame,
        )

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
            "selection_mode": self.selection_mode,
            "fallback": bool(self.fallback),
            "fallback_reasons": [dict(r) for r in self.fallback_reasons],
            "scenario": self.scenario.name,
            "success": bool(self.success),
            "status": str(self.status),
            "message": self.message,
            "vehicle": self.scenario.vehicle.to_dict(),
            "body_model": self.body_model,
            "global_body_model": self.scenario.planner.hybrid_astar.body,
            "body_models": self.body_models,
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


class PlannerLike(Protocol):
    """What every planner of :mod:`reachpark.planning.registry` is: bound to one
    scenario and its lot, it plans from the scenario's start or another pose.

    :class:`~reachpark.planning.pipeline.Planner` (the reachable-set pipeline) and
    :class:`~reachpark.planning.direct.DirectPlanner` are planners; so is a user's
    own method registered with :func:`~reachpark.planning.registry.register_method`.
    :func:`reachpark.simulate` takes any of them (``planner=``).

    Attributes
    ----------
    scenario : Scenario
        The scenario it plans (its lot, vehicle and goal).
    lot : Lot
        The scenario's lot, built.
    """

    scenario: Scenario
    lot: Lot

    def plan(self, start: ArrayLike | None = None) -> Plan:
        """A plan from ``start`` ``(x, y, psi)`` (default: the scenario's start)."""
        ...


def check_endpoints(
    scenario: Scenario, lot: Lot, vehicle: Any
) -> tuple[PlanStatus, str, Path | None] | None:
    """What every method checks before planning: ``(status, message, path)`` when the
    start pose collides (or lies outside the lot), the goal footprint collides, or the
    start is already at the goal within the local planner's tolerances (a one-sample
    path); None when planning may go on."""
    start = scenario.start_pose
    cl = scenario.planner.clothoid
    if not (lot.contains_pose(start) and lot.footprint_free(start[None], vehicle)[0]):
        return (
            PlanStatus.START_IN_COLLISION,
            "the start pose collides with a restricted area or lies outside the lot",
            None,
        )
    if not lot.footprint_free(np.zeros((1, 3)), vehicle)[0]:
        return (
            PlanStatus.GOAL_IN_COLLISION,
            "the goal footprint (the parked pose) collides with a restricted area",
            None,
        )
    dxy = math.hypot(start[0], start[1])
    dpsi = abs(float(wrap_angle(start[2])))
    if dxy <= math.hypot(cl.eps_y, cl.x_stop) and dpsi <= cl.eps_psi:
        path = Path(
            np.zeros(1), start[:1], start[1:2], start[2:3], np.zeros(1), np.full(1, -1, np.int8)
        )
        msg = (
            f"already parked: the start is {dxy:.3f} m and {math.degrees(dpsi):.2f} deg "
            "off the goal"
        )
        return PlanStatus.ALREADY_PARKED, msg, path
    return None
