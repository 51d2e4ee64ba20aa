"""Vehicle model: geometry, limits, the paper's discrete kinematic model, body covers.

The pose of the vehicle is the pose of the centre of its rear axle (``cra``):
``(x, y, psi)``, psi counter-clockwise from +x. See the paper's Table I and eq. (2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark._validate import check_int, check_positive, check_range
from reachpark.config import from_mapping
from reachpark.errors import ConfigError

__all__ = ["BodyCircles", "VehicleParams", "body_circles", "footprint", "kinematic_step"]


@dataclass(frozen=True)
class VehicleParams:
    """Geometry and actuator limits of the ego vehicle (SI units, radians).

    Defaults are the paper's Table I; the paper leaves the limits open, so the
    values chosen here are those of a typical compact car:

    Parameters
    ----------
    length, width : float
        Body length and width ``l_vl``, ``l_vw`` [m] (Table I: 4.325, 1.890).
    wheelbase : float
        ``l`` [m] (Table I: 2.630).
    rear_overhang : float
        Rear bumper to rear axle ``l_r`` [m] (Table I: 0.845).
    max_steer : float
        Front-wheel steering limit [rad]. Default 35 deg, a minimum turning radius of
        3.76 m at the rear axle, usual for this size of car.
    max_steer_rate : float
        Front-wheel steering-rate limit [rad/s]. Default 0.5 rad/s (28.6 deg/s at the
        wheel, about 430 deg/s at the steering wheel with ``steering_ratio`` 15), what an
        electric power steering delivers at parking speed.
    steer_time_constant : float
        First-order lag of the steering actuator [s]. Default 0.1 s.
    steering_ratio : float
        Steering-wheel angle over front-wheel angle, for plots of the steering wheel.
    max_speed : float
        Speed limit during parking [m/s]. Default 1.0 m/s (3.6 km/h).
    max_accel : float
        Longitudinal acceleration limit (both signs) [m/s^2]. Default 1.0.
    powertrain_tau : float
        Time constant ``tau`` of the powertrain lag of the paper's Remark 1 [s].
        Default 0.3 s.
    """

    length: float = 4.325
    width: float = 1.890
    wheelbase: float = 2.630
    rear_overhang: float = 0.845
    max_steer: float = math.radians(35.0)
    max_steer_rate: float = 0.5
    steer_time_constant: float = 0.1
    steering_ratio: float = 15.0
    max_speed: float = 1.0
    max_accel: float = 1.0
    powertrain_tau: float = 0.3

    def __post_init__(self) -> None:
        o = "vehicle"
        for name in (
            "length",
            "width",
            "wheelbase",
            "max_steer_rate",
            "steering_ratio",
            "max_speed",
            "max_accel",
        ):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        for name in ("rear_overhang", "steer_time_constant", "powertrain_tau"):
            object.__setattr__(
                self, name, check_positive(o, name, getattr(self, name), allow_zero=True)
            )
        object.__setattr__(
            self,
            "max_steer",
            check_range(o, "max_steer", self.max_steer, 0.0, math.radians(60.0), lo_open=True),
        )
        if self.wheelbase + self.rear_overhang >= self.length:
            raise ConfigError(
                f"vehicle.wheelbase + vehicle.rear_overhang = "
                f"{self.wheelbase + self.rear_overhang!r}: expected less than "
                f"vehicle.length = {self.length!r} (the front axle must lie inside the body)"
            )

    @property
    def front_overhang(self) -> float:
        """Front axle to front bumper [m]."""
        return self.length - self.wheelbase - self.rear_overhang

    @property
    def max_curvature(self) -> float:
        """Largest path curvature of the rear axle centre, ``tan(max_steer) / l`` [1/m]."""
        return math.tan(self.max_steer) / self.wheelbase

    @property
    def min_turning_radius(self) -> float:
        """Smallest turning radius of the rear axle centre [m]."""
        return 1.0 / self.max_curvature

    def steer_from_curvature(self, kappa: ArrayLike) -> NDArray[np.float64]:
        """Front-wheel angle ``atan(kappa l)`` of the paper, saturated at ``max_steer``."""
        d = np.arctan(np.asarray(kappa, dtype=float) * self.wheelbase)
        return np.clip(d, -self.max_steer, self.max_steer)

    def curvature_from_steer(self, delta: ArrayLike) -> NDArray[np.float64]:
        """Path curvature ``tan(delta) / l`` of a front-wheel angle."""
        return np.tan(np.asarray(delta, dtype=float)) / self.wheelbase

    def to_dict(self) -> dict[str, float]:
        """All fields as a plain dict (for outputs)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> VehicleParams:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class BodyCircles:
    """A cover of the vehicle body by ``n`` equal circles on its centre line.

    Attributes
    ----------
    offsets : tuple of float
        Distances of the circle centres ahead of the rear axle along the heading [m].
    radius : float
        Common radius [m]. For ``n = 2`` this is the paper's ``R`` and the offsets are
        its ``x_r``, ``x_f`` (quarter and three-quarter points of the body).
    """

    offsets: tuple[float, ...]
    radius: float
    name: str = field(default="")

    def centres(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Circle centres of many poses, shape ``(N, n, 2)``."""
        p = np.atleast_2d(np.asarray(poses, dtype=float))
        off = np.asarray(self.offsets)
        c, s = np.cos(p[:, 2:3]), np.sin(p[:, 2:3])
        return np.stack([p[:, 0:1] + off * c, p[:, 1:2] + off * s], axis=-1)


def body_circles(vehicle: VehicleParams, n: int = 2) -> BodyCircles:
    """Cover the body rectangle with ``n`` circles of equal radius.

    The body is cut into ``n`` equal slices along its length; each circle circumscribes
    one slice. ``n = 2`` gives the paper's model (eqs. for ``x_r``, ``x_f`` and ``R``).

    Examples
    --------
    >>> bc = body_circles(VehicleParams(), 2)
    >>> [round(o, 3) for o in bc.offsets], round(bc.radius, 3)
    ([0.236, 2.399], 1.436)
    """
    n = check_int("body", "n", n, minimum=1)
    half = vehicle.length / (2 * n)
    offsets = tuple(-vehicle.rear_overhang + (2 * i + 1) * half for i in range(n))
    radius = math.hypot(half, vehicle.width / 2)
    return BodyCircles(offsets=offsets, radius=radius, name=f"circles{n}")


def footprint(vehicle: VehicleParams, poses: ArrayLike) -> NDArray[np.float64]:
    """Exact rectangular footprint corners of many poses, shape ``(N, 4, 2)``.

    Corners are counter-clockwise: rear-right, front-right, front-left, rear-left.
    """
    p = np.atleast_2d(np.asarray(poses, dtype=float))
    xr, xf = -vehicle.rear_overhang, vehicle.length - vehicle.rear_overhang
    hw = vehicle.width / 2
    local = np.array([[xr, -hw], [xf, -hw], [xf, hw], [xr, hw]])
    c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
    x = p[:, 0:1] + c * local[:, 0] - s * local[:, 1]
    y = p[:, 1:2] + s * local[:, 0] + c * local[:, 1]
    return np.stack([x, y], axis=-1)


def kinematic_step(
    state: ArrayLike, v: ArrayLike, delta: ArrayLike, ts: float, wheelbase: float
) -> NDArray[np.float64]:
    """One step of the paper's discrete kinematic model, eq. (2) (forward Euler, ZOH).

    Parameters
    ----------
    state : array_like, shape (..., 3)
        Poses ``(x, y, psi)`` of the rear-axle centre.
    v, delta : array_like
        Longitudinal speed [m/s] (negative in reverse) and front-wheel angle [rad].
    ts : float
        Sampling time [s].
    wheelbase : float
        ``l`` [m].
    """
    s = np.asarray(state, dtype=float)
    x, y, psi = s[..., 0], s[..., 1], s[..., 2]
    v = np.asarray(v, dtype=float)
    return np.stack(
        [
            x + ts * v * np.cos(psi),
            y + ts * v * np.sin(psi),
            psi + ts * v / wheelbase * np.tan(delta),
        ],
        axis=-1,
    )
