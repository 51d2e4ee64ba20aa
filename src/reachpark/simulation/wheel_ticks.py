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
  real wheel-speed module).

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

__all__ = ["TickOdometry"]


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

    __slots__ = ("_dir", "_edges", "_n", "_odo", "_res", "_t", "_timeout", "_ts", "_win", "v")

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
            self._n = n
        self._t, self._odo = t, odo
        self.v = v = self._speed(t)
        # distance: the cell the edges say, the fraction from the speed since the edge
        e = self._edges
        base = (self._n + (1 if self._dir < 0 else 0)) * res if e else self._n * res
        frac = abs(v) * (t - e[-1]) if e else 0.0
        frac = min(frac, 0.999 * res)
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
