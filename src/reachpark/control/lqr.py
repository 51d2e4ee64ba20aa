"""Gain-scheduled discrete LQR on the path-error model (``controller.type = "lqr"``).

The model is the MPC's (:mod:`reachpark.control.mpc`) at the feedforward steering 0:
states ``x = (e_lat, e_psi, delta)`` as deviations from the feedforward, input the
steering command ``u`` through the actuator's first-order lag, signed speed ``v``::

    e_lat[k+1] = e_lat[k] + v dt e_psi[k]
    e_psi[k+1] = e_psi[k] + v dt / l delta[k]
    delta[k+1] = a delta[k] + (1 - a) u[k],        a = exp(-dt / T)

with the stage cost ``x' Q x + r_steer u^2 + r_rate (u - delta)^2`` (the MPC's), i.e.
``Q = diag(q_lat, q_psi, q_steer + r_rate)``, ``R = r_steer + r_rate`` and the cross
term ``N = (0, 0, -r_rate)'``. The gain of ``control.dlqr`` is tabulated over the
speed, per direction, once; a command interpolates it at the measured speed and adds
the feedforward steering, taken one actuator lag ahead, less the estimated steering
offset, and is clipped to the steering and rate limits.

The gain is python-control's ``dlqr`` (its SciPy method: ``scipy.linalg.
solve_discrete_are`` and one linear solve) computed here directly, so a process does
not import python-control (which imports ``scipy.signal`` and matplotlib: more than a
second); a test compares the two bit for bit.
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from reachpark.control.config import ControllerConfig, LQRConfig
from reachpark.control.delay import DeadTimePredictor
from reachpark.control.lateral import LateralCommand, LateralRequest
from reachpark.control.limits import SteeringLimits, lag_lead
from reachpark.vehicle import VehicleParams

__all__ = ["LQRController", "error_model", "lqr_gain", "lqr_weights"]


def error_model(
    v: float, dt: float, wheelbase: float, lag: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, B)`` of the discrete error model at signed speed ``v``.

    Parameters
    ----------
    v : float
        Signed speed [m/s] (negative in reverse).
    dt : float
        Sample time [s].
    wheelbase : float
        ``l`` [m].
    lag : float
        Time constant ``T`` of the steering actuator [s] (0: none).

    Examples
    --------
    >>> A, B = error_model(-1.0, 0.05, 2.5, 0.0)
    >>> A.tolist(), B.ravel().tolist()
    ([[1.0, -0.05, 0.0], [0.0, 1.0, -0.02], [0.0, 0.0, 0.0]], [0.0, 0.0, 1.0])
    """
    a = math.exp(-dt / lag) if lag > 1e-9 else 0.0
    vdt = v * dt
    A = np.array([[1.0, vdt, 0.0], [0.0, 1.0, vdt / wheelbase], [0.0, 0.0, a]])
    B = np.array([[0.0], [0.0], [1.0 - a]])
    return A, B


def lqr_weights(
    q_lat: float, q_psi: float, q_steer: float, r_steer: float, r_rate: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(Q, R, N)`` of the stage cost ``x'Qx + r_steer u^2 + r_rate (u - delta)^2``."""
    Q = np.diag([q_lat, q_psi, q_steer + r_rate])
    R = np.array([[r_steer + r_rate]])
    N = np.array([[0.0], [0.0], [-r_rate]])
    return Q, R, N


def lqr_gain(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    Q: NDArray[np.float64],
    R: NDArray[np.float64],
    N: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gain ``K`` (``u = -K x``) and Riccati solution ``P``, as ``control.dlqr``.

    ``K = (R + B'PB)^-1 (B'PA + N')``, ``P`` from ``scipy.linalg.solve_discrete_are``
    with the cross term ``N`` (zero if None): python-control's computation without
    SLICOT, the same doubles. ``Q`` gets ``1e-9 I`` added, so that a zero
    weight (``q_lat = 0``) still leaves the problem well posed. Results are memoised
    per process (a bounded table keyed by the exact input bytes): the controllers of
    every run of a sweep solve the same Riccati equations, so only the first run of a
    worker pays for them. The returned arrays are copies.
    """
    mats = [np.ascontiguousarray(m, dtype=float) for m in (A, B, Q, R)]
    n = None if N is None else np.ascontiguousarray(N, dtype=float)
    key = tuple((m.shape, m.tobytes()) for m in mats) + (
        None if n is None else (n.shape, n.tobytes()),
    )
    hit = _GAINS.get(key)
    if hit is None:
        Ar, Br, Q0, Rr = mats
        Qr = Q0 + 1e-9 * np.eye(Q0.shape[0])
        S = np.zeros((Q0.shape[0], Rr.shape[1])) if n is None else n
        P = scipy.linalg.solve_discrete_are(Ar, Br, Qr, Rr, e=None, s=S)
        K = scipy.linalg.solve(Br.T @ P @ Br + Rr, Br.T @ P @ Ar + S.T)
        hit = (np.asarray(K, dtype=float), np.asarray(P, dtype=float))
        if len(_GAINS) >= _GAINS_MAX:
            _GAINS.pop(next(iter(_GAINS)))
        _GAINS[key] = hit
    return hit[0].copy(), hit[1].copy()


#: Memo of :func:`lqr_gain` (insertion order; the oldest entry goes first).
_GAINS: dict[tuple, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
_GAINS_MAX = 4096


class LQRController:
    """LQR behind the :class:`~reachpark.control.lateral.LateralController` interface.

    Parameters
    ----------
    vehicle : VehicleParams
    config : ControllerConfig
        Uses ``config.lqr`` (:class:`~reachpark.control.config.LQRConfig`).

    Attributes
    ----------
    speeds : ndarray
        Speeds [m/s] of the gain table.
    gains : dict
        Direction (+1, -1) -> array ``(len(speeds), 3)`` of gains ``K``.

    Examples
    --------
    >>> ctl = LQRController(VehicleParams(), ControllerConfig(type="lqr"))
    >>> K = ctl.gain(0.5, -1)   # reverse, 0.5 m/s: gains on (e_lat, e_psi, delta)
    >>> K.shape, bool(K[0] > 0), bool(K[1] < 0)
    ((3,), True, True)
    """

    def __init__(self, vehicle: VehicleParams, config: ControllerConfig) -> None:
        cfg: LQRConfig = config.lqr
        self.cfg = cfg
        self.dt = cfg.dt
        lag = vehicle.steer_time_constant
        self.lead = lag_lead(cfg.dt, lag)
        # the preview must reach the lag's lead past the dead time
        self.horizon = math.ceil((self.lead + cfg.steer_dead_time) / cfg.dt - 1e-9)
        self.delay = DeadTimePredictor(
            cfg.steer_dead_time,
            cfg.dt,
            vehicle.wheelbase,
            lag,
            cfg.rate_margin * vehicle.max_steer_rate,
        )
        self.limits = SteeringLimits.from_vehicle(
            vehicle, cfg.dt, cfg.steer_margin, cfg.rate_margin
        )
        self.speeds = np.linspace(
            cfg.min_speed, max(vehicle.max_speed, cfg.min_speed), cfg.n_speeds
        )
        self.gains = {
            d: np.array([self._gain(d * v, vehicle) for v in self.speeds]) for d in (1, -1)
        }

    def _gain(self, v: float, vehicle: VehicleParams) -> NDArray[np.float64]:
        cfg = self.cfg
        A, B = error_model(v, cfg.dt, vehicle.wheelbase, vehicle.steer_time_constant)
        fade = 1.0 if cfg.lat_speed_ref <= 0 else min(1.0, (abs(v) / cfg.lat_speed_ref) ** 2)
        Q, R, N = lqr_weights(cfg.q_lat * fade, cfg.q_psi, cfg.q_steer, cfg.r_steer, cfg.r_rate)
        K, _ = lqr_gain(A, B, Q, R, N)
        return K.ravel()

    def gain(self, speed: float, direction: int) -> NDArray[np.float64]:
        """The gain at ``|speed|`` (linear in the table, clamped to its ends)."""
        table = self.gains[1 if direction >= 0 else -1]
        v = abs(speed)
        return np.array([np.interp(v, self.speeds, table[:, j]) for j in range(3)])

    def reset(self) -> None:
        """Forget the commands in flight (the feedback itself is static)."""
        self.delay.reset()

    def command(self, request: LateralRequest) -> LateralCommand:
        """``u = delta_ff(t + lead) - offset - K x``, clipped to the limits; with a dead
        time, ``x`` and the preview are those predicted at ``t + D``."""
        t0 = time.perf_counter()
        (e_lat, e_psi, steer), p = self.delay.predict(
            request.t,
            (request.e_lat, request.e_psi, request.steer),
            request.preview,
            request.offset,
            request.scale,
        )
        k1, k2, k3 = self.gain(request.v * (1.0 + request.scale), request.direction)
        d_ff = float(p.delta_ff[0]) - request.offset
        x1 = e_lat - float(p.e_lat_ff[0])
        x2 = e_psi - float(p.e_psi_ff[0])
        x3 = steer - d_ff
        u_ff = p.delta_ff_ahead(self.lead / self.dt)
        u = u_ff - request.offset - (k1 * x1 + k2 * x2 + k3 * x3)
        u = self.limits.clip(u, steer)
        self.delay.record(request.t, u)
        return LateralCommand(steer=u, source="lqr", solve_ms=(time.perf_counter() - t0) * 1e3)
