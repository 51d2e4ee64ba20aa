"""Pose estimation between the sensors and the controller.

Two estimators share one small interface (:class:`PoseEstimator`): per plant step
``update(k, odometry, fix, offset, scale) -> (x, y, psi)``, where ``odometry`` is
``(v, steer, ds)`` (wheel speed, steering angle, wheel distance since the previous
step) and ``fix`` the pose fix that arrived at this step, ``(k_stamp, x, y, psi)``, or
None.

* :class:`HeldFix` (``controller.estimator = "none"``): the latest fix, held. With a
  fix every plant step and no latency it is the raw measurement (the original loop).
* :class:`PoseEKF` (``"ekf"``): an extended Kalman filter of ``(x, y, psi)``. The
  prediction is the kinematic model driven by the odometry (wheel distance scaled by
  ``1 + scale``, steering angle plus ``offset``, both estimated by
  :class:`~reachpark.control.mpc.OffsetEstimator`); the correction is the pose fix
  (``H = I``). A fix taken ``d`` steps ago is applied at its time stamp and the state
  re-propagated to the present over a ring buffer of the stored states, covariances
  and odometry (latency compensation), so the controller acts on the present pose.

The steering offset and speed scale are NOT states of the filter: the existing
recursive least-squares :class:`~reachpark.control.mpc.OffsetEstimator` keeps
estimating them, from the filtered heading, and the filter uses its estimates (a 3x3
filter stays cheap in scalar Python: the prediction is written out with plain floats;
the correction, at the fix rate, uses small numpy arrays).

The filter's tuning, :class:`EKFConfig`, is ``plant.ekf``: the localisation filter is
part of the simulated vehicle platform (its sensors and their fusion), the controller
only chooses whether it acts on the filtered or the raw pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from reachpark._validate import check_positive
from reachpark.vehicle import VehicleParams

__all__ = ["ESTIMATORS", "EKFConfig", "HeldFix", "PoseEKF", "PoseEstimator", "make_estimator"]

#: ``controller.estimator`` values.
ESTIMATORS: tuple[str, ...] = ("none", "ekf")

Fix = tuple[int, float, float, float]
_TRIU = np.triu_indices(3)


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
    buffer_time: float = 0.5

    def __post_init__(self) -> None:
        o = "EKFConfig"
        for n in ("pose_std_xy", "pose_std_psi", "buffer_time"):
            object.__setattr__(self, n, check_positive(o, n, getattr(self, n)))
        for n in ("lateral_rate_psd", "heading_rate_psd", "distance_std", "steer_std"):
            object.__setattr__(self, n, check_positive(o, n, getattr(self, n), allow_zero=True))


@runtime_checkable
class PoseEstimator(Protocol):
    """What the tracking loop needs of a pose estimator."""

    def update(
        self,
        k: int,
        odometry: tuple[float, float, float],
        fix: Fix | None,
        offset: float,
        scale: float,
    ) -> tuple[float, float, float]:
        """The pose estimate at plant step ``k``."""
        ...


class HeldFix:
    """No estimation: the latest pose fix, held until the next one arrives.

    Examples
    --------
    >>> e = HeldFix()
    >>> e.update(0, (0.0, 0.0, 0.0), (0, 1.0, 2.0, 0.1), 0.0, 0.0)
    (1.0, 2.0, 0.1)
    >>> e.update(1, (0.5, 0.0, 0.005), None, 0.0, 0.0)
    (1.0, 2.0, 0.1)
    """

    __slots__ = ("_pose",)

    def __init__(self) -> None:
        self._pose: tuple[float, float, float] | None = None

    def update(
        self,
        k: int,
        odometry: tuple[float, float, float],
        fix: Fix | None,
        offset: float,
        scale: float,
    ) -> tuple[float, float, float]:
        if fix is not None:
            self._pose = (fix[1], fix[2], fix[3])
        if self._pose is None:
            raise RuntimeError("HeldFix: no pose fix received yet")
        return self._pose


class PoseEKF:
    """EKF of the rear-axle pose with odometry prediction and delayed fixes.

    Parameters
    ----------
    vehicle : VehicleParams
        The nominal vehicle (its wheelbase is the filter's model).
    config : EKFConfig
    ts : float
        Plant step [s] (the odometry rate).

    Attributes
    ----------
    fixes, dropped : int
        Fixes applied, and fixes older than the buffer (ignored).

    Examples
    --------
    Standing still, a fix pulls the estimate half-way when the prior is as uncertain
    as the fix:

    >>> f = PoseEKF(VehicleParams(), EKFConfig(), 0.01)
    >>> f.update(0, (0.0, 0.0, 0.0), (0, 0.0, 0.0, 0.0), 0.0, 0.0)
    (0.0, 0.0, 0.0)
    >>> x, y, psi = f.update(1, (0.0, 0.0, 0.0), (1, 0.02, 0.0, 0.0), 0.0, 0.0)
    >>> round(x, 6)
    0.01
    """

    __slots__ = (
        "_buf",
        "_inp",
        "_l",
        "_n",
        "_q_ds2",
        "_q_lat",
        "_q_psi",
        "_q_st2",
        "_r",
        "_steer",
        "dropped",
        "fixes",
        "k",
        "ts",
    )

    def __init__(self, vehicle: VehicleParams, config: EKFConfig, ts: float) -> None:
        self.ts = ts
        self._l = vehicle.wheelbase
        self._q_lat = config.lateral_rate_psd * ts
        self._q_psi = config.heading_rate_psd * ts
        self._q_ds2 = config.distance_std**2
        self._q_st2 = config.steer_std**2
        self._r = np.diag([config.pose_std_xy**2, config.pose_std_xy**2, config.pose_std_psi**2])
        self._n = max(2, math.ceil(config.buffer_time / ts) + 1)
        # ring buffers: posterior (x, y, psi, p00, p01, p02, p11, p12, p22) at step k,
        # and the prediction input (distance, curvature) that led from k - 1 to k
        self._buf: list[list[float] | None] = [None] * self._n
        self._inp: list[tuple[float, float, float]] = [(0.0, 0.0, 1.0)] * self._n
        self._steer = 0.0
        self.k = -1
        self.fixes = 0
        self.dropped = 0

    @property
    def state(self) -> tuple[float, float, float]:
        """The present estimate ``(x, y, psi)``."""
        s = self._buf[self.k % self._n]
        if s is None:
            raise RuntimeError("PoseEKF: no pose fix received yet")
        return (s[0], s[1], s[2])

    @property
    def covariance(self) -> NDArray[np.float64]:
        """The present 3x3 covariance."""
        s = self._buf[self.k % self._n]
        if s is None:
            raise RuntimeError("PoseEKF: no pose fix received yet")
        return _full(s)

    def update(
        self,
        k: int,
        odometry: tuple[float, float, float],
        fix: Fix | None,
        offset: float,
        scale: float,
    ) -> tuple[float, float, float]:
        """Predict to step ``k`` with the previous steering and this step's distance,
        then apply ``fix`` (at its time stamp) if one arrived."""
        n = self._n
        prev = self._buf[self.k % n] if self.k >= 0 else None
        d = (1.0 + scale) * odometry[2]
        kap = math.tan(self._steer + offset) / self._l
        c = math.cos(self._steer + offset)
        self._inp[k % n] = (d, kap, c)
        self._buf[k % n] = self._predict(prev, d, kap, c) if prev is not None else None
        self._steer = odometry[1]
        self.k = k
        if fix is not None:
            self._apply(fix)
        return self.state

    def _predict(self, s: list[float], d: float, kap: float, c: float) -> list[float]:
        x, y, psi, p00, p01, p02, p11, p12, p22 = s
        cs, sn = math.cos(psi), math.sin(psi)
        a, b = -d * sn, d * cs
        n00 = p00 + 2.0 * a * p02 + a * a * p22
        n01 = p01 + a * p12 + b * p02 + a * b * p22
        n02 = p02 + a * p22
        n11 = p11 + 2.0 * b * p12 + b * b * p22
        n12 = p12 + b * p22
        if d != 0.0:
            ql = self._q_lat
            qt = self._q_ds2 * d * d
            n00 += ql * sn * sn + qt * cs * cs
            n01 += (qt - ql) * sn * cs
            n11 += ql * cs * cs + qt * sn * sn
            dd = d / (self._l * c * c)
            p22 = p22 + self._q_psi + self._q_st2 * dd * dd + qt * kap * kap
        return [x + d * cs, y + d * sn, psi + d * kap, n00, n01, n02, n11, n12, p22]

    def _apply(self, fix: Fix) -> None:
        kf, fx, fy, fpsi = fix
        n = self._n
        k = self.k
        if k - kf >= n or kf > k:
            self.dropped += 1
            return
        s = self._buf[kf % n]
        if s is None:  # first fix: initialise with the measurement's covariance
            r = self._r
            s = [fx, fy, fpsi, float(r[0, 0]), 0.0, 0.0, float(r[1, 1]), 0.0, float(r[2, 2])]
        else:
            s = self._correct(s, fx, fy, fpsi)
        self._buf[kf % n] = s
        for j in range(kf + 1, k + 1):
            d, kap, c = self._inp[j % n]
            s = self._predict(s, d, kap, c)
            self._buf[j % n] = s
        self.fixes += 1

    def _correct(self, s: list[float], fx: float, fy: float, fpsi: float) -> list[float]:
        P = _full(s)
        nu = np.array([fx - s[0], fy - s[1], math.remainder(fpsi - s[2], 2.0 * math.pi)])
        S = P + self._r
        K = np.linalg.solve(S, P).T  # P S^-1 (P and S symmetric)
        xn = np.array(s[:3]) + K @ nu
        IK = np.eye(3) - K
        Pn = IK @ P @ IK.T + K @ self._r @ K.T  # Joseph form
        return [*xn.tolist(), *Pn[_TRIU].tolist()]


def _full(s: list[float]) -> NDArray[np.float64]:
    return np.array([[s[3], s[4], s[5]], [s[4], s[6], s[7]], [s[5], s[7], s[8]]])


def make_estimator(
    name: str, vehicle: VehicleParams, config: EKFConfig, ts: float
) -> PoseEstimator:
    """The estimator ``controller.estimator`` names (``"none"`` or ``"ekf"``)."""
    if name == "ekf":
        return PoseEKF(vehicle, config, ts)
    return HeldFix()
