"""Goal tests of the Hybrid A* search towards a goal *set* (numba kernels).

An expanded node is tested against the set: its own pose, Reeds-Shepp shots to the
set's poses ahead of and behind it, to those on its constant-curvature reach (the
probes) and to the representative pose of least estimated cost. Each success is a goal
record with its total cost (path, shot and terminal cost), pushed on the search heap.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.planning.analytic_expansion import cheapest_free_word, final_run
from reachpark.planning.heap import heap_push
from reachpark.planning.reeds_shepp import shortest_length

__all__ = [
    "probe_targets",
    "reps_heuristic",
    "set_records",
    "set_target",
    "shot_targets",
]

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _set_cost(
    pose: tuple[float, float, float], term: float, last_dir: int, gset: Any, dir_cost: float
) -> float:
    """Terminal cost of ending the global stage at ``pose`` of the goal set: the
    clothoid stage's cost ``term``, a direction change into it when the last move was
    forward, and the tie-break weight times the paper's cost J of the pose."""
    sx, sy, spsi, a1, a2, a3, a4, psi_pref, jw = gset[3]
    x, y, th = pose
    d1 = (spsi - th + math.pi) % _TWO_PI - math.pi
    d4 = (psi_pref - th + math.pi) % _TWO_PI - math.pi
    j = a1 * abs(d1) + a2 * math.hypot(x - sx, y - sy) + a3 * math.hypot(x, y) + a4 * abs(d4)
    return term + (dir_cost if last_dir > 0 else 0.0) + jw * j


@njit(cache=True)
def _in_set_cell(pose: tuple[float, float, float], gset: Any) -> float:
    """Terminal cost of ``pose`` if all eight corners of its goal-grid cell are in the
    set (the largest of theirs), else ``inf``."""
    mask, term, axes = gset[0], gset[1], gset[2]
    x0, dx, y0, dy, p0, dp = axes
    th = (pose[2] + math.pi) % _TWO_PI - math.pi
    i = math.floor((pose[0] - x0) / dx)
    j = math.floor((pose[1] - y0) / dy)
    k = math.floor((th - p0) / dp)
    if i < 0 or j < 0 or k < 0:
        return math.inf
    if i + 1 >= mask.shape[0] or j + 1 >= mask.shape[1] or k + 1 >= mask.shape[2]:
        return math.inf
    worst = 0.0
    for a in range(2):
        for b in range(2):
            for c in range(2):
                if not mask[i + a, j + b, k + c]:
                    return math.inf
                worst = max(worst, term[i + a, j + b, k + c])
    return worst


@njit(cache=True)
def set_target(pose: tuple[float, float, float], offset: float, gset: Any) -> tuple[int, int, int]:
    """The goal-set grid pose at the point ``offset`` ahead of ``pose`` (along its
    heading) whose heading is closest to the pose's, within ``max_dpsi``; ``k = -1``
    if there is none."""
    mask, axes, max_dpsi = gset[0], gset[2], gset[6]
    x0, dx, y0, dy, p0, dp = axes
    c = math.cos(pose[2])
    s = math.sin(pose[2])
    i = round((pose[0] + offset * c - x0) / dx)
    j = round((pose[1] + offset * s - y0) / dy)
    if i < 0 or j < 0 or i >= mask.shape[0] or j >= mask.shape[1]:
        return i, j, -1
    best = -1
    best_d = max_dpsi
    for k in range(mask.shape[2]):
        if mask[i, j, k]:
            d = abs((p0 + k * dp - pose[2] + math.pi) % _TWO_PI - math.pi)
            if d <= best_d:
                best_d = d
                best = k
    return i, j, best


@njit(cache=True)
def probe_targets(
    pose: tuple[float, float, float], gset: Any, rev_cost: float, steer_cost: float
) -> NDArray[np.int64]:
    """Goal-set grid poses on the node's constant-curvature reach.

    Each probe ``(kappa, direction)`` of ``gset[10]`` drives an arc from ``pose`` up
    to ``length``, sampled evenly at most ``step`` apart (``gset[11] = (length, step,
    tol, x_lo, x_hi, y_lo, y_hi)``, the last four the set's xy bounds; ``gset[12]``
    the lowest and highest heading index of the set's poses per xy grid point). At
    each sample the set's poses at the nearest xy grid point within ``tol`` of the
    arc's heading are candidates (the closest heading); per probe the candidate of
    least estimated cost ``w a + terminal cost`` (``a`` the length driven, ``w`` its
    reverse and steering weight) is kept. Returns rows ``(i, j, k)``, at most one per
    probe (none when the set's xy bounds are farther than ``length``).
    """
    mask, term, axes, probes, krange = gset[0], gset[1], gset[2], gset[10], gset[12]
    length, step, tol, x_lo, x_hi, y_lo, y_hi = gset[11]
    x0, dx, y0, dy, p0, dp = axes
    out = np.empty((probes.shape[0], 3), np.int64)
    n = 0
    gap_x = max(x_lo - pose[0], pose[0] - x_hi, 0.0)
    gap_y = max(y_lo - pose[1], pose[1] - y_hi, 0.0)
    if length <= 0.0 or math.hypot(gap_x, gap_y) > length:
        return out[:0]
    n_samples = math.ceil(length / step - 1e-9)
    h = length / n_samples
    kt = math.ceil(tol / dp)
    k_max = 0.0
    for q in range(probes.shape[0]):
        k_max = max(k_max, abs(probes[q, 0]))
    c0, s0 = math.cos(pose[2]), math.sin(pose[2])
    for q in range(probes.shape[0]):
        kappa, d = probes[q, 0], probes[q, 1]
        w = (rev_cost if d < 0 else 1.0) + (steer_cost * abs(kappa) / k_max if k_max else 0.0)
        cd, sd = math.cos(kappa * d * h), math.sin(kappa * d * h)
        x, y, c, sn = pose[0], pose[1], c0, s0
        best = math.inf
        hit = False
        for t in range(1, n_samples + 1):
            # the arc's samples by rotation (no trigonometry per sample)
            c, sn, c_old, s_old = c * cd - sn * sd, sn * cd + c * sd, c, sn
            if kappa == 0.0:
                x += d * h * c
                y += d * h * sn
            else:
                x += (sn - s_old) / kappa
                y += (c_old - c) / kappa
            i = round((x - x0) / dx)
            j = round((y - y0) / dy)
            if i < 0 or j < 0 or i >= krange.shape[0] or j >= krange.shape[1]:
                continue
            if krange[i, j, 1] < 0:
                continue
            th = (pose[2] + kappa * d * t * h + math.pi) % _TWO_PI - math.pi
            kc = round((th - p0) / dp)
            k_best = -1
            e_best = tol
            for k in range(max(krange[i, j, 0], kc - kt), min(krange[i, j, 1], kc + kt) + 1):
                if mask[i, j, k]:
                    e = abs(p0 + k * dp - th)
                    if e <= e_best:
                        e_best = e
                        k_best = k
            if k_best >= 0 and w * t * h + term[i, j, k_best] < best:
                best = w * t * h + term[i, j, k_best]
                out[n, 0], out[n, 1], out[n, 2] = i, j, k_best
                hit = True
        if hit:
            n += 1
    return out[:n]


@njit(cache=True)
def shot_targets(
    pose: tuple[float, float, float], g: float, shoot: bool, gset: Any, counters: Any,
    rec_cost: Any, costs: tuple[float, float, float],
) -> NDArray[np.int64]:  # fmt: skip
    """Goal-set grid poses ``(i, j, k)`` to shoot at from a node of cost ``g``: those at
    ``offsets`` ahead of and behind it, those its probe arcs find
    (:func:`probe_targets`, unless the straight-line distance shows they cannot beat
    the best record) and, when ``shoot``, the representative of least Reeds-Shepp
    plus terminal cost, in this order (``len(offsets)`` rows, those of the probes,
    one).
    Rows with ``k = -1`` are none (repeats are set so)."""
    r, rev_cost, steer_cost = costs
    term, offsets = gset[1], gset[4]
    x0, dx, y0, dy, p0, dp = gset[2]
    probed = probe_targets(pose, gset, rev_cost, steer_cost)
    n_off = offsets.shape[0]
    n_t = n_off + probed.shape[0] + 1
    out = np.full((n_t, 3), -1, np.int64)
    for q in range(n_off):
        out[q, 0], out[q, 1], out[q, 2] = set_target(pose, offsets[q], gset)
    best = counters[7]
    for q in range(probed.shape[0]):
        i, j, k = probed[q, 0], probed[q, 1], probed[q, 2]
        # a lower bound of the record's cost (a word is no shorter than the straight
        # line; the direction change and tie-break terms are >= 0)
        lb = g + math.hypot(x0 + i * dx - pose[0], y0 + j * dy - pose[1]) + term[i, j, k]
        if best < 0 or lb < rec_cost[best]:
            out[n_off + q, 0], out[n_off + q, 1], out[n_off + q, 2] = i, j, k
    if shoot:
        rep = gset[8][reps_heuristic(pose, gset, r)[1]]
        i = round((rep[0] - x0) / dx)
        j = round((rep[1] - y0) / dy)
        k = round((rep[2] - p0) / dp)
        if gset[0][i, j, k]:  # else refused before
            out[n_t - 1, 0], out[n_t - 1, 1], out[n_t - 1, 2] = i, j, k
    for q in range(1, n_t):
        for u in range(q):
            if out[q, 2] >= 0 and (out[u] == out[q]).all():
                out[q, 2] = -1
    return out


@njit(cache=True)
def set_records(
    ni: int, pose: tuple[float, float, float], pdir: int, shoot: bool, size: int,
    nodes: Any, heap: Any, problem: Any, gset: Any, recs: Any,
) -> int:  # fmt: skip
    """Goal tests of an expanded node: its own pose when it lies in a goal-set cell,
    Reeds-Shepp shots to the set's poses at ``offsets`` ahead of and behind it, to the
    set's poses on its constant-curvature reach (:func:`probe_targets`) and (when
    ``shoot``) to the representative pose of least Reeds-Shepp plus terminal cost.
    Each success becomes a goal record on the heap with its total cost, except a
    probe's word that ends less than a primitive's length after a cusp
    (:func:`final_run`); return the new heap size."""
    g_a, counters = nodes[1], nodes[7]
    hf, hid = heap
    col, r = problem[0], problem[5]
    step, max_cands, rev_cost, dir_cost, steer_cost = problem[12]
    term, axes = gset[1], gset[2]
    rec_node, rec_kap, rec_len, rec_end, rec_cost = recs
    x0, dx, y0, dy, p0, dp = axes
    g = g_a[ni]
    t_here = _in_set_cell(pose, gset)
    if math.isfinite(t_here):
        n = counters[5]
        rec_node[n] = ni
        rec_kap[n, :] = 0.0
        rec_len[n, :] = 0.0
        rec_end[n, 0] = pose[0]
        rec_end[n, 1] = pose[1]
        rec_end[n, 2] = pose[2]
        rec_cost[n] = g + _set_cost(pose, t_here, pdir, gset, dir_cost)
        size = _note_record(n, size, hf, hid, counters, rec_cost, problem[9])
        return size  # a pose inside the set needs no shot
    targets = shot_targets(pose, g, shoot, gset, counters, rec_cost, (r, rev_cost, steer_cost))
    n_off = gset[4].shape[0]
    for q in range(targets.shape[0]):
        i, j, k = targets[q, 0], targets[q, 1], targets[q, 2]
        if k < 0:
            continue
        target = (x0 + i * dx, y0 + j * dy, p0 + k * dp)
        counters[3] += 1
        ok, kap, lens, cost = cheapest_free_word(
            pose, target, r, col, (step, max_cands, pdir, rev_cost, dir_cost, steer_cost, 0)
        )
        if not ok:
            continue
        ok, last = final_run(lens, pdir, abs(problem[6][0, 1]))
        if not ok and n_off <= q < targets.shape[0] - 1:
            continue  # a probe's target just past a cusp
        n = counters[5]
        rec_node[n] = ni
        rec_kap[n, :] = kap
        rec_len[n, :] = lens
        rec_end[n, 0] = target[0]
        rec_end[n, 1] = target[1]
        rec_end[n, 2] = target[2]
        rec_cost[n] = g + cost + _set_cost(target, term[i, j, k], last, gset, dir_cost)
        size = _note_record(n, size, hf, hid, counters, rec_cost, problem[9])
    return size


@njit(cache=True)
def reps_heuristic(pose: tuple[float, float, float], gset: Any, r: float) -> tuple[float, int]:
    """Smallest Reeds-Shepp distance plus terminal cost from ``pose`` to the goal
    set's representative poses, and the index of that representative."""
    reps, rep_term = gset[8], gset[9]
    best = math.inf
    arg = 0
    for q in range(reps.shape[0]):
        v = shortest_length(pose, (reps[q, 0], reps[q, 1], reps[q, 2]), r) + rep_term[q]
        if v < best:
            best = v
            arg = q
    return best, arg


@njit(cache=True)
def _note_record(
    n: int, size: int, hf: Any, hid: Any, counters: Any, rec_cost: Any, weight: float
) -> int:  # fmt: skip
    """Push goal record ``n`` on the heap (as node ``-1 - n``), keep the best one and
    when the first was found; return the new heap size.

    The record's key is its cost times the heuristic weight, like the keys ``g + w h``
    of the open nodes: a record ends the search once no open node's ``g / w + h`` is
    below its cost, so a weighted search does not stop at the first costly record
    (three gear shifts on 7m-top where one was feasible)."""
    counters[5] = n + 1
    best = counters[7]
    if best < 0:
        counters[6] = counters[2]
    if best < 0 or rec_cost[n] < rec_cost[best]:
        counters[7] = n
    return heap_push(hf, hid, size, weight * rec_cost[n], -1 - n)
