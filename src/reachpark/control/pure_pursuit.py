"""Pure pursuit of the rear axle (``controller.type = "pure_pursuit"``).

The target is where the feedforward's reference path, from the rear axle's
projection on, leaves the circle of radius ``L = max(min_lookahead, k_v |v|)`` around
the rear axle (past the part's end: on its last piece's extension). The circular arc
from the rear axle, tangent to the heading, through the target has curvature
``2 sin(alpha) / L``, ``alpha`` the target's bearing from the heading. In reverse the
geometry is mirrored (heading flipped by pi, wheel angle negated)::

    c_pp = d 2 sin(alpha_d) / L,     delta = atan(l c_pp) - offset

(``d`` = +1 forward, -1 reverse, ``alpha_d`` the bearing from the heading flipped in
reverse, ``offset`` the estimated steering offset). With ``feedforward = True``, the
pure pursuit curvature of the reference itself (the same law seen from the reference
pose at the rear axle's arc length) is replaced by the feedforward's,
``tan(delta_ff) / l`` one actuator lag ahead: ``c = tan(delta_ff) / l + c_pp -
c_pp,ref``. The command is clipped to the steering and rate limits.
"""

from __future__ import annotations

import math
import time

import numpy as np

from reachpark.control.config import ControllerConfig, PurePursuitConfig
from reachpark.control.lateral import LateralCommand, LateralRequest
from reachpark.control.reference import PolylineTracker
from reachpark.vehicle import VehicleParams

__all__ = ["PurePursuitController", "pursuit_curvature"]


def pursuit_curvature(
    pose: tuple[float, float, float], target: tuple[float, float], direction: int
) -> float:
    """Steering curvature ``tan(delta) / l`` of the pure-pursuit arc from ``pose`` to
    ``target``, driving in ``direction`` (+1 forward, -1 reverse).

    Examples
    --------
    >>> round(pursuit_curvature((0.0, 0.0, 0.0), (1.0, 1.0), 1), 6)   # a quarter circle
    1.0
    >>> round(pursuit_curvature((0.0, 0.0, 0.0), (-1.0, 1.0), -1), 6)  # same, reversing
    1.0
    """
    x, y, psi = pose
    dx, dy = target[0] - x, target[1] - y
    d2 = dx * dx + dy * dy
    if d2 <= 1e-18:
        return 0.0
    # lateral offset of the target in the (mirrored) body frame: 2 sin(alpha) / L = 2 y_b / L^2
    y_b = direction * (-math.sin(psi) * dx + math.cos(psi) * dy)
    return direction * 2.0 * y_b / d2


class PurePursuitController(PolylineTracker):
    """Pure pursuit behind the :class:`~reachpark.control.lateral.LateralController`
    interface.

    Parameters
    ----------
    vehicle : VehicleParams
    config : ControllerConfig
        Uses ``config.pure_pursuit``
        (:class:`~reachpark.control.config.PurePursuitConfig`).
    """

    def __init__(self, vehicle: VehicleParams, config: ControllerConfig) -> None:
        cfg: PurePursuitConfig = config.pure_pursuit
        super().__init__(vehicle, cfg)

    def lookahead_distance(self, v: float) -> float:
        """``max(min_lookahead, lookahead_gain |v|)`` [m]."""
        return max(self.cfg.min_lookahead, self.cfg.lookahead_gain * abs(v))

    def command(self, request: LateralRequest) -> LateralCommand:
        """The pure pursuit steering for one control sample."""
        t0 = time.perf_counter()
        ref = request.reference
        path, d, s = self.polyline(ref), request.direction, request.s
        dist = self.lookahead_distance(request.v)
        x, y, _ = request.pose
        c = pursuit_curvature(request.pose, path.lookahead(x, y, s, dist), d)
        if self.cfg.feedforward:
            p = request.preview
            d_ff = p.delta_ff_ahead(self.lead / self.dt)
            xr, yr = path.point(s)
            psi_r = float(np.interp(s, ref.s, ref.psi_ref))
            c_ref = pursuit_curvature((xr, yr, psi_r), path.lookahead(xr, yr, s, dist), d)
            c += math.tan(d_ff) / self.l - c_ref
        u = math.atan(self.l * c) - request.offset
        u = self.limits.clip(u, request.steer)
        return LateralCommand(
            steer=u, source="pure_pursuit", solve_ms=(time.perf_counter() - t0) * 1e3
        )
