"""Replanning from where the car is, around objects that appeared during the run.

The closed loop (:class:`~reachpark.simulation.tracking.TrackingLoop`) calls a
:class:`Replanner` with the car's estimated pose and the outlines of the objects it
knows. The replanner treats each object, grown by a clearance, as one more restricted
area of the lot, and tries, cheapest first:

1. **the clothoid from here** -- when the pose's grid point is in S_cfr (a lookup in
   the set kept from the start), or the pose is off the set's grid: the local
   planner's single reverse maneuver from the present pose, verified with the exact
   footprint against the lot and the objects;
2. **the planner** -- the scenario's own pipeline (Hybrid A* into S_cfr, then its
   fallbacks) on the lot with the objects, from the present pose. Its S_cfr comes from
   the set kept from the start: objects only remove poses, so only the rollouts of
   that S_cfr whose swept region meets an object are checked again, against the
   objects alone (:func:`~reachpark.planning.reachable_update.set_with_areas`), instead
   of computing the set of the lot with them.

Nothing is planned through an object: a result that is not verified is a failure
(``success = False``), and the loop then waits for the objects to leave.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from reachpark.lot import ObstacleZone, footprint_distance
from reachpark.path import Path
from reachpark.planning.clothoid import rollout
from reachpark.planning.collision import BodyModel
from reachpark.planning.pipeline import Planner, lot_context
from reachpark.planning.reachable import ReachableSet
from reachpark.planning.reachable_update import (
    SweptCells,
    distance_field_with_areas,
    set_with_areas,
    swept_cells,
)
from reachpark.planning.verify import verify_plan
from reachpark.scenario import Scenario
from reachpark.vehicle import footprint
from reachpark.world import WorldLotParams, WorldObstacle

__all__ = ["Replan", "ReplanStatus", "Replanner", "in_set", "with_objects"]


#: The swept regions of the last few sets replanned in (by set key; a set's regions
#: depend on nothing else), so that runs on the same lot compute them once.
_SWEPT: dict[str, SweptCells] = {}
_SWEPT_KEPT = 4


class ReplanStatus(StrEnum):
    """How a replan ended."""

    #: the local planner's clothoid from the present pose is free
    CLOTHOID = "clothoid"
    #: the planning pipeline found a verified plan around the objects
    PLANNED = "planned"
    #: the final correction: forward along the heading, then the clothoid into the goal
    CORRECTION = "correction"
    #: no verified plan from here with these objects
    FAILED = "failed"


@dataclass(frozen=True, eq=False)
class Replan:
    """Outcome of one replan.

    Attributes
    ----------
    success : bool
        A verified path from the pose to the goal was found.
    status : ReplanStatus
    message : str
    path : Path or None
    local_start : int or None
        Index of the path's final single reverse maneuver.
    method : str
        The stage that planned (``"clothoid"`` or the plan's ``method``).
    seconds : float
        Wall time of the replan (a statistic only: nothing depends on it).
    """

    success: bool
    status: ReplanStatus
    message: str
    path: Path | None = None
    local_start: int | None = None
    method: str = ""
    seconds: float = 0.0


def _grown(
    objects: Sequence[NDArray[np.float64]], clearance: float, keep_free: shapely.Geometry
) -> list[NDArray[np.float64]]:
    """The outlines grown by ``clearance``, less the region ``keep_free`` (the car's
    present footprint: it may start closer than the clearance, and drive away)."""
    out = []
    for o in objects:
        poly = shapely.Polygon(np.asarray(o, dtype=float))
        grown = poly.buffer(clearance, quad_segs=2) if clearance > 0 else poly
        grown = grown.difference(keep_free)
        parts = getattr(grown, "geoms", [grown])
        for g in parts:
            if g.geom_type == "Polygon" and g.area > 1e-6:
                out.append(np.asarray(g.exterior.coords, dtype=float)[:-1])
    return out


def with_objects(scenario: Scenario, objects: Sequence[NDArray[np.float64]]) -> Scenario:
    """The scenario with each object outline (parking frame) as a restricted area."""
    if not objects:
        return scenario
    lot = scenario.lot
    if isinstance(lot, WorldLotParams):
        to_world = lot.table_transform(scenario.vehicle)
        extra = []
        for i, o in enumerate(objects):
            pts = np.column_stack([o, np.zeros(len(o))])
            w = to_world.poses_to_world(pts)
            extra.append(
                WorldObstacle(f"object{i}", tuple((float(a), float(b)) for a, b in w[:, :2]))
            )
        new_lot: Any = dataclasses.replace(lot, obstacles=(*lot.obstacles, *extra))
    else:
        zones = tuple(
            ObstacleZone(f"object{i}", tuple((float(a), float(b)) for a, b in o))
            for i, o in enumerate(objects)
        )
        new_lot = dataclasses.replace(lot, obstacle_zones=(*lot.obstacle_zones, *zones))
    return dataclasses.replace(scenario, lot=new_lot)


class Replanner:
    """Plans again from a pose with the objects known then.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario (lot, vehicle, planner settings).
    clearance : float
        Distance [m] the objects are grown by (the safety monitor's margin, so that a
        new path does not stop the car again at once).
    cache_dir : path, optional
        Reachable-set cache of the planner.
    lot_clearance : float
        Least clearance [m] of the clothoid from the pose to the lot's own obstacles
        (the safety monitor's ``lot_margin``: a car that stopped for the lot is not sent
        along a path it would stop on again); below it, the planner.
    keep_set : bool
        S_cfr of the lot with objects from the set kept from the start (default: its
        rollouts checked again against the objects alone), or computed on the lot with
        the objects (``False``: the collision pass over all of S_r; the same set, in
        seconds per new object).
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        clearance: float = 0.0,
        cache_dir: Any = None,
        lot_clearance: float = 0.0,
        keep_set: bool = True,
    ):
        self.scenario = scenario
        self.clearance = float(clearance)
        self.lot_clearance = float(lot_clearance)
        self.cache_dir = cache_dir
        self.keep_set = bool(keep_set)
        self.replans: list[Replan] = []
        self._lot = lot_context(scenario).lot  # the lot's structures, shared and cached
        self._base: Planner | None = None  # the planner of the lot without objects
        self._swept: SweptCells | None = None

    @property
    def base(self) -> Planner:
        """The planner of the scenario's lot without objects (its sets: the ones kept
        from the start, from memory or the cache)."""
        if self._base is None:
            self._base = Planner(self.scenario, cache_dir=self.cache_dir)
        return self._base

    def prepare(self) -> Replanner:
        """Compute what replanning around objects needs before the run: the set kept
        from the start and its swept regions (else the first replan with an object
        computes them). Returns the replanner.

        Examples
        --------
        >>> from reachpark.scenario import load_scenario
        >>> rp = Replanner(load_scenario("7m-bottom")).prepare()  # doctest: +SKIP
        """
        cfg = self.scenario.planner
        rs = self.base.reachable_set
        if self._swept is None and self.keep_set and cfg.reachable.body is BodyModel.EXACT:
            self._swept = _SWEPT.get(rs.key)
            if self._swept is None:
                self._swept = swept_cells(rs, self.scenario.vehicle, cfg.clothoid,
                                          cfg.reachable, self._lot)  # fmt: skip
                while len(_SWEPT) >= _SWEPT_KEPT:
                    _SWEPT.pop(next(iter(_SWEPT)))
                _SWEPT[rs.key] = self._swept
        return self

    def _kept_set(self, scen: Scenario, grown: list[NDArray[np.float64]]) -> ReachableSet:
        """S_cfr of the lot with the objects ``grown`` from the set kept from the start
        (:func:`~reachpark.planning.reachable_update.set_with_areas`, only the rollouts
        whose swept region meets an object rolled out again)."""
        self.prepare()
        cfg, lot = scen.planner, lot_context(scen).lot
        # the new lot's distance fields from the kept lot's (Hybrid A*, the set's)
        for res in {cfg.reachable.df_resolution, cfg.hybrid_astar.distance_field_resolution}:
            lot.keep_distance_field(distance_field_with_areas(self._lot.distance_field(res), grown))
        return set_with_areas(
            self.base.reachable_set, lot, scen.vehicle, grown, cfg.clothoid, cfg.reachable,
            self._swept,
        )  # fmt: skip

    def __call__(
        self, pose: Sequence[float], objects: Sequence[NDArray[np.float64]]
    ) -> Replan:
        """A verified path from ``pose`` ``(x, y, psi)`` (parking frame) to the goal
        around ``objects`` (outlines ``(n, 2)``, parking frame)."""
        t0 = time.perf_counter()
        res = self._plan(np.asarray(pose, dtype=float), objects)
        res = dataclasses.replace(res, seconds=time.perf_counter() - t0)
        self.replans.append(res)
        return res

    def correction(self, pose: Sequence[float], length: float) -> Replan:
        """The final correction from ``pose`` ``(x, y, psi)`` (parking frame), a car
        standing near the goal but not at it: ``length`` metres forward along its
        heading (straight wheels), then the local planner's clothoid back into the goal,
        verified with the exact footprint against the lot (and its clearance
        ``lot_clearance``). When that is not free, two and then one third of
        ``length``; a failed :class:`Replan` when none is.

        Examples
        --------
        >>> from reachpark.scenario import load_scenario
        >>> rp = Replanner(load_scenario("7m-bottom"), lot_clearance=0.03)
        >>> r = rp.correction((0.02, -0.03, 0.02), 1.5)  # doctest: +SKIP
        >>> str(r.status), r.path.n_direction_changes, r.local_start > 0  # doctest: +SKIP
        ('correction', 1, True)
        """
        t0 = time.perf_counter()
        res = self._correct(np.asarray(pose, dtype=float), float(length))
        return dataclasses.replace(res, seconds=time.perf_counter() - t0)

    def _correct(self, pose: NDArray[np.float64], length: float) -> Replan:
        vehicle, pcfg = self.scenario.vehicle, self.scenario.planner
        x0, y0, p0 = (float(v) for v in pose)
        for frac in (1.0, 2.0 / 3.0, 1.0 / 3.0):
            n = max(2, int(np.ceil(frac * length / pcfg.clothoid.plan_step)) + 1)
            s = np.linspace(0.0, frac * length, n)
            ahead = np.column_stack([x0 + s * np.cos(p0), y0 + s * np.sin(p0), np.full(n, p0)])
            back = rollout(ahead[-1], vehicle, pcfg.clothoid)
            if not back.success:
                continue
            forward = Path.from_poses(ahead, 1, kappa=np.zeros(n))
            path = Path.concatenate([forward, back.path])
            ver = verify_plan(path, self._lot, vehicle, pcfg, local_start=n)
            if ver.ok and not ver.min_clearance_m < self.lot_clearance:
                msg = f"final correction: {frac * length:.2f} m forward, the clothoid back"
                return Replan(True, ReplanStatus.CORRECTION, msg, path, n, "correction")
        return Replan(False, ReplanStatus.FAILED, "no free final correction from here")

    def _plan(self, pose: NDArray[np.float64], objects: Sequence[NDArray[np.float64]]) -> Replan:
        vehicle = self.scenario.vehicle
        here = shapely.Polygon(footprint(vehicle, pose[None])[0])
        near = min(
            (here.distance(shapely.Polygon(np.asarray(o, dtype=float))) for o in objects),
            default=np.inf,
        )
        if near <= 0.0:
            return Replan(False, ReplanStatus.FAILED, "the car touches an object")
        # the objects grown by the clearance, less the car's own footprint (grown by
        # half its distance from them): the car stopped closer than the clearance
        keep = here.buffer(0.5 * near, quad_segs=2) if objects else here
        grown = _grown(objects, self.clearance, keep)
        pcfg = self.scenario.planner
        if in_set(self.base.reachable_set, pose) is not False:
            r = rollout(pose, vehicle, pcfg.clothoid)
            ver = None
            if r.success:
                ver = verify_plan(r.path, self._lot, vehicle, pcfg, local_start=0)
            if ver is not None and ver.ok and not ver.min_clearance_m < self.lot_clearance:
                # the lot as planned (its cached structures), then the objects alone
                fine = r.path.resample(pcfg.verify_step).poses
                if not grown or float(footprint_distance(vehicle, fine, grown).min()) > 0.0:
                    return Replan(
                        True, ReplanStatus.CLOTHOID, "clothoid from the present pose", r.path,
                        0, "clothoid",
                    )
        planner = self.base
        if grown:
            scen = with_objects(self.scenario, grown)
            kept = self._kept_set(scen, grown) if self.keep_set else None
            planner = Planner(scen, cache_dir=self.cache_dir, reachable_set=kept)
        plan = planner.plan(pose)
        if plan.success and plan.path is not None:
            return Replan(
                True, ReplanStatus.PLANNED, f"planned around {len(objects)} object(s)",
                plan.path, plan.local_start, plan.method,
            )
        return Replan(False, ReplanStatus.FAILED, f"no plan around the objects: {plan.message}")


def in_set(rs: ReachableSet, pose: Sequence[float]) -> bool | None:
    """Whether the grid point nearest to ``pose`` ``(x, y, psi)`` is in S_cfr of ``rs``
    (None: the pose lies off the set's grid, more than half a cell beyond its ends).

    Examples
    --------
    >>> import numpy as np
    >>> ax = np.array([0.0, 1.0])
    >>> free = np.zeros((2, 2, 2), dtype=bool); free[1, 0, 1] = True
    >>> rs = ReachableSet(ax, ax, ax, free, free, {}, "")
    >>> in_set(rs, (0.9, 0.2, 1.1)), in_set(rs, (0.2, 0.2, 0.2)), in_set(rs, (3.0, 0.0, 0.0))
    (True, False, None)
    """
    idx = []
    for axis, v in zip((rs.x, rs.y, rs.psi), pose, strict=True):
        half = 0.5 * (float(axis[1] - axis[0]) if len(axis) > 1 else 0.0)
        if not float(axis[0]) - half <= float(v) <= float(axis[-1]) + half:
            return None
        idx.append(int(np.abs(axis - float(v)).argmin()))
    return bool(rs.collision_free[idx[0], idx[1], idx[2]])
