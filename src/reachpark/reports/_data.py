"""Read-only views of plans and runs, from live objects or from run-directory files.

Every figure and report function accepts either a live object (:class:`~reachpark.Plan`,
:class:`~reachpark.SimulationResult`) or what :func:`reachpark.io.read_run_dir` returns
(the ``plan.json`` dict, the ``trajectory.csv`` columns, the ``metrics.json`` dict).
These views turn both into the same plain arrays, so there is one drawing code path.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import NDArray

from reachpark.errors import ConfigError
from reachpark.reports.labels import guarded_plan
from reachpark.scenario import scenario_from_mapping
from reachpark.vehicle import VehicleParams

__all__ = ["LotView", "PlanView", "RunView", "lot_view", "plan_view", "run_view"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class LotView:
    """Polygons of a lot as ``(N, 2)`` arrays with their ``zone_names`` labels."""

    areas: tuple[NDArray[np.float64], ...]
    names: tuple[str, ...]
    workspace: NDArray[np.float64] | None = None
    slot: NDArray[np.float64] | None = None

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the workspace (or of the areas)."""
        pts = self.workspace if self.workspace is not None else np.vstack(self.areas)
        return (
            float(pts[:, 0].min()),
            float(pts[:, 1].min()),
            float(pts[:, 0].max()),
            float(pts[:, 1].max()),
        )


def lot_view(lot: Any) -> LotView:
    """A :class:`LotView` of a :class:`reachpark.lot.Lot` (or of a ``LotView``)."""
    if isinstance(lot, LotView):
        return lot
    d = lot.to_dict()
    names = tuple(d.get("restricted_area_names") or ())
    areas = tuple(np.asarray(a, dtype=float) for a in d["restricted_areas"])
    if len(names) != len(areas):
        names = ("restricted",) * len(areas)
    ws = np.asarray(d["workspace"], dtype=float) if d.get("workspace") else None
    slot = np.asarray(d["slot"], dtype=float) if d.get("slot") else None
    return LotView(areas, names, ws, slot)


def _scenario_from_parameters(params: dict[str, Any] | None):
    """Rebuild a scenario from the ``parameters`` of a plan or metrics file (or None)."""
    if not params:
        return None

    data = {k: v for k, v in params.items() if k != "source"}
    try:
        return scenario_from_mapping(data, source=str(params.get("source", "")))
    except Exception as exc:  # a file of another version: figures still work without it
        logger.info("cannot rebuild the scenario from the run's parameters: %s", exc)
        return None


@dataclass(frozen=True, eq=False)
class PlanView:
    """What the figures need of a plan."""

    scenario: str
    success: bool
    status: str
    message: str
    lot: LotView
    vehicle: VehicleParams
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    psi: NDArray[np.float64]
    s: NDArray[np.float64]
    kappa: NDArray[np.float64]
    direction: NDArray[np.int8]
    stage: NDArray[np.str_]
    start: NDArray[np.float64]
    intermediate: NDArray[np.float64] | None
    goal: NDArray[np.float64]
    gear_shifts: int
    timing_s: dict[str, float]
    parameters: dict[str, Any]
    reachable_set: Any = None
    scenario_obj: Any = None
    method: str = ""
    fallback: bool = False
    guarded: bool = False

    @property
    def cusps(self) -> NDArray[np.intp]:
        """Indices where the direction changes (first sample of the new segment)."""
        if len(self.direction) < 2:
            return np.zeros(0, dtype=np.intp)
        return np.flatnonzero(np.diff(self.direction) != 0) + 1

    def segment_slices(self) -> list[slice]:
        """Slices of the single-direction segments."""
        b = [0, *self.cusps.tolist(), len(self.x)]
        return [slice(a, c) for a, c in pairwise(b) if c > a]

    @property
    def poses(self) -> NDArray[np.float64]:
        """``(N, 3)`` poses."""
        return np.column_stack([self.x, self.y, self.psi])


def plan_view(plan: Any) -> PlanView:
    """A :class:`PlanView` of a :class:`~reachpark.Plan` or a ``plan.json`` dict."""
    if isinstance(plan, PlanView):
        return plan
    if isinstance(plan, dict):
        return _plan_view_from_dict(plan)
    if not hasattr(plan, "to_dict") or not hasattr(plan, "lot"):
        raise ConfigError(f"plan = {type(plan).__name__}: expected a reachpark Plan or plan dict")
    p = plan.path
    if p is not None:
        arrays = (p.x, p.y, p.psi, p.s, p.kappa, p.direction)
        stage = np.asarray(plan.stage, dtype=str)
    else:
        arrays = tuple(np.zeros(0) for _ in range(6))
        stage = np.zeros(0, dtype=str)
    return PlanView(
        scenario=plan.scenario.name,
        success=bool(plan.success),
        status=str(plan.status),
        message=str(plan.message),
        lot=lot_view(plan.lot),
        vehicle=plan.scenario.vehicle,
        x=np.asarray(arrays[0], float),
        y=np.asarray(arrays[1], float),
        psi=np.asarray(arrays[2], float),
        s=np.asarray(arrays[3], float),
        kappa=np.asarray(arrays[4], float),
        direction=np.asarray(arrays[5], np.int8),
        stage=stage,
        start=np.asarray(plan.start, float),
        intermediate=None if plan.intermediate is None else np.asarray(plan.intermediate, float),
        goal=np.asarray(plan.goal, float),
        gear_shifts=int(plan.gear_shifts),
        timing_s={k: float(v) for k, v in plan.timing_s.items()},
        parameters=plan.scenario.to_dict(),
        reachable_set=plan.reachable_set,
        scenario_obj=plan.scenario,
        method=str(getattr(plan, "method", "")),
        fallback=bool(getattr(plan, "fallback", False)),
        guarded=guarded_plan(getattr(plan, "fallback_reasons", ()), str(plan.message)),
    )


def _plan_view_from_dict(d: dict[str, Any]) -> PlanView:
    if not str(d.get("format", "")).startswith("reachpark.plan/"):
        raise ConfigError(f"plan format = {d.get('format')!r}: expected 'reachpark.plan/1'")
    params = d.get("parameters") or {}
    scen = _scenario_from_parameters(params)
    if scen is not None:
        lot = lot_view(scen.build_lot())
    else:
        areas = tuple(np.asarray(a, float) for a in d.get("restricted_areas", []))
        lot = LotView(areas, ("restricted",) * len(areas))
    vehicle = VehicleParams.from_dict(d["vehicle"]) if d.get("vehicle") else VehicleParams()
    path = d.get("path") or {}

    def arr(k: str, dtype: Any = float) -> NDArray[Any]:
        return np.asarray(path.get(k) or [], dtype=dtype)

    inter = d.get("intermediate")
    return PlanView(
        scenario=str(d.get("scenario", "")),
        success=bool(d.get("success", False)),
        status=str(d.get("status", "")),
        message=str(d.get("message", "")),
        lot=lot,
        vehicle=vehicle,
        x=arr("x"),
        y=arr("y"),
        psi=arr("psi"),
        s=arr("s"),
        kappa=arr("kappa"),
        direction=arr("direction", np.int8),
        stage=np.asarray(path.get("stage") or [], dtype=str),
        start=np.asarray(d.get("start") or [math.nan] * 3, float),
        intermediate=None if inter is None else np.asarray(inter, float),
        goal=np.asarray(d.get("goal") or [0.0, 0.0, 0.0], float),
        gear_shifts=int(d.get("gear_shifts") or 0),
        timing_s={k: float(v) for k, v in (d.get("timing_s") or {}).items() if v is not None},
        parameters=params,
        scenario_obj=scen,
        method=str(d.get("method") or ""),
        fallback=bool(d.get("fallback", False)),
        guarded=guarded_plan(d.get("fallback_reasons") or (), str(d.get("message", ""))),
    )


@dataclass(frozen=True, eq=False)
class RunView:
    """What the tracking figures and the report need of a closed-loop run.

    ``traj`` holds the ``trajectory.csv`` columns plus ``segment`` (index of the plan's
    driving segment) and ``stage`` (0 global, 1 local: the plan's stage at the sample's
    reference point) per sample.
    """

    name: str
    plan: PlanView
    traj: dict[str, NDArray[np.float64]]
    metrics: dict[str, Any]
    success: bool
    status: str
    message: str
    parameters: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    #: The safety monitor's log: ``{"stops": [...], "replans": [...]}``, each entry a
    #: dict with ``t`` [s] (empty for a run without events).
    safety: dict[str, Any] = field(default_factory=dict)

    @property
    def vehicle(self) -> VehicleParams:
        """The run's vehicle."""
        return self.plan.vehicle

    @property
    def has_trajectory(self) -> bool:
        """Whether a closed-loop log is available."""
        return len(self.traj.get("t", ())) > 1

    @property
    def cusp_times(self) -> NDArray[np.float64]:
        """Times at which the gear changes [s]."""
        if not self.has_trajectory:
            return np.zeros(0)
        d = self.traj["direction"]
        idx = np.flatnonzero(np.diff(d) != 0) + 1
        return self.traj["t"][idx]

    def steer_reference(self) -> NDArray[np.float64]:
        """The plan's front-wheel angle ``atan(kappa l)`` at each sample's reference
        point (nearest plan sample of the segment being driven) [rad]."""
        return self._ref_lookup(np.arctan(self.plan.kappa * self.vehicle.wheelbase))

    def _ref_lookup(self, values: NDArray[Any]) -> NDArray[Any]:
        tr = self.traj
        n = len(tr["t"])
        out = np.full(n, np.nan) if values.dtype.kind == "f" else np.empty(n, values.dtype)
        slices = self.plan.segment_slices()
        if not slices:
            return out
        seg = tr["segment"].astype(int)
        xr = np.where(np.isfinite(tr["x_ref"]), tr["x_ref"], tr["x"])
        yr = np.where(np.isfinite(tr["y_ref"]), tr["y_ref"], tr["y"])
        for j in np.unique(seg):
            sl = slices[int(np.clip(j, 0, len(slices) - 1))]
            m = np.flatnonzero(seg == j)
            px, py = self.plan.x[sl], self.plan.y[sl]
            for a in range(0, len(m), 1024):
                mm = m[a : a + 1024]
                d2 = (xr[mm, None] - px[None]) ** 2 + (yr[mm, None] - py[None]) ** 2
                out[mm] = values[sl][np.argmin(d2, axis=1)]
        return out


def _segments_from_direction(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    if len(direction) == 0:
        return np.zeros(0)
    return np.concatenate([[0], np.cumsum(np.diff(direction) != 0)]).astype(float)


def _plan_stage(rv: RunView) -> None:
    """Set ``traj["stage"]`` (0 global, 1 local) from the plan's stage at each sample's
    reference point, the same for a live result and a run read from files (the
    controller's own stage flag, if logged, stays in ``traj["stage_log"]``)."""
    tr = rv.traj
    if not tr or "t" not in tr:
        return
    if "stage" in tr:
        tr["stage_log"] = tr["stage"]
    codes = np.where(rv.plan.stage == "local", 1.0, 0.0)
    tr["stage"] = rv._ref_lookup(codes) if len(codes) else np.zeros(len(tr["t"]))


def run_view(run: Any, *, name: str | None = None, label: str = "") -> RunView:
    """A :class:`RunView` of a :class:`~reachpark.SimulationResult` or a run record
    (``reachpark.io.RunRecord``: ``plan`` dict, ``trajectory`` columns, ``metrics``)."""
    if isinstance(run, RunView):
        return run
    if hasattr(run, "scenario") and hasattr(run, "tracking"):
        pv = plan_view(run.plan)
        traj: dict[str, NDArray[np.float64]] = {}
        if run.tracking is not None and run.tracking.log:
            traj = {k: np.asarray(v, dtype=float) for k, v in run.tracking.log.items()}
        rv = RunView(
            name=name or run.scenario.name,
            plan=pv,
            traj=traj,
            metrics=dict(run.metrics),
            success=bool(run.success),
            status=str(run.status),
            message=str(run.message),
            parameters=run.scenario.to_dict(),
            label=label,
            safety=run.tracking.safety_log if run.tracking is not None else {},
        )
        _plan_stage(rv)
        return rv
    if hasattr(run, "plan") and hasattr(run, "trajectory") and hasattr(run, "metrics"):
        pv = plan_view(run.plan)
        traj = {k: np.asarray(v, dtype=float) for k, v in (run.trajectory or {}).items()}
        if traj and "t" in traj:
            traj.setdefault("segment", _segments_from_direction(traj["direction"]))
        m = dict(run.metrics)
        params = m.pop("parameters", None) or pv.parameters
        safety = m.pop("safety_log", None)
        rv = RunView(
            name=name or str(m.get("scenario") or pv.scenario or getattr(run, "path", "run")),
            plan=pv,
            traj=traj,
            metrics=m,
            success=bool(m.get("success", False)),
            status=str(m.get("status", "")),
            message=str(m.get("message", "")),
            parameters=params,
            label=label,
            safety=safety if isinstance(safety, dict) else {},
        )
        _plan_stage(rv)
        return rv
    raise ConfigError(
        f"run = {type(run).__name__}: expected a SimulationResult or a run record "
        "(reachpark.io.read_run_dir)"
    )
