"""Obstacle-aware 2-D grid heuristic for Hybrid A* (internal).

The rear-axle centre of any collision-free pose keeps at least
``min(width / 2, rear_overhang)`` from every restricted area (the body rectangle
contains the disc of that radius around the rear axle). A grid cell is *free* if some
point of it may satisfy this, using the exact clearance of the cell centre plus half the
cell diagonal, so the free set is optimistic. The heuristic of a cell is its shortest
8-connected path length (edge weights = distances between cell centres) to the goal's
cell over free cells, by Dijkstra from the goal (:func:`scipy.sparse.csgraph.dijkstra`).
Towards a goal *set* with a cost of ending in each of its cells, the heuristic of a cell
is the smallest sum of that path length and the end cell's cost (one Dijkstra from a
virtual source joined to every end cell by an edge of its cost).
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["GridHeuristic"]

logger = logging.getLogger(__name__)


class GridHeuristic:
    """Dijkstra distance-to-goal over the free cells of a lot.

    Parameters
    ----------
    lot : reachpark.lot.Lot
        The lot; its ``bounds`` and ``clearance(xs, ys)`` (exact, 0 inside obstacles and
        outside the workspace) are used.
    resolution : float
        Cell size [m].
    required_clearance : float
        Clearance the rear-axle point must have in a collision-free pose [m].
    """

    def __init__(self, lot: Any, resolution: float, required_clearance: float) -> None:
        xmin, ymin, xmax, ymax = lot.bounds
        self.resolution = float(resolution)
        self.x0 = float(xmin)
        self.y0 = float(ymin)
        self.nx = max(1, math.ceil((xmax - xmin) / resolution))
        self.ny = max(1, math.ceil((ymax - ymin) / resolution))
        cx = self.x0 + (np.arange(self.nx) + 0.5) * resolution
        cy = self.y0 + (np.arange(self.ny) + 0.5) * resolution
        xx, yy = np.meshgrid(cx, cy, indexing="ij")
        clearance = np.asarray(lot.clearance(xx.ravel(), yy.ravel()), dtype=float)
        half_diag = resolution * math.sqrt(2.0) / 2.0
        self.free = (clearance + half_diag >= required_clearance).reshape(self.nx, self.ny)
        self._cache: dict[int | str, NDArray[np.float64]] = {}
        self._graph = self._build_graph(self.free)

    def _build_graph(self, free: NDArray[np.bool_]) -> Any:
        nx, ny = self.nx, self.ny
        idx = np.arange(nx * ny).reshape(nx, ny)
        rows: list[NDArray[np.int64]] = []
        cols: list[NDArray[np.int64]] = []
        vals: list[NDArray[np.float64]] = []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            i0, i1 = max(0, -di), nx - max(0, di)
            j0, j1 = max(0, -dj), ny - max(0, dj)
            a = free[i0:i1, j0:j1]
            b = free[i0 + di : i1 + di, j0 + dj : j1 + dj]
            ia = idx[i0:i1, j0:j1]
            ib = idx[i0 + di : i1 + di, j0 + dj : j1 + dj]
            both = a & b
            rows.append(ia[both])
            cols.append(ib[both])
            vals.append(np.full(int(both.sum()), math.hypot(di, dj) * self.resolution))
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        v = np.concatenate(vals)
        n = nx * ny
        return coo_matrix((v, (r, c)), shape=(n, n)).tocsr()

    def cell(self, x: float, y: float) -> tuple[int, int] | None:
        """Cell index of a point, or None outside the grid."""
        i = math.floor((x - self.x0) / self.resolution)
        j = math.floor((y - self.y0) / self.resolution)
        if 0 <= i < self.nx and 0 <= j < self.ny:
            return i, j
        return None

    def distances(self, goal_x: float, goal_y: float) -> NDArray[np.float64]:
        """Distance [m] of every cell to the goal's cell, shape ``(nx, ny)``; ``inf``
        where the goal cannot be reached (cached per goal cell)."""
        c = self.cell(goal_x, goal_y)
        if c is None:
            return np.full((self.nx, self.ny), np.inf)
        key = c[0] * self.ny + c[1]
        if key in self._cache:
            return self._cache[key]
        graph = self._graph
        if not self.free[c]:
            # The goal cell is always a node of its own component; connect it to its
            # free neighbours so that the search can still end there.
            free = self.free.copy()
            free[c] = True
            graph = self._build_graph(free)
        d = dijkstra(graph, directed=False, indices=key)
        out = np.ascontiguousarray(d.reshape(self.nx, self.ny))
        self._cache[key] = out
        logger.debug(
            "grid heuristic for goal cell %s: %d reachable cells", c, int(np.isfinite(out).sum())
        )
        return out

    def distances_to_set(
        self, key: str, cells: NDArray[np.int64], costs: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Smallest ``distance to an end cell + its cost`` of every cell, shape
        ``(nx, ny)``; ``inf`` where no end cell can be reached (cached by ``key``).

        Parameters
        ----------
        key : str
            Identifies the set (with its costs) in the cache.
        cells : ndarray of int, shape (M, 2)
            End cells ``(i, j)`` (free or not: they are joined to the graph).
        costs : ndarray, shape (M,)
            Cost of ending in each (> 0).
        """
        if key in self._cache:
            return self._cache[key]
        n = self.nx * self.ny
        if len(cells) == 0:
            out = np.full((self.nx, self.ny), np.inf)
        else:
            free = self.free.copy()
            free[cells[:, 0], cells[:, 1]] = True
            g = self._build_graph(free).tocoo()
            src = cells[:, 0] * self.ny + cells[:, 1]
            rows = np.concatenate([g.row, np.full(len(src), n)])
            cols = np.concatenate([g.col, src])
            vals = np.concatenate([g.data, np.maximum(costs, 1e-9)])
            graph = coo_matrix((vals, (rows, cols)), shape=(n + 1, n + 1)).tocsr()
            d = dijkstra(graph, directed=False, indices=n)
            out = np.ascontiguousarray(d[:n].reshape(self.nx, self.ny))
        if len(self._cache) >= 16:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = out
        return out
