"""The goal set of the global stage: the poses of S_cfr and what ending there costs.

In the ``goal_set`` selection mode the global planner does not aim at one intermediate
pose chosen beforehand; it may end anywhere in S_cfr. A :class:`GoalSet` holds the
reachable-set grid's mask and, per pose, the *terminal cost*: the estimated length of
the clothoid stage from that pose, weighted like reverse driving (the stage is one
reverse maneuver). The length is estimated from the local planner's cubic
``f(x) = c2 x^2 + c3 x^3`` through the pose and the goal, whose slope is the heading
(``theta = f'(x)``): ``L = int_0^x dx' / cos(theta(x'))`` by 8-point Gauss-Legendre,
with ``|theta|`` capped at 80 deg. It ranks the set's poses; the real stage is rolled
out and verified for the pose the search ends at.

Examples
--------
>>> import numpy as np
>>> float(np.round(clothoid_length_estimate(np.array([[8.0, 0.0, 0.0]]))[0], 6))
8.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["GoalSet", "clothoid_length_estimate"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_MAX_SLOPE = math.radians(80.0)


def clothoid_length_estimate(poses: NDArray[np.float64]) -> NDArray[np.float64]:
    """Estimated length [m] of the single reverse clothoid maneuver from each pose
    ``(x, y, psi)`` (rows) to the goal ``(0, 0, 0)`` (see the module docstring)."""
    p = np.atleast_2d(np.asarray(poses, dtype=float))
    x = np.maximum(p[:, 0], 1e-6)
    y, psi = p[:, 1], p[:, 2]
    c2 = (3.0 * y - x * psi) / x**2
    c3 = (x * psi - 2.0 * y) / x**3
    t = 0.5 * x[:, None] * (_GL_X[None, :] + 1.0)
    theta = np.clip(2.0 * c2[:, None] * t + 3.0 * c3[:, None] * t**2, -_MAX_SLOPE, _MAX_SLOPE)
    return 0.5 * x * (_GL_W[None, :] / np.cos(theta)).sum(axis=1)


@dataclass(frozen=True, eq=False)
class GoalSet:
    """Grid poses the global stage may end at, with the cost of ending there.

    Attributes
    ----------
    x, y, psi : ndarray
        Uniform grid axes [m, m, rad] (those of the reachable set).
    resolution : (float, float, float)
        Grid spacing in x, y [m] and psi [rad].
    mask : ndarray of bool, shape (len(x), len(y), len(psi))
        Poses of the set.
    terminal_cost : ndarray, same shape
        Cost of the final stage from each pose (``inf`` outside the set).
    key : str
        Identifies the set (the reachable set's key and the cost model).
    name : str
        What the set is (``"S_cfr"``, ``"S_cfr (extended grid)"``).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    psi: NDArray[np.float64]
    resolution: tuple[float, float, float]
    mask: NDArray[np.bool_]
    terminal_cost: NDArray[np.float64]
    key: str
    name: str = "S_cfr"
    _cache: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_reachable_set(cls, rs, *, reverse_cost: float = 1.5, name: str = "S_cfr") -> GoalSet:
        """The collision-free reachable set of ``rs`` with terminal cost
        ``reverse_cost * clothoid_length_estimate``."""
        cfg = rs.params["reachable"]
        res = (
            float(cfg["resolution_x"]),
            float(cfg["resolution_y"]),
            math.radians(float(cfg["resolution_psi_deg"])),
        )
        mask = np.ascontiguousarray(rs.collision_free, dtype=bool)
        term = np.full(mask.shape, np.inf)
        i, j, k = np.nonzero(mask)
        poses = np.column_stack([rs.x[i], rs.y[j], rs.psi[k]])
        term[i, j, k] = reverse_cost * clothoid_length_estimate(poses)
        return cls(
            np.asarray(rs.x, float),
            np.asarray(rs.y, float),
            np.asarray(rs.psi, float),
            res,
            mask,
            term,
            f"{rs.key}:{reverse_cost:g}",
            name,
        )

    @property
    def n_poses(self) -> int:
        """Number of poses in the set."""
        return int(self.mask.sum())

    @property
    def axes(self) -> tuple[float, float, float, float, float, float]:
        """``(x0, dx, y0, dy, psi0, dpsi)`` of the grid."""
        dx, dy, dp = self.resolution
        return (float(self.x[0]), dx, float(self.y[0]), dy, float(self.psi[0]), dp)

    @property
    def xy_bounds(self) -> tuple[float, float, float, float]:
        """``(x_lo, x_hi, y_lo, y_hi)`` of the set's poses [m] (``inf`` and ``-inf``
        when it is empty; cached)."""
        if "xy_bounds" not in self._cache:
            i, j, _ = np.nonzero(self.mask)
            self._cache["xy_bounds"] = (
                (float(self.x[i.min()]), float(self.x[i.max()]),
                 float(self.y[j.min()]), float(self.y[j.max()]))
                if len(i) else (math.inf, -math.inf, math.inf, -math.inf)
            )  # fmt: skip
        return self._cache["xy_bounds"]

    @property
    def heading_ranges(self) -> NDArray[np.int64]:
        """Per xy grid point, the lowest and highest heading index of the set's poses
        there, shape ``(len(x), len(y), 2)`` (``(0, -1)``: none; cached)."""
        if "heading_ranges" not in self._cache:
            any_k = self.mask.any(axis=2)
            n = self.mask.shape[2]
            lo = np.where(any_k, np.argmax(self.mask, axis=2), 0)
            hi = np.where(any_k, n - 1 - np.argmax(self.mask[:, :, ::-1], axis=2), -1)
            self._cache["heading_ranges"] = np.ascontiguousarray(
                np.stack([lo, hi], axis=2).astype(np.int64)
            )
        return self._cache["heading_ranges"]

    @property
    def min_terminal_cost(self) -> float:
        """The smallest terminal cost of the set (``inf`` when it is empty)."""
        return float(self.terminal_cost.min()) if self.mask.any() else math.inf

    def representatives(
        self, y_step: float = 0.5, psi_step: float = math.radians(10.0)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One pose per ``y_step`` of y and ``psi_step`` of heading: the one of least
        terminal cost; returns the poses ``(R, 3)`` and their terminal costs (cached)."""
        key = ("reps", y_step, psi_step)
        if key not in self._cache:
            i, j, k = np.nonzero(self.mask)
            cost = self.terminal_cost[i, j, k]
            by = np.floor((self.y[j] - self.y[0]) / y_step).astype(np.int64)
            bp = np.floor((self.psi[k] - self.psi[0]) / psi_step).astype(np.int64)
            binid = by * (int(np.ceil(2 * math.pi / psi_step)) + 1) + bp
            order = np.lexsort((cost, binid))
            first = order[np.r_[True, np.diff(binid[order]) != 0]] if len(order) else order
            poses = np.column_stack([self.x[i[first]], self.y[j[first]], self.psi[k[first]]])
            self._cache[key] = (poses, cost[first])
        return self._cache[key]

    def xy_costs(
        self, x0: float, y0: float, resolution: float, shape: tuple[int, int]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Cells ``(i, j)`` of a 2-D grid (origin ``x0, y0``, cell ``resolution``,
        ``shape``) holding poses of the set, and the smallest terminal cost in each
        (cached)."""
        key = ("xy", x0, y0, resolution, shape)
        if key not in self._cache:
            self._cache[key] = self._xy_costs(x0, y0, resolution, shape)
        return self._cache[key]

    def _xy_costs(
        self, x0: float, y0: float, resolution: float, shape: tuple[int, int]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        i, j, k = np.nonzero(self.mask)
        ci = np.floor((self.x[i] - x0) / resolution).astype(np.int64)
        cj = np.floor((self.y[j] - y0) / resolution).astype(np.int64)
        ok = (ci >= 0) & (cj >= 0) & (ci < shape[0]) & (cj < shape[1])
        flat = ci[ok] * shape[1] + cj[ok]
        best = np.full(shape[0] * shape[1], np.inf)
        np.minimum.at(best, flat, self.terminal_cost[i[ok], j[ok], k[ok]])
        cells = np.flatnonzero(np.isfinite(best))
        return np.column_stack([cells // shape[1], cells % shape[1]]), best[cells]
