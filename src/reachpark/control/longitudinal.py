"""Longitudinal control: speed profiles along the path and speed tracking.

Two speed laws, as in the paper:

* on the Hybrid-A* stage (and every segment before the final maneuver): a speed
  profile along the arc length, at most ``max_speed``, slow enough that the steering
  can follow the plan's curvature changes within its rate limit, accelerating and
  braking within an acceleration limit, with standstill at every cusp;
* on the final reverse maneuver (the clothoid stage): the paper's ``v^d = -nu x``
  (Remark 1), ``x`` the rear axle's x in the parking frame, ``|v^d|`` limited, ending
  when ``x <= x_stop`` and the car stands.

The speed is tracked through the powertrain lag by a PID loop with the reference's
own acceleration fed forward and an acceleration feedback that damps the lag
(:class:`SpeedController`), so the car keeps up with its profile when starting and
braking instead of creeping at the ends of segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.control.config import FeedforwardConfig, LongitudinalConfig
from reachpark.vehicle import VehicleParams

__all__ = ["SpeedController", "SpeedProfile", "final_speed_law", "speed_profile"]


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """Speed magnitude along one driving segment.

    Attributes
    ----------
    s : ndarray
        Arc length from the segment start [m].
    v_cap : ndarray
        Speed bound *without* the acceleration ramp from standstill (speed limit,
        steering-rate limit, ``nu x`` law, braking to the segment end) [m/s]; the
        controller and the MPC's prediction use it.
    v : ndarray
        The profile [m/s] (``v_cap`` with the acceleration ramp from standstill),
        zero at both ends.
    t : ndarray
        Time along the profile from the segment start [s].
    """

    s: NDArray[np.float64]
    v_cap: NDArray[np.float64]
    v: NDArray[np.float64]
    t: NDArray[np.float64]

    @property
    def duration(self) -> float:
        """Duration of the segment along the profile [s]."""
        return float(self.t[-1])


def speed_profile(
    s: ArrayLike,
    delta_path: ArrayLike,
    vehicle: VehicleParams,
    ff: FeedforwardConfig,
    *,
    x: ArrayLike | None = None,
    nu: float | None = None,
    local_from: float | None = None,
    initial_steer: float | None = None,
    steer_slope: ArrayLike | None = None,
) -> SpeedProfile:
    """Time-optimal-ish speed profile along a segment (two-pass, acceleration limited).

    Parameters
    ----------
    s : array_like
        Arc length from the segment start, increasing [m].
    delta_path : array_like
        Steering ``atan(kappa l)`` of the plan at ``s`` [rad].
    vehicle : VehicleParams
    ff : FeedforwardConfig
        Margins (``speed_margin``, ``accel_margin``, ``rate_margin``), ``steer_window``
        and ``min_speed``.
    x, nu, local_from : optional
        On the final maneuver: the rear axle's x along the segment, the gain ``nu``
        and the arc length where the local stage starts; from there on the speed is
        at most ``nu * x`` (the paper's law).
    initial_steer : float, optional
        The wheel angle the segment must start with (no steering at standstill): the
        mismatch ``D`` to the plan's initial steering is a jump, driven at the
        heading-error budget's speed until the steering has caught up.
    steer_slope : array_like, optional
        ``|d delta / ds|`` of the plan's own steering at ``s`` [rad/m]: the speed there
        is at most ``plan_rate_margin * max_steer_rate / slope``, so the plan's steering,
        driven at this profile, changes no faster than the car can steer (the smoother
        may bend a short segment sharply where it plans to drive slowly).
    """
    s = np.asarray(s, dtype=float)
    dp = np.asarray(delta_path, dtype=float)
    v_max = ff.speed_margin * vehicle.max_speed
    a_max = ff.accel_margin * vehicle.max_accel
    rate = ff.rate_margin * vehicle.max_steer_rate
    cap = np.full(s.shape, v_max)
    if len(s) >= 2 and s[-1] > s[0]:
        h = 0.5 * ff.steer_window
        change = np.abs(np.interp(s + h, s, dp) - np.interp(s - h, s, dp))
        with np.errstate(divide="ignore"):
            lim = np.where(
                change > 1e-9, rate * ff.steer_window / np.maximum(change, 1e-12), np.inf
            )
        cap = np.minimum(cap, lim)
        # heading-error budget at quick steering changes (see FeedforwardConfig)
        hj = 0.5 * ff.jump_window
        jump = np.abs(np.interp(s + hj, s, dp) - np.interp(s - hj, s, dp))
        with np.errstate(divide="ignore"):
            lim2 = np.where(
                jump > 1e-9,
                4.0
                * vehicle.wheelbase
                * rate
                * ff.jump_heading_error
                / np.maximum(jump, 1e-12) ** 2,
                np.inf,
            )
        cap = np.minimum(cap, np.maximum(lim2, ff.min_speed))
    if steer_slope is not None:
        slope = np.asarray(steer_slope, dtype=float)
        with np.errstate(divide="ignore"):
            lim3 = ff.plan_rate_margin * vehicle.max_steer_rate / np.maximum(slope, 1e-12)
        cap = np.minimum(cap, np.maximum(lim3, ff.min_speed))
    if initial_steer is not None and len(s) >= 2:
        jump0 = abs(float(dp[0]) - float(initial_steer))
        if jump0 > 1e-6:
            v_c = max(
                ff.min_speed, 4.0 * vehicle.wheelbase * rate * ff.jump_heading_error / jump0**2
            )
            d_c = v_c * jump0 / rate  # distance covered while the steering catches up
            cap = np.where(s - s[0] <= d_c, np.minimum(cap, v_c), cap)
    if x is not None and nu is not None:
        xs = np.asarray(x, dtype=float)
        mask = s >= (local_from if local_from is not None else s[0])
        cap = np.where(mask, np.minimum(cap, nu * np.maximum(xs, 0.0)), cap)
    n = len(s)
    ds = np.diff(s)
    # backward pass: braking to standstill at the end
    vb = cap.copy()
    if n:
        vb[-1] = 0.0
    for i in range(n - 2, -1, -1):
        vb[i] = min(vb[i], math.sqrt(vb[i + 1] ** 2 + 2.0 * a_max * ds[i]))
    # forward pass: acceleration from standstill
    vf = vb.copy()
    if n:
        vf[0] = 0.0
    for i in range(n - 1):
        vf[i + 1] = min(vf[i + 1], math.sqrt(vf[i] ** 2 + 2.0 * a_max * ds[i]))
    vm = np.maximum(0.5 * (vf[1:] + vf[:-1]), ff.min_speed)
    t = np.concatenate([[0.0], np.cumsum(ds / vm)]) if n else np.zeros(0)
    return SpeedProfile(s=s, v_cap=vb, v=vf, t=t)


def final_speed_law(x: float, nu: float, v_limit: float) -> float:
    """The paper's ``v^d = -nu x`` with ``|v^d| <= v_limit`` (reverse: negative)."""
    return -min(max(nu * x, 0.0), v_limit)


class SpeedController:
    """PID speed loop with acceleration feedback, producing the powertrain's demand.

    ``a^d = a_ff + kp e + ki int(e) + kd de/dt + ka (a_ref - a)`` with ``e = v^d - v``,
    clipped to ``max_accel`` (with anti-windup: the integrator holds while saturated).
    ``a`` is the measured acceleration, the wheel speed's difference over the last
    plant step (zero at standstill); ``a_ref`` is the reference's acceleration now
    (``a_ff`` is that of the demand a powertrain lag ahead). The ``ka`` term damps the
    loop through the powertrain lag, so ``kp`` can be high. A standstill demand
    (``v^d = 0`` with no feedforward) brakes firmly.
    """

    __slots__ = ("_e_prev", "_i", "_v_prev", "a_max", "ka", "kd", "ki", "kp", "ts")

    def __init__(self, config: LongitudinalConfig, vehicle: VehicleParams, ts: float) -> None:
        self.kp, self.ki, self.kd = config.kp, config.ki, config.kd
        self.ka = config.ka
        self.a_max = vehicle.max_accel
        self.ts = ts
        self._i = 0.0
        self._e_prev = 0.0
        self._v_prev: float | None = None

    def reset(self) -> None:
        """Forget the integrator and derivative state (at a gear shift)."""
        self._i = 0.0
        self._e_prev = 0.0
        self._v_prev = None

    def command(
        self, v_des: float, v: float, a_ff: float = 0.0, a_ref: float | None = None
    ) -> float:
        """Acceleration demand for the desired signed speed ``v_des`` at speed ``v``
        (``a_ref``: the reference's present acceleration, default ``a_ff``)."""
        if v_des == 0.0 and a_ff == 0.0:
            # a standstill demand: brake firmly (the brakes hold the car at v = 0)
            self._e_prev = -v
            self._v_prev = v
            return -math.copysign(self.a_max, v) if v != 0.0 else 0.0
        e = v_des - v
        de = (e - self._e_prev) / self.ts
        self._e_prev = e
        a_meas = 0.0 if self._v_prev is None else (v - self._v_prev) / self.ts
        self._v_prev = v
        ar = a_ff if a_ref is None else a_ref
        a = a_ff + self.kp * e + self.ki * self._i + self.kd * de + self.ka * (ar - a_meas)
        if -self.a_max < a < self.a_max:
            self._i += e * self.ts
        return min(max(a, -self.a_max), self.a_max)
