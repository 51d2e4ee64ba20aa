"""Seeded disturbances of the simulated world, and the named disturbance profiles.

A disturbance configuration collects everything in which the simulated world differs
from the controller's model: process disturbances (offsets, drifts), calibration errors
of the true car, actuator imperfections (dead time, backlash) and sensor imperfections
(pose noise, bias, rate and latency; wheel-speed quantisation). The true car itself (a
whole different :class:`~reachpark.vehicle.VehicleParams`, e.g. another steering rate
or lag) is ``plant.vehicle`` (:class:`~reachpark.simulation.plant.PlantConfig`); the
relative errors here apply on top of it.

The paper applies "bounded disturbances" to its plant but gives no values. The
profiles below, and every bound in them, are this project's choice (none is the
paper's). The former name of "mild", "paper", is a deprecated alias: it is still
accepted and gives "mild" (with a logged notice). Random values are drawn from
:class:`numpy.random.Generator` streams seeded by the run's seed, so the same seed gives
the same run bit for bit: the original draws (offset, scale, process, uniform noise)
from the seed's own stream in a fixed order, the newer ones (Gaussian pose noise, pose
bias) from a child stream (``SeedSequence(seed, spawn_key=(1,))``), so switching them
on does not change the original draws.

``scale`` multiplies every random bound (steering offset, speed scale, process rates,
pose noise and bias) - not the deterministic errors (wheelbase, steering gain, dead
time, backlash), rates, latencies or resolutions: it is the knob of robustness curves.

Profiles (uniform bounds are half-widths; Gaussian values are standard deviations):

============  =========================================================================
name          content
============  =========================================================================
"none"        no disturbance at all.
"mild"        steering offset U(+-0.5 deg), drawn once per run (wheel misalignment);
              speed scale error U(+-3 %), once per run (wheel slip / tyre radius);
              process disturbance on the lateral position rate, perpendicular to the
              heading, U(+-0.02 m/s), and on the heading rate U(+-0.01 rad/s), both held
              for 0.1 s then redrawn (road unevenness, tyre forces the kinematic model
              ignores). Process disturbances act only while the vehicle moves: a car
              standing on its brakes does not drift.
"noisy"       "mild" plus measurement noise on the pose fed to the controller:
              U(+-1 cm) on x and y, U(+-0.2 deg) on psi, drawn at every plant step.
"harsh"       steering offset U(+-1.5 deg), speed scale U(+-10 %), lateral rate
              U(+-0.05 m/s), heading rate U(+-0.03 rad/s), held 0.2 s; pose fixes at
              20 Hz, 50 ms late, with Gaussian noise of 2 cm (x, y) and 0.5 deg (psi).
"mismatch"    "harsh" plus a true car that is not the model: wheelbase +3 %, steering
              gain -5 %, 60 ms steering dead time, 0.5 deg steering backlash.
"production"  every effect at once, at values typical of a series car
              (:data:`~reachpark.simulation.config.PRODUCTION`): the process and
              calibration errors of "mild"; wheel ticks of 2 cm (an ABS tone wheel
              of 48 teeth, both edges counted, 96 per turn of a 205/55 R16 tyre of
              1.99 m circumference: 2.07 cm); an 80 ms steering dead time (CAN
              cycles of 10-20 ms each way plus the EPS's own filtering; the middle
              of the 50-100 ms commonly quoted for series EPS, unknown to the
              controller); localisation at 10 Hz, 80 ms late (a camera or GNSS
              pipeline: exposure, processing, bus), Gaussian noise 2 cm / 0.3 deg
              and a slowly varying bias of 2 cm / 0.2 deg (map misalignment);
              wheelbase +2 % (the effective wheelbase of a tyre with slip angles),
              steering gain -3 %, 0.2 deg steering play. These are typical
              figures chosen by this project, not measurements of one car; the
              controller is told none of them (the default estimator ``"auto"``
              picks the EKF for the sparse, late fixes).
============  =========================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from reachpark.simulation.config import (
    DEPRECATED_PROFILES,
    PLANT_ERRORS,
    RANDOM_BOUNDS,
    DisturbanceConfig,
)

__all__ = [
    "DEPRECATED_PROFILES",
    "PLANT_ERRORS",
    "RANDOM_BOUNDS",
    "DisturbanceConfig",
    "DisturbanceRealisation",
    "realise",
]


@dataclass(frozen=True, eq=False)
class DisturbanceRealisation:
    """One seeded draw of all disturbances of a run (pre-drawn, plain floats/arrays).

    Attributes
    ----------
    steer_offset, speed_scale : float
        Constant offsets of this run.
    lateral, heading : ndarray
        Process disturbance values per hold interval.
    hold_steps : int
        Plant steps per hold interval.
    noise : ndarray, shape (n_steps, 3) or None
        Error of a pose fix taken at each plant step on ``(x, y, psi)`` (uniform and
        Gaussian noise plus bias); None if there is none.
    moving_only, speed_scaled : bool
        See :class:`DisturbanceConfig`.
    pose_every, pose_latency_steps : int
        Plant steps between pose fixes and of their latency.
    odometry_resolution : float
        Metres per encoder tick (0: exact).
    odometry_window, odometry_timeout : float
        Wheel-speed window and standstill timeout [s].
    wheelbase_scale, steer_gain, steer_gain_speed : float
        True wheelbase over nominal; steering gain ``steer_gain + steer_gain_speed |v|``.
    dead_steps : int
        Steering dead time in plant steps.
    backlash : float
        Steering play [rad].
    """

    steer_offset: float
    speed_scale: float
    lateral: NDArray[np.float64]
    heading: NDArray[np.float64]
    hold_steps: int
    noise: NDArray[np.float64] | None
    moving_only: bool
    speed_scaled: bool = False
    pose_every: int = 1
    pose_latency_steps: int = 0
    odometry_resolution: float = 0.0
    odometry_window: float = 0.05
    odometry_timeout: float = 0.5
    wheelbase_scale: float = 1.0
    steer_gain: float = 1.0
    steer_gain_speed: float = 0.0
    dead_steps: int = 0
    backlash: float = 0.0


def realise(
    config: DisturbanceConfig, seed: int, n_steps: int, ts: float
) -> DisturbanceRealisation:
    """Draw every disturbance of a run of ``n_steps`` plant steps of ``ts`` seconds.

    The draw order is fixed (offset, scale, process, noise; then, from a child stream,
    Gaussian noise and bias), so the same seed gives the same values, whatever the run
    does.
    """
    rng = np.random.default_rng(seed)
    c = config
    k = c.scale
    hold = max(1, round(c.hold_time / ts))
    n_hold = n_steps // hold + 2
    off = float(rng.uniform(-1.0, 1.0)) * (c.steer_offset * k)
    scale = float(rng.uniform(-1.0, 1.0)) * (c.speed_scale * k)
    lat = rng.uniform(-1.0, 1.0, n_hold) * (c.lateral_rate * k)
    head = rng.uniform(-1.0, 1.0, n_hold) * (c.heading_rate * k)
    noise = None
    if c.meas_xy > 0 or c.meas_psi > 0:
        u = rng.uniform(-1.0, 1.0, (n_steps + 1, 3))
        noise = u * (np.array([c.meas_xy, c.meas_xy, c.meas_psi]) * k)
    extra = _pose_error(c, seed, n_steps + 1, ts)
    if extra is not None:
        noise = extra if noise is None else noise + extra
    return DisturbanceRealisation(
        steer_offset=off,
        speed_scale=scale,
        lateral=lat,
        heading=head,
        hold_steps=hold,
        noise=noise,
        moving_only=c.moving_only,
        speed_scaled=c.speed_scaled,
        pose_every=max(1, round(1.0 / (c.pose_rate * ts))) if c.pose_rate > 0 else 1,
        pose_latency_steps=round(c.pose_latency / ts),
        odometry_resolution=c.odometry_resolution,
        odometry_window=c.odometry_window,
        odometry_timeout=c.odometry_timeout,
        wheelbase_scale=1.0 + c.wheelbase_error,
        steer_gain=1.0 + c.steer_gain_error,
        steer_gain_speed=c.steer_gain_speed,
        dead_steps=round(c.steer_dead_time / ts),
        backlash=c.backlash,
    )


def _pose_error(c: DisturbanceConfig, seed: int, n: int, ts: float) -> NDArray[np.float64] | None:
    """Gaussian noise plus Gauss-Markov bias per plant step, or None if both are off."""
    std = np.array([c.pose_std_xy, c.pose_std_xy, c.pose_std_psi]) * c.scale
    bias = np.array([c.pose_bias_xy, c.pose_bias_xy, c.pose_bias_psi]) * c.scale
    if not (np.any(std > 0) or np.any(bias > 0)):
        return None
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
    out = rng.standard_normal((n, 3)) * std
    if np.any(bias > 0):
        from scipy.signal import lfilter

        phi = math.exp(-ts / c.pose_bias_time)
        w = rng.standard_normal((n, 3))
        w[0] /= math.sqrt(1.0 - phi * phi)  # start in the stationary distribution
        b = lfilter([math.sqrt(1.0 - phi * phi)], [1.0, -phi], w, axis=0)
        out += b * bias
    return out
