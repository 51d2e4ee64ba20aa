"""Pose estimation between the sensors and the controller.

Two estimators share one small interface (:class:`PoseEstimator`): per plant step
``update(k, odometry, fix) -> (x, y, psi)``, where ``odometry`` is ``(v, steer, ds)``
(wheel speed, steering angle, wheel distance since the previous step) and ``fix`` the
pose fix that arrived at this step, ``(k_stamp, x, y, psi)``, or None. An estimator
that also estimates the steering offset and the speed scale error exposes them as
``offset`` and ``scale`` (and the curvature gain error as ``gain``, if it estimates
it); the loop then uses them instead of its separate
:class:`~reachpark.control.mpc.OffsetEstimator` and hands them to the controller.

* :class:`HeldFix` (``controller.estimator = "none"``): the latest fix, held. With a
  fix every plant step and no latency it is the raw measurement (the original loop);
  the offset and scale come from the recursive least-squares ``OffsetEstimator``.
* :class:`PoseEKF` (``"ekf"``): an extended Kalman filter of ``(x, y, psi, o, e, g)``,
  the pose plus the steering offset, the speed scale error and the curvature gain error,
  i.e. the offset estimator folded into the filter's state. The gain state is the
  disturbance model of offset-free tracking (Pannocchia and Rawlings 2003; Maeder,
  Borrelli and Morari 2009): a true car whose steering gain or wheelbase is not the
  model's turns by ``(1 + g)`` times the model's curvature, an error no constant offset
  describes (it changes sign with the steering); the MPC predicts with the estimated
  ``g`` and aims at the steering that gives the plan's curvature. The prediction is the
  kinematic model driven by the odometry; the correction is the pose fix. A fix taken
  ``d`` steps ago is applied at its time stamp and the state re-propagated to the
  present over a ring buffer of the stored states, covariances and odometry (latency
  compensation), so the controller acts on the present pose. Folding the offset and
  scale in matters: the pose fixes observe the speed scale directly (distance driven
  against wheel distance), while the least-squares fit sees it only through heading
  increments in curves, where a heading disturbance makes it wander (measured: 4 cm
  position error from a wrong scale). The filter is 6x6: the prediction (every plant
  step, and over the buffer after a late fix) is one compiled kernel on preallocated
  arrays, :func:`ekf_predict`, that uses the sparsity of the Jacobian; the correction
  (at the fix rate) uses small numpy arrays.

The filter's tuning, :class:`EKFConfig`, is ``plant.ekf``: the localisation filter is
part of the simulated vehicle platform (its sensors and their fusion), the controller
only chooses whether it acts on the filtered or the raw pose.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.control.registry import ESTIMATORS
from reachpark.simulation.config import EKFConfig
from reachpark.vehicle import VehicleParams

__all__ = [
    "EKFConfig",
    "HeldFix",
    "PoseEKF",
    "PoseEstimator",
    "ekf_predict",
    "held_fix",
    "make_estimator",
    "resolve_estimator",
]

Fix = tuple[int, float, float, float]


@runtime_checkable
class PoseEstimator(Protocol):
    """What the tracking loop needs of a pose estimator."""

    def update(
        self, k: int, odometry: tuple[float, float, float], fix: Fix | None
    ) -> tuple[float, float, float]:
        """The pose estimate at plant step ``k``."""
        ...


class HeldFix:
    """No estimation: the latest pose fix, held until the next one arrives.

    Examples
    --------
    >>> e = HeldFix()
    >>> e.update(0, (0.0, 0.0, 0.0), (0, 1.0, 2.0, 0.1))
    (1.0, 2.0, 0.1)
    >>> e.update(1, (0.5, 0.0, 0.005), None)
    (1.0, 2.0, 0.1)
    """

    __slots__ = ("_pose",)

    def __init__(self) -> None:
        self._pose: tuple[float, float, float] | None = None

    def update(
        self, k: int, odometry: tuple[float, float, float], fix: Fix | None
    ) -> tuple[float, float, float]:
        """The latest fix's pose."""
        if fix is not None:
            self._pose = (fix[1], fix[2], fix[3])
        if self._pose is None:
            raise RuntimeError("HeldFix: no pose fix received yet")
        return self._pose


@njit(cache=True)
def ekf_predict(
    X: NDArray[np.float64],
    P: NDArray[np.float64],
    ds_in: NDArray[np.float64],
    steer_in: NDArray[np.float64],
    src: int,
    k0: int,
    k1: int,
    q: NDArray[np.float64],
    F: NDArray[np.float64],
    T: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Predict the ring buffers ``X (n, 6)``, ``P (n, 6, 6)`` over steps ``k0 + 1 ..
    k1`` from slot ``src`` (the first step's source; then each step's result).

    Step ``j`` (into slot ``j % n``) uses the wheel distance ``ds_in[j %
    n]`` and steering ``steer_in[j % n]``; ``q`` holds ``(wheelbase, lateral rate psd
    * ts, heading rate psd * ts, distance std^2, steer std^2, offset walk^2, scale
    walk^2, gain walk^2)``; ``F`` (the Jacobian: the identity but for seven entries,
    written here) and ``T`` are 6x6 work arrays. ``F P F'`` is two BLAS products, as numpy's
    ``matmul`` forms them (the same doubles as the per-step numpy code before).
    """
    n = X.shape[0]
    l, ql, qpsi, qds2, qst2, qo2, qe2 = q[0], q[1], q[2], q[3], q[4], q[5], q[6]
    qg2 = q[7]
    for j in range(k0 + 1, k1 + 1):
        dst = j % n
        ds, steer = ds_in[dst], steer_in[dst]
        x, y, psi, o, e, g = X[src, 0], X[src, 1], X[src, 2], X[src, 3], X[src, 4], X[src, 5]
        D = (1.0 + e) * ds
        cs, sn = np.cos(psi), np.sin(psi)
        dl = steer + o
        cd = np.cos(dl)
        kap0 = np.tan(dl) / l
        kap = (1.0 + g) * kap0
        X[dst, 0] = x + D * cs
        X[dst, 1] = y + D * sn
        X[dst, 2] = psi + D * kap
        X[dst, 3] = o
        X[dst, 4] = e
        X[dst, 5] = g
        dd = D * (1.0 + g) / (l * cd * cd)
        F[0, 2], F[0, 4] = -D * sn, ds * cs
        F[1, 2], F[1, 4] = D * cs, ds * sn
        F[2, 3], F[2, 4], F[2, 5] = dd, ds * kap, D * kap0
        Pd = P[dst]
        np.dot(F, P[src], T)
        np.dot(T, F.T, Pd)
        if D != 0.0:
            qt = qds2 * D * D
            Pd[0, 0] += ql * sn * sn + qt * cs * cs
            Pd[0, 1] += (qt - ql) * sn * cs
            Pd[1, 0] = Pd[0, 1]
            Pd[1, 1] += ql * cs * cs + qt * sn * sn
            Pd[2, 2] += qpsi + qst2 * dd * dd + qt * kap * kap
            Pd[3, 3] += qo2 * abs(D)
            Pd[4, 4] += qe2 * abs(D)
            Pd[5, 5] += qg2 * abs(D)
        src = dst


class PoseEKF:
    """EKF of the pose, the steering offset, the speed scale and the curvature gain,
    with delayed fixes.

    State ``(x, y, psi, o, e, g)``: rear-axle pose, steering offset ``o`` [rad], speed
    scale error ``e`` (true distance over wheel distance, less 1) and curvature gain
    error ``g`` (true curvature over the model's, less 1: a steering gain or wheelbase
    error). Prediction per plant step with the wheel distance ``ds`` and the steering
    angle ``delta`` of the previous step (``D = (1 + e) ds``)::

        x += D cos psi,  y += D sin psi,  psi += D (1 + g) tan(delta + o) / l,
        o, e, g constant

    (plus random walks of ``o``, ``e`` and ``g`` per metre driven; with
    ``estimate_gain = False`` ``g`` stays 0). A pose fix observes
    ``(x, y, psi)``; it is applied at its time stamp and the filter re-propagated to
    the present over the stored odometry.

    Parameters
    ----------
    vehicle : VehicleParams
        The nominal vehicle (its wheelbase is the filter's model).
    config : EKFConfig
    ts : float
        Plant step [s] (the odometry rate).

    Attributes
    ----------
    offset, scale, gain : float
        Present estimates of the steering offset, the speed scale error and the
        curvature gain error (used by the loop instead of the separate offset
        estimator).
    fixes, dropped : int
        Fixes applied, and fixes older than the buffer (ignored).

    Examples
    --------
    Standing still, a fix pulls the estimate half-way when the prior is as uncertain
    as the fix:

    >>> f = PoseEKF(VehicleParams(), EKFConfig(), 0.01)
    >>> f.update(0, (0.0, 0.0, 0.0), (0, 0.0, 0.0, 0.0))
    (0.0, 0.0, 0.0)
    >>> x, y, psi = f.update(1, (0.0, 0.0, 0.0), (1, 0.02, 0.0, 0.0))
    >>> round(x, 6)
    0.01
    """

    def __init__(self, vehicle: VehicleParams, config: EKFConfig, ts: float) -> None:
        c = config
        self.ts = ts
        # the prediction kernel's constants (see ekf_predict)
        self._q = np.array(
            [
                vehicle.wheelbase,
                c.lateral_rate_psd * ts,
                c.heading_rate_psd * ts,
                c.distance_std**2,
                c.steer_std**2,
                c.offset_walk**2,
                c.scale_walk**2,
                c.gain_walk**2 if c.estimate_gain else 0.0,
            ]
        )
        self._o_max, self._e_max, self._g_max = c.offset_max, c.scale_max, c.gain_max
        self._r = np.diag([c.pose_std_xy**2, c.pose_std_xy**2, c.pose_std_psi**2])
        g0 = c.gain_max**2 / 4.0 if c.estimate_gain else 0.0
        self._p0 = np.diag([0.0, 0.0, 0.0, c.offset_max**2 / 4.0, c.scale_max**2 / 4.0, g0])
        self._n = n = max(2, math.ceil(c.buffer_time / ts) + 1)
        # ring buffers: posterior at step k (stamp -1: none), and the odometry (wheel
        # distance, steering angle) that led from k - 1 to k
        self._X = np.zeros((n, 6))
        self._P = np.zeros((n, 6, 6))
        self._stamp = [-1] * n
        self._ds = np.zeros(n)
        self._st = np.zeros(n)
        self._F = np.eye(6)
        self._T = np.empty((6, 6))
        self._steer = 0.0
        self.k = -1
        self.offset = 0.0
        self.scale = 0.0
        self.gain = 0.0
        self.fixes = 0
        self.dropped = 0

    @property
    def state(self) -> tuple[float, float, float]:
        """The present pose estimate ``(x, y, psi)``."""
        i = self.k % self._n
        if self._stamp[i] != self.k:
            raise RuntimeError("PoseEKF: no pose fix received yet")
        x = self._X[i]
        return (float(x[0]), float(x[1]), float(x[2]))

    @property
    def covariance(self) -> NDArray[np.float64]:
        """The present 6x6 covariance (pose block: ``[:3, :3]``)."""
        return self._P[self.k % self._n].copy()

    def update(
        self, k: int, odometry: tuple[float, float, float], fix: Fix | None
    ) -> tuple[float, float, float]:
        """Predict to step ``k`` with the previous steering and this step's distance,
        then apply ``fix`` (at its time stamp) if one arrived."""
        n = self._n
        self._ds[k % n] = odometry[2]
        self._st[k % n] = self._steer
        if self.k >= 0 and self._stamp[self.k % n] == self.k:
            self._predict(self.k % n, k - 1, k)
            self._stamp[k % n] = k
        self._steer = odometry[1]
        self.k = k
        if fix is not None:
            self._apply(fix)
        i = k % n
        if self._stamp[i] == k:
            self.offset, self.scale = float(self._X[i, 3]), float(self._X[i, 4])
            self.gain = float(self._X[i, 5])
        return self.state

    def _predict(self, src: int, k0: int, k1: int) -> None:
        """Predict over steps ``k0 + 1 .. k1`` from buffer slot ``src``."""
        ekf_predict(self._X, self._P, self._ds, self._st, src, k0, k1, self._q, self._F, self._T)

    def _apply(self, fix: Fix) -> None:
        kf, fx, fy, fpsi = fix
        n, k = self._n, self.k
        if k - kf >= n or kf > k:
            self.dropped += 1
            return
        i = kf % n
        if self._stamp[i] != kf:  # first fix: initialise at the measurement
            self._X[i] = (fx, fy, fpsi, 0.0, 0.0, 0.0)
            self._P[i] = self._p0
            self._P[i, :3, :3] = self._r
            self._stamp[i] = kf
        else:
            self._correct(i, fx, fy, fpsi)
        self._predict(i, kf, k)
        for j in range(kf + 1, k + 1):
            self._stamp[j % n] = j
        self.fixes += 1

    def _correct(self, i: int, fx: float, fy: float, fpsi: float) -> None:
        X, P, R = self._X[i], self._P[i], self._r
        nu = np.array([fx - X[0], fy - X[1], math.remainder(fpsi - X[2], 2.0 * math.pi)])
        S = P[:3, :3] + R
        K = np.linalg.solve(S, P[:3, :]).T  # P H' S^-1 (S symmetric)
        X += K @ nu
        X[3] = min(max(X[3], -self._o_max), self._o_max)
        X[4] = min(max(X[4], -self._e_max), self._e_max)
        X[5] = min(max(X[5], -self._g_max), self._g_max)
        IK = np.eye(6)
        IK[:, :3] -= K
        P[:] = IK @ P @ IK.T + K @ R @ K.T  # Joseph form


def held_fix(vehicle: VehicleParams, config: EKFConfig, ts: float) -> HeldFix:
    """The factory of ``controller.estimator = "none"`` (its arguments are unused)."""
    return HeldFix()


def resolve_estimator(name: str, pose_rate: float, pose_latency: float, ts: float) -> str:
    """The estimator ``"auto"`` stands for: ``"ekf"`` when pose fixes are sparse
    (``pose_rate`` below one per plant step ``ts``) or late (``pose_latency > 0``),
    else ``"none"``; any other name unchanged.

    Examples
    --------
    >>> resolve_estimator("auto", 10.0, 0.08, 0.01), resolve_estimator("auto", 0.0, 0.0, 0.01)
    ('ekf', 'none')
    """
    if name != "auto":
        return name
    sparse = pose_rate > 0.0 and round(1.0 / (pose_rate * ts)) > 1
    return "ekf" if sparse or pose_latency > 0.0 else "none"


def make_estimator(
    name: str, vehicle: VehicleParams, config: EKFConfig, ts: float
) -> PoseEstimator:
    """The estimator ``controller.estimator`` names, a key of
    :data:`reachpark.control.registry.ESTIMATORS` (``"none"``, ``"ekf"`` or a
    registered one): ``factory(vehicle, plant.ekf, plant_step)``."""
    return ESTIMATORS.get_entry(name)(vehicle, config, ts)
