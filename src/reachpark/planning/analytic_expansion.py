"""Analytic expansion of the Hybrid A* search: a collision-free Reeds-Shepp word to a
target pose (numba kernels over the public API of :mod:`reachpark.planning.reeds_shepp`).

The candidate words are ranked under the search's cost model (reverse weight,
direction changes, steering) and the cheapest collision-free one is taken.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.planning.arcs import word_clear
from reachpark.planning.reeds_shepp import LEFT, RIGHT, STRAIGHT, WORD_TYPES, word_candidates

__all__ = [
    "cheapest_free_word",
    "final_run",
]


@njit(cache=True)
def cheapest_free_word(
    pose: tuple[float, float, float],
    goal: tuple[float, float, float],
    r: float,
    col: Any,
    rsaux: Any,
) -> tuple[bool, NDArray[np.float64], NDArray[np.float64], float]:
    """Analytic expansion: the cheapest collision-free Reeds-Shepp word to the goal.

    ``rsaux = (step, max_candidates, parent_dir, reverse_cost, direction_change_cost,
    steer_cost, final_dir)``; a word that ends driving against ``final_dir`` (when not
    0) costs one more direction change. Returns ``(found, kappas (5,), lengths (5,),
    cost)``.
    """
    step, max_cands, parent_dir, rev_cost, dir_cost, steer_cost, final_dir = rsaux
    words, segs = word_candidates(pose, goal, r)
    n = words.shape[0]
    kap = np.zeros((n, 5))
    lens = np.zeros((n, 5))
    costs = np.empty(n)
    for q in range(n):
        cost = 0.0
        prev = parent_dir
        for j in range(5):
            length = segs[q, j]
            code = WORD_TYPES[words[q], j]
            if abs(length) <= 1e-10 * r or code == 0:
                continue
            d = 1 if length > 0 else -1
            cost += abs(length) * (rev_cost if d < 0 else 1.0)
            if code == LEFT:
                kap[q, j] = 1.0 / r
                cost += steer_cost * abs(length)
            elif code == RIGHT:
                kap[q, j] = -1.0 / r
                cost += steer_cost * abs(length)
            elif code == STRAIGHT:
                kap[q, j] = 0.0
            if prev != 0 and d != prev:  # noqa: PLR1714 - numba
                cost += dir_cost
            prev = d
            lens[q, j] = length
        if final_dir != 0 and prev != 0 and prev != final_dir:  # noqa: PLR1714 - numba
            cost += dir_cost
        costs[q] = cost
    order = np.argsort(costs, kind="mergesort")
    for t in range(min(n, max_cands)):
        q = order[t]
        # A coarse pass first rejects most colliding words cheaply; the fine pass at
        # ``step`` (the samples of the returned path) decides.
        if word_clear(pose, kap[q], lens[q], 4.0 * step, col) and word_clear(
            pose, kap[q], lens[q], step, col
        ):
            return True, kap[q].copy(), lens[q].copy(), costs[q]
    return False, np.zeros(5), np.zeros(5), math.inf


@njit(cache=True)
def final_run(lens: NDArray[np.float64], pdir: int, min_run: float) -> tuple[bool, int]:
    """Whether a Reeds-Shepp word (lengths ``lens``) driven from a node reached in
    direction ``pdir`` ends at least ``min_run`` after its last change of direction
    (else the final stage would start on a stub, a few centimetres of driving too
    short to smooth), and the direction it ends in (``pdir`` for an empty word)."""
    last = pdir
    run = 0.0
    cusp = False
    for u in range(lens.shape[0]):
        if lens[u] == 0.0:
            continue
        d = 1 if lens[u] > 0 else -1
        if last != 0 and d != last:  # noqa: PLR1714 - numba
            cusp = True
            run = 0.0
        run += abs(lens[u])
        last = d
    return not cusp or run >= min_run, last
