"""The simulated vehicle: the paper's discrete kinematic model with actuators.

The plant is the TRUE car: ``plant.vehicle`` (None: the scenario's, i.e. the
controller's nominal vehicle) with the run's calibration errors
(``disturbance.wheelbase_error``, ``steer_gain_error``, ...) applied on top, so that the
controller's model and the car differ exactly as configured.

Per plant step ``Ts`` (scalar math, no numpy: the loop runs thousands of times):

* steering: the command waits ``dead_steps`` plant steps (transport delay), then drives
  the actuator: first-order lag ``delta' = (u - delta) / T`` (``vehicle.
  steer_time_constant``), the rate clipped to ``vehicle.max_steer_rate`` and the angle
  to ``vehicle.max_steer``; the road wheels follow the actuator angle ``delta``
  through the backlash (a play of ``backlash`` rad: they move only once it is taken
  up) and see ``(steer_gain + steer_gain_speed |v|) * wheel + steer_offset``;
* powertrain (paper, Remark 1): ``a(k+1) = (1 - Ts/tau) a(k) + Ts/tau a^d(k)`` with
  ``|a^d| <= vehicle.max_accel``, ``v(k+1) = v(k) + Ts a(k)``; the gear selects the
  sign of ``v``: the brakes hold the car at ``v = 0`` instead of rolling against the
  gear (and absorb the powertrain state);
* kinematics, eq. (2) of the paper, with the true speed ``(1 + speed_scale) v`` and the
  bounded process disturbances on the lateral position rate and the heading rate.
"""

from __future__ import annotations

import math

from reachpark.simulation.config import PlantConfig
from reachpark.simulation.disturbance import DisturbanceRealisation
from reachpark.vehicle import VehicleParams

__all__ = ["Plant", "PlantConfig"]


class Plant:
    """Disturbed discrete vehicle model (state as plain float attributes).

    Attributes ``x, y, psi, v, steer`` (actuator angle), ``wheel`` (road-wheel angle
    behind the backlash, before gain and offset; used only with a backlash) and
    ``odo`` (signed wheel distance since the start) are the true state.

    Parameters
    ----------
    vehicle : VehicleParams
        The true car (before the realisation's relative errors).
    config : PlantConfig
    disturbance : DisturbanceRealisation
    pose : tuple of float
        Initial rear-axle pose ``(x, y, psi)``.
    steer : float
        Initial front-wheel angle [rad].
    """

    __slots__ = (
        "_a",
        "_delay",
        "_dlat",
        "_dpsi",
        "_gain",
        "_gain_v",
        "_half_play",
        "_hold",
        "_k",
        "_lat",
        "_moving_only",
        "_scale",
        "_speed_scaled",
        "_vmax",
        "_wheelbase",
        "a",
        "gear",
        "max_accel",
        "max_rate",
        "max_steer",
        "odo",
        "offset",
        "psi",
        "steer",
        "steer_rate",
        "tau",
        "ts",
        "tsteer",
        "v",
        "wheel",
        "x",
        "y",
    )

    def __init__(
        self,
        vehicle: VehicleParams,
        config: PlantConfig,
        disturbance: DisturbanceRealisation,
        pose: tuple[float, float, float],
        steer: float = 0.0,
    ) -> None:
        self.ts = config.ts
        self._wheelbase = vehicle.wheelbase * disturbance.wheelbase_scale
        self.max_steer = vehicle.max_steer
        self.max_rate = vehicle.max_steer_rate
        self.max_accel = vehicle.max_accel
        self.tsteer = vehicle.steer_time_constant
        self.tau = vehicle.powertrain_tau
        self.x, self.y, self.psi = (float(p) for p in pose)
        self.steer = min(max(float(steer), -self.max_steer), self.max_steer)
        self.steer_rate = 0.0
        self.wheel = self.steer
        self.odo = 0.0
        self._gain = disturbance.steer_gain
        self._gain_v = disturbance.steer_gain_speed
        self._half_play = 0.5 * disturbance.backlash
        n_dead = disturbance.dead_steps
        self._delay = [self.steer] * n_dead if n_dead > 0 else None
        self.v = 0.0
        self.a = 0.0
        self.gear = 1
        self.offset = disturbance.steer_offset
        self._scale = 1.0 + disturbance.speed_scale
        self._lat = disturbance.lateral.tolist()
        self._dpsi = disturbance.heading.tolist()
        self._hold = disturbance.hold_steps
        self._moving_only = disturbance.moving_only
        self._speed_scaled = disturbance.speed_scaled
        self._vmax = vehicle.max_speed
        self._k = 0
        self._a = self.ts / self.tau if self.tau > 0 else 1.0
        self._dlat = 0.0

    def step(self, steer_cmd: float, accel_cmd: float, gear: int) -> None:
        """Advance one plant step with the steering command, acceleration command
        ``a^d`` and gear (+1 forward, -1 reverse)."""
        ts = self.ts
        # --- kinematics (eq. 2) with the state at step k
        v_true = self._scale * self.v
        g = self._gain + self._gain_v * abs(self.v)
        d_eff = g * (self.wheel if self._half_play > 0.0 else self.steer) + self.offset
        c, s = math.cos(self.psi), math.sin(self.psi)
        j = self._k // self._hold
        if self._speed_scaled:
            f = min(abs(self.v) / self._vmax, 1.0)
            w_lat = f * self._lat[j]
            w_psi = f * self._dpsi[j]
        elif self.v != 0.0 or not self._moving_only:
            w_lat = self._lat[j]
            w_psi = self._dpsi[j]
        else:
            w_lat = w_psi = 0.0
        self.x += ts * (v_true * c - w_lat * s)
        self.y += ts * (v_true * s + w_lat * c)
        self.psi += ts * (v_true / self._wheelbase * math.tan(d_eff) + w_psi)
        self.odo += ts * self.v
        # --- steering: dead time, actuator lag, rate limit, angle limit, backlash
        buf = self._delay
        if buf is not None:
            i = self._k % len(buf)
            buf[i], steer_cmd = steer_cmd, buf[i]
        if self.tsteer > 0:
            rate = (steer_cmd - self.steer) / self.tsteer
        else:
            rate = (steer_cmd - self.steer) / ts
        rate = min(max(rate, -self.max_rate), self.max_rate)
        new = min(max(self.steer + ts * rate, -self.max_steer), self.max_steer)
        self.steer_rate = (new - self.steer) / ts
        self.steer = new
        h = self._half_play
        if h > 0.0:
            if new - self.wheel > h:
                self.wheel = new - h
            elif new - self.wheel < -h:
                self.wheel = new + h
        # --- powertrain (Remark 1) and gear / brakes
        ad = min(max(accel_cmd, -self.max_accel), self.max_accel)
        v_new = self.v + ts * self.a
        self.a += self._a * (ad - self.a)
        self.gear = 1 if gear >= 0 else -1
        if v_new * self.gear < 0.0 or (v_new == 0.0 and ad * self.gear <= 0.0):
            v_new = 0.0
            self.a = 0.0
        self.v = v_new
        self._k += 1
