"""Numba kernels of the reachable-set computation (internal).

Exact body: every rollout step is checked once, at its midpoint, with the body grown
by what the step can sweep (:func:`reachpark.planning.collision.sweep_growth`) plus
``extra``, so that the whole continuous motion is covered, not only the samples.
Circle covers: the paper's Algorithm 1, the circles at every sample.

:func:`reach_grid_lanes` (geometric rollouts, the default) and :func:`reach_slice` (one
pose at a time; also the time-stepped rollouts) give identical sets; the first is about
twice as fast: SIMD lanes, collision tests only for S_r, each rollout stopped at its
first collision (``benchmarks/bench_reachable.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from reachpark.planning.clothoid import curvature_law, step_length
from reachpark.planning.collision import cover_radius, pose_check, pose_hits, sweep_growth

__all__ = ["arc_step", "free_grid_lanes", "reach_grid_lanes", "reach_lanes", "reach_slice"]


@numba.njit(cache=True, inline="always")
def _step_hit(x, y, c, s, chord, dpsi, sig, extra, col):  # pragma: no cover - numba
    """Midpoint check of one step (midpoint ``(x, y)``, heading ``(c, s)``); circle
    covers: the plain check of the pose."""
    if col[0] == 0:
        return pose_hits(x, y, c, s, 0.0, col)
    return pose_hits(x, y, c, s, sweep_growth(chord, dpsi, sig, col[7]) + extra, col)


@numba.njit(cache=True, inline="always")
def _arc_step(px, py, c, s, kap, sig):  # pragma: no cover - numba
    """Exact reverse arc of length ``sig``: half the heading change ``h``, the chord,
    ``cos/sin`` of the chord direction and of the new heading, without trigonometric
    calls (series of sin, cos and sinc, to 1e-11 relative for ``|h| <= 0.25``)."""
    h = 0.5 * kap * sig
    h2 = h * h
    sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0))
    sh = h * sinc
    ch = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0))
    chord = sinc * sig
    cm = c * ch + s * sh
    sm = s * ch - c * sh
    c2 = ch * ch - sh * sh
    s2 = 2.0 * sh * ch
    return h, chord, cm, sm, c * c2 + s * s2, s * c2 - c * s2


#: The exact reverse arc of the rollouts (for other kernels that step them alike).
arc_step = _arc_step


@numba.njit(cache=True, parallel=True)
def reach_slice(
    x, yg, pg, law, time_mode, wheelbase, ts, nu, vmax, extra, col, out_r, out_c, mirror
):  # pragma: no cover - numba
    """Roll out every (y, psi) pose of one x slice; fill ``out_r`` / ``out_c``.

    ``law = (d, kmax, ga, gb, xt, step, x_stop, max_len, eps_y, eps_psi)``. ``out_r[j, k]``: the
    rollout reaches the goal within the tolerances (S_r); ``out_c[j, k]``: and the body
    is free over every step (S_cfr).

    With ``mirror`` (grid symmetric in y and psi), the curvature law being odd in
    ``(y, psi)``, the rollout of ``(y, psi)`` mirrored is the rollout of ``(-y, -psi)``:
    one rollout serves both, with the collision test run on both copies.
    """
    d, kmax, ga, gb, xt, step, x_stop, max_len, eps_y, eps_psi = law
    ny = yg.shape[0]
    npsi = pg.shape[0]
    n_max = int(max_len / step) + 64 if time_mode == 0 else 4_000_000
    n_items = ny * npsi
    if mirror:
        n_items = (n_items + 1) // 2
    for jk in numba.prange(n_items):
        j = jk // npsi
        k = jk % npsi
        px = x
        py = yg[j]
        pp = pg[k]
        c = math.cos(pp)
        s = math.sin(pp)
        g0 = extra if col[0] == 1 else 0.0
        free = not pose_hits(px, py, c, s, g0, col)
        free_m = mirror and not pose_hits(px, -py, c, -s, g0, col)
        ok = False
        dist = 0.0
        for _ in range(n_max):
            if px <= x_stop + 1e-12:
                ok = True
                break
            kap = curvature_law(px, py, pp, d, kmax, ga, gb, xt)
            if time_mode == 0:
                sig = step_length(px, c, d, step, x_stop)
                h, chord, cm, sm, c, s = _arc_step(px, py, c, s, kap, sig)
                mx = px - 0.5 * chord * cm
                my = py - 0.5 * chord * sm
                px -= chord * cm
                py -= chord * sm
                pp -= 2.0 * h
                dpsi = 2.0 * h
            else:
                v = max(-nu * px, -vmax)
                sig = -v * ts
                dpsi = ts * v / wheelbase * math.tan(math.atan(kap * wheelbase))
                mx = px + 0.5 * ts * v * c
                my = py + 0.5 * ts * v * s
                px, py, pp = px + ts * v * c, py + ts * v * s, pp + dpsi
                chord = sig
                cm = math.cos(pp - 0.5 * dpsi)
                sm = math.sin(pp - 0.5 * dpsi)
                c = math.cos(pp)
                s = math.sin(pp)
            dist += sig
            if col[0] == 0:
                mx, my, cm, sm, chord, dpsi = px, py, c, s, 0.0, 0.0
            if free and _step_hit(mx, my, cm, sm, chord, dpsi, sig, extra, col):
                free = False
            if free_m and _step_hit(mx, -my, cm, -sm, chord, dpsi, sig, extra, col):
                free_m = False
            if dist > max_len:
                break
        r = ok and abs(py) <= eps_y and abs(pp) <= eps_psi
        out_r[j, k] = r
        out_c[j, k] = r and free
        if mirror:
            out_r[ny - 1 - j, npsi - 1 - k] = r
            out_c[ny - 1 - j, npsi - 1 - k] = r and free_m


#: Rollouts a thread advances together (:func:`reach_slice_lanes`).
LANES = 16


@numba.njit(cache=True)
def reach_grid_lanes(
    xs, yg, pg, law, extra, col, out_r, out_c, mirror, n_share
):  # pragma: no cover - numba
    """Geometric rollouts of the grid ``xs x yg x pg``, in two passes; results
    identical to :func:`reach_slice` (same operations in the same order per rollout).

    1. S_r: every rollout, without collision tests.
    2. S_cfr: only the rollouts of S_r are run again, now with the collision tests,
       and each stops at its first collision (a rollout that does not reach the goal
       cannot be in S_cfr, and one that collides is out whatever follows).

    In each pass a thread keeps ``LANES`` rollouts in flight: every step advances all
    of them in one branch-free loop (compiled to SIMD code), then a scalar pass tests
    them, and a lane whose rollout has ended is refilled at once with the next pose of
    its share. The poses are dealt to ``n_share`` interleaved shares (a few per
    thread: each gets a similar mix of short and long rollouts). With ``mirror``
    (grid symmetric in ``(y, psi)``) one rollout serves a pose and its mirror image.
    ``out_r``, ``out_c``: shape ``(len(xs), len(yg), len(pg))``.
    """
    reach_lanes(xs, yg, pg, law, out_r, mirror, n_share)
    free_grid_lanes(xs, yg, pg, law, extra, col, out_r, out_c, mirror, n_share)


@numba.njit(cache=True, parallel=True)
def reach_lanes(xs, yg, pg, law, out_r, mirror, n_share):  # pragma: no cover - numba
    """Pass 1 of :func:`reach_grid_lanes` alone: S_r of the grid (no collision test;
    it depends on the vehicle, the local planner and the grid only)."""
    ny = yg.shape[0]
    npsi = pg.shape[0]
    m = ((ny + 1) // 2 if mirror else ny) * npsi  # items per x slice
    items = np.arange(xs.shape[0] * m)
    for g in numba.prange(n_share):
        _reach_share(xs, yg, pg, law, items, n_share, g, out_r, mirror)


@numba.njit(cache=True, parallel=True)
def free_grid_lanes(
    xs, yg, pg, law, extra, col, reach, out_c, mirror, n_share
):  # pragma: no cover - numba
    """Pass 2 of :func:`reach_grid_lanes` alone: S_cfr from a given S_r ``reach``
    (shape ``(len(xs), len(yg), len(pg))``, symmetric under the mirror when
    ``mirror``). S_r depends on the vehicle and the grid only, so it is computed once
    and every new lot runs only this pass; the result is the one
    :func:`reach_grid_lanes` gives (the same function runs)."""
    ny = yg.shape[0]
    npsi = pg.shape[0]
    m = ((ny + 1) // 2 if mirror else ny) * npsi  # items per x slice
    n_all = xs.shape[0] * m
    todo = np.empty(n_all, dtype=np.int64)
    n = 0
    for it in range(n_all):
        i, j, k = _index(it, m, npsi)
        # with the mirror an item stands for (j, k) and its image: both may be needed
        if reach[i, j, k] or (mirror and reach[i, ny - 1 - j, npsi - 1 - k]):
            todo[n] = it
            n += 1
    out_c[:, :, :] = False
    for g in numba.prange(n_share):
        _free_share(xs, yg, pg, law, extra, col, todo[:n], n_share, g, out_c, mirror)
    for i in range(xs.shape[0]):  # an image outside S_r is outside S_cfr
        for j in range(ny):
            for k in range(npsi):
                if not reach[i, j, k]:
                    out_c[i, j, k] = False


@numba.njit(cache=True, error_model="numpy")
def _reach_share(xs, yg, pg, law, items, n_share, g, out_r, mirror):  # pragma: no cover
    """Pass 1 on ``items[g::n_share]``: whether each rollout reaches the goal."""
    d, kmax, ga, gb, xt, step, x_stop, max_len, eps_y, eps_psi = law
    ny = yg.shape[0]
    npsi = pg.shape[0]
    m = ((ny + 1) // 2 if mirror else ny) * npsi
    n_max = int(max_len / step) + 64
    px = np.ones(LANES)
    py = np.zeros(LANES)
    pp = np.zeros(LANES)
    c = np.ones(LANES)
    s = np.zeros(LANES)
    dist = np.zeros(LANES)
    nst = np.zeros(LANES, dtype=np.int64)
    item = np.full(LANES, -1, dtype=np.int64)
    nxt = np.int64(g)
    live = 0
    idle = True
    while True:
        for q in range(LANES if idle else 0):  # refill idle lanes
            while item[q] < 0 and nxt < items.shape[0]:
                it = items[nxt]
                nxt += n_share
                px[q], py[q], pp[q], c[q], s[q] = _start(xs, yg, pg, it, m)
                dist[q] = 0.0
                nst[q] = 0
                if px[q] <= x_stop + 1e-12:  # at the goal already: no step
                    r = abs(py[q]) <= eps_y and abs(pp[q]) <= eps_psi
                    _store(it, r, r, r, m, ny, npsi, out_r, mirror)
                else:
                    item[q] = it
                    live += 1
        if live == 0:
            return
        idle = False
        n_end = 0
        for q in range(LANES):  # branch-free: vectorised
            kap = curvature_law(px[q], py[q], pp[q], d, kmax, ga, gb, xt)
            sig = step_length(px[q], c[q], d, step, x_stop)
            h, chord, cm, sm, c[q], s[q] = _arc_step(px[q], py[q], c[q], s[q], kap, sig)
            px[q] -= chord * cm
            py[q] -= chord * sm
            pp[q] -= 2.0 * h
            dist[q] += sig
            nst[q] += 1
            n_end += (px[q] <= x_stop + 1e-12) | (nst[q] >= n_max) | (dist[q] > max_len)
        for q in range(LANES if n_end > 0 else 0):  # some rollout may have ended
            if item[q] >= 0:
                ok = nst[q] < n_max and px[q] <= x_stop + 1e-12
                if ok or nst[q] >= n_max or dist[q] > max_len:
                    r = ok and abs(py[q]) <= eps_y and abs(pp[q]) <= eps_psi
                    _store(item[q], r, r, r, m, ny, npsi, out_r, mirror)
                    item[q] = -1
                    live -= 1
                    idle = True


@numba.njit(cache=True, error_model="numpy")
def _free_share(xs, yg, pg, law, extra, col, items, n_share, g, out_c, mirror):  # pragma: no cover
    """Pass 2 on ``items[g::n_share]`` (poses of S_r): whether the body stays free
    over every step of the rollout (and of its mirror image); a rollout stops at its
    first collision (of both images, with ``mirror``)."""
    d, kmax, ga, gb, xt, step, x_stop, max_len = law[:8]
    ny = yg.shape[0]
    npsi = pg.shape[0]
    m = ((ny + 1) // 2 if mirror else ny) * npsi
    n_max = int(max_len / step) + 64
    exact = col[0] == 1
    rho = col[7]
    g0 = extra if exact else 0.0
    px = np.ones(LANES)
    py = np.zeros(LANES)
    pp = np.zeros(LANES)
    c = np.ones(LANES)
    s = np.zeros(LANES)
    dist = np.zeros(LANES)
    mx = np.zeros(LANES)
    my = np.zeros(LANES)
    mc = np.zeros(LANES)
    ms = np.zeros(LANES)
    grow = np.zeros(LANES)
    inc = np.zeros(LANES)
    nst = np.zeros(LANES, dtype=np.int64)
    item = np.full(LANES, -1, dtype=np.int64)
    # exact body: clearance proven at the last full check, and how far the cover
    # centres may have moved since (a check is skipped while they stay clear)
    anc = np.zeros(LANES)
    anc_m = np.zeros(LANES)
    dsp = np.zeros(LANES)
    dsp_m = np.zeros(LANES)
    fr = np.zeros(LANES, dtype=np.bool_)
    fm = np.zeros(LANES, dtype=np.bool_)
    nxt = np.int64(g)
    live = 0
    while True:
        for q in range(LANES):  # refill idle lanes
            while item[q] < 0 and nxt < items.shape[0]:
                it = items[nxt]
                nxt += n_share
                px[q], py[q], pp[q], c[q], s[q] = _start(xs, yg, pg, it, m)
                fr[q] = not pose_hits(px[q], py[q], c[q], s[q], g0, col)
                fm[q] = mirror and not pose_hits(px[q], -py[q], c[q], -s[q], g0, col)
                if px[q] <= x_stop + 1e-12 or not (fr[q] or fm[q]):  # done: no step
                    _store(it, True, fr[q], fm[q], m, ny, npsi, out_c, mirror)
                    continue
                dist[q] = 0.0
                nst[q] = 0
                anc[q] = 0.0
                anc_m[q] = 0.0
                dsp[q] = 0.0
                dsp_m[q] = 0.0
                item[q] = it
                live += 1
        if live == 0:
            return
        for q in range(LANES):  # branch-free: vectorised
            kap = curvature_law(px[q], py[q], pp[q], d, kmax, ga, gb, xt)
            sig = step_length(px[q], c[q], d, step, x_stop)
            h, chord, cm, sm, c[q], s[q] = _arc_step(px[q], py[q], c[q], s[q], kap, sig)
            mx[q] = px[q] - 0.5 * chord * cm
            my[q] = py[q] - 0.5 * chord * sm
            mc[q] = cm
            ms[q] = sm
            grow[q] = sweep_growth(chord, 2.0 * h, sig, rho) + extra
            inc[q] = sig * (1.0 + rho * abs(kap)) + abs(h) * sig * 0.5
            px[q] -= chord * cm
            py[q] -= chord * sm
            pp[q] -= 2.0 * h
            dist[q] += sig
            nst[q] += 1
        for q in range(LANES):
            if item[q] < 0:
                continue
            if exact:
                r_cov = cover_radius(grow[q], col)
                if fr[q]:
                    dsp[q] += inc[q]
                    if dsp[q] + r_cov >= anc[q]:
                        hit, anc[q] = pose_check(mx[q], my[q], mc[q], ms[q], grow[q], col)
                        dsp[q] = inc[q]
                        fr[q] = not hit
                if fm[q]:
                    dsp_m[q] += inc[q]
                    if dsp_m[q] + r_cov >= anc_m[q]:
                        hit, anc_m[q] = pose_check(mx[q], -my[q], mc[q], -ms[q], grow[q], col)
                        dsp_m[q] = inc[q]
                        fm[q] = not hit
            else:
                if fr[q] and pose_hits(px[q], py[q], c[q], s[q], 0.0, col):
                    fr[q] = False
                if fm[q] and pose_hits(px[q], -py[q], c[q], -s[q], 0.0, col):
                    fm[q] = False
            # the rollout reaches the goal (pass 1): it ends where pass 1 ended it
            ended = nst[q] >= n_max or px[q] <= x_stop + 1e-12 or dist[q] > max_len
            if ended or not (fr[q] or fm[q]):
                _store(item[q], True, fr[q], fm[q], m, ny, npsi, out_c, mirror)
                item[q] = -1
                live -= 1


@numba.njit(cache=True, inline="always")
def _index(it, m, npsi):  # pragma: no cover - numba
    """Grid index ``(i, j, k)`` of item ``it`` (``m`` items per x slice)."""
    r = it % m
    return it // m, r // npsi, r % npsi


@numba.njit(cache=True, inline="always")
def _start(xs, yg, pg, it, m):  # pragma: no cover - numba
    """Start pose ``(x, y, psi, cos psi, sin psi)`` of grid item ``it``."""
    i, j, k = _index(it, m, pg.shape[0])
    p = pg[k]
    return xs[i], yg[j], p, math.cos(p), math.sin(p)


@numba.njit(cache=True, inline="always")
def _store(it, r, v, v_m, m, ny, npsi, out, mirror):  # pragma: no cover - numba
    """``out`` of grid item ``it``: ``r and v``, and ``r and v_m`` for its mirror."""
    i, j, k = _index(it, m, npsi)
    out[i, j, k] = r and v
    if mirror:
        out[i, ny - 1 - j, npsi - 1 - k] = r and v_m
