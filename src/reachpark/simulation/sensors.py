"""The simulated car's sensors: pose fixes (localisation) and odometry.

Per plant step the loop reads

* :meth:`Sensors.odometry`: ``(v, steer, ds)``, the wheel speed, the steering
  actuator's angle (what the power steering measures; backlash and gain errors lie
  behind it) and the wheel distance since the previous step. Exact by default; with
  ``disturbance.odometry_resolution`` both come from encoder ticks
  (:class:`~reachpark.simulation.wheel_ticks.TickOdometry`: distance exact to one
  tick, speed by the M/T method over ``odometry_window``, zero after
  ``odometry_timeout`` without a tick);
* :meth:`Sensors.pose_fix`: the pose fix arriving at this step, ``(k_stamp, x, y,
  psi)`` or None. Fixes are taken every ``pose_every`` plant steps from the true pose
  plus the realised error (uniform and Gaussian noise plus bias) and delivered
  ``pose_latency_steps`` later. The car stands before the run starts, so the fix of
  step 0 is available at once (whatever the latency).

With the defaults (a fix every step, no latency, exact odometry) the readings are
exactly those of the original loop: the true pose plus the noise of that step, the
true wheel speed and steering angle.
"""

from __future__ import annotations

from collections import deque
from typing import Protocol

from reachpark.simulation.disturbance import DisturbanceRealisation
from reachpark.simulation.wheel_ticks import TickOdometry

__all__ = ["CarState", "Sensors"]


class CarState(Protocol):
    """What the sensors read of the plant."""

    x: float
    y: float
    psi: float
    v: float
    steer: float
    odo: float


class Sensors:
    """Pose fixes and odometry of one run (see module docs).

    Parameters
    ----------
    disturbance : DisturbanceRealisation
        The run's sensor errors, rate and latency.
    ts : float
        Plant step [s].

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from reachpark.simulation.disturbance import DisturbanceConfig, realise
    >>> d = realise(DisturbanceConfig(pose_rate=20.0, pose_latency=0.05), 0, 100, 0.01)
    >>> s = Sensors(d, 0.01)
    >>> car = SimpleNamespace(x=1.0, y=2.0, psi=0.0, v=0.0, steer=0.0, odo=0.0)
    >>> [k for k in range(16) if s.pose_fix(k, car) is not None]  # taken at 0, 5, 10
    [0, 10, 15]
    """

    __slots__ = (
        "_every",
        "_lat",
        "_noise",
        "_pending",
        "_s_prev",
        "_ticks",
        "_ts",
        "_v_prev",
    )

    def __init__(self, disturbance: DisturbanceRealisation, ts: float) -> None:
        d = disturbance
        self._ts = ts
        self._noise = d.noise.tolist() if d.noise is not None else None
        self._every = d.pose_every
        self._lat = d.pose_latency_steps
        self._pending: deque[tuple[int, float, float, float]] = deque()
        self._ticks: TickOdometry | None = None
        if d.odometry_resolution > 0.0:
            self._ticks = TickOdometry(
                d.odometry_resolution, d.odometry_window, d.odometry_timeout, ts
            )
        self._v_prev = 0.0
        self._s_prev = 0.0

    @property
    def standstill_dwell(self) -> float:
        """Time [s] the brakes must hold before a zero wheel speed means standstill:
        the tick timeout with wheel ticks, else 0 (the exact speed is exactly 0)."""
        return self._ticks.timeout if self._ticks is not None else 0.0

    @property
    def ticks(self) -> TickOdometry | None:
        """The wheel-tick odometry (None: exact odometry)."""
        return self._ticks

    @property
    def tick_resolution(self) -> float:
        """Wheel travel per tick [m] of the wheel-speed sensor (0: exact odometry)."""
        return self._ticks.resolution if self._ticks is not None else 0.0

    def pose_fix(self, k: int, car: CarState) -> tuple[int, float, float, float] | None:
        """The fix that arrives at plant step ``k`` (call once per step, in order)."""
        if k % self._every == 0:
            nz = self._noise
            if nz is not None:
                e = nz[k]
                fix = (k, car.x + e[0], car.y + e[1], car.psi + e[2])
            else:
                fix = (k, car.x, car.y, car.psi)
            if self._lat == 0 or k == 0:
                return fix
            self._pending.append(fix)
        p = self._pending
        if p and p[0][0] + self._lat <= k:
            return p.popleft()
        return None

    def odometry(self, car: CarState) -> tuple[float, float, float]:
        """``(v, steer, ds)`` at this step (call once per step, in order)."""
        ticks = self._ticks
        if ticks is None:
            ds = self._ts * self._v_prev
            self._v_prev = car.v
            return car.v, car.steer, ds
        v, s = ticks.update(car.odo)
        ds, self._s_prev = s - self._s_prev, s
        return v, car.steer, ds
