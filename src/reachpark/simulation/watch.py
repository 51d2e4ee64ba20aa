"""The closed loop's watch over the lot: perception, the safety monitor, replanning.

:class:`Watch` is what :class:`~reachpark.simulation.tracking.TrackingLoop` consults
when a scenario has events (objects that appear): while the car drives it checks the
footprint ahead against the objects the car knows (:meth:`Watch.must_stop`); once the
car has stopped for an object it decides (:meth:`Watch.at_standstill`) to drive on
when the way is clear, to replan from the estimated pose after ``wait_s`` (the
replanner is any callable ``(pose, objects) -> Replan``, e.g.
:class:`reachpark.planning.replan.Replanner`), or, after ``block_timeout_s``, that the
car is blocked. Every decision depends on simulated time only, never on wall time.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from enum import StrEnum
from typing import Any

import numpy as np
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
    """

    def __init__(
        self,
        events: Sequence[ObjectEvent],
        vehicle: VehicleParams,
        perception: PerceptionConfig,
        monitor: MonitorConfig,
        replanner: Callable[[Sequence[float], Sequence[NDArray[np.float64]]], Any] | None = None,
    ) -> None:
        self.events = tuple(events)
        self.vehicle = vehicle
        self.config = monitor
        self.perception = Perception(self.events, perception)
        self.monitor = SafetyMonitor(vehicle, monitor)
        self.replanner = replanner if monitor.replan else None
        self.stops: list[dict[str, Any]] = []
        self.replans: list[dict[str, Any]] = []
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
        object it stands near is not stopped); a stop is recorded with its reason."""
        objs = self.perception.known(t, pose)
        if not objs:
            return False
        length = self.monitor.horizon(speed)
        if not self._approaching(pose, steer, direction, length, ahead, objs):
            return False
        clear = self._last
        self.stops.append(
            {"t": t, "x": float(pose[0]), "y": float(pose[1]), "clearance_m": clear}
        )
        log.info(
            "stop for an object at t = %.2f s: clearance %.3f m ahead < margin %.3f m",
            t, clear, self.config.margin,
        )
        self._still_since = None
        return True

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
        objs = self.perception.known(t, pose)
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
            res = self.replanner(tuple(float(p) for p in pose), objs)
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
            if res.success:
                self._still_since = None
                return Action.REPLANNED, res
        if waited >= c.block_timeout_s:
            return Action.BLOCKED, None
        return Action.WAIT, None

    # ------------------------------------------------------------------ afterwards
    def metrics(
        self, t: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64],
        psi: NDArray[np.float64],
    ) -> dict[str, Any]:
        """``stops_for_objects``, ``replans``, ``replan_latency_ms_median``,
        ``min_clearance_m`` (the true footprint against the true objects while they
        exist) and ``object_contacts`` (samples where they touched)."""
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
        return {
            "stops_for_objects": len(self.stops),
            "replans": len(self.replans),
            "replans_succeeded": sum(
                r["status"] in ("clothoid", "planned") for r in self.replans
            ),
            "replan_latency_ms_median": float(np.median(lat)) if lat else math.nan,
            "min_clearance_m": float(clear.min()) if np.isfinite(clear).any() else math.nan,
            "object_contacts": int(np.count_nonzero(clear <= 0.0)),
        }
