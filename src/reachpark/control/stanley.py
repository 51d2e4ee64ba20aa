"""Stanley steering (``controller.type = "stanley"``), forward and in reverse.

Forward (Hoffmann, Tomlin, Montemerlo, Thrun 2007) the control point is the front
axle: its cross-track error ``e_f`` from the feedforward's front-axle path (the
reference poses moved a wheelbase along their heading), and::

    delta = delta_ff - e_psi - atan(k e_f / (v_soft + |v|))

With the kinematic model, ``e_f`` then decays like ``exp(-k s / (v_soft + |v|))``
over the travelled distance ``s``. In reverse the geometry is mirrored: heading flipped
by pi, wheel angle negated, and the rear axle, which now leads, is the control point
with its own cross-track error ``e_lat``::

    delta = delta_ff + e_psi - atan(k_reverse e_lat / (v_soft + |v|))

(``e_lat`` and ``e_psi`` are the tracking loop's errors, positive left of the plan's
heading and ``psi - psi_plan``, less the feedforward's own.) ``delta_ff`` is the
feedforward steering one actuator lag ahead, less the estimated steering offset; with
``feedforward = False`` it is only the negated offset (the classic law). The command
is clipped to the steering and rate limits.
"""

from __future__ import annotations

import math
import time

from reachpark.control.config import ControllerConfig, StanleyConfig
from reachpark.control.lateral import LateralCommand, LateralRequest
from reachpark.control.reference import PolylineTracker
from reachpark.vehicle import VehicleParams

__all__ = ["StanleyController"]


class StanleyController(PolylineTracker):
    """Stanley behind the :class:`~reachpark.control.lateral.LateralController` interface.

    Parameters
    ----------
    vehicle : VehicleParams
    config : ControllerConfig
        Uses ``config.stanley`` (:class:`~reachpark.control.config.StanleyConfig`).
    """

    def __init__(self, vehicle: VehicleParams, config: ControllerConfig) -> None:
        cfg: StanleyConfig = config.stanley
        # the front axle's reference path: the reference moved a wheelbase ahead
        super().__init__(vehicle, cfg, ahead=vehicle.wheelbase)

    def front_error(self, request: LateralRequest) -> float:
        """Cross-track error [m] of the front axle from the front-axle reference path,
        positive left."""
        front = self.polyline(request.reference)
        x, y, psi = request.pose
        fx, fy = x + self.l * math.cos(psi), y + self.l * math.sin(psi)
        s = request.s
        reach = 1.0 + abs(request.e_lat)
        _, e = front.project(fx, fy, s - reach, s + reach)
        return e

    def command(self, request: LateralRequest) -> LateralCommand:
        """The Stanley steering for one control sample."""
        t0 = time.perf_counter()
        cfg, p = self.cfg, request.preview
        d_ff = -request.offset
        if cfg.feedforward:
            d_ff += p.delta_ff_ahead(self.lead / self.dt)
        e_psi = request.e_psi - float(p.e_psi_ff[0])
        speed = cfg.softening_speed + abs(request.v)
        if request.direction >= 0:
            u = d_ff - e_psi - math.atan(cfg.k * self.front_error(request) / speed)
        else:
            e_lat = request.e_lat - float(p.e_lat_ff[0])
            u = d_ff + e_psi - math.atan(cfg.k_reverse * e_lat / speed)
        u = self.limits.clip(u, request.steer)
        return LateralCommand(steer=u, source="stanley", solve_ms=(time.perf_counter() - t0) * 1e3)
