"""Geometric queries on a driving part's reference polyline (for the geometric trackers).

A :class:`Polyline` holds the nodes of one driving part, parameterised by the part's
arc length ``s`` (increasing in the driving direction, forward or reverse). Queries
look only at the nodes of an arc-length window around a hint (the tracking loop's
projection of the rear axle), so their cost does not grow with the part's length.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from reachpark.control.feedforward import SegmentReference
    from reachpark.vehicle import VehicleParams

__all__ = ["Polyline", "PolylineTracker"]


class Polyline:
    """Nodes ``(x[i], y[i])`` at arc length ``s[i]`` (non-decreasing, at least 2 nodes).

    Examples
    --------
    >>> line = Polyline([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.0, 0.0, 0.0])
    >>> s, e = line.project(0.5, 0.3, 0.0, 2.0)
    >>> round(s, 6), round(e, 6)   # 0.3 m left of the x axis, driven towards +x
    (0.5, 0.3)
    >>> line.lookahead(0.5, 0.0, 0.5, 1.0)   # the circle of 1 m meets it at x = 1.5
    (1.5, 0.0)
    """

    __slots__ = ("s", "x", "y")

    def __init__(self, s: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64]):
        self.s = np.asarray(s, dtype=float)
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)

    @classmethod
    def feedforward(cls, ref: SegmentReference, ahead: float = 0.0) -> Polyline:
        """The feedforward reference path of ``ref`` (the plan shifted by ``e_lat``),
        or the path of the point ``ahead`` metres along its heading (``ahead`` = the
        wheelbase: the front axle's reference path)."""
        psi = ref.psi_ref
        x, y = ref.x_ref, ref.y_ref
        if ahead:
            x = x + ahead * np.cos(psi)
            y = y + ahead * np.sin(psi)
        return cls(ref.s, x, y)

    def _window(self, s_lo: float, s_hi: float) -> tuple[int, int]:
        """Node range ``[i0, i1]`` (at least one segment) covering ``[s_lo, s_hi]``."""
        n = len(self.s)
        i0 = int(np.searchsorted(self.s, s_lo, side="right")) - 1
        i1 = int(np.searchsorted(self.s, s_hi, side="left"))
        i0 = min(max(i0, 0), n - 2)
        i1 = min(max(i1, i0 + 1), n - 1)
        return i0, i1

    def point(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` (clamped to the ends)."""
        return float(np.interp(s, self.s, self.x)), float(np.interp(s, self.s, self.y))

    def project(self, px: float, py: float, s_lo: float, s_hi: float) -> tuple[float, float]:
        """Closest point to ``(px, py)`` on the nodes within ``[s_lo, s_hi]``.

        Returns its arc length and the signed distance of the point, positive left of
        the driving direction. Before the first and past the last node the end pieces
        are extended along their direction.
        """
        i0, i1 = self._window(s_lo, s_hi)
        ax, ay = self.x[i0:i1], self.y[i0:i1]
        dx, dy = self.x[i0 + 1 : i1 + 1] - ax, self.y[i0 + 1 : i1 + 1] - ay
        l2 = np.maximum(dx * dx + dy * dy, 1e-18)
        t = ((px - ax) * dx + (py - ay) * dy) / l2
        lo = np.zeros_like(t)
        hi = np.ones_like(t)
        if i0 == 0:
            lo[0] = -np.inf
        if i1 == len(self.s) - 1:
            hi[-1] = np.inf
        t = np.clip(t, lo, hi)
        qx, qy = ax + t * dx, ay + t * dy
        j = int(np.argmin((px - qx) ** 2 + (py - qy) ** 2))
        seg_len = math.sqrt(l2[j])
        e = (dx[j] * (py - qy[j]) - dy[j] * (px - qx[j])) / seg_len
        s = self.s[i0 + j] + t[j] * (self.s[i0 + j + 1] - self.s[i0 + j])
        return float(s), float(e)

    def lookahead(self, px: float, py: float, s_from: float, dist: float) -> tuple[float, float]:
        """Where the polyline, from arc length ``s_from`` on, first leaves the circle of
        radius ``dist`` around ``(px, py)``; past the last node on the last piece's
        extension. If the point at ``s_from`` itself lies outside the circle, that
        point."""
        x0, y0 = self.point(s_from)
        r2 = dist * dist
        if (x0 - px) ** 2 + (y0 - py) ** 2 >= r2:
            return x0, y0
        n = len(self.s)
        i = int(np.searchsorted(self.s, s_from, side="right"))  # first node past s_from
        ax, ay = x0, y0
        span = 2.0 * dist + 1.0
        while i < n:
            k = int(np.searchsorted(self.s, self.s[i] + span, side="right"))
            xs, ys = self.x[i:k], self.y[i:k]
            out = np.flatnonzero((xs - px) ** 2 + (ys - py) ** 2 >= r2)
            if out.size:
                j = i + int(out[0])
                if j > i:
                    ax, ay = float(self.x[j - 1]), float(self.y[j - 1])
                return self._exit(ax, ay, float(self.x[j]), float(self.y[j]), px, py, r2)
            ax, ay = float(self.x[k - 1]), float(self.y[k - 1])
            i = k
        # past the end: along the last piece's direction
        ux, uy = self.x[-1] - self.x[-2], self.y[-1] - self.y[-2]
        norm = math.hypot(ux, uy) or 1.0
        bx, by = ax + ux / norm * (2.0 * dist), ay + uy / norm * (2.0 * dist)
        return self._exit(ax, ay, bx, by, px, py, r2)

    @staticmethod
    def _exit(
        ax: float, ay: float, bx: float, by: float, px: float, py: float, r2: float
    ) -> tuple[float, float]:
        """The point of the segment a-b (a inside the circle, b outside) on the circle."""
        dx, dy = bx - ax, by - ay
        fx, fy = ax - px, ay - py
        a = dx * dx + dy * dy
        if a <= 1e-18:
            return bx, by
        b = 2.0 * (fx * dx + fy * dy)
        c = fx * fx + fy * fy - r2
        t = (-b + math.sqrt(max(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
        t = min(max(t, 0.0), 1.0)
        return ax + t * dx, ay + t * dy


class PolylineTracker:
    """Shared set-up of the geometric trackers (Stanley, pure pursuit).

    The control period ``dt`` of their configuration, the feedforward taken one
    actuator lag ahead (``lead``, and the preview ``horizon`` that covers it), the
    steering limits, and the driving part's reference path as a :class:`Polyline`,
    built once per part (``ahead``: moved that far along the reference heading, e.g.
    a wheelbase for the front axle).

    Parameters
    ----------
    vehicle : VehicleParams
    cfg : StanleyConfig or PurePursuitConfig
        Uses ``dt``, ``steer_margin`` and ``rate_margin``.
    ahead : float
        Offset of the tracked point along the reference heading [m].
    """

    def __init__(self, vehicle: VehicleParams, cfg: Any, ahead: float = 0.0) -> None:
        from reachpark.control.limits import SteeringLimits, lag_lead

        self.cfg = cfg
        self.dt = cfg.dt
        self.l = vehicle.wheelbase
        self.lead = lag_lead(cfg.dt, vehicle.steer_time_constant)
        self.horizon = math.ceil(self.lead / cfg.dt - 1e-9)
        self.limits = SteeringLimits.from_vehicle(
            vehicle, cfg.dt, cfg.steer_margin, cfg.rate_margin
        )
        self._ahead = ahead
        self._ref: object = None
        self._line: Polyline | None = None

    def reset(self) -> None:
        """Drop the cached reference path (a new part comes)."""
        self._ref = None
        self._line = None

    def polyline(self, reference: SegmentReference) -> Polyline:
        """The reference path of the driving part (built on its first use)."""
        if reference is not self._ref or self._line is None:
            self._ref = reference
            self._line = Polyline.feedforward(reference, ahead=self._ahead)
        return self._line
