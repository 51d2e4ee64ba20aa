"""Constant-curvature arcs of the Hybrid A* search (numba kernels).

The pose at the end of an arc, the collision test of a pose and of a swept arc
(:mod:`reachpark.planning.collision`), of a chain of arcs (a Reeds-Shepp word), and the
exact samples of such a chain for the output path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.planning.collision import arc_hits, pose_hits

__all__ = [
    "arc_clear",
    "arc_end",
    "pose_clear",
    "sample_arcs",
    "word_clear",
]


@njit(cache=True)
def arc_end(pose: tuple[float, float, float], k: float, s: float) -> tuple[float, float, float]:
    """Pose after driving a signed length ``s`` at steering curvature ``k``."""
    x, y, th = pose
    dth = k * s
    if abs(dth) < 1e-9:
        thm = th + 0.5 * dth
        return x + s * math.cos(thm), y + s * math.sin(thm), th + dth
    return (
        x + (math.sin(th + dth) - math.sin(th)) / k,
        y + (math.cos(th) - math.cos(th + dth)) / k,
        th + dth,
    )


@njit(cache=True)
def pose_clear(pose: tuple[float, float, float], col: Any) -> bool:
    """Collision test of one pose; ``col = CollisionModel.arrays``."""
    return not pose_hits(pose[0], pose[1], math.cos(pose[2]), math.sin(pose[2]), 0.0, col)


@njit(cache=True)
def arc_clear(
    pose: tuple[float, float, float], k: float, length: float, step: float, col: Any
) -> bool:
    """Swept test of one arc, in sub-steps of at most ``step`` (:func:`arc_hits`)."""
    return not arc_hits(pose[0], pose[1], pose[2], k, length, step, col)


@njit(cache=True)
def word_clear(
    pose: tuple[float, float, float],
    kap: NDArray[np.float64],
    lens: NDArray[np.float64],
    step: float,
    col: Any,
) -> bool:
    """Circle test along a chain of arcs, sampled at most ``step`` apart per arc."""
    p = pose
    for j in range(kap.shape[0]):
        if lens[j] == 0.0:
            continue
        if not arc_clear(p, kap[j], lens[j], step, col):
            return False
        p = arc_end(p, kap[j], lens[j])
    return True


@njit(cache=True)
def sample_arcs(
    p0: tuple[float, float, float],
    kappas: NDArray[np.float64],
    lengths: NDArray[np.float64],
    step: float,
) -> NDArray[np.float64]:
    """Sample a chain of arcs at the same points as the collision test; rows
    ``(s, x, y, psi, kappa, direction)``, cusps repeated with the new direction."""
    nseg = kappas.shape[0]
    total = 1
    for i in range(nseg):
        if lengths[i] != 0.0:
            total += math.ceil(abs(lengths[i]) / step) + 1
    out = np.empty((total, 6))
    first = -1
    for i in range(nseg):
        if lengths[i] != 0.0:
            first = i
            break
    d0 = 1.0
    k0 = 0.0
    if first >= 0:
        d0 = 1.0 if lengths[first] > 0 else -1.0
        k0 = kappas[first]
    out[0, 0] = 0.0
    out[0, 1] = p0[0]
    out[0, 2] = p0[1]
    out[0, 3] = p0[2]
    out[0, 4] = k0
    out[0, 5] = d0
    m = 1
    p = p0
    s = 0.0
    prev = d0
    for i in range(nseg):
        length = lengths[i]
        if length == 0.0:
            continue
        k = kappas[i]
        d = 1.0 if length > 0 else -1.0
        if d != prev:
            out[m, 0] = s
            out[m, 1] = p[0]
            out[m, 2] = p[1]
            out[m, 3] = p[2]
            out[m, 4] = k
            out[m, 5] = d
            m += 1
        n = max(1, math.ceil(abs(length) / step))
        for j in range(1, n + 1):
            a = length if j == n else length * j / n
            c = arc_end(p, k, a)
            out[m, 0] = s + abs(a)
            out[m, 1] = c[0]
            out[m, 2] = c[1]
            out[m, 3] = c[2]
            out[m, 4] = k
            out[m, 5] = d
            m += 1
        p = arc_end(p, k, length)
        s += abs(length)
        prev = d
    return out[:m]
