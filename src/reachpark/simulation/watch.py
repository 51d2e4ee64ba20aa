"""The closed loop's watch over the lot: perception, the safety monitor, replanning.

:class:`Watch` is what :class:`~reachpark.simulation.tracking.TrackingLoop` consults
while the car drives: it checks the footprint ahead against the objects the car knows
(events: objects that appear) and, with ``monitor.watch_lot``, the displaced reference
ahead against the lot's own obstacles (:meth:`Watch.must_stop`). Once the car has
stopped for an object it decides (:meth:`Watch.at_standstill`) to drive on when the
way is clear, to replan from the estimated pose after ``wait_s`` (the replanner is any
callable ``(pose, objects) -> Replan``, e.g.
:class:`reachpark.planning.replan.Replanner`), or, after ``block_timeout_s``, that the
car is blocked; after a stop for the lot it replans at once (the lot does not move
away) and, with no plan from there, is blocked. A car that ends its final maneuver
with its estimated pose beyond ``monitor.correct_position`` / ``correct_heading_deg``
of the goal gets a final correction (:meth:`Watch.at_goal`: forward, then the clothoid
back, from the replanner's ``correction``). Every decision depends on simulated time
only, never on wall time.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from enum import StrEnum
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from reachpark.lot import footprint_distance
from reachpark.simulation.config import MonitorConfig, ObjectEvent, PerceptionConfig
from reachpark.simulation.monitor import SafetyMonitor
from reachpark.simulation.perception import Perception, objects_at
from reachpark.vehicle import VehicleParams

__all__ = ["Action", "Watch"]

log = logging.getLogger(__name__)


class Action(StrEnum):
    """What a car standing for an object does next."""

    WAIT = "wait"
    RESUME = "resume"
    REPLANNED = "replanned"
    BLOCKED = "blocked"


class Watch:
    """Perception, safety monitor and replanning state of one run.

    Parameters
    ----------
    events : sequence of ObjectEvent
        The objects (parking frame).
    vehicle : VehicleParams
    perception : PerceptionConfig
    monitor : MonitorConfig
    replanner : callable, optional
        ``(pose, objects) -> Replan``; None: the car only waits.
    lot : shapely geometry, optional
        The lot's obstacles (parking frame), watched with ``monitor.watch_lot``.

    Attributes
    ----------
    stops : list of dict
        Every stop: ``t``, ``x``, ``y``, ``clearance_m`` (predicted) and ``reason``
        (``"object"`` or ``"lot"``).
    replans : list of dict
        Every replan: ``t``, ``x``, ``y``, ``status``, ``method``, ``latency_s``.
    corrections : list of dict
        Every final correction tried: ``t``, ``x``, ``y``, ``psi`` (the estimated pose),
        ``status``, ``latency_s``.
    """

    def __init__(
        self,
        events: Sequence[ObjectEvent],
        vehicle: VehicleParams,
        perception: PerceptionConfig,
        monitor: MonitorConfig,
        replanner: Callable[[Sequence[float], Sequence[NDArray[np.float64]]], Any] | None = None,
        lot: shapely.Geometry | None = None,
    ) -> None:
        self.events = tuple(events)
        self.vehicle = vehicle
        self.config = monitor
        self.perception = Perception(self.events, perception)
        self.monitor = SafetyMonitor(vehicle, monitor, lot)
        self._lot_stop = False
        # distance [m] the car may drive before the lot is checked again, and when it
        # was last updated
        self._lot_budget, self._lot_t, self._lot_h = 0.0, -math.inf, 0.0
        self.replanner = replanner if monitor.replan else None
        self.stops: list[dict[str, Any]] = []
        self.replans: list[dict[str, Any]] = []
        self.corrections: list[dict[str, Any]] = []
        self._still_since: float | None = None
        self._last_try = -math.inf
        self._last = math.inf

    # ------------------------------------------------------------------ driving
    def must_stop(
        self,
        t: float,
        pose: Sequence[float],
        speed: float,
        steer: float,
        direction: int,
        ahead: NDArray[np.float64],
    ) -> bool:
        """Whether the footprint over the stopping distance (the reference poses
        ``ahead`` and the car's own predicted arc) comes closer than ``margin`` to a
        known object, and closer than the car is now (a car driving away from an
        object it stands near is not stopped); a stop is recorded with its reason.
        With the lot watched, likewise the reference ``ahead`` displaced by the car's
        lateral error against the lot's obstacles and ``lot_margin``."""
        lot_due = self.monitor.lot is not None and self._lot_due(t, speed)
        if lot_due and self._near_lot(pose, ahead):
            self._record_stop(t, pose, "lot", self.config.lot_margin)
            self._lot_stop = True
            return True
        objs = self.perception.known(t, pose)
        if not objs:
            return False
        length = self.monitor.horizon(speed)
        if not self._approaching(pose, steer, direction, length, ahead, objs):
            return False
        self._record_stop(t, pose, "object", self.config.margin)
        return True

    def _record_stop(self, t: float, pose: Sequence[float], reason: str, margin: float) -> None:
        clear = self._last
        self.stops.append(
            {
                "t": t,
                "x": float(pose[0]),
                "y": float(pose[1]),
                "clearance_m": clear,
                "reason": reason,
            }
        )
        log.info(
            "stop for the %s at t = %.2f s: clearance %.3f m ahead < margin %.3f m",
            reason, t, clear, margin,
        )
        self._still_since = None

    def _lot_due(self, t: float, speed: float) -> bool:
        """Whether the lot must be checked at ``t``: once the car has driven, plus the
        growth of the horizon checked, a third of the last predicted clearance above
        ``lot_margin`` since that check (the poses ahead move by the distance driven,
        their corners by at most twice it, and the lateral error changes by less than
        it), so far from the lot it is checked seldom."""
        if self._lot_t > -math.inf:
            self._lot_budget -= abs(speed) * (t - self._lot_t)
        self._lot_t = t
        h = self.monitor.horizon(speed)
        if self._lot_budget - max(h - self._lot_h, 0.0) > 0.0:
            return False
        self._lot_h = h
        return True

    def _near_lot(self, pose: Sequence[float], ahead: NDArray[np.float64]) -> bool:
        """Whether the reference ahead, displaced by the car's lateral error, comes
        closer to the lot than ``lot_margin``, by half ``lot_margin`` closer than the
        reference itself (a plan that passes close by is tracked, not stopped on) and
        than the car is now (predicted clearance in :attr:`_last`)."""
        m = self.monitor
        if len(ahead) < 2:
            return False
        pred = m.displaced(pose, ahead)[1:]
        self._last = m.lot_clearance(pred)
        self._lot_budget = max(self._last - self.config.lot_margin, 0.0) / 3.0
        if self._last >= self.config.lot_margin:
            return False
        if self._last > m.lot_clearance(ahead[1:], remember=False) - 0.5 * self.config.lot_margin:
            return False
        now = m.lot_clearance(np.asarray([pose], dtype=float), remember=False)
        return self._last < now - 1e-3

    def _approaching(
        self,
        pose: Sequence[float],
        steer: float,
        direction: int,
        length: float,
        ahead: NDArray[np.float64],
        objs: list[NDArray[np.float64]],
    ) -> bool:
        """Whether the poses ahead come closer to an object than ``margin`` and than
        the car's present footprint (its least clearance ahead in :attr:`_last`)."""
        own = self.monitor.predicted(pose, steer, direction, length)
        now = self.monitor.clearance(own[:1], objs)
        poses = np.vstack([own[1:], ahead]) if len(ahead) else own[1:]
        self._last = self.monitor.clearance(poses, objs)
        return self.monitor.blocked(self._last) and self._last < now - 1e-3

    def brake(self, speed: float) -> float:
        """The acceleration command of a stop for an object."""
        return -math.copysign(self.monitor.decel, speed) if speed != 0.0 else 0.0

    # ------------------------------------------------------------------ standing
    def at_standstill(
        self,
        t: float,
        pose: Sequence[float],
        steer: float,
        direction: int,
        ahead: NDArray[np.float64],
    ) -> tuple[Action, Any]:
        """What a car standing for an object does at ``t``: ``(action, replan)``.

        ``ahead`` are the reference poses over the horizon at full speed: the car
        drives on only when those and its own arc over that horizon are clear by
        ``margin`` (a longer horizon than the stop's, so it does not stop again at
        once)."""
        if self._still_since is None:
            self._still_since = t
        self._lot_budget = 0.0  # the next drive starts with a check
        objs = self.perception.known(t, pose)
        if self._lot_stop:
            return self._after_lot_stop(t, pose, objs)
        length = self.monitor.horizon(self.vehicle.max_speed)
        if not objs or not self._approaching(pose, steer, direction, length, ahead, objs):
            log.info("the way is clear at t = %.2f s: driving on", t)
            return Action.RESUME, None
        waited = t - self._still_since
        c = self.config
        if (
            self.replanner is not None
            and waited >= c.wait_s
            and len(self.replans) < c.max_replans
            and t - self._last_try >= c.wait_s
        ):
            self._last_try = t
            res = self._replan(t, pose, objs)
            if res.success:
                self._still_since = None
                return Action.REPLANNED, res
        if waited >= c.block_timeout_s:
            return Action.BLOCKED, None
        return Action.WAIT, None

    @property
    def reason(self) -> str:
        """What the last stop was for: ``"an object"`` or ``"the lot"``."""
        return "the lot" if self.stops and self.stops[-1]["reason"] == "lot" else "an object"

    def _after_lot_stop(
        self, t: float, pose: Sequence[float], objs: list[NDArray[np.float64]]
    ) -> tuple[Action, Any]:
        """Standing after a stop for the lot: a plan from here at once, else blocked."""
        self._lot_stop = False
        if self.replanner is not None and len(self.replans) < self.config.max_replans:
            self._last_try = t
            res = self._replan(t, pose, objs)
            if res.success:
                self._still_since = None
                return Action.REPLANNED, res
        return Action.BLOCKED, None

    def _replan(self, t: float, pose: Sequence[float], objs: list[NDArray[np.float64]]) -> Any:
        """One call of the replanner, recorded."""
        res = self.replanner(tuple(float(p) for p in pose), objs)  # type: ignore[misc]
        self.replans.append(
            {
                "t": t,
                "x": float(pose[0]),
                "y": float(pose[1]),
                "status": str(res.status),
                "method": res.method,
                "latency_s": res.seconds,
            }
        )
        log.info("replan at t = %.2f s: %s (%s)", t, res.status, res.message)
        return res

    # ------------------------------------------------------------------ at the goal
    def at_goal(self, t: float, pose: Sequence[float], goal: Sequence[float]) -> Any:
        """The final correction of a car standing at the end of its final maneuver
        at the estimated ``pose``: a verified path (forward, then the clothoid back into
        ``goal``; the replanner's ``correction``) when the pose is beyond
        ``correct_position`` or ``correct_heading_deg`` of ``goal`` and fewer than
        ``max_corrections`` were tried; else None (the run ends here)."""
        c = self.config
        correct = getattr(self.replanner, "correction", None)
        if correct is None or len(self.corrections) >= c.max_corrections:
            return None
        gx, gy, gp = goal
        far = math.hypot(pose[0] - gx, pose[1] - gy) > c.correct_position
        turned = abs(math.remainder(pose[2] - gp, 2.0 * math.pi)) > math.radians(
            c.correct_heading_deg
        )
        if not (far or turned):
            return None
        res = correct(tuple(float(p) for p in pose), c.correction_length)
        self.corrections.append(
            {
                "t": t,
                "x": float(pose[0]),
                "y": float(pose[1]),
                "psi": float(pose[2]),
                "status": str(res.status),
                "latency_s": res.seconds,
            }
        )
        log.info("final correction at t = %.2f s: %s (%s)", t, res.status, res.message)
        return res if res.success else None

    # ------------------------------------------------------------------ afterwards
    def metrics(
        self, t: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64],
        psi: NDArray[np.float64],
    ) -> dict[str, Any]:
        """``stops_for_objects``, ``stops_for_lot``, ``replans``,
        ``replan_latency_ms_median``, ``min_clearance_m`` (the true footprint against
        the true objects while they exist), ``min_predicted_lot_clearance_m`` (the
        monitor's least prediction against the lot; NaN if not watched) and
        ``object_contacts`` (samples where they touched)."""
        n = len(t)
        clear = np.full(n, np.inf)
        every = 2
        idx = np.unique(np.r_[np.arange(0, n, every), n - 1]) if n else np.zeros(0, int)
        for i in idx:
            objs = objects_at(self.events, float(t[i]))
            if objs:
                clear[i] = footprint_distance(
                    self.vehicle, np.array([[x[i], y[i], psi[i]]]), objs
                )[0]
        lat = [r["latency_s"] * 1e3 for r in self.replans]
        lot_c = self.monitor.min_lot_clearance
        return {
            "stops_for_objects": sum(s["reason"] == "object" for s in self.stops),
            "stops_for_lot": sum(s["reason"] == "lot" for s in self.stops),
            "min_predicted_lot_clearance_m": lot_c if math.isfinite(lot_c) else math.nan,
            "replans": len(self.replans),
            "replans_succeeded": sum(
                r["status"] in ("clothoid", "planned") for r in self.replans
            ),
            "replan_latency_ms_median": float(np.median(lat)) if lat else math.nan,
            "min_clearance_m": float(clear.min()) if np.isfinite(clear).any() else math.nan,
            "object_contacts": int(np.count_nonzero(clear <= 0.0)),
            "final_corrections": sum(r["status"] == "correction" for r in self.corrections),
        }
