"""numba kernels of the lot's distance field (:class:`reachpark.lot.DistanceField`).

They live apart from :mod:`reachpark.lot` so that building a lot (and loading a
scenario) does not import numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["df_lower_bound", "df_query"]


@numba.njit(cache=True, inline="always")
def df_lower_bound(values, x0, y0, res, x, y):  # pragma: no cover - numba
    """Clearance lower bound at one point (numba-callable; 0 outside the grid)."""
    i = int(math.floor((x - x0) / res + 0.5))
    j = int(math.floor((y - y0) / res + 0.5))
    if i < 0 or j < 0 or i >= values.shape[0] or j >= values.shape[1]:
        return 0.0
    return values[i, j]


@numba.njit(cache=True)
def df_query(values, x0, y0, res, xs, ys):  # pragma: no cover - numba
    """:func:`df_lower_bound` at the points ``(xs[k], ys[k])``."""
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        out[k] = df_lower_bound(values, x0, y0, res, xs[k], ys[k])
    return out
