"""Steering limits of a lateral controller: angle and rate, with margins.

Every controller clips its command with :class:`SteeringLimits`, so that the angle
and rate limits hold whatever the control law asks for. The actuator is a first-order
lag ``delta' = (u - delta) / T``: its rate is largest at the start of a control
interval, ``|u - delta| / T``, so ``|u - delta| <= T * rate`` bounds the rate over the
whole interval (without a lag, ``|u - delta| <= dt * rate``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from reachpark.vehicle import VehicleParams

__all__ = ["SteeringLimits", "lag_lead"]


@dataclass(frozen=True)
class SteeringLimits:
    """Bounds of the steering command.

    Attributes
    ----------
    max_steer : float
        Largest command ``|u|`` [rad].
    max_step : float
        Largest ``|u - delta|`` from the measured wheel angle ``delta`` [rad].

    Examples
    --------
    >>> lim = SteeringLimits.from_vehicle(VehicleParams(), dt=0.05)
    >>> round(lim.max_step, 3)  # steer_time_constant 0.1 s x max_steer_rate 0.5 rad/s
    0.05
    >>> lim.clip(1.0, 0.2)
    0.25
    """

    max_steer: float
    max_step: float

    @classmethod
    def from_vehicle(
        cls,
        vehicle: VehicleParams,
        dt: float,
        steer_margin: float = 1.0,
        rate_margin: float = 1.0,
    ) -> SteeringLimits:
        """The limits of ``vehicle`` scaled by the margins, for control step ``dt``."""
        rate = rate_margin * vehicle.max_steer_rate
        T = vehicle.steer_time_constant
        step = T * rate if T > 1e-9 else rate * dt
        return cls(steer_margin * vehicle.max_steer, step)

    def clip(self, u: float, delta: float) -> float:
        """``u`` clipped to ``|u| <= max_steer`` and ``|u - delta| <= max_step``.

        The rate bound wins when the measured angle lies beyond ``max_steer`` (a
        smaller margin than the wheel reached): the command then steers back as fast
        as the rate allows.
        """
        u = min(max(u, -self.max_steer), self.max_steer)
        return min(max(u, delta - self.max_step), delta + self.max_step)


def lag_lead(dt: float, time_constant: float) -> float:
    """How far ahead [s] to take a feedforward through the actuator lag.

    A command held over ``dt`` through the lag ``T`` moves the wheel by
    ``(1 - a) (u - delta)``, ``a = exp(-dt / T)``; on a steering ramp the wheel keeps
    to the ramp when the command is the ramp's value ``dt / (1 - a)`` ahead (about
    ``T + dt / 2``; ``dt`` without a lag).

    Examples
    --------
    >>> round(lag_lead(0.05, 0.1), 4)
    0.1271
    >>> lag_lead(0.05, 0.0)
    0.05
    """
    if time_constant <= 1e-9:
        return dt
    return dt / -math.expm1(-dt / time_constant)
