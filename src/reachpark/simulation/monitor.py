"""The safety monitor of the closed loop: the clearance of the car's footprint ahead.

Every check, the monitor takes the poses the car will occupy over its stopping
distance plus a look-ahead (:meth:`SafetyMonitor.horizon`): the reference ahead of the
car's progress, and the car's own predicted motion (a kinematic arc from its estimated
pose at its present wheel angle, which is where any controller drives it first); the
exact rectangular footprint at each pose is measured against the objects the car knows
(:mod:`reachpark.simulation.perception`). Below ``margin`` the loop stops the car
(:class:`~reachpark.simulation.config.MonitorConfig`).

Against the lot's own obstacles the reference ahead is the plan, free by construction;
what can hit them is a car that is off it. :meth:`SafetyMonitor.displaced` moves the
reference poses ahead sideways by the car's present lateral error from the reference
(the footprint of a car that keeps its error), and :meth:`SafetyMonitor.lot_clearance`
measures them against the lot; below ``lot_margin`` and by half of it below the
reference's own clearance the loop stops the car.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import NDArray

from reachpark.lot import footprint_distance
from reachpark.simulation.config import MonitorConfig
from reachpark.vehicle import VehicleParams, footprint

__all__ = ["SafetyMonitor", "footprint_distance"]


class SafetyMonitor:
    """Clearance checks of the poses ahead of the car.

    Parameters
    ----------
    vehicle : VehicleParams
        The car's body (the controller's model).
    config : MonitorConfig

    Examples
    --------
    >>> from reachpark.simulation.config import MonitorConfig
    >>> from reachpark.vehicle import VehicleParams
    >>> m = SafetyMonitor(VehicleParams(), MonitorConfig())
    >>> round(m.horizon(1.0), 3)  # 1 m/s: braking 0.5 m, reaction 0.1 m, look-ahead 1 m
    1.6
    """

    def __init__(
        self, vehicle: VehicleParams, config: MonitorConfig, lot: shapely.Geometry | None = None
    ) -> None:
        self.vehicle = vehicle
        self.config = config
        self.decel = min(config.decel, vehicle.max_accel)
        self.min_clearance = math.inf
        #: the lot's obstacles (one geometry, prepared) or None: not watched
        self.lot = lot if lot is not None and config.watch_lot and not lot.is_empty else None
        if self.lot is not None:
            shapely.prepare(self.lot)
        #: least predicted clearance to the lot ever seen [m]
        self.min_lot_clearance = math.inf

    def horizon(self, speed: float) -> float:
        """Distance [m] to check ahead at ``speed``: stopping distance plus look-ahead."""
        v = abs(speed)
        c = self.config
        return v * v / (2.0 * self.decel) + v * c.reaction_s + c.lookahead

    def predicted(
        self, pose: Sequence[float], steer: float, direction: int, length: float, ds: float = 0.1
    ) -> NDArray[np.float64]:
        """Poses of a constant-steering arc of ``length`` from ``pose`` (the car's own
        motion before feedback changes it), every ``ds`` metres."""
        n = max(2, math.ceil(length / ds) + 1)
        s = np.linspace(0.0, length, n) * direction
        k = math.tan(steer) / self.vehicle.wheelbase
        x0, y0, p0 = pose
        psi = p0 + k * s
        if abs(k) < 1e-9:
            x, y = x0 + s * math.cos(p0), y0 + s * math.sin(p0)
        else:
            x = x0 + (np.sin(psi) - math.sin(p0)) / k
            y = y0 - (np.cos(psi) - math.cos(p0)) / k
        return np.column_stack([x, y, psi])

    @staticmethod
    def displaced(pose: Sequence[float], ahead: NDArray[np.float64]) -> NDArray[np.float64]:
        """The reference poses ``ahead`` (the first at the car's progress) moved sideways
        by the lateral error of ``pose`` from the first (left positive), headings kept.

        Examples
        --------
        >>> ahead = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
        >>> SafetyMonitor.displaced((0.0, -0.1, 0.02), ahead).round(3).tolist()
        [[0.0, -0.1, 0.0], [1.0, -0.1, 0.0]]
        """
        if not len(ahead):
            return ahead
        x0, y0, p0 = ahead[0]
        e = -(pose[0] - x0) * math.sin(p0) + (pose[1] - y0) * math.cos(p0)
        out = ahead.copy()
        out[:, 0] -= e * np.sin(ahead[:, 2])
        out[:, 1] += e * np.cos(ahead[:, 2])
        return out

    def lot_clearance(self, poses: NDArray[np.float64], remember: bool = True) -> float:
        """Least clearance of the footprint at ``poses`` to the lot's obstacles
        (``inf`` when the lot is not watched); with ``remember``, kept in
        :attr:`min_lot_clearance` (the least prediction)."""
        if self.lot is None or not len(poses):
            return math.inf
        cars = shapely.polygons(footprint(self.vehicle, poses))
        m = float(np.min(shapely.distance(cars, self.lot)))
        if remember:
            self.min_lot_clearance = min(self.min_lot_clearance, m)
        return m

    def clearance(
        self, poses: NDArray[np.float64], objects: Sequence[NDArray[np.float64]]
    ) -> float:
        """Least clearance of the footprint at ``poses`` to ``objects`` (and remember the
        least ever seen in :attr:`min_clearance`)."""
        d = footprint_distance(self.vehicle, poses, objects)
        m = float(d.min()) if d.size else math.inf
        self.min_clearance = min(self.min_clearance, m)
        return m

    def blocked(self, clearance: float) -> bool:
        """Whether a clearance calls for a stop."""
        return clearance < self.config.margin
