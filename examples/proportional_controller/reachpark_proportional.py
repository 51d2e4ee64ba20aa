"""A proportional path-tracking controller: the smallest controller of one's own.

``delta = delta_ff - offset - k_lat * de_lat - direction * k_psi * de_psi``

with ``de_lat``, ``de_psi`` the lateral and heading errors less the feedforward's own
offsets from the plan (:class:`reachpark.control.lateral.LateralRequest`). Signs:
``e_lat > 0`` is left of the plan, ``e_psi > 0`` is turned counter-clockwise from it,
a positive wheel angle turns left. Forward, both errors call for steering right. In
reverse the heading term changes sign with ``direction``: backing up, a positive wheel
angle turns the heading clockwise. The lateral term keeps its sign, because in
reverse a lateral error is removed by turning the heading the other way. Per metre
travelled, the lateral error then obeys
``e'' + (k_psi / l) e' + (k_lat / l) e = 0`` in both directions (``l`` the
wheelbase). With the defaults the damping is 0.65 and the natural frequency
0.44 rad/m.

Use it in one of two ways:

* as a plugin file, ``reachpark --plugin reachpark_proportional.py simulate 7m-free
  --controller proportional`` (or ``plugins = ["reachpark_proportional.py"]`` in a
  scenario or study file);
* as an installed package, ``pip install ./examples/proportional_controller``: its entry
  point (group ``reachpark.controllers``) makes ``controller.type = "proportional"``
  known without any ``plugins`` key.

Its gains are ``controller.params.k_lat`` and ``controller.params.k_psi``: set them in
a scenario (``[controller.params]``), override them (``--config``), sweep and tune them.
"""

from __future__ import annotations

import math

from reachpark.control.lateral import LateralCommand, LateralRequest
from reachpark.control.registry import register_controller
from reachpark.errors import ConfigError

__all__ = ["Proportional"]


class Proportional:
    """Feedforward plus proportional feedback on the lateral and heading errors.

    Parameters
    ----------
    vehicle : reachpark.vehicle.VehicleParams
        The controller's vehicle (wheelbase, steering limit, actuator lag).
    config : reachpark.control.config.ControllerConfig
        The whole controller configuration (unused here but for its sample time).
    k_lat : float
        Gain on the lateral error [rad/m] (``controller.params.k_lat``).
    k_psi : float
        Gain on the heading error [rad/rad] (``controller.params.k_psi``).
    dt : float
        Control sample time [s] (``controller.params.dt``).
    """

    name = "proportional"

    def __init__(self, vehicle, config, k_lat: float = 0.5, k_psi: float = 1.5, dt: float = 0.05):
        for name, value in (("k_lat", k_lat), ("k_psi", k_psi), ("dt", dt)):
            if not value > 0:
                raise ConfigError(
                    param=f"controller.params.{name}", detail=f" = {value!r}: expected > 0"
                )
        self.vehicle = vehicle
        self.k_lat, self.k_psi = float(k_lat), float(k_psi)
        self.dt, self.horizon = float(dt), 2
        self._lag_steps = vehicle.steer_time_constant / self.dt

    def reset(self) -> None:
        """Nothing to forget: the law has no state."""

    def command(self, request: LateralRequest) -> LateralCommand:
        """The steering command of one control sample."""
        p = request.preview
        de_lat = request.e_lat - float(p.e_lat_ff[0])
        de_psi = math.remainder(request.e_psi - float(p.e_psi_ff[0]), 2.0 * math.pi)
        feedback = -self.k_lat * de_lat - request.direction * self.k_psi * de_psi
        steer = p.delta_ff_ahead(self._lag_steps) - request.offset + feedback
        limit = self.vehicle.max_steer
        return LateralCommand(steer=min(max(steer, -limit), limit), source="proportional")


# Importing this file as a plugin registers the controller (as an installed package
# the entry point does; replacing it then is a no-op).
register_controller("proportional", Proportional, replace=True)
