"""The Hybrid A* search loop (numba kernels) and the storage it runs on.

:func:`search_pose_chunk` searches towards a goal pose (an analytic expansion ends it),
:func:`search_set_chunk` towards a goal set (:mod:`reachpark.planning.goal_set_search`);
both expand nodes with :func:`expand_node` and return a status code
(:data:`RUNNING`, ...). :class:`SearchState` holds the node, heap, cell and goal-record
arrays and grows them when a chunk asks for room.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.geometry import wrap_angle
from reachpark.planning.analytic_expansion import cheapest_free_word
from reachpark.planning.arcs import arc_clear, arc_end
from reachpark.planning.goal_set import GoalSet
from reachpark.planning.goal_set_search import reps_heuristic, set_records
from reachpark.planning.heap import heap_pop, heap_push
from reachpark.planning.reeds_shepp import shortest_length

__all__ = [
    "EXHAUSTED",
    "EXP_LIMIT",
    "GROW",
    "RUNNING",
    "SOLVED",
    "SearchState",
    "cell_key",
    "expand_node",
    "search_pose_chunk",
    "search_set_chunk",
]

_TWO_PI = 2.0 * math.pi

#: Status codes of the search loop.
RUNNING, SOLVED, EXHAUSTED, GROW, EXP_LIMIT = 0, 1, 2, 3, 4


@njit(cache=True)
def cell_key(pose: tuple[float, float, float], keyinfo: Any) -> int:
    """Search-cell index of a pose, or -1 outside the grid."""
    kx0, ky0, kres, nkx, nky, yres, nyaw = keyinfo
    ix = math.floor((pose[0] - kx0) / kres)
    iy = math.floor((pose[1] - ky0) / kres)
    if ix < 0 or iy < 0 or ix >= nkx or iy >= nky:
        return -1
    yaw = pose[2] - _TWO_PI * math.floor(pose[2] / _TWO_PI)
    iyaw = math.floor(yaw / yres) % nyaw
    return (ix * nky + iy) * nyaw + iyaw


@njit(cache=True)
def expand_node(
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
        c = arc_end(pose, k, length)
        ck = cell_key(c, keyinfo)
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
        if not arc_clear(pose, k, length, step, col):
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
        size = heap_push(hf, hid, size, g_new + weight * hg, n_nodes)
        n_nodes += 1
    return n_nodes, size


@njit(cache=True)
def search_pose_chunk(nodes: Any, heap: Any, cells: Any, problem: Any, max_iter: int) -> int:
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
    status = RUNNING
    it = 0
    while it < max_iter:
        if counters[4] >= 0 and (
            expansions - counters[6] >= patience
            or size == 0
            or expansions >= max_exp
            or hf[0] >= rs_out[2, 1]
        ):
            status = SOLVED  # the best connection found (no open node promises less)
            break
        if size == 0:
            status = EXHAUSTED
            break
        if expansions >= max_exp:
            status = EXP_LIMIT
            break
        if n_nodes + m > cap:
            status = GROW
            break
        f_top = hf[0]
        ni, size = heap_pop(hf, hid, size)
        key = key_a[ni]
        if closed[key]:
            continue
        if math.isnan(hrs_a[ni]):
            hr = shortest_length((poses[ni, 0], poses[ni, 1], poses[ni, 2]), goal, r)
            hrs_a[ni] = hr
            f_new = g_a[ni] + weight * max(hr, hg_a[ni])
            if f_new > f_top and size > 0 and f_new > hf[0]:
                size = heap_push(hf, hid, size, f_new, ni)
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
            ok, kap, lens, cost = cheapest_free_word(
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
                    status = SOLVED
                    break
        n_nodes, size = expand_node(ni, pose, pi, n_nodes, size, nodes, heap, cells, problem)
    counters[0] = n_nodes
    counters[1] = size
    counters[2] = expansions
    counters[3] = rs_attempts
    return status


@njit(cache=True)
def search_set_chunk(
    nodes: Any, heap: Any, cells: Any, problem: Any, gset: Any, recs: Any, max_iter: int
) -> int:
    """The search towards a goal *set* (:func:`search_pose_chunk` for a goal pose).

    ``counters = [n_nodes, heap_size, expansions, rs_attempts, found_record, n_records,
    expansion of the first record, best record]``; ``gset = (mask, terminal cost, axes,
    J data, offsets, patience, max_dpsi, min terminal cost, representatives, their
    terminal costs, probes, probe data, heading ranges)`` (:func:`probe_targets`);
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
    status = RUNNING
    it = 0
    while it < max_iter:
        best = counters[7]
        if best >= 0 and counters[2] - counters[6] >= patience:
            counters[4] = best
            status = SOLVED
            break
        if size == 0 or counters[2] >= max_exp:
            if best >= 0:
                counters[4] = best
                status = SOLVED
            else:
                status = EXHAUSTED if size == 0 else EXP_LIMIT
            break
        if n_nodes + m > cap or counters[5] + need_rec > cap_rec:
            status = GROW
            break
        f_top = hf[0]
        ni, size = heap_pop(hf, hid, size)
        if ni < 0:
            rec = -1 - ni
            if math.isfinite(rec_cost[rec]):
                counters[4] = rec
                status = SOLVED
                break
            continue
        key = key_a[ni]
        if closed[key]:
            continue
        if math.isnan(hrs_a[ni]):
            hr = reps_heuristic((poses[ni, 0], poses[ni, 1], poses[ni, 2]), gset, r)[0]
            hrs_a[ni] = hr
            f_new = g_a[ni] + weight * max(hr, hg_a[ni])
            if f_new > f_top and size > 0 and f_new > hf[0]:
                size = heap_push(hf, hid, size, f_new, ni)
                continue
        closed[key] = True
        counters[2] += 1
        it += 1
        pose = (poses[ni, 0], poses[ni, 1], poses[ni, 2])
        closest[0] = min(closest[0], hg_a[ni] - min_term)
        pi = prim_a[ni]
        pdir = dirs[pi] if pi >= 0 else 0
        shoot = (counters[2] - 1) % problem[10] == 0 or hrs_a[ni] - min_term <= problem[11]
        size = set_records(ni, pose, pdir, shoot, size, nodes, heap, problem, gset, recs)
        n_nodes, size = expand_node(ni, pose, pi, n_nodes, size, nodes, heap, cells, problem)
    counters[0] = n_nodes
    counters[1] = size
    return status


def _grow(a: NDArray[Any], cap: int) -> NDArray[Any]:
    out = np.empty((cap, *a.shape[1:]), dtype=a.dtype)
    out[: len(a)] = a
    return out


class SearchState:
    """Node storage, heap, per-cell tables and goal records of one query (grown on
    demand), started at pose ``s`` with key ``weight * h0``; ``cells = (best_g,
    closed)`` are the per-cell tables and ``keyinfo`` the search-cell grid."""

    def __init__(
        self,
        s: tuple[float, float, float],
        h0: float,
        h_rs0: float,
        h_grid0: float,
        cells: tuple[NDArray[np.float64], NDArray[np.bool_]],
        keyinfo: tuple[Any, ...],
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
        self.best_g, self.closed = cells
        self.counters = np.zeros(8, np.int64)
        self.closest = np.array([math.inf])
        self.rs_out = np.zeros((3, 5))
        start_key = int(cell_key(s, keyinfo))
        self.poses[0] = s
        self.g_a[0] = 0.0
        self.parent_a[0] = -1
        self.prim_a[0] = -1
        self.hrs_a[0] = h_rs0
        self.hg_a[0] = h_grid0
        self.key_a[0] = start_key
        self.best_g[start_key] = 0.0
        self.counters[0] = 1
        self.counters[1] = heap_push(self.hf, self.hid, 0, weight * h0, 0)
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
