"""Hybrid A*: a kinematically feasible path from a start pose to a goal pose.

The search runs over a grid of ``(x, y, psi)`` cells (Dolgov et al., 2008). Each
expansion drives constant-curvature *motion primitives* (arcs of a fixed length, a few
steering angles, forward and reverse) from the node's continuous pose; a child survives
if its body clears the restricted areas at every collision sample. The cost counts the
travelled length (reverse weighted), direction changes, steering magnitude and steering
changes. The heuristic is the larger of the obstacle-free Reeds-Shepp distance and the
obstacle-aware 2-D grid distance (Dijkstra over free cells from the goal). Every
``rs_interval`` expansions, and at every expansion once the Reeds-Shepp distance to the
goal is small, an *analytic expansion* tries the Reeds-Shepp words from the node to the
goal (cheapest first under the same cost model); the first collision-free one ends the
search, so the path reaches the goal exactly.

Collision checking uses :mod:`reachpark.planning.collision`: the exact rectangular
footprint by default (or a circle cover, ``circles2`` being the paper's model), grown by
``safety_margin``; every arc is checked in sub-steps of at most ``collision_step``, each
at its midpoint with the body grown by what the sub-step sweeps, so the continuous
motion is collision-free, not only the samples. The output is sampled exactly (arcs) at
``path_step``. Every returned path is finally checked with the exact rectangular
footprint (:meth:`Lot.footprint_free`, shapely).

The search stops on counted work: a solution, an exhausted search space, or
``max_expansions`` node expansions, so that the same query gives the same result at any
machine load. ``wall_time_limit_s`` adds an optional wall-clock guard (off by default);
a query it stops says so (status ``"time_limit"``).

Examples
--------
>>> from reachpark.lot import CorridorLotParams, Lot
>>> from reachpark.vehicle import VehicleParams
>>> veh = VehicleParams()
>>> lot = Lot.corridor_lot(CorridorLotParams(), veh)
>>> res = plan_hybrid_astar(lot, veh, (8.15, -4.5, np.pi / 2), (8.0, 2.5, 0.9))
>>> res.success, res.status
(True, 'solved')
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from reachpark.errors import ConfigError
from reachpark.geometry import wrap_angle
from reachpark.lot import Lot
from reachpark.path import Path
from reachpark.planning._grid_heuristic import GridHeuristic
from reachpark.planning.collision import (
    BodyModel,
    arc_hits,
    collision_model,
    pose_hits,
)
from reachpark.planning.config import HybridAStarConfig
from reachpark.planning.goal_set import GoalSet
from reachpark.planning.reeds_shepp import (
    _LEFT,
    _RIGHT,
    _STRAIGHT,
    _WORD_TYPES,
    _rs_candidates,
    _rs_length,
    reeds_shepp_distances,
)
from reachpark.vehicle import VehicleParams

__all__ = [
    "BodyModel",
    "HybridAStar",
    "HybridAStarConfig",
    "HybridAStarResult",
    "HybridAStarStats",
    "SearchStatus",
    "plan_hybrid_astar",
]

logger = logging.getLogger(__name__)

_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------- results
class SearchStatus(StrEnum):
    """Outcome of one Hybrid A* query (a ``str``: JSON and comparisons see the value)."""

    SOLVED = "solved"
    EXPANSION_LIMIT = "expansion_limit"
    TIME_LIMIT = "time_limit"
    NO_PATH = "no_path"
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"
    VERIFICATION_FAILED = "verification_failed"


@dataclass(frozen=True)
class HybridAStarStats:
    """Search statistics of one query.

    Attributes
    ----------
    expansions : int
        Nodes expanded.
    time_s : float
        Wall-clock time of the query [s].
    rs_attempts : int
        Analytic Reeds-Shepp expansions tried.
    closest_approach_m : float
        Smallest Euclidean distance of an expanded node's rear axle to the goal [m]
        (``inf`` if nothing was expanded).
    n_nodes : int
        Nodes created (start included).
    goal_records : int
        Goal-set queries: end poses found (each a candidate end of the path).
    rejected : int
        Goal-set queries: end poses refused (exact footprint or ``accept``).
    """

    expansions: int = 0
    time_s: float = 0.0
    rs_attempts: int = 0
    closest_approach_m: float = math.inf
    n_nodes: int = 0
    goal_records: int = 0
    rejected: int = 0

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True, eq=False)
class HybridAStarResult:
    """Outcome of one Hybrid A* query.

    Attributes
    ----------
    success : bool
        A collision-free path reaching the goal exactly was found.
    status : SearchStatus
        ``"solved"``, ``"expansion_limit"`` (``max_expansions`` spent), ``"no_path"``,
        ``"time_limit"`` (only with the optional ``wall_time_limit_s`` guard),
        ``"start_in_collision"``, ``"goal_in_collision"`` or ``"verification_failed"``.
    message : str
        Human-readable explanation.
    path : Path or None
        The path (never empty) on success, else None.
    stats : HybridAStarStats
        Search statistics.
    body_model : str
        Body model used by the search's collision test.
    cost : float
        Cost of the path under the configured cost model (``inf`` on failure).
    """

    success: bool
    status: SearchStatus
    message: str
    path: Path | None
    stats: HybridAStarStats
    body_model: str = ""
    cost: float = math.inf

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the path as :meth:`Path.to_dict`, or None)."""
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "body_model": self.body_model,
            "cost": self.cost if math.isfinite(self.cost) else None,
            "stats": self.stats.to_dict(),
            "path": self.path.to_dict() if self.path is not None else None,
        }


# ----------------------------------------------------------------------- numba core
@njit(cache=True)
def _arc(pose: tuple[float, float, float], k: float, s: float) -> tuple[float, float, float]:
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
def _pose_free(pose: tuple[float, float, float], col: Any) -> bool:
    """Collision test of one pose; ``col = CollisionModel.arrays``."""
    return not pose_hits(pose[0], pose[1], math.cos(pose[2]), math.sin(pose[2]), 0.0, col)


@njit(cache=True)
def _segment_free(
    pose: tuple[float, float, float], k: float, length: float, step: float, col: Any
) -> bool:
    """Swept test of one arc, in sub-steps of at most ``step`` (:func:`arc_hits`)."""
    return not arc_hits(pose[0], pose[1], pose[2], k, length, step, col)


@njit(cache=True)
def _heap_push(hf: NDArray[np.float64], hid: NDArray[np.int64], size: int, f: float, i: int) -> int:
    """Push ``(f, i)`` on a binary min-heap (ties broken by ``i``); return the new size."""
    j = size
    hf[j] = f
    hid[j] = i
    while j > 0:
        p = (j - 1) // 2
        if hf[p] < hf[j] or (hf[p] == hf[j] and hid[p] < hid[j]):
            break
        hf[p], hf[j] = hf[j], hf[p]
        hid[p], hid[j] = hid[j], hid[p]
        j = p
    return size + 1


@njit(cache=True)
def _heap_pop(hf: NDArray[np.float64], hid: NDArray[np.int64], size: int) -> tuple[int, int]:
    """Pop the smallest entry; return ``(node, new size)``."""
    top = hid[0]
    size -= 1
    if size > 0:
        hf[0] = hf[size]
        hid[0] = hid[size]
        j = 0
        while True:
            a = 2 * j + 1
            if a >= size:
                break
            b = a + 1
            c = a
            if b < size and (hf[b] < hf[a] or (hf[b] == hf[a] and hid[b] < hid[a])):
                c = b
            if hf[c] < hf[j] or (hf[c] == hf[j] and hid[c] < hid[j]):
                hf[c], hf[j] = hf[j], hf[c]
                hid[c], hid[j] = hid[j], hid[c]
                j = c
            else:
                break
    return top, size


@njit(cache=True)
def _cell_key(pose: tuple[float, float, float], keyinfo: Any) -> int:
    """Search-cell index of a pose, or -1 outside the grid."""
    kx0, ky0, kres, nkx, nky, yres, nyaw = keyinfo
    ix = math.floor((pose[0] - kx0) / kres)
    iy = math.floor((pose[1] - ky0) / kres)
    if ix < 0 or iy < 0 or ix >= nkx or iy >= nky:
        return -1
    yaw = pose[2] - _TWO_PI * math.floor(pose[2] / _TWO_PI)
    iyaw = math.floor(yaw / yres) % nyaw
    return (ix * nky + iy) * nyaw + iyaw


# Status codes of the search loop.
_RUNNING, _SOLVED, _EXHAUSTED, _GROW, _EXP_LIMIT = 0, 1, 2, 3, 4


@njit(cache=True)
def _expand(
    ni: int,
    pose: tuple[float, float, float],
    pi: int,
    n_nodes: int,
    size: int,
    nodes: Any,
    heap: Any,
    cells: Any,
    problem: Any,
) -> tuple[int, int]:
    """Create the collision-free children of node ``ni`` (at ``pose``, reached by
    primitive ``pi``) that improve their cell; return the new node count and heap size."""
    poses, g_a, parent_a, prim_a, hrs_a, hg_a, key_a = nodes[:7]
    hf, hid = heap
    best_g, closed = cells
    col, keyinfo, hgrid, hinfo = problem[:4]
    prims, trans = problem[6], problem[7]
    weight = problem[9]
    step = problem[12][0]
    hx0, hy0, hres = hinfo
    g_here = g_a[ni]
    for mi in range(prims.shape[0]):
        k = prims[mi, 0]
        length = prims[mi, 1]
        c = _arc(pose, k, length)
        ck = _cell_key(c, keyinfo)
        if ck < 0 or closed[ck]:
            continue
        g_new = g_here + trans[pi + 1, mi]
        if best_g[ck] <= g_new:
            continue
        hi = math.floor((c[0] - hx0) / hres)
        hj = math.floor((c[1] - hy0) / hres)
        if hi < 0 or hj < 0 or hi >= hgrid.shape[0] or hj >= hgrid.shape[1]:
            continue
        hg = hgrid[hi, hj]
        if not math.isfinite(hg):
            continue
        if not _segment_free(pose, k, length, step, col):
            continue
        best_g[ck] = g_new
        poses[n_nodes, 0] = c[0]
        poses[n_nodes, 1] = c[1]
        poses[n_nodes, 2] = c[2]
        g_a[n_nodes] = g_new
        parent_a[n_nodes] = ni
        prim_a[n_nodes] = mi
        hrs_a[n_nodes] = math.nan
        hg_a[n_nodes] = hg
        key_a[n_nodes] = ck
        size = _heap_push(hf, hid, size, g_new + weight * hg, n_nodes)
        n_nodes += 1
    return n_nodes, size


@njit(cache=True)
def _search_chunk(nodes: Any, heap: Any, cells: Any, problem: Any, max_iter: int) -> int:
    """Run up to ``max_iter`` expansions of the search, in place; return a status code.

    ``nodes = (poses (cap, 3), g, parent, prim, h_rs, h_grid, key, counters, closest,
    rs_out)`` with ``counters = [n_nodes, heap_size, expansions, rs_attempts,
    found_node]``,
    ``closest = [min distance]`` and ``rs_out (3, 5)`` (kappas, lengths, cost) of the
    analytic expansion that solved the query. ``heap = (f, node)``, ``cells = (best_g,
    closed)`` per search cell. ``problem`` holds the static data of the query.

    The Reeds-Shepp part of the heuristic is evaluated lazily: a node enters the heap
    with its grid heuristic and gets its Reeds-Shepp distance when it first reaches the
    top; if that raises its key above the next one it goes back into the heap.
    """
    poses, g_a, _, prim_a, hrs_a, hg_a, key_a, counters, closest, rs_out = nodes
    hf, hid = heap
    closed = cells[1]
    col, goal, r, prims, dirs, weight = (
        problem[0],
        problem[4],
        problem[5],
        problem[6],
        problem[8],
        problem[9],
    )
    rs_interval, rs_near, rs_static, max_exp = problem[10], problem[11], problem[12], problem[13]
    patience, final_dir = problem[14], problem[15]
    step, max_cands, rev_cost, dir_cost, steer_cost = rs_static
    cap = poses.shape[0]
    m = prims.shape[0]
    n_nodes = counters[0]
    size = counters[1]
    expansions = counters[2]
    rs_attempts = counters[3]
    status = _RUNNING
    it = 0
    while it < max_iter:
        if counters[4] >= 0 and (
            expansions - counters[6] >= patience
            or size == 0
            or expansions >= max_exp
            or hf[0] >= rs_out[2, 1]
        ):
            status = _SOLVED  # the best connection found (no open node promises less)
            break
        if size == 0:
            status = _EXHAUSTED
            break
        if expansions >= max_exp:
            status = _EXP_LIMIT
            break
        if n_nodes + m > cap:
            status = _GROW
            break
        f_top = hf[0]
        ni, size = _heap_pop(hf, hid, size)
        key = key_a[ni]
        if closed[key]:
            continue
        if math.isnan(hrs_a[ni]):
            hr = _rs_length((poses[ni, 0], poses[ni, 1], poses[ni, 2]), goal, r)
            hrs_a[ni] = hr
            f_new = g_a[ni] + weight * max(hr, hg_a[ni])
            if f_new > f_top and size > 0 and f_new > hf[0]:
                size = _heap_push(hf, hid, size, f_new, ni)
                continue
        closed[key] = True
        expansions += 1
        it += 1
        pose = (poses[ni, 0], poses[ni, 1], poses[ni, 2])
        d = math.hypot(pose[0] - goal[0], pose[1] - goal[1])
        closest[0] = min(closest[0], d)
        pi = prim_a[ni]
        pdir = dirs[pi] if pi >= 0 else 0
        if (expansions - 1) % rs_interval == 0 or hrs_a[ni] <= rs_near:
            rs_attempts += 1
            ok, kap, lens, cost = _try_rs(
                pose,
                goal,
                r,
                col,
                (step, max_cands, pdir, rev_cost, dir_cost, steer_cost, final_dir),
            )
            if ok and (counters[4] < 0 or g_a[ni] + cost < rs_out[2, 1]):
                rs_out[0, :] = kap
                rs_out[1, :] = lens
                rs_out[2, 0] = cost
                rs_out[2, 1] = g_a[ni] + cost
                if counters[4] < 0:
                    counters[6] = expansions
                counters[4] = ni
                if patience == 0:
                    status = _SOLVED
                    break
        n_nodes, size = _expand(ni, pose, pi, n_nodes, size, nodes, heap, cells, problem)
    counters[0] = n_nodes
    counters[1] = size
    counters[2] = expansions
    counters[3] = rs_attempts
    return status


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
def _set_target(pose: tuple[float, float, float], offset: float, gset: Any) -> tuple[int, int, int]:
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
def _probe_targets(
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
def _shot_targets(
    pose: tuple[float, float, float], g: float, shoot: bool, gset: Any, counters: Any,
    rec_cost: Any, costs: tuple[float, float, float],
) -> NDArray[np.int64]:  # fmt: skip
    """Goal-set grid poses ``(i, j, k)`` to shoot at from a node of cost ``g``: those at
    ``offsets`` ahead of and behind it, those its probe arcs find
    (:func:`_probe_targets`, unless the straight-line distance shows they cannot beat
    the best record) and, when ``shoot``, the representative of least Reeds-Shepp
    plus terminal cost, in this order (``len(offsets)`` rows, those of the probes,
    one).
    Rows with ``k = -1`` are none (repeats are set so)."""
    r, rev_cost, steer_cost = costs
    term, offsets = gset[1], gset[4]
    x0, dx, y0, dy, p0, dp = gset[2]
    probed = _probe_targets(pose, gset, rev_cost, steer_cost)
    n_off = offsets.shape[0]
    n_t = n_off + probed.shape[0] + 1
    out = np.full((n_t, 3), -1, np.int64)
    for q in range(n_off):
        out[q, 0], out[q, 1], out[q, 2] = _set_target(pose, offsets[q], gset)
    best = counters[7]
    for q in range(probed.shape[0]):
        i, j, k = probed[q, 0], probed[q, 1], probed[q, 2]
        # a lower bound of the record's cost (a word is no shorter than the straight
        # line; the direction change and tie-break terms are >= 0)
        lb = g + math.hypot(x0 + i * dx - pose[0], y0 + j * dy - pose[1]) + term[i, j, k]
        if best < 0 or lb < rec_cost[best]:
            out[n_off + q, 0], out[n_off + q, 1], out[n_off + q, 2] = i, j, k
    if shoot:
        rep = gset[8][_reps_heuristic(pose, gset, r)[1]]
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
def _final_run(lens: NDArray[np.float64], pdir: int, min_run: float) -> tuple[bool, int]:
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


@njit(cache=True)
def _set_records(
    ni: int, pose: tuple[float, float, float], pdir: int, shoot: bool, size: int,
    nodes: Any, heap: Any, problem: Any, gset: Any, recs: Any,
) -> int:  # fmt: skip
    """Goal tests of an expanded node: its own pose when it lies in a goal-set cell,
    Reeds-Shepp shots to the set's poses at ``offsets`` ahead of and behind it, to the
    set's poses on its constant-curvature reach (:func:`_probe_targets`) and (when
    ``shoot``) to the representative pose of least Reeds-Shepp plus terminal cost.
    Each success becomes a goal record on the heap with its total cost, except a
    probe's word that ends less than a primitive's length after a cusp
    (:func:`_final_run`); return the new heap size."""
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
    targets = _shot_targets(pose, g, shoot, gset, counters, rec_cost, (r, rev_cost, steer_cost))
    n_off = gset[4].shape[0]
    for q in range(targets.shape[0]):
        i, j, k = targets[q, 0], targets[q, 1], targets[q, 2]
        if k < 0:
            continue
        target = (x0 + i * dx, y0 + j * dy, p0 + k * dp)
        counters[3] += 1
        ok, kap, lens, cost = _try_rs(
            pose, target, r, col, (step, max_cands, pdir, rev_cost, dir_cost, steer_cost, 0)
        )
        if not ok:
            continue
        ok, last = _final_run(lens, pdir, abs(problem[6][0, 1]))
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
def _reps_heuristic(pose: tuple[float, float, float], gset: Any, r: float) -> tuple[float, int]:
    """Smallest Reeds-Shepp distance plus terminal cost from ``pose`` to the goal
    set's representative poses, and the index of that representative."""
    reps, rep_term = gset[8], gset[9]
    best = math.inf
    arg = 0
    for q in range(reps.shape[0]):
        v = _rs_length(pose, (reps[q, 0], reps[q, 1], reps[q, 2]), r) + rep_term[q]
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
    return _heap_push(hf, hid, size, weight * rec_cost[n], -1 - n)


@njit(cache=True)
def _search_set_chunk(
    nodes: Any, heap: Any, cells: Any, problem: Any, gset: Any, recs: Any, max_iter: int
) -> int:
    """The search towards a goal *set* (:func:`_search_chunk` for a goal pose).

    ``counters = [n_nodes, heap_size, expansions, rs_attempts, found_record, n_records,
    expansion of the first record, best record]``; ``gset = (mask, terminal cost, axes,
    J data, offsets, patience, max_dpsi, min terminal cost, representatives, their
    terminal costs, probes, probe data, heading ranges)`` (:func:`_probe_targets`);
    ``recs`` are the goal records (node, RS kappas and lengths, end pose, total cost).
    The search ends when a goal record reaches the top of the heap (no open node
    promises less), or ``patience`` expansions after the first record with the best
    one found so far.
    """
    poses, g_a, _, prim_a, hrs_a, hg_a, key_a, counters, closest, _ = nodes
    hf, hid = heap
    closed = cells[1]
    prims, dirs, max_exp, min_term = problem[6], problem[8], problem[13], gset[7]
    r, weight = problem[5], problem[9]
    patience = gset[5]
    rec_cost = recs[4]
    cap = poses.shape[0]
    cap_rec = rec_cost.shape[0]
    m = prims.shape[0]
    need_rec = gset[4].shape[0] + gset[10].shape[0] + 1
    n_nodes = counters[0]
    size = counters[1]
    status = _RUNNING
    it = 0
    while it < max_iter:
        best = counters[7]
        if best >= 0 and counters[2] - counters[6] >= patience:
            counters[4] = best
            status = _SOLVED
            break
        if size == 0 or counters[2] >= max_exp:
            if best >= 0:
                counters[4] = best
                status = _SOLVED
            else:
                status = _EXHAUSTED if size == 0 else _EXP_LIMIT
            break
        if n_nodes + m > cap or counters[5] + need_rec > cap_rec:
            status = _GROW
            break
        f_top = hf[0]
        ni, size = _heap_pop(hf, hid, size)
        if ni < 0:
            rec = -1 - ni
            if math.isfinite(rec_cost[rec]):
                counters[4] = rec
                status = _SOLVED
                break
            continue
        key = key_a[ni]
        if closed[key]:
            continue
        if math.isnan(hrs_a[ni]):
            hr = _reps_heuristic((poses[ni, 0], poses[ni, 1], poses[ni, 2]), gset, r)[0]
            hrs_a[ni] = hr
            f_new = g_a[ni] + weight * max(hr, hg_a[ni])
            if f_new > f_top and size > 0 and f_new > hf[0]:
                size = _heap_push(hf, hid, size, f_new, ni)
                continue
        closed[key] = True
        counters[2] += 1
        it += 1
        pose = (poses[ni, 0], poses[ni, 1], poses[ni, 2])
        closest[0] = min(closest[0], hg_a[ni] - min_term)
        pi = prim_a[ni]
        pdir = dirs[pi] if pi >= 0 else 0
        shoot = (counters[2] - 1) % problem[10] == 0 or hrs_a[ni] - min_term <= problem[11]
        size = _set_records(ni, pose, pdir, shoot, size, nodes, heap, problem, gset, recs)
        n_nodes, size = _expand(ni, pose, pi, n_nodes, size, nodes, heap, cells, problem)
    counters[0] = n_nodes
    counters[1] = size
    return status


@njit(cache=True)
def _try_rs(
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
    words, segs = _rs_candidates(pose, goal, r)
    n = words.shape[0]
    kap = np.zeros((n, 5))
    lens = np.zeros((n, 5))
    costs = np.empty(n)
    for q in range(n):
        cost = 0.0
        prev = parent_dir
        for j in range(5):
            length = segs[q, j]
            code = _WORD_TYPES[words[q], j]
            if abs(length) <= 1e-10 * r or code == 0:
                continue
            d = 1 if length > 0 else -1
            cost += abs(length) * (rev_cost if d < 0 else 1.0)
            if code == _LEFT:
                kap[q, j] = 1.0 / r
                cost += steer_cost * abs(length)
            elif code == _RIGHT:
                kap[q, j] = -1.0 / r
                cost += steer_cost * abs(length)
            elif code == _STRAIGHT:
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
        if _word_free(pose, kap[q], lens[q], 4.0 * step, col) and _word_free(
            pose, kap[q], lens[q], step, col
        ):
            return True, kap[q].copy(), lens[q].copy(), costs[q]
    return False, np.zeros(5), np.zeros(5), math.inf


@njit(cache=True)
def _word_free(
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
        if not _segment_free(p, kap[j], lens[j], step, col):
            return False
        p = _arc(p, kap[j], lens[j])
    return True


@njit(cache=True)
def _sample_arcs(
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
            c = _arc(p, k, a)
            out[m, 0] = s + abs(a)
            out[m, 1] = c[0]
            out[m, 2] = c[1]
            out[m, 3] = c[2]
            out[m, 4] = k
            out[m, 5] = d
            m += 1
        p = _arc(p, k, length)
        s += abs(length)
        prev = d
    return out[:m]


# ---------------------------------------------------------------------- the planner
def _as_pose(name: str, pose: ArrayLike) -> tuple[float, float, float]:
    try:
        a = np.asarray(pose, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} = {pose!r}: expected a pose (x, y, psi)") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} = {pose!r}: expected a finite pose (x, y, psi)")
    return float(a[0]), float(a[1]), float(a[2])


class HybridAStar:
    """Hybrid A* planner bound to one lot and vehicle.

    Construction precomputes what every query on the lot reuses: the distance field
    and circle cover for the collision test, the motion primitives and their costs, and
    the free cells of the 2-D grid heuristic (whose Dijkstra table is cached per goal
    cell).

    Parameters
    ----------
    lot : reachpark.lot.Lot
        The parking lot (restricted areas and workspace).
    vehicle : VehicleParams
        The ego vehicle.
    config : HybridAStarConfig, optional
        Planner parameters; defaults if omitted.
    """

    def __init__(
        self, lot: Lot, vehicle: VehicleParams, config: HybridAStarConfig | None = None
    ) -> None:
        if config is None:
            config = HybridAStarConfig()
        if not isinstance(config, HybridAStarConfig):
            raise ConfigError(f"config = {config!r}: expected a HybridAStarConfig")
        if not isinstance(vehicle, VehicleParams):
            raise ConfigError(f"vehicle = {vehicle!r}: expected a VehicleParams")
        self.lot = lot
        self.vehicle = vehicle
        self.config = config
        cfg = config
        self.collision = collision_model(
            lot, vehicle, cfg.body, cfg.safety_margin, cfg.distance_field_resolution
        )
        self._col = self.collision.arrays
        self.max_steer = vehicle.max_steer * cfg.steer_fraction
        self.max_curvature = math.tan(self.max_steer) / vehicle.wheelbase
        self.turning_radius = 1.0 / self.max_curvature
        steer = np.linspace(-1.0, 1.0, cfg.n_steer)
        kap = np.tan(steer * self.max_steer) / vehicle.wheelbase
        kap[cfg.n_steer // 2] = 0.0
        dirs = np.concatenate([np.ones(cfg.n_steer), -np.ones(cfg.n_steer)])
        self._prims = np.ascontiguousarray(
            np.column_stack([np.concatenate([kap, kap]), dirs * cfg.motion_length])
        )
        steer2 = np.concatenate([steer, steer])
        base = cfg.motion_length * (
            np.where(dirs < 0, cfg.reverse_cost, 1.0) + cfg.steer_cost * np.abs(steer2)
        )

        def transitions(dir_cost: float) -> NDArray[np.float64]:
            m = len(dirs)
            trans = np.empty((m + 1, m))
            trans[0] = base
            for p in range(m):
                trans[p + 1] = (
                    base
                    + dir_cost * (dirs != dirs[p])
                    + cfg.steer_change_cost * np.abs(steer2 - steer2[p])
                )
            return trans

        self._trans = transitions(cfg.direction_change_cost)
        self._trans_set = transitions(cfg.set_direction_change_cost)
        self._dirs = dirs.astype(int)
        self._probes = np.ascontiguousarray(np.column_stack([self._prims[:, 0], dirs]))
        xmin, ymin, xmax, ymax = lot.bounds
        self._kx0, self._ky0 = float(xmin), float(ymin)
        self._nkx = max(1, math.ceil((xmax - xmin) / cfg.xy_resolution))
        self._nky = max(1, math.ceil((ymax - ymin) / cfg.xy_resolution))
        self._nyaw = max(1, round(_TWO_PI / cfg.yaw_resolution))
        self._yres = _TWO_PI / self._nyaw
        self.grid = GridHeuristic(
            lot, cfg.xy_resolution, min(vehicle.width / 2, vehicle.rear_overhang)
        )

    # -------------------------------------------------------------- helpers
    def pose_free(self, pose: ArrayLike) -> bool:
        """Whether the search's body model clears the lot at ``pose``."""
        return bool(_pose_free(_as_pose("pose", pose), self._col))

    def _fail(self, status: str, message: str, t0: float, **stats: Any) -> HybridAStarResult:
        st = HybridAStarStats(time_s=time.perf_counter() - t0, **stats)
        logger.info("hybrid A*: %s (%s)", status, message)
        return HybridAStarResult(False, SearchStatus(status), message, None, st, self.config.body)

    # ----------------------------------------------------------------- query
    def plan(
        self,
        start: ArrayLike,
        goal: ArrayLike | GoalSet,
        *,
        accept: Callable[[Path], bool] | None = None,
        tie_break: tuple[float, ...] | None = None,
        final_direction: int = 0,
    ) -> HybridAStarResult:
        """Plan from ``start`` to ``goal`` (a pose, or any pose of a goal set).

        Parameters
        ----------
        start : array_like, shape (3,)
            Rear-axle pose ``(x, y, psi)`` in the parking frame.
        goal : array_like, shape (3,) or GoalSet
            A goal pose (reached exactly by an analytic Reeds-Shepp expansion), or a
            :class:`~reachpark.planning.goal_set.GoalSet`: the search then ends at the
            pose of the set with the smallest path cost plus terminal cost (see
            :meth:`_plan_set`).
        accept : callable, optional
            Goal sets only: ``accept(path) -> bool`` decides on the path the search
            found (it ends at ``path.end``; its heading may differ from the set pose's by
            a multiple of 2 pi); a refused end
            pose is dropped and the search goes on, at most ``max_rejections`` times.
            Given ``accept``, the caller checks the path (the exact-footprint check of
            ``verify_footprint`` is left to it).
        tie_break : tuple, optional
            Goal sets only: ``(a1, a2, a3, a4, psi_pref, weight)``, the paper's cost J
            of the end pose times ``weight`` is added to its terminal cost.
        final_direction : {0, -1, 1}
            Goal poses only: the driving direction the path is to end in (0: either).
            A connection that ends in the other direction costs one more
            ``direction_change_cost`` (the paper's pipeline: -1, its final stage
            reverses into the slot).

        Returns
        -------
        HybridAStarResult
            Failures on valid input (no path, budgets exhausted, start or goal in
            collision) are reported through ``status`` and ``message``, not raised.
        """
        if isinstance(goal, GoalSet):
            return self._plan_set(start, goal, accept, tie_break)
        return self._plan_pose(start, goal, final_direction)

    def _plan_pose(
        self, start: ArrayLike, goal: ArrayLike, final_direction: int
    ) -> HybridAStarResult:
        """Search towards a goal pose (see :meth:`plan`)."""
        t0 = time.perf_counter()
        cfg = self.config
        s = _as_pose("start", start)
        g = _as_pose("goal", goal)
        model = cfg.body
        early = self._check_start(s, t0)
        if early is not None:
            return early
        if not _pose_free(g, self._col):
            exact = bool(self.lot.footprint_free(np.array([g]), self.vehicle, cfg.safety_margin)[0])
            extra = (
                " (its exact footprint is free: the circle cover is conservative there)"
                if exact and model != BodyModel.EXACT
                else ""
            )
            return self._fail(
                "goal_in_collision",
                f"the goal pose {g} is in collision under the body model {model}{extra}",
                t0,
            )
        hgrid = self.grid.distances(g[0], g[1])
        h_rs0 = float(_rs_length(s, g, self.turning_radius))
        c0 = self.grid.cell(s[0], s[1])
        h_grid0 = float(hgrid[c0]) if c0 is not None else math.inf
        st = _SearchState(s, max(h_rs0, h_grid0), h_rs0, h_grid0, self, cfg.heuristic_weight)
        if final_direction not in (-1, 0, 1):
            raise ConfigError(f"final_direction = {final_direction!r}: expected -1, 0 or 1")
        problem = self._problem(hgrid, g, to_set=False, final_direction=final_direction)
        # a zero-length chunk compiles (or loads) the kernel before the clock of the
        # optional wall-clock guard starts: a guard on search time, not on JIT compilation
        _search_chunk(st.nodes, st.heap, st.cells, problem, 0)
        t_search = time.perf_counter()
        while True:
            code = _search_chunk(st.nodes, st.heap, st.cells, problem, 64)
            status = self._status(code, st, t_search)
            if status is not None:
                break
        stats = st.stats()
        if status != "solved":
            extra = ""
            if status == "no_path" and not math.isfinite(h_grid0):
                extra = " (the 2-D grid of free cells has no route from the start to the goal)"
            return self._fail(status, self._why(status, stats, extra), t0, **stats)
        node = int(st.counters[4])
        kap, lens = st.rs_out[0].copy(), st.rs_out[1].copy()
        path = self._path(s, st, node, kap, lens, g)
        cost = float(st.g_a[node] + st.rs_out[2, 0])
        return self._finish(path, cost, stats, t0)

    def _plan_set(
        self,
        start: ArrayLike,
        goal: GoalSet,
        accept: Callable[[Path], bool] | None,
        tie_break: tuple[float, ...] | None,
    ) -> HybridAStarResult:
        """Search towards a goal set.

        Goal test at every expansion: the node's pose lies in a cell of the set's grid
        whose eight corners are in the set, or an analytic Reeds-Shepp word reaches a
        set pose at one of ``set_shot_offsets`` ahead of or behind the node (the one
        with the heading closest to the node's), or one found on the arcs of the
        primitives' curvatures driven ``set_probe_length`` from the node (single grid
        poses where the set is thin in heading). Each success is a goal record with
        cost ``g + word cost + terminal cost (+ a direction change into the reverse
        final stage after a forward move) + tie-break J``. The heuristic is the grid
        distance to the set's cells plus their smallest terminal cost.
        """
        t0 = time.perf_counter()
        cfg = self.config
        s = _as_pose("start", start)
        early = self._check_start(s, t0)
        if early is not None:
            return early
        if goal.n_poses == 0:
            return self._fail("no_path", f"the goal set {goal.name} is empty", t0)
        cells, costs = goal.xy_costs(
            self.grid.x0, self.grid.y0, self.grid.resolution, (self.grid.nx, self.grid.ny)
        )
        hgrid = self.grid.distances_to_set(goal.key, cells, costs)
        c0 = self.grid.cell(s[0], s[1])
        h_grid0 = float(hgrid[c0]) if c0 is not None else math.inf
        reps, rep_term = self._representatives(s, goal)
        st = _SearchState(s, h_grid0, math.nan, h_grid0, self, cfg.heuristic_weight)
        problem = self._problem(hgrid, s, to_set=True)
        a1, a2, a3, a4, psi_pref, jw = tie_break or (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        mask = goal.mask.copy()
        gset = (
            mask, goal.terminal_cost, goal.axes, (*s, a1, a2, a3, a4, psi_pref, jw),
            np.asarray(cfg.set_shot_offsets, dtype=float), cfg.set_patience,
            cfg.set_max_heading_error, goal.min_terminal_cost, reps, rep_term,
            self._probes, (float(cfg.set_probe_length), min(goal.resolution[:2]),
                          float(cfg.set_probe_heading_tolerance), *goal.xy_bounds),
            goal.heading_ranges,
        )  # fmt: skip
        rejected = 0
        _search_set_chunk(st.nodes, st.heap, st.cells, problem, gset, st.recs, 0)  # compile
        t_search = time.perf_counter()
        while True:
            code = _search_set_chunk(st.nodes, st.heap, st.cells, problem, gset, st.recs, 64)
            status = self._status(code, st, t_search)
            if status is None:
                continue
            if status != "solved":
                break
            rec = int(st.counters[4])
            node = int(st.rec_node[rec])
            end = st.rec_end[rec].copy()
            path = self._path(s, st, node, st.rec_kap[rec].copy(), st.rec_len[rec].copy(), end)
            if accept is not None:
                ok = bool(accept(path))
            else:
                ok = not cfg.verify_footprint or bool(
                    self.lot.footprint_free(path.poses, self.vehicle, cfg.safety_margin).all()
                )
            if ok:
                cost = float(st.rec_cost[rec])
                return self._finish(path, cost, st.stats(rejected=rejected), t0, check=False)
            rejected += 1
            if rejected >= cfg.max_rejections:
                status = "rejected"
                break
            st.reject(rec, goal, mask)
        stats = st.stats(rejected=rejected)
        extra = f"; {rejected} end pose(s) refused" if rejected else ""
        if status == "rejected":
            msg = f"every end pose found in {goal.name} was refused ({rejected})"
            return self._fail("no_path", msg, t0, **stats)
        return self._fail(status, self._why(status, stats, extra, target=goal.name), t0, **stats)

    # ---------------------------------------------------------- query parts
    def _representatives(
        self, s: tuple[float, float, float], goal: GoalSet
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The ``set_representatives`` representative poses of the goal set closest to
        ``s`` in Reeds-Shepp distance plus terminal cost (targets of the search's
        Reeds-Shepp heuristic and shots)."""
        reps, term = goal.representatives()
        d = reeds_shepp_distances(reps, s, self.turning_radius) + term
        keep = np.argsort(d, kind="stable")[: self.config.set_representatives]
        return np.ascontiguousarray(reps[keep]), np.ascontiguousarray(term[keep])

    def _check_start(self, s: tuple[float, float, float], t0: float) -> HybridAStarResult | None:
        if not _pose_free(s, self._col):
            return self._fail(
                "start_in_collision",
                f"the start pose {s} is in collision under the body model {self.config.body}",
                t0,
            )
        if _cell_key(s, self._keyinfo) < 0:
            return self._fail("no_path", f"the start pose {s} lies outside the lot", t0)
        return None

    @property
    def _keyinfo(self) -> tuple[Any, ...]:
        return (
            self._kx0, self._ky0, self.config.xy_resolution, self._nkx, self._nky,
            self._yres, self._nyaw,
        )  # fmt: skip

    def _problem(
        self, hgrid: NDArray[np.float64], goal: Any, *, to_set: bool, final_direction: int = 0
    ) -> tuple:
        cfg = self.config
        dir_cost = cfg.set_direction_change_cost if to_set else cfg.direction_change_cost
        return (
            self._col, self._keyinfo, hgrid, (self.grid.x0, self.grid.y0, self.grid.resolution),
            goal, self.turning_radius, self._prims, self._trans_set if to_set else self._trans,
            self._dirs, float(cfg.heuristic_weight), cfg.rs_interval,
            float(cfg.rs_near_distance),
            (float(cfg.collision_step), cfg.rs_max_candidates, float(cfg.reverse_cost),
             float(dir_cost), float(cfg.steer_cost)),
            cfg.max_expansions, cfg.goal_patience, final_direction,
        )  # fmt: skip

    def _status(self, code: int, st: _SearchState, t0: float) -> str | None:
        """The outcome of a search chunk, or None to go on (after growing storage).

        The search stops on counted work (the kernel's codes); the wall clock is read
        only when the optional guard ``wall_time_limit_s`` is set."""
        if code == _SOLVED:
            return "solved"
        if code == _EXHAUSTED:
            return "no_path"
        if code == _EXP_LIMIT:
            return "expansion_limit"
        if code == _GROW:
            st.grow()
            return None
        guard = self.config.wall_time_limit_s
        if guard is not None and time.perf_counter() - t0 > guard:
            return "time_limit"
        return None

    def _why(self, status: str, stats: dict[str, Any], extra: str, target: str = "goal") -> str:
        cfg = self.config
        messages = {
            "time_limit": (
                f"wall-clock guard wall_time_limit_s = {cfg.wall_time_limit_s} s fired "
                "(a result that depends on machine load)"
            ),
            "expansion_limit": f"expansion limit of {cfg.max_expansions} reached",
            "no_path": "the search space reachable from the start is exhausted",
        }
        return (
            f"{messages[status]}{extra} after {stats['expansions']} expansions without a "
            f"collision-free connection to the {target}; closest approach "
            f"{stats['closest_approach_m']:.3f} m (body model {cfg.body})"
        )

    def _path(
        self,
        s: tuple[float, float, float],
        st: _SearchState,
        node: int,
        kap: NDArray[np.float64],
        lens: NDArray[np.float64],
        end: Any,
    ) -> Path:
        """The sampled path to ``node`` and on along the arcs ``kap, lens`` to ``end``."""
        prims = self._prims
        ni = node
        chain: list[int] = []
        while ni > 0:
            chain.append(int(st.prim_a[ni]))
            ni = int(st.parent_a[ni])
        chain.reverse()
        kappas = np.concatenate([prims[chain, 0], kap]) if chain else kap
        lengths = np.concatenate([prims[chain, 1], lens]) if chain else lens
        rows = _sample_arcs(
            s, np.ascontiguousarray(kappas), np.ascontiguousarray(lengths), self.config.path_step
        )
        rows[-1, 1] = end[0]
        rows[-1, 2] = end[1]
        rows[-1, 3] = end[2] + _TWO_PI * round((rows[-1, 3] - end[2]) / _TWO_PI)
        if len(rows) > 1 and rows[-2, 0] == rows[-1, 0]:
            rows[-2, 1:4] = rows[-1, 1:4]
        return Path(
            rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4],
            rows[:, 5].astype(np.int8),
        )  # fmt: skip

    def _finish(
        self, path: Path, cost: float, stats: dict[str, Any], t0: float, check: bool = True
    ) -> HybridAStarResult:
        cfg = self.config
        model = cfg.body
        if check and cfg.verify_footprint:
            free = np.asarray(
                self.lot.footprint_free(path.poses, self.vehicle, cfg.safety_margin), dtype=bool
            )
            if not free.all():
                bad = int(np.flatnonzero(~free)[0])
                return self._fail(
                    "verification_failed",
                    f"the found path collides under the exact footprint at sample {bad} "
                    f"(s = {path.s[bad]:.3f} m); the body model {model} with "
                    f"collision_step {cfg.collision_step} m and path_step {cfg.path_step} m "
                    "did not cover it",
                    t0,
                    **stats,
                )
        st = HybridAStarStats(time_s=time.perf_counter() - t0, **stats)
        msg = (
            f"solved after {st.expansions} expansions and {st.rs_attempts} Reeds-Shepp "
            f"attempts: length {path.length:.2f} m, {path.n_direction_changes} direction "
            f"changes (body model {model})"
        )
        logger.debug("hybrid A*: %s in %.1f ms", msg, 1e3 * st.time_s)
        return HybridAStarResult(True, SearchStatus.SOLVED, msg, path, st, model, cost)

    def _cells(self) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Fresh per-cell tables (best cost so far, closed flag)."""
        n = self._nkx * self._nky * self._nyaw
        return np.full(n, np.inf), np.zeros(n, dtype=np.bool_)


def _grow(a: NDArray[Any], cap: int) -> NDArray[Any]:
    out = np.empty((cap, *a.shape[1:]), dtype=a.dtype)
    out[: len(a)] = a
    return out


class _SearchState:
    """Node storage, heap, per-cell tables and goal records of one query (grown on
    demand)."""

    def __init__(
        self,
        s: tuple[float, float, float],
        h0: float,
        h_rs0: float,
        h_grid0: float,
        planner: HybridAStar,
        weight: float,
    ) -> None:
        cap = 4096
        self.poses = np.empty((cap, 3))
        self.g_a = np.empty(cap)
        self.parent_a = np.empty(cap, np.int64)
        self.prim_a = np.empty(cap, np.int64)
        self.hrs_a = np.empty(cap)
        self.hg_a = np.empty(cap)
        self.key_a = np.empty(cap, np.int64)
        self.hf = np.empty(cap)
        self.hid = np.empty(cap, np.int64)
        self.rec_node = np.empty(cap, np.int64)
        self.rec_kap = np.empty((cap, 5))
        self.rec_len = np.empty((cap, 5))
        self.rec_end = np.empty((cap, 3))
        self.rec_cost = np.empty(cap)
        self.best_g, self.closed = planner._cells()
        self.counters = np.zeros(8, np.int64)
        self.closest = np.array([math.inf])
        self.rs_out = np.zeros((3, 5))
        start_key = int(_cell_key(s, planner._keyinfo))
        self.poses[0] = s
        self.g_a[0] = 0.0
        self.parent_a[0] = -1
        self.prim_a[0] = -1
        self.hrs_a[0] = h_rs0
        self.hg_a[0] = h_grid0
        self.key_a[0] = start_key
        self.best_g[start_key] = 0.0
        self.counters[0] = 1
        self.counters[1] = _heap_push(self.hf, self.hid, 0, weight * h0, 0)
        self.counters[4] = -1
        self.counters[7] = -1

    _NODE_ARRAYS = ("poses", "g_a", "parent_a", "prim_a", "hrs_a", "hg_a", "key_a", "hf", "hid")
    _REC_ARRAYS = ("rec_node", "rec_kap", "rec_len", "rec_end", "rec_cost")

    @property
    def nodes(self) -> tuple:
        return (
            self.poses, self.g_a, self.parent_a, self.prim_a, self.hrs_a, self.hg_a,
            self.key_a, self.counters, self.closest, self.rs_out,
        )  # fmt: skip

    @property
    def heap(self) -> tuple:
        return (self.hf, self.hid)

    @property
    def cells(self) -> tuple:
        return (self.best_g, self.closed)

    @property
    def recs(self) -> tuple:
        return (self.rec_node, self.rec_kap, self.rec_len, self.rec_end, self.rec_cost)

    def grow(self) -> None:
        """Double the node storage (and the goal records with it)."""
        for name in (*self._NODE_ARRAYS, *self._REC_ARRAYS):
            a = getattr(self, name)
            setattr(self, name, _grow(a, 2 * len(a)))

    def reject(self, rec: int, goal: GoalSet, mask: NDArray[np.bool_]) -> None:
        """Drop goal record ``rec`` and every record ending within a grid cell of it;
        take its grid pose(s) out of ``mask``; restart the patience count."""
        n = int(self.counters[5])
        end = self.rec_end[rec]
        dx, dy, dp = goal.resolution
        near = (
            (np.abs(self.rec_end[:n, 0] - end[0]) <= dx)
            & (np.abs(self.rec_end[:n, 1] - end[1]) <= dy)
            & (np.abs(wrap_angle(self.rec_end[:n, 2] - end[2])) <= dp)
        )
        self.rec_cost[:n][near] = np.inf
        x0, _, y0, _, p0, _ = goal.axes
        th = float(wrap_angle(end[2]))
        i = int(np.clip(round((end[0] - x0) / dx), 0, mask.shape[0] - 1))
        j = int(np.clip(round((end[1] - y0) / dy), 0, mask.shape[1] - 1))
        k = int(np.clip(round((th - p0) / dp), 0, mask.shape[2] - 1))
        mask[max(0, i - 1) : i + 2, max(0, j - 1) : j + 2, max(0, k - 1) : k + 2] = False
        costs = self.rec_cost[:n]
        best = int(np.argmin(costs)) if n else -1
        self.counters[7] = best if n and math.isfinite(costs[best]) else -1
        self.counters[6] = self.counters[2]

    def stats(self, **extra: Any) -> dict[str, Any]:
        return {
            "expansions": int(self.counters[2]),
            "rs_attempts": int(self.counters[3]),
            "closest_approach_m": float(self.closest[0]),
            "n_nodes": int(self.counters[0]),
            **({"goal_records": int(self.counters[5])} if self.counters[5] else {}),
            **extra,
        }


def plan_hybrid_astar(
    lot: Lot,
    vehicle: VehicleParams,
    start: ArrayLike,
    goal: ArrayLike,
    config: HybridAStarConfig | None = None,
) -> HybridAStarResult:
    """Plan one query with a fresh :class:`HybridAStar` (use the class to reuse its
    precomputation across queries on one lot).

    Parameters
    ----------
    lot : reachpark.lot.Lot
        The parking lot.
    vehicle : VehicleParams
        The ego vehicle.
    start, goal : array_like, shape (3,)
        Rear-axle poses ``(x, y, psi)``.
    config : HybridAStarConfig, optional
        Planner parameters.

    Returns
    -------
    HybridAStarResult
    """
    return HybridAStar(lot, vehicle, config).plan(start, goal)
