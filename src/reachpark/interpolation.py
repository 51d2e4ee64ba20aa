"""Linear interpolation of one scalar on float lists, bit for bit as :func:`numpy.interp`.

The closed loop reads its speed profile and plan at a single arc length several times
per plant step. :func:`numpy.interp` on a scalar costs a few microseconds of argument
conversion and dispatch per call; :func:`interp_scalar` does the same arithmetic on
Python floats (a binary search of the stdlib :mod:`bisect` and one slope), so the
results are the very same doubles: the interval is the last ``j`` with ``xp[j] <= x``,
the value ``slope * (x - xp[j]) + fp[j]`` with ``slope = (fp[j+1] - fp[j]) / (xp[j+1] -
xp[j])``, the end values held outside ``[xp[0], xp[-1]]``, and numpy's fall-backs for a
non-finite product.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence

__all__ = ["interp_scalar", "interp_scalar_pair"]


def interp_scalar(x: float, xp: Sequence[float], fp: Sequence[float]) -> float:
    """``float(numpy.interp(x, xp, fp))`` for one point, on lists of floats.

    Parameters
    ----------
    x : float
        Where to interpolate.
    xp : sequence of float
        Non-decreasing sample positions (at least one; not checked: this is the
        inner loop's function, pass what :func:`numpy.interp` accepts).
    fp : sequence of float
        Values at ``xp`` (same length).

    Returns
    -------
    float
        The same double :func:`numpy.interp` returns.

    Examples
    --------
    >>> interp_scalar(0.25, [0.0, 1.0, 2.0], [0.0, 2.0, 3.0])
    0.5
    >>> interp_scalar(-1.0, [0.0, 1.0], [5.0, 7.0]), interp_scalar(3.0, [0.0, 1.0], [5.0, 7.0])
    (5.0, 7.0)
    """
    if math.isnan(x):
        return x
    j = bisect_right(xp, x) - 1
    if j < 0:
        return fp[0]
    last = len(xp) - 1
    if j >= last:
        return fp[last]
    x0 = xp[j]
    if x0 == x:
        return fp[j]
    f0, f1 = fp[j], fp[j + 1]
    slope = (f1 - f0) / (xp[j + 1] - x0)
    y = slope * (x - x0) + f0
    if math.isnan(y):
        y = slope * (x - xp[j + 1]) + f1
        if math.isnan(y) and f0 == f1:
            y = f0
    return y


def interp_scalar_pair(
    x: float, xp: Sequence[float], fa: Sequence[float], fb: Sequence[float]
) -> tuple[float, float]:
    """``(interp_scalar(x, xp, fa), interp_scalar(x, xp, fb))`` with one search.

    Two profiles on the same grid (the closed loop's speed cap and speed profile) read
    at one arc length: the same doubles as two calls of :func:`interp_scalar`.

    Examples
    --------
    >>> interp_scalar_pair(0.25, [0.0, 1.0, 2.0], [0.0, 2.0, 3.0], [1.0, 1.0, 0.0])
    (0.5, 1.0)
    """
    if math.isnan(x):
        return x, x
    j = bisect_right(xp, x) - 1
    if j < 0:
        return fa[0], fb[0]
    last = len(xp) - 1
    if j >= last:
        return fa[last], fb[last]
    x0 = xp[j]
    if x0 == x:
        return fa[j], fb[j]
    x1 = xp[j + 1]
    return _at(x, x0, x1, fa[j], fa[j + 1]), _at(x, x0, x1, fb[j], fb[j + 1])


def _at(x: float, x0: float, x1: float, f0: float, f1: float) -> float:
    """The value at ``x`` of the interval ``[x0, x1]`` (``x0 < x < x1``), as numpy's."""
    slope = (f1 - f0) / (x1 - x0)
    y = slope * (x - x0) + f0
    if math.isnan(y):
        y = slope * (x - x1) + f1
        if math.isnan(y) and f0 == f1:
            y = f0
    return y
