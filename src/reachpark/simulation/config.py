"""Configurations of the simulated world and of how a run is judged.

Plain data, validated on construction, loaded through :mod:`reachpark.config` (the
``disturbance``, ``plant``, ``plant.ekf`` and ``simulation`` tables of a scenario).
This module imports no numerics, so a scenario can be loaded without the tracking loop
and its solvers; :mod:`reachpark.simulation.disturbance`,
:mod:`~reachpark.simulation.plant` and :mod:`~reachpark.simulation.estimator` use these
classes and re-export them.

Goal tolerance (:class:`GoalTolerance`), by default 0.10 m of the rear-axle centre
from the goal and 2 deg of heading.
The paper gives no acceptance criterion; ISO 16787:2017 (assisted parking systems,
performance requirements and test procedures) defines the test procedure for the end
position, but its acceptance values were not available to this project, so the
defaults are this project's choice, sized on the paper's geometry (Table I): the 2.9 m
slot leaves 0.505 m on each side of the 1.89 m car; 0.10 m is a fifth of that, and
2 deg turns the 4.325 m body by at most 0.10 m at its far end. Both are dotted
parameters (``simulation.goal_tolerance.position``, ``.heading_deg``, ``.speed``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

from reachpark._validate import check_bool, check_finite, check_int, check_positive, check_range
from reachpark.config import from_mapping
from reachpark.errors import ConfigError
from reachpark.registry import ENTRY_POINT_GROUPS, Registry
from reachpark.vehicle import VehicleParams

__all__ = [
    "DEPRECATED_PROFILES",
    "DISTURBANCE_PROFILES",
    "PLANT_ERRORS",
    "RANDOM_BOUNDS",
    "DisturbanceConfig",
    "EKFConfig",
    "GoalTolerance",
    "MonitorConfig",
    "ObjectEvent",
    "PerceptionConfig",
    "PlantConfig",
    "SimulationConfig",
]
logger = logging.getLogger(__name__)

#: Former disturbance-profile names, still accepted (with a logged notice): old -> new.
DEPRECATED_PROFILES: dict[str, str] = {"paper": "mild"}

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

    PROFILES: ClassVar[tuple[str, ...]] = (
        "mild",
        "noisy",
        "none",
        "harsh",
        "mismatch",
        "production",
    )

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
        """The named profile (see :mod:`reachpark.simulation.disturbance`; every bound is
        this project's choice), its random bounds times ``scale``.

        A deprecated name (:data:`DEPRECATED_PROFILES`: ``"paper"``) gives the profile
        it was renamed to, under its new name, and logs a notice.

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
        >>> DisturbanceConfig.profile("paper").name  # the former name of "mild"
        'mild'
        """
        if name in DEPRECATED_PROFILES:
            new = DEPRECATED_PROFILES[name]
            logger.warning(
                "disturbance profile %r is deprecated: it is now called %r (its bounds are "
                "this project's choice, not the paper's)",
                name,
                new,
            )
            name = new
        entry = DISTURBANCE_PROFILES.get_entry(name)
        if name not in cls.PROFILES:
            return _registered_profile(cls, name, entry, scale)
        if name == "none":
            return cls(name="none", scale=scale)
        mild = dict(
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
            "production": PRODUCTION,
            "mild": mild,
            "noisy": {**mild, "meas_xy": 0.01, "meas_psi": math.radians(0.2)},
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



#: The "production" profile: every plant effect at a realistic value at once (sources in
#: :mod:`reachpark.simulation.disturbance`).
PRODUCTION: dict[str, Any] = {
    # process and calibration, as "mild": wheel misalignment, tyre radius, drift
    "steer_offset": math.radians(0.5),
    "speed_scale": 0.03,
    "lateral_rate": 0.02,
    "heading_rate": 0.01,
    "hold_time": 0.1,
    # localisation: 10 Hz, 80 ms late, 2 cm / 0.3 deg noise, 2 cm / 0.2 deg slow bias
    "pose_rate": 10.0,
    "pose_latency": 0.08,
    "pose_std_xy": 0.02,
    "pose_std_psi": math.radians(0.3),
    "pose_bias_xy": 0.02,
    "pose_bias_psi": math.radians(0.2),
    # wheel-speed sensor: 2 cm per edge
    "odometry_resolution": 0.02,
    # the true car: wheelbase +2 %, steering gain -3 %, 80 ms EPS dead time, 0.2 deg play
    "wheelbase_error": 0.02,
    "steer_gain_error": -0.03,
    "steer_dead_time": 0.08,
    "backlash": math.radians(0.2),
}

#: ``disturbance.profile`` names: the built-in profiles of
#: :meth:`DisturbanceConfig.profile`, then registered ones, each a
#: :class:`DisturbanceConfig`, a mapping of its fields, or a callable returning either
#: (entry-point group ``reachpark.disturbances``).
DISTURBANCE_PROFILES: Registry[Any] = Registry(
    "disturbance profile",
    "disturbance.profile",
    builtins={n: n for n in DisturbanceConfig.PROFILES},
    group=ENTRY_POINT_GROUPS["disturbances"],
)


def _registered_profile(
    cls: type[DisturbanceConfig], name: str, entry: Any, scale: float
) -> DisturbanceConfig:
    """A registered profile's config, named ``name``, at ``scale``."""
    if callable(entry) and not isinstance(entry, DisturbanceConfig | Mapping):
        entry = entry()
    if isinstance(entry, DisturbanceConfig):
        return replace(entry, scale=scale, name=name)
    if isinstance(entry, Mapping):
        fields_ = {k: v for k, v in entry.items() if k not in ("name", "scale")}
        return from_mapping(cls, {**fields_, "scale": scale, "name": name}, "disturbance")
    raise ConfigError(
        f"disturbance.profile = {name!r}: its registered entry {entry!r} is not a "
        "DisturbanceConfig, a mapping of its fields or a callable returning one"
    )

@dataclass(frozen=True)
class EKFConfig:
    """Tuning of the pose EKF (``plant.ekf``). Defaults match the ``"harsh"`` profile.

    Parameters
    ----------
    pose_std_xy, pose_std_psi : float
        Assumed standard deviation of a pose fix [m, rad] (the measurement noise R).
    lateral_rate_psd : float
        Power spectral density [m^2/s] of the white noise on the lateral position rate
        (a drift held ``T`` seconds with variance ``s^2`` has ``s^2 T``; the "harsh"
        U(+-0.05 m/s) held 0.2 s: 1.7e-4). Applied only while the car moves.
    heading_rate_psd : float
        Likewise for the heading rate [rad^2/s] ("harsh": 0.03 rad/s held 0.2 s: 6e-5).
    distance_std : float
        Relative standard deviation of the odometry distance per step (residual speed
        scale error, quantisation).
    steer_std : float
        Standard deviation [rad] of the effective wheel angle about the compensated
        measurement (offset residual, backlash, gain error).
    offset_walk, scale_walk : float
        Random walk of the steering offset [rad/sqrt(m)] and the speed scale error
        [1/sqrt(m)] per metre driven (how fast the filter forgets old evidence).
    offset_max, scale_max : float
        Bounds of the offset and scale estimates (their prior standard deviation is
        half of it).
    estimate_gain : bool
        Estimate the curvature gain error ``g`` too (the true curvature is ``(1 + g)
        tan(delta + o) / l``: a steering gain or wheelbase error of the true car). With
        False, ``g`` stays 0 (the filter of the pose, offset and scale alone).
    gain_walk : float
        Random walk of ``g`` [1/sqrt(m)] per metre driven.
    gain_max : float
        Bound of the ``g`` estimate (its prior standard deviation is half of it).
    buffer_time : float
        Length [s] of the state buffer for latency compensation; older fixes are
        dropped.
    """

    pose_std_xy: float = 0.02
    pose_std_psi: float = math.radians(0.5)
    lateral_rate_psd: float = 1.7e-4
    heading_rate_psd: float = 6e-5
    distance_std: float = 0.02
    steer_std: float = math.radians(0.3)
    offset_walk: float = 1e-3
    scale_walk: float = 2e-3
    offset_max: float = math.radians(3.0)
    scale_max: float = 0.2
    estimate_gain: bool = True
    gain_walk: float = 2e-3
    gain_max: float = 0.2
    buffer_time: float = 0.5

    def __post_init__(self) -> None:
        o = "EKFConfig"
        for n in (
            "pose_std_xy",
            "pose_std_psi",
            "buffer_time",
            "offset_max",
            "scale_max",
            "gain_max",
        ):
            object.__setattr__(self, n, check_positive(o, n, getattr(self, n)))
        for n in (
            "lateral_rate_psd",
            "heading_rate_psd",
            "distance_std",
            "steer_std",
            "offset_walk",
            "scale_walk",
            "gain_walk",
        ):
            object.__setattr__(self, n, check_positive(o, n, getattr(self, n), allow_zero=True))
        if not isinstance(self.estimate_gain, bool):
            raise ConfigError(f"{o}.estimate_gain = {self.estimate_gain!r}: expected True or False")


@dataclass(frozen=True)
class PlantConfig:
    """The simulated vehicle platform: step, duration, the true car, its pose filter.

    Parameters
    ----------
    ts : float
        Plant step [s] (default 0.01 s), also the odometry rate.
    max_duration : float
        Limit of the simulated duration [s]; a run that has not parked by then ends
        with status ``"timeout"``.
    vehicle : VehicleParams or None
        The true car (its wheelbase, steering limit, rate limit and lag, powertrain
        lag, ...) when it differs from the controller's nominal vehicle; None (default):
        the scenario's vehicle. In a scenario file give the whole table
        (``[plant.vehicle]``; unset fields take the :class:`VehicleParams` defaults, not
        the scenario's); small calibration errors are easier as the relative
        ``disturbance.wheelbase_error`` / ``steer_gain_error``.
    ekf : EKFConfig
        Tuning of the localisation filter used when ``controller.estimator = "ekf"``
        (the filter belongs to the vehicle platform, like its sensors).
    """

    ts: float = 0.01
    max_duration: float = 120.0
    vehicle: VehicleParams | None = None
    ekf: EKFConfig = field(default_factory=EKFConfig)

    def __post_init__(self) -> None:
        object.__setattr__(self, "ts", check_positive("PlantConfig", "ts", self.ts))
        object.__setattr__(
            self, "max_duration", check_positive("PlantConfig", "max_duration", self.max_duration)
        )
        if self.vehicle is not None and not isinstance(self.vehicle, VehicleParams):
            raise ConfigError(
                f"PlantConfig.vehicle = {self.vehicle!r}: expected a VehicleParams or None"
            )
        if not isinstance(self.ekf, EKFConfig):
            raise ConfigError(f"PlantConfig.ekf = {self.ekf!r}: expected an EKFConfig")


@dataclass(frozen=True)
class GoalTolerance:
    """When a stopped car counts as parked (``simulation.goal_tolerance``).

    Parameters
    ----------
    position : float
        Largest distance of the rear-axle centre from the goal position [m]
        (default 0.10 m; see the module docs for the source).
    heading_deg : float
        Largest heading error [deg] (default 2 deg).
    speed : float
        Largest speed [m/s] that counts as at rest (default 0.01 m/s).

    Examples
    --------
    >>> GoalTolerance().heading
    0.03490658503988659
    >>> GoalTolerance(position=-1.0)
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: GoalTolerance.position = -1.0: expected a number > 0
    """

    position: float = 0.10
    heading_deg: float = 2.0
    speed: float = 0.01

    def __post_init__(self) -> None:
        for name in ("position", "heading_deg", "speed"):
            object.__setattr__(
                self, name, check_positive("GoalTolerance", name, getattr(self, name))
            )

    @property
    def heading(self) -> float:
        """The heading tolerance [rad]."""
        return math.radians(self.heading_deg)


@dataclass(frozen=True)
class ObjectEvent:
    """An object that appears in the lot during a run (a scenario's ``[[events]]``).

    Given in the scenario's frame (a world lot's events in world coordinates).

    Parameters
    ----------
    t : float
        Time after the start [s] at which the object appears.
    until : float, optional
        Time [s] at which it leaves (None: it stays).
    polygon : tuple of (x, y)
        Its outline at time ``t`` [m] (a simple polygon, at least three vertices).
    velocity : tuple of float
        Its velocity ``(vx, vy)`` [m/s] (a moving object; default at rest).
    name : str
        A label for logs and figures.
    dx, dy : float
        A shift of the outline [m] (so that a study can vary where the object is:
        ``events.0.dx``).

    Examples
    --------
    >>> e = ObjectEvent(t=3.0, until=9.0, polygon=((8, 1), (8.5, 1), (8.5, 1.5), (8, 1.5)))
    >>> e.active(5.0), e.active(9.0)
    (True, False)
    >>> ObjectEvent(t=2.0, until=1.0, polygon=((0, 0), (1, 0), (0, 1)))
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: ObjectEvent.until = 1.0: expected a time > t = 2.0 or None
    """

    t: float = 0.0
    until: float | None = None
    polygon: tuple[tuple[float, float], ...] = ()
    velocity: tuple[float, float] = (0.0, 0.0)
    name: str = "object"
    dx: float = 0.0
    dy: float = 0.0

    def __post_init__(self) -> None:
        t = check_positive("ObjectEvent", "t", self.t, allow_zero=True)
        object.__setattr__(self, "t", t)
        if self.until is not None:
            until = check_finite("ObjectEvent", "until", self.until)
            if not until > t:
                raise ConfigError(
                    f"ObjectEvent.until = {self.until!r}: expected a time > t = {t!r} or None"
                )
            object.__setattr__(self, "until", until)
        try:
            pts = tuple((float(x), float(y)) for x, y in self.polygon)
        except (TypeError, ValueError):
            pts = ()
        if len(pts) < 3 or not all(math.isfinite(c) for p in pts for c in p):
            raise ConfigError(
                f"ObjectEvent.polygon = {self.polygon!r}: expected at least three finite "
                "(x, y) vertices"
            )
        area2 = sum(
            pts[i][0] * pts[i - 1][1] - pts[i - 1][0] * pts[i][1] for i in range(len(pts))
        )
        if area2 == 0.0:
            raise ConfigError(
                f"ObjectEvent.polygon = {list(pts)!r}: expected a polygon with positive area"
            )
        object.__setattr__(self, "polygon", pts)
        try:
            vel = tuple(float(v) for v in self.velocity)
        except (TypeError, ValueError):
            vel = ()
        if len(vel) != 2 or not all(math.isfinite(v) for v in vel):
            raise ConfigError(
                f"ObjectEvent.velocity = {self.velocity!r}: expected two finite numbers "
                "(vx, vy) [m/s]"
            )
        object.__setattr__(self, "velocity", vel)
        if not isinstance(self.name, str):
            raise ConfigError(f"ObjectEvent.name = {self.name!r}: expected a string")
        for name in ("dx", "dy"):
            object.__setattr__(self, name, check_finite("ObjectEvent", name, getattr(self, name)))

    def active(self, t: float) -> bool:
        """Whether the object is in the lot at time ``t``."""
        return self.t <= t and (self.until is None or t < self.until)

    def outline(self, t: float) -> tuple[tuple[float, float], ...]:
        """Its outline at time ``t`` (moved by ``velocity`` since it appeared)."""
        dt = max(t - self.t, 0.0)
        vx, vy = self.velocity
        ox, oy = self.dx + vx * dt, self.dy + vy * dt
        return tuple((x + ox, y + oy) for x, y in self.polygon)


@dataclass(frozen=True)
class PerceptionConfig:
    """What the simulated perception sees (``simulation.perception``).

    An object is seen when a point of it lies within ``range_m`` of the rear-axle
    centre and within the field of view ``fov_deg`` (centred on the direction of
    travel's axis, forward and backward: parking cameras and ultrasonic sensors cover
    both ends), and it is reported ``latency_s`` late, where it was then.

    Parameters
    ----------
    range_m : float
        Detection range [m] (default 12 m: surround-view cameras detect objects at
        about 10-15 m).
    fov_deg : float
        Field of view [deg] at each end of the car (360: all around; default 360).
    latency_s : float
        Delay from the object's appearance to its report [s] (default 0.15 s).
    """

    range_m: float = 12.0
    fov_deg: float = 360.0
    latency_s: float = 0.15

    def __post_init__(self) -> None:
        check_positive("PerceptionConfig", "range_m", self.range_m)
        fov = check_positive("PerceptionConfig", "fov_deg", self.fov_deg)
        if fov > 360.0:
            raise ConfigError(f"PerceptionConfig.fov_deg = {fov!r}: expected at most 360")
        check_positive("PerceptionConfig", "latency_s", self.latency_s, allow_zero=True)


@dataclass(frozen=True)
class MonitorConfig:
    """The safety monitor of the closed loop (``simulation.monitor``).

    Every ``check_every`` plant steps the footprint along the next
    ``v^2 / (2 decel) + v reaction_s + lookahead`` metres of the reference (and of the
    controller's predicted motion, where it has one) is checked against the known
    objects; when its clearance falls below ``margin`` the car brakes at ``decel`` to
    a stop, waits ``wait_s`` for the way to clear, then replans from its estimated pose
    (at most ``max_replans`` times); a car that can neither go on nor replan within
    ``block_timeout_s`` ends the run with status ``"blocked"`` at standstill.

    With ``watch_lot`` the monitor also watches the lot's own obstacles: the reference
    over the same distance, displaced by the car's present lateral error from it (the
    footprint of a car that keeps its error), against the lot; when its clearance falls
    below ``lot_margin``, by ``lot_margin / 2`` below the reference's own clearance (a
    plan that passes close by is tracked, not stopped on) and below the car's present,
    the car brakes to a stop and replans from its estimated pose at once (the lot does
    not move away); a car with no plan from there ends the run ``"blocked"``.

    Parameters
    ----------
    enabled : bool
        Watch at all (default True; without events nothing is ever known).
    margin : float
        Clearance [m] below which the car stops (default 0.3 m).
    lookahead : float
        Distance [m] checked beyond the braking distance (default 1.0 m).
    decel : float
        Braking deceleration [m/s^2] of a stop for an object (default 1.0 m/s^2; the
        vehicle's ``max_accel`` caps it).
    reaction_s : float
        Delay [s] from the decision to full braking (default 0.1 s).
    wait_s : float
        Standstill [s] before replanning around a still-present object (default 2 s).
    block_timeout_s : float
        Standstill [s] after which a blocked car ends the run (default 20 s).
    replan : bool
        Replan from the estimated pose (default True; False: only wait).
    max_replans : int
        Replans per run at most (default 5).
    check_every : int
        Plant steps between two checks (default 5).
    watch_lot : bool
        Watch the lot's obstacles too, not only the objects of events (default True).
    lot_margin : float
        Predicted clearance [m] to the lot below which the car stops (default 0.03 m;
        a stop also needs the prediction to come closer than the car is now, so a car
        standing near a wall may drive away from it).
    correct_position, correct_heading_deg : float
        The final correction: a car that ends its final maneuver with its *estimated*
        pose farther than ``correct_position`` [m] or ``correct_heading_deg`` [deg] from
        the goal, and inside the lot, drives forward ``correction_length`` metres along
        its heading and reverses into the goal again on the local planner's clothoid
        from there (:meth:`reachpark.planning.replan.Replanner.correction`; the lot
        verified as for a plan), at most ``max_corrections`` times (default 0.03 m /
        0.6 deg, below the 5 cm / 1 deg of a precise parking so that the estimate's own
        error leaves room; a run that ends within them is untouched).
    correction_length : float
        Length [m] of the correction's forward drive (default 2.5 m: over a shorter one the
        clothoid back corrects with sharper steering, which the car overshoots; shorter ones, down
        to a third of it, are tried when it is not free).
    max_corrections : int
        Final corrections per run at most (default 2; 0: none).
    """

    enabled: bool = True
    margin: float = 0.3
    lookahead: float = 1.0
    decel: float = 1.0
    reaction_s: float = 0.1
    wait_s: float = 2.0
    block_timeout_s: float = 20.0
    replan: bool = True
    max_replans: int = 5
    check_every: int = 5
    watch_lot: bool = True
    lot_margin: float = 0.03
    correct_position: float = 0.03
    correct_heading_deg: float = 0.6
    correction_length: float = 2.5
    max_corrections: int = 2

    def __post_init__(self) -> None:
        check_bool("MonitorConfig", "enabled", self.enabled)
        for name in ("correct_position", "correct_heading_deg", "correction_length"):
            check_positive("MonitorConfig", name, getattr(self, name))
        check_int("MonitorConfig", "max_corrections", self.max_corrections)
        check_bool("MonitorConfig", "replan", self.replan)
        check_bool("MonitorConfig", "watch_lot", self.watch_lot)
        for name in ("margin", "lookahead", "reaction_s", "wait_s", "lot_margin"):
            check_positive("MonitorConfig", name, getattr(self, name), allow_zero=True)
        check_positive("MonitorConfig", "decel", self.decel)
        check_positive("MonitorConfig", "block_timeout_s", self.block_timeout_s)
        check_int("MonitorConfig", "max_replans", self.max_replans)
        check_int("MonitorConfig", "check_every", self.check_every, minimum=1)


@dataclass(frozen=True)
class SimulationConfig:
    """How a closed-loop run is judged (the scenario's ``simulation`` table).

    Parameters
    ----------
    goal_tolerance : GoalTolerance
        When a stopped car counts as parked.
    perception : PerceptionConfig
        What the simulated perception sees of the scenario's ``events``.
    monitor : MonitorConfig
        The safety monitor: stops for objects, replanning, blocked runs.
    """

    goal_tolerance: GoalTolerance = field(default_factory=GoalTolerance)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    monitor: MonitorConfig = field(default_factory=MonitorConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.goal_tolerance, GoalTolerance):
            raise ConfigError(
                f"SimulationConfig.goal_tolerance = {self.goal_tolerance!r}: "
                "expected a GoalTolerance"
            )
        for name, cls in (("perception", PerceptionConfig), ("monitor", MonitorConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(
                    f"SimulationConfig.{name} = {getattr(self, name)!r}: expected a "
                    f"{cls.__name__}"
                )
