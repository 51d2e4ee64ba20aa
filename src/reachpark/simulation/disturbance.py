"""Seeded disturbances of the simulated world, and the named disturbance profiles.

A disturbance configuration collects everything in which the simulated world differs
from the controller's model: process disturbances (offsets, drifts), calibration errors
of the true car, actuator imperfections (dead time, backlash) and sensor imperfections
(pose noise, bias, rate and latency; wheel-speed quantisation). The true car itself (a
whole different :class:`~reachpark.vehicle.VehicleParams`, e.g. another steering rate
or lag) is ``plant.vehicle`` (:class:`~reachpark.simulation.plant.PlantConfig`); the
relative errors here apply on top of it.

The paper applies "bounded disturbances" to its plant but gives no values. The
profiles below are this project's choice. Random values are drawn from
:class:`numpy.random.Generator` streams seeded by the run's seed, so the same seed gives
the same run bit for bit: the original draws (offset, scale, process, uniform noise)
from the seed's own stream in a fixed order, the newer ones (Gaussian pose noise, pose
bias) from a child stream (``SeedSequence(seed, spawn_key=(1,))``), so switching them
on does not change the original draws.

``scale`` multiplies every random bound (steering offset, speed scale, process rates,
pose noise and bias) - not the deterministic errors (wheelbase, steering gain, dead
time, backlash), rates, latencies or resolutions: it is the knob of robustness curves.

Profiles (uniform bounds are half-widths; Gaussian values are standard deviations):

==========  =========================================================================
name        content
==========  =========================================================================
"none"      no disturbance at all.
"paper"     steering offset U(+-0.5 deg), drawn once per run (wheel misalignment);
            speed scale error U(+-3 %), once per run (wheel slip / tyre radius);
            process disturbance on the lateral position rate, perpendicular to the
            heading, U(+-0.02 m/s), and on the heading rate U(+-0.01 rad/s), both held
            for 0.1 s then redrawn (road unevenness, tyre forces the kinematic model
            ignores). Process disturbances act only while the vehicle moves: a car
            standing on its brakes does not drift.
"noisy"     "paper" plus measurement noise on the pose fed to the controller:
            U(+-1 cm) on x and y, U(+-0.2 deg) on psi, drawn at every plant step.
"harsh"     steering offset U(+-1.5 deg), speed scale U(+-10 %), lateral rate
            U(+-0.05 m/s), heading rate U(+-0.03 rad/s), held 0.2 s; pose fixes at
            20 Hz, 50 ms late, with Gaussian noise of 2 cm (x, y) and 0.5 deg (psi).
"mismatch"  "harsh" plus a true car that is not the model: wheelbase +3 %, steering
            gain -5 %, 60 ms steering dead time, 0.5 deg steering backlash.
==========  =========================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from reachpark._validate import check_finite, check_positive, check_range
from reachpark.errors import ConfigError

__all__ = [
    "PLANT_ERRORS",
    "RANDOM_BOUNDS",
    "DisturbanceConfig",
    "DisturbanceRealisation",
    "realise",
]


#: Fields that are random bounds (multiplied by ``scale``).
RANDOM_BOUNDS: tuple[str, ...] = (
    "steer_offset",
    "speed_scale",
    "lateral_rate",
    "heading_rate",
    "meas_xy",
    "meas_psi",
    "pose_std_xy",
    "pose_std_psi",
    "pose_bias_xy",
    "pose_bias_psi",
)

#: Fields that are deterministic errors of the true car or its actuators.
PLANT_ERRORS: tuple[str, ...] = (
    "wheelbase_error",
    "steer_gain_error",
    "steer_gain_speed",
    "steer_dead_time",
    "backlash",
    "odometry_resolution",
)


@dataclass(frozen=True)
class DisturbanceConfig:
    """Everything in which the simulated world differs from the controller's model.

    Parameters
    ----------
    steer_offset : float
        Constant front-wheel angle offset [rad], U(+-bound), drawn once per run.
    speed_scale : float
        Relative error of the true speed over the wheel speed [-], once per run.
    lateral_rate : float
        Additive disturbance of the lateral position rate (perpendicular to the
        heading) [m/s], piecewise constant over ``hold_time``.
    heading_rate : float
        Additive disturbance of the heading rate [rad/s], held like ``lateral_rate``.
    hold_time : float
        Hold time [s] of the process disturbances.
    meas_xy : float
        Uniform noise bound on x and y of every pose fix [m] (white).
    meas_psi : float
        Uniform noise bound on psi of every pose fix [rad].
    moving_only : bool
        Process disturbances act only while the vehicle moves (default True).
    speed_scaled : bool
        Scale the process disturbances by ``|v| / vehicle.max_speed`` (a sideslip /
        curvature error rather than a drift: the bounds are reached at the speed limit).
        Default False: the bounds hold at any speed, the harder case at low speed.
    scale : float
        Factor on every random bound (see :data:`RANDOM_BOUNDS`; default 1).
    pose_rate : float
        Rate of the pose fixes [Hz], rounded to a whole number of plant steps; 0: one
        fix per plant step (default).
    pose_latency : float
        Age of a pose fix when it reaches the controller [s], rounded to plant steps.
    pose_std_xy, pose_std_psi : float
        Standard deviation of the Gaussian white noise of a fix [m, rad].
    pose_bias_xy, pose_bias_psi : float
        Stationary standard deviation of a slowly varying pose bias [m, rad]: a
        first-order Gauss-Markov process per axis (a map misalignment, a drifting
        localisation), common to consecutive fixes.
    pose_bias_time : float
        Correlation time of the bias [s] (default 30 s: a random walk over a maneuver).
    odometry_resolution : float
        Distance per wheel-encoder tick [m]; 0: exact wheel speed (default).
    odometry_window : float
        Counting window [s] of the wheel speed from the ticks (M/T method: the ticks
        in the window over the time between the first and last of them; below two
        ticks per window the period of the last two).
    odometry_timeout : float
        Time without a tick [s] after which the wheel speed reads 0 (standstill;
        default 0.5 s).
    wheelbase_error : float
        Relative error of the true wheelbase over the nominal one (+0.03: 3 % longer).
    steer_gain_error : float
        Relative error of the road-wheel angle over the actuator angle.
    steer_gain_speed : float
        Speed-dependent part of the steering gain error [1/(m/s)]: the gain is
        ``1 + steer_gain_error + steer_gain_speed * |v|``.
    steer_dead_time : float
        Transport delay of the steering command [s], rounded to plant steps.
    backlash : float
        Total play between the steering actuator and the road wheels [rad]: the
        wheels follow the actuator only once the play is taken up (a dead band on
        reversal of the steering direction).
    name : str
        Label (set by :meth:`profile`).
    """

    steer_offset: float = 0.0
    speed_scale: float = 0.0
    lateral_rate: float = 0.0
    heading_rate: float = 0.0
    hold_time: float = 0.1
    meas_xy: float = 0.0
    meas_psi: float = 0.0
    moving_only: bool = True
    speed_scaled: bool = False
    scale: float = 1.0
    pose_rate: float = 0.0
    pose_latency: float = 0.0
    pose_std_xy: float = 0.0
    pose_std_psi: float = 0.0
    pose_bias_xy: float = 0.0
    pose_bias_psi: float = 0.0
    pose_bias_time: float = 30.0
    odometry_resolution: float = 0.0
    odometry_window: float = 0.05
    odometry_timeout: float = 0.5
    wheelbase_error: float = 0.0
    steer_gain_error: float = 0.0
    steer_gain_speed: float = 0.0
    steer_dead_time: float = 0.0
    backlash: float = 0.0
    name: str = "custom"

    PROFILES: ClassVar[tuple[str, ...]] = ("paper", "noisy", "none", "harsh", "mismatch")

    def __post_init__(self) -> None:
        o = "DisturbanceConfig"
        for f in (
            *RANDOM_BOUNDS,
            "scale",
            "pose_rate",
            "pose_latency",
            "odometry_resolution",
            "steer_dead_time",
            "backlash",
        ):
            object.__setattr__(self, f, check_positive(o, f, getattr(self, f), allow_zero=True))
        for f in ("hold_time", "pose_bias_time", "odometry_window", "odometry_timeout"):
            object.__setattr__(self, f, check_positive(o, f, getattr(self, f)))
        if self.speed_scale >= 0.5:
            raise ConfigError(
                f"{o}.speed_scale = {self.speed_scale!r}: expected a number in [0, 0.5)"
            )
        if self.speed_scale * self.scale >= 1.0:
            raise ConfigError(
                f"{o}.scale = {self.scale!r}: expected speed_scale * scale < 1 "
                f"(speed_scale = {self.speed_scale!r})"
            )
        for f in ("wheelbase_error", "steer_gain_error"):
            object.__setattr__(
                self, f, check_range(o, f, getattr(self, f), -0.5, 0.5, lo_open=True, hi_open=True)
            )
        object.__setattr__(
            self, "steer_gain_speed", check_finite(o, "steer_gain_speed", self.steer_gain_speed)
        )
        for f in ("moving_only", "speed_scaled"):
            if not isinstance(getattr(self, f), bool):
                raise ConfigError(f"{o}.{f} = {getattr(self, f)!r}: expected True or False")

    @classmethod
    def profile(cls, name: str, *, scale: float = 1.0) -> DisturbanceConfig:
        """The named profile (see module docs), its random bounds times ``scale``.

        Raises
        ------
        ConfigError
            For an unknown name; the message lists the valid ones.

        Examples
        --------
        >>> DisturbanceConfig.profile("mismatch").steer_dead_time
        0.06
        >>> DisturbanceConfig.profile("harsh", scale=2.0).scale
        2.0
        """
        if name not in cls.PROFILES:
            raise ConfigError(
                f"disturbance profile = {name!r}: expected one of "
                f"{', '.join(map(repr, cls.PROFILES))}"
            )
        if name == "none":
            return cls(name="none", scale=scale)
        paper = dict(
            steer_offset=math.radians(0.5),
            speed_scale=0.03,
            lateral_rate=0.02,
            heading_rate=0.01,
            hold_time=0.1,
        )
        harsh = dict(
            steer_offset=math.radians(1.5),
            speed_scale=0.10,
            lateral_rate=0.05,
            heading_rate=0.03,
            hold_time=0.2,
            pose_rate=20.0,
            pose_latency=0.05,
            pose_std_xy=0.02,
            pose_std_psi=math.radians(0.5),
        )
        mismatch = dict(
            wheelbase_error=0.03,
            steer_gain_error=-0.05,
            steer_dead_time=0.06,
            backlash=math.radians(0.5),
        )
        table: dict[str, dict[str, Any]] = {
            "paper": paper,
            "noisy": {**paper, "meas_xy": 0.01, "meas_psi": math.radians(0.2)},
            "harsh": harsh,
            "mismatch": {**harsh, **mismatch},
        }
        return cls(**table[name], scale=scale, name=name)

    @property
    def is_zero(self) -> bool:
        """True if the simulated world is the controller's model, exactly."""
        return all(getattr(self, f) == 0.0 for f in (*RANDOM_BOUNDS, *PLANT_ERRORS)) and (
            self.pose_rate == 0.0 and self.pose_latency == 0.0
        )

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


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
