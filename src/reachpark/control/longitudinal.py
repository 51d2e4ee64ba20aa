"""Longitudinal control: speed profiles along the path and speed tracking.

Two speed laws, as in the paper:

* on the Hybrid-A* stage (and every segment before the final maneuver): a speed
  profile along the arc length, at most ``max_speed``, slow enough that the steering
  can follow the plan's curvature changes within its rate limit, accelerating and
  braking within an acceleration limit, with standstill at every cusp;
* on the final reverse maneuver (the clothoid stage): the paper's ``v^d = -nu x``
  (Remark 1), ``x`` the rear axle's x in the parking frame, ``|v^d|`` limited.

The final stop is driven as production parking controllers drive it
(:class:`StopApproach`): within ``approach_distance`` of the plan's end the stop point
is fixed in wheel-odometry coordinates and the distance to go counts down with the
wheel ticks (a pose fix then moves the stop point only by its share of the mean, not
the car); the paper's ``nu x``, which decays towards zero, is floored at a creep speed
(fast enough for frequent ticks); and the brakes come on when the distance to go
equals the braking distance through the powertrain lag (:func:`braking_distance`,
the lag model stepped as the plant steps), so the car stops on the stop point to
about one plant step's travel plus the error of the fixed stop point. Then the
brakes hold the car (standstill hold).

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

__all__ = [
    "SpeedController",
    "SpeedProfile",
    "StopApproach",
    "braking_distance",
    "final_speed_law",
    "speed_profile",
]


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

    :attr:`accel` is the powertrain's acceleration at the present step as the lag model
    (``vehicle.powertrain_tau``) gives it from the loop's own commands: what the
    car's acceleration is before this step's command acts (the stopping law needs it;
    0 after :meth:`reset`, at standstill).
    """

    __slots__ = (
        "_a_next",
        "_e_prev",
        "_i",
        "_lag",
        "_v_prev",
        "a_max",
        "accel",
        "ka",
        "kd",
        "ki",
        "kp",
        "ts",
    )

    def __init__(self, config: LongitudinalConfig, vehicle: VehicleParams, ts: float) -> None:
        self.kp, self.ki, self.kd = config.kp, config.ki, config.kd
        self.ka = config.ka
        self.a_max = vehicle.max_accel
        self.ts = ts
        tau = vehicle.powertrain_tau
        self._lag = ts / tau if tau > 0 else 1.0
        self._i = 0.0
        self._e_prev = 0.0
        self._v_prev: float | None = None
        self.accel = self._a_next = 0.0

    def reset(self) -> None:
        """Forget the integrator and derivative state (at a gear shift, from standstill)."""
        self._i = 0.0
        self._e_prev = 0.0
        self._v_prev = None
        self.accel = self._a_next = 0.0

    def _model(self, a: float) -> float:
        """Step the lag model with the command ``a``; returns ``a``."""
        self.accel = now = self._a_next
        self._a_next = now + self._lag * (a - now)
        return a

    def command(
        self, v_des: float, v: float, a_ff: float = 0.0, a_ref: float | None = None
    ) -> float:
        """Acceleration demand for the desired signed speed ``v_des`` at speed ``v``
        (``a_ref``: the reference's present acceleration, default ``a_ff``)."""
        if v_des == 0.0 and a_ff == 0.0:
            # a standstill demand: brake firmly (the brakes hold the car at v = 0)
            self._e_prev = -v
            self._v_prev = v
            return self._model(-math.copysign(self.a_max, v) if v != 0.0 else 0.0)
        e = v_des - v
        de = (e - self._e_prev) / self.ts
        self._e_prev = e
        a_meas = 0.0 if self._v_prev is None else (v - self._v_prev) / self.ts
        self._v_prev = v
        ar = a_ff if a_ref is None else a_ref
        a = a_ff + self.kp * e + self.ki * self._i + self.kd * de + self.ka * (ar - a_meas)
        if -self.a_max < a < self.a_max:
            self._i += e * self.ts
        return self._model(min(max(a, -self.a_max), self.a_max))


def braking_distance(v: float, a: float, a_brake: float, tau: float, ts: float) -> float:
    """Distance [m] a car at speed ``v`` covers when it brakes with ``a_brake`` from now.

    The powertrain of the plant (paper, Remark 1) stepped as the plant steps it: per
    step of ``ts`` the car moves ``ts v``, then ``v += ts a`` and the acceleration
    follows the demand ``-a_brake`` through the lag ``tau`` (``a += ts / tau (-a_brake
    - a)``); the brakes hold the car once the speed would cross zero. All along the
    direction of travel: ``v >= 0`` the speed magnitude, ``a`` the acceleration now
    (positive: speeding up), ``a_brake > 0``.

    Parameters
    ----------
    v, a : float
        Speed [m/s] and acceleration [m/s^2] now, along the direction of travel.
    a_brake : float
        Deceleration demanded [m/s^2] (> 0).
    tau : float
        Powertrain lag [s] (0: the demand acts at once).
    ts : float
        Plant step [s].

    Returns
    -------
    float
        The distance until standstill [m] (0 for a standing car).

    Examples
    --------
    Without a lag, ``v^2 / (2 a)`` up to the discretisation; the lag adds about ``v
    tau / 2`` at low speed:

    >>> round(braking_distance(1.0, 0.0, 1.0, 0.0, 0.001), 3)
    0.501
    >>> round(braking_distance(0.08, 0.0, 1.0, 0.3, 0.01), 4)
    0.0136
    """
    lag = ts / tau if tau > 0 else 1.0
    d = 0.0
    # at most the steps to stop from v under the full demand, plus the lag's rise
    for _ in range(int((v / a_brake + 10.0 * max(tau, ts) + abs(a) / a_brake) / ts) + 10):
        if v <= 0.0:
            break
        d += ts * v
        v += ts * a
        a += lag * (-a_brake - a)
    return d


class StopApproach:
    """The final stop: distance to go from the wheel odometry, creep, stopping law.

    Within ``config.approach_distance`` of the stop point (by the pose estimate) the
    stop point is fixed in wheel-distance coordinates: each step, the wheel distance
    driven (scale-corrected) plus the estimated distance to go is one reading of where
    the stop point lies, and their mean since the approach began is the stop point
    (the pose fixes' noise averages out, and between fixes nothing moves it). The
    distance to go is that point less the wheel distance driven, exact to the ticks'
    resolution. :meth:`demand` floors the speed demand at the creep speed
    ``max(creep_speed, creep_tick_rate * tick_resolution)``; :meth:`must_brake` says
    when the distance to go is the :func:`braking_distance` with the full brake
    (``vehicle.max_accel``) through the powertrain lag.

    Parameters
    ----------
    config : LongitudinalConfig
    vehicle : VehicleParams
        The controller's model of the car (its powertrain lag and acceleration limit).
    ts : float
        Plant step [s].
    tick_resolution : float
        Wheel travel per tick [m] of the car's wheel-speed sensor (0: exact odometry).

    Attributes
    ----------
    creep : float
        Creep speed [m/s].
    travel : float
        Wheel distance driven [m] (scale-corrected, along the direction of travel).

    Examples
    --------
    Creeping at 0.1 m/s towards a stop point 0.3 m ahead, the pose estimate's
    distance to go 1 cm off, alternately long and short: the stop point is the mean of
    the readings, and the car brakes 1.9 cm before it (the braking distance from 0.1
    m/s through the 0.3 s lag), when it truly has 1.9 cm to go.

    >>> from reachpark.control.config import LongitudinalConfig
    >>> from reachpark.vehicle import VehicleParams
    >>> stop = StopApproach(LongitudinalConfig(), VehicleParams(), 0.01, 0.02)
    >>> stop.creep  # 4 ticks per second of 2 cm
    0.08
    >>> k = 0
    >>> while not stop.must_brake(0.1, 0.0):
    ...     k += 1
    ...     stop.advance(0.001)
    ...     _ = stop.locate(0.3 - 0.001 * k + 0.01 * (-1) ** k)
    >>> round(stop.d_go, 4), round(0.3 - 0.001 * k, 4)
    (0.0191, 0.019)
    >>> round(braking_distance(0.1, 0.0, 1.0, 0.3, 0.01), 4)
    0.0191
    """

    __slots__ = ("_lag", "_n", "_point", "_sum", "a_brake", "creep", "travel", "ts", "window")

    def __init__(
        self,
        config: LongitudinalConfig,
        vehicle: VehicleParams,
        ts: float,
        tick_resolution: float = 0.0,
    ) -> None:
        self.creep = max(config.creep_speed, config.creep_tick_rate * tick_resolution)
        self.window = config.approach_distance
        self.a_brake = vehicle.max_accel
        self._lag = vehicle.powertrain_tau
        self.ts = ts
        self.travel = 0.0
        self._sum = 0.0
        self._n = 0
        self._point = math.inf

    @property
    def d_go(self) -> float:
        """Distance to go [m]: the stop point less the wheel distance driven (inf
        before the approach began)."""
        return self._point - self.travel

    @property
    def active(self) -> bool:
        """True once the approach began (the estimate came within the window)."""
        return self._n > 0

    def advance(self, travel: float) -> None:
        """Count ``travel`` metres of (scale-corrected) wheel distance along the
        direction of travel since the previous step (call every step of the part)."""
        self.travel += travel

    def locate(self, d_est: float) -> float:
        """The distance to go [m], given the pose estimate's distance to go ``d_est``
        now (a reading of the stop point once the approach began)."""
        if self._n or d_est <= self.window:
            self._sum += d_est + self.travel
            self._n += 1
            self._point = self._sum / self._n
        return self.d_go

    def demand(self, vmag: float) -> float:
        """The speed demand's magnitude, floored at the creep speed in the approach."""
        return max(vmag, self.creep) if self._n else vmag

    def must_brake(self, v: float, a: float, scale: float = 0.0) -> bool:
        """True when the brakes must come on: the distance to go is at most the braking
        distance from wheel speed ``v`` and acceleration ``a`` (magnitudes along the
        direction of travel) with the speed scale error ``scale`` (true distance over
        wheel distance, less 1)."""
        if not self._n:
            return False
        if self.d_go <= 0.0:
            return True
        bd = braking_distance(v, a, self.a_brake, self._lag, self.ts)
        return self.d_go <= (1.0 + scale) * bd
