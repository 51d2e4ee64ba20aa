"""Wheel speed and distance from wheel-encoder ticks, as a parking controller gets them.

A wheel-speed sensor gives an edge every ``resolution`` metres of wheel travel (a
direction-sensing sensor also tells which way), time-stamped by the hardware. From
those edges, as production wheel-speed processing does:

* **distance**: the signed edge count times the resolution is exact to one tick; the
  position inside the current tick cell is interpolated with the measured speed since
  the last edge and clipped to the cell (the quantisation is part of the model: the
  estimate never leaves the cell the edges say the wheel is in);
* **speed**: the M/T method, i.e. the edges counted over a window (``window``) divided
  by the time between the first and the last of them. At high speed that is a count
  per window, at low speed (fewer than two edges in the window) the period between
  the last two edges. While no edge arrives the speed is at most one tick over the
  time since the last edge (the reading falls as the wheel slows), and after
  ``timeout`` without an edge the wheel stands (speed 0, the standstill flag of a
  real wheel-speed module);
* **distance at standstill**: the middle of the cell the edges say. The wheel stopped
  somewhere in it before the next edge came, and the speed since the last edge no
  longer tells where (it is the last period's until the wheel has stood a tick's time,
  then one tick over the time since the edge), so the estimate is right to half a tick
  either way. (Interpolating with that reading and dropping to the last edge at the
  timeout left a car that had stopped mid-cell up to a tick short.)

Edges are time-stamped exactly (linear between plant steps), as an encoder interface
with a microsecond timer does; the plant step is 10 ms.

Examples
--------
Constant 0.1 m/s, ticks of 2 cm: the first edge after 0.2 s, the period measured from
the second one on.

>>> odo = TickOdometry(0.02, window=0.05, timeout=0.5, ts=0.01)
>>> out = [odo.update(0.001 * k) for k in range(60)]
>>> [round(v, 6) for v, _ in out[38:42]]
[0.0, 0.0, 0.1, 0.1]
>>> round(out[-1][1], 4)  # distance at 0.059 m: two ticks plus 0.1 m/s * 0.19 s
0.059
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["TickOdometry", "WheelObserver"]


class TickOdometry:
    """Speed and distance of one wheel from its encoder ticks (see module docs).

    Parameters
    ----------
    resolution : float
        Wheel travel per tick [m] (> 0).
    window : float
        Counting window [s] of the M/T speed.
    timeout : float
        Time without an edge [s] after which the wheel stands.
    ts : float
        Plant step [s]: :meth:`update` is called once per step.
    """

    __slots__ = (
        "_dir",
        "_edges",
        "_n",
        "_odo",
        "_res",
        "_t",
        "_timeout",
        "_ts",
        "_win",
        "edge_count",
        "edge_s",
        "edge_t",
        "v",
    )

    def __init__(self, resolution: float, window: float, timeout: float, ts: float) -> None:
        self._res = float(resolution)
        self._win = float(window)
        self._timeout = float(timeout)
        self._ts = float(ts)
        self._t = -float(ts)
        self._odo = 0.0
        self._n = 0  # tick index floor(odo / res)
        self._dir = 0
        self._edges: deque[float] = deque(maxlen=256)
        self.v = 0.0
        #: edges seen so far, the time [s] and signed position [m] of the last one
        self.edge_count = 0
        self.edge_t = self.edge_s = 0.0

    @property
    def resolution(self) -> float:
        """Wheel travel per tick [m]."""
        return self._res

    @property
    def timeout(self) -> float:
        """Time without an edge [s] after which the wheel stands."""
        return self._timeout

    def update(self, odo: float) -> tuple[float, float]:
        """``(v, s)``: signed speed and distance estimate at the next plant step, given
        the true signed wheel travel ``odo`` then."""
        res = self._res
        t0, t = self._t, self._t + self._ts
        n = math.floor(odo / res)
        if n != self._n:
            d = 1 if n > self._n else -1
            if d != self._dir:
                self._edges.clear()
                self._dir = d
            span = odo - self._odo
            # the edges crossed on the way, time-stamped where the wheel passed them
            first = self._n + 1 if d > 0 else self._n
            for m in range(first, n + 1 if d > 0 else n, d):
                frac = (m * res - self._odo) / span if span != 0.0 else 1.0
                self._edges.append(t0 + self._ts * min(max(frac, 0.0), 1.0))
                self.edge_count += 1
                self.edge_s = m * res
            self.edge_t = self._edges[-1]
            self._n = n
        self._t, self._odo = t, odo
        self.v = v = self._speed(t)
        # distance: the cell the edges say, the fraction from the speed since the edge
        e = self._edges
        if not e:
            return v, self._n * res
        base = (self._n + (1 if self._dir < 0 else 0)) * res
        if t - e[-1] > self._timeout:  # standstill: the middle of the cell
            frac = 0.5 * res
        else:
            frac = min(abs(v) * (t - e[-1]), 0.999 * res)
        return v, base + (frac if self._dir >= 0 else -frac)

    def _speed(self, t: float) -> float:
        e = self._edges
        if len(e) < 2 or t - e[-1] > self._timeout:
            return 0.0
        i = 0
        lo = t - self._win
        while i < len(e) - 2 and e[i] < lo:
            i += 1
        v = self._res * (len(e) - 1 - i) / max(e[-1] - e[i], 1e-9)
        since = t - e[-1]
        if since * v > self._res:
            v = self._res / since
        return self._dir * v


class WheelObserver:
    """Wheel distance and speed between ticks from the powertrain model, set at ticks.

    At low speed the ticks come seldom (every 0.25 s at 8 cm/s with ticks of 2 cm), and
    a speed measured from their timing is the mean over the last tick interval: late
    by half an interval, and stale until the next tick. A speed loop fed that reading
    overshoots, and a stopping law misjudges the braking distance. Between ticks, the
    observer predicts the wheel's distance and speed with the powertrain model (the
    acceleration the speed loop's lag model gives, :attr:`SpeedController.accel
    <reachpark.control.longitudinal.SpeedController.accel>`); at each tick the
    distance is set to the tick's exact position (advanced to now), and the speed
    corrected by ``gain`` times the distance error over the tick interval.

    Parameters
    ----------
    ts : float
        Plant step [s].
    gain : float
        Speed correction per tick (0 < gain <= 1).

    Examples
    --------
    Ticks of 2 cm at a constant 5 cm/s, the observer started at the right speed: it
    holds 5 cm/s between ticks and its distance stays on the wheel's.

    >>> odo = TickOdometry(0.02, window=0.05, timeout=0.5, ts=0.01)
    >>> _ = odo.update(0.0)
    >>> obs = WheelObserver(0.01)
    >>> obs.reset(0.0, 0.05, odo.edge_count)
    >>> for k in range(1, 200):
    ...     _ = odo.update(0.0005 * k)
    ...     obs.update(0.0, odo, 0.01 * k)
    >>> round(obs.v, 6), round(obs.s - 0.0005 * 199, 6)
    (0.05, 0.0)
    """

    __slots__ = ("_count", "_gain", "_t_edge", "_ts", "s", "v")

    def __init__(self, ts: float, gain: float = 0.5) -> None:
        self._ts = float(ts)
        self._gain = float(gain)
        self.s = self.v = 0.0
        self._count = 0
        self._t_edge: float | None = None

    def reset(self, s: float, v: float, edge_count: int) -> None:
        """Start from distance ``s`` [m] and speed ``v`` [m/s] (signed); the ticks
        have counted ``edge_count`` edges so far (only later ones correct)."""
        self.s, self.v = float(s), float(v)
        self._count = int(edge_count)
        self._t_edge = None

    def update(self, accel: float, ticks: TickOdometry, t: float) -> None:
        """One plant step: the car moved with speed :attr:`v` and accelerated with
        ``accel`` (signed, the previous step's); then the ticks' last edge, read at
        time ``t``, corrects distance and speed."""
        ts = self._ts
        v_step = self.v  # the speed over the step just taken
        self.s += ts * v_step
        self.v += ts * accel
        if ticks.edge_count == self._count:
            return
        self._count = ticks.edge_count
        since = t - ticks.edge_t  # the edge lies within the step just taken
        err = ticks.edge_s - (self.s - since * v_step)
        if self._t_edge is not None:
            period = ticks.edge_t - self._t_edge
            if period > 0.0:
                self.v += self._gain * err / period
        self._t_edge = ticks.edge_t
        self.s = ticks.edge_s + since * v_step
