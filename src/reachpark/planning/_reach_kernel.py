"""Numba kernels of the reachable-set computation (internal)."""

from __future__ import annotations

import math

import numba
import numpy as np

from reachpark.lot import df_lower_bound
from reachpark.planning.clothoid import curvature_law

__all__ = ["reach_slice", "triangles_hit_rect"]


@numba.njit(cache=True, inline="always")
def _separated(ax, ay, px, py, tx0, ty0, tx1, ty1, tx2, ty2):  # pragma: no cover - numba
    """Whether the axis ``(ax, ay)`` separates the rectangle ``px, py`` and a triangle."""
    r0 = 1e300
    r1 = -1e300
    for i in range(4):
        p = px[i] * ax + py[i] * ay
        r0 = min(r0, p)
        r1 = max(r1, p)
    a = tx0 * ax + ty0 * ay
    b = tx1 * ax + ty1 * ay
    e = tx2 * ax + ty2 * ay
    return max(a, b, e) < r0 or min(a, b, e) > r1


@numba.njit(cache=True)
def triangles_hit_rect(x, y, psi, rect, tris, dfv, x0, y0, res):  # pragma: no cover
    """Exact rectangle-vs-triangles test (separating axes), with a distance-field
    early-out. ``rect = (x_rear, x_front, half_width, centre_offset, half_diagonal)``."""
    c = math.cos(psi)
    s = math.sin(psi)
    cx = x + rect[3] * c
    cy = y + rect[3] * s
    if df_lower_bound(dfv, x0, y0, res, cx, cy) > rect[4]:
        return False
    # rectangle corners
    xr, xf, hw = rect[0], rect[1], rect[2]
    px = np.empty(4)
    py = np.empty(4)
    lx = (xr, xf, xf, xr)
    ly = (-hw, -hw, hw, hw)
    for i in range(4):
        px[i] = x + c * lx[i] - s * ly[i]
        py[i] = y + s * lx[i] + c * ly[i]
    rminx = px.min()
    rmaxx = px.max()
    rminy = py.min()
    rmaxy = py.max()
    for t in range(tris.shape[0]):
        tx0, ty0, tx1, ty1, tx2, ty2 = (
            tris[t, 0],
            tris[t, 1],
            tris[t, 2],
            tris[t, 3],
            tris[t, 4],
            tris[t, 5],
        )
        if (
            max(tx0, tx1, tx2) < rminx
            or min(tx0, tx1, tx2) > rmaxx
            or max(ty0, ty1, ty2) < rminy
            or min(ty0, ty1, ty2) > rmaxy
        ):
            continue
        # separating axes: the rectangle's heading and normal, the triangle's edge normals
        separated = _separated(c, s, px, py, tx0, ty0, tx1, ty1, tx2, ty2) or _separated(
            -s, c, px, py, tx0, ty0, tx1, ty1, tx2, ty2
        )
        if not separated:
            ex = (tx1 - tx0, tx2 - tx1, tx0 - tx2)
            ey = (ty1 - ty0, ty2 - ty1, ty0 - ty2)
            for k in range(3):
                if _separated(-ey[k], ex[k], px, py, tx0, ty0, tx1, ty1, tx2, ty2):
                    separated = True
                    break
        if not separated:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _circles_hit_cs(x, y, c, s, offsets, radius, dfv, x0, y0, res):  # pragma: no cover
    for o in offsets:
        if df_lower_bound(dfv, x0, y0, res, x + o * c, y + o * s) < radius:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _hit_cs(
    x, y, psi, c, s, kind, offsets, radius, rect, tris, dfv, x0, y0, res
):  # pragma: no cover
    if kind == 0:
        return _circles_hit_cs(x, y, c, s, offsets, radius, dfv, x0, y0, res)
    return triangles_hit_rect(x, y, psi, rect, tris, dfv, x0, y0, res)


@numba.njit(cache=True, parallel=True)
def reach_slice(
    x,
    yg,
    pg,
    d,
    kmax,
    ga,
    gb,
    step,
    x_stop,
    max_len,
    eps_y,
    eps_psi,
    time_mode,
    wheelbase,
    ts,
    nu,
    vmax,
    kind,
    offsets,
    radius,
    rect,
    tris,
    dfv,
    x0,
    y0,
    res,
    out_r,
    out_c,
    mirror,
):  # pragma: no cover - numba
    """Roll out every (y, psi) pose of one x slice; fill ``out_r`` / ``out_c``.

    ``out_r[j, k]``: the rollout reaches the goal within the tolerances (S_r);
    ``out_c[j, k]``: and every step of it, the start included, is collision-free (S_cfr).

    With ``mirror`` (grid symmetric in y and psi), the curvature law being odd in
    ``(y, psi)``, the rollout of ``(y, psi)`` mirrored is the rollout of ``(-y, -psi)``:
    one rollout serves both, with the collision test run on both copies.
    """
    ny = yg.shape[0]
    npsi = pg.shape[0]
    n_max = int(max_len / step) + 3 if time_mode == 0 else 4_000_000
    n_items = ny * npsi
    if mirror:
        n_items = (n_items + 1) // 2
    for jk in numba.prange(n_items):
        j = jk // npsi
        k = jk % npsi
        jm = ny - 1 - j
        km = npsi - 1 - k
        px = x
        py = yg[j]
        pp = pg[k]
        c = math.cos(pp)
        s = math.sin(pp)
        free = not _hit_cs(px, py, pp, c, s, kind, offsets, radius, rect, tris, dfv, x0, y0, res)
        free_m = mirror and not _hit_cs(
            px, -py, -pp, c, -s, kind, offsets, radius, rect, tris, dfv, x0, y0, res
        )
        ok = False
        dist = 0.0
        for _ in range(n_max):
            if px <= x_stop + 1e-12:
                ok = True
                break
            kap = curvature_law(px, py, pp, d, kmax, ga, gb)
            if time_mode == 0:
                sig = step
                if c > 1e-3 and px - sig * c < x_stop:
                    sig = max((px - x_stop) / c, 1e-6)
                h = 0.5 * kap * sig
                h2 = h * h
                if abs(h) < 0.05:
                    sh = h * (1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0)))
                    ch = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0))
                    sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0))
                else:
                    sh = math.sin(h)
                    ch = math.cos(h)
                    sinc = sh / h
                chord = sinc * sig
                # cos/sin of (psi - h) by angle subtraction
                cm = c * ch + s * sh
                sm = s * ch - c * sh
                px -= chord * cm
                py -= chord * sm
                pp -= 2.0 * h
                dist += sig
                # rotate (c, s) by -2h without trigonometry: cos/sin of 2h from h
                c2 = ch * ch - sh * sh
                s2 = 2.0 * sh * ch
                c, s = c * c2 + s * s2, s * c2 - c * s2
            else:
                v = -nu * px
                v = max(v, -vmax)
                delta = math.atan(kap * wheelbase)
                px, py, pp = (
                    px + ts * v * c,
                    py + ts * v * s,
                    pp + ts * v / wheelbase * math.tan(delta),
                )
                dist -= v * ts
                c = math.cos(pp)
                s = math.sin(pp)
            if free and _hit_cs(
                px, py, pp, c, s, kind, offsets, radius, rect, tris, dfv, x0, y0, res
            ):
                free = False
            if free_m and _hit_cs(
                px, -py, -pp, c, -s, kind, offsets, radius, rect, tris, dfv, x0, y0, res
            ):
                free_m = False
            if dist > max_len:
                break
        r = ok and abs(py) <= eps_y and abs(pp) <= eps_psi
        out_r[j, k] = r
        out_c[j, k] = r and free
        if mirror:
            out_r[jm, km] = r
            out_c[jm, km] = r and free_m


@numba.njit(cache=True, parallel=True)
def reach_slice_lanes(
    x,
    yg,
    pg,
    d,
    kmax,
    ga,
    gb,
    step,
    x_stop,
    max_len,
    eps_y,
    eps_psi,
    offsets,
    radius,
    dfv,
    x0,
    y0,
    res,
    out_r,
    out_c,
):  # pragma: no cover
    """Geometric rollouts with a circle body model, ``LANES`` independent rollouts per
    thread in lock-step.

    A single rollout is a chain of dependent floating-point operations (latency bound);
    interleaving independent rollouts lets the CPU overlap them. Results are identical
    to :func:`reach_slice`. The grid is assumed symmetric in ``(y, psi)`` (mirror).
    """
    LANES = 32
    ny = yg.shape[0]
    npsi = pg.shape[0]
    n_max = int(max_len / step) + 3
    nj = (ny + 1) // 2
    nb = (npsi + LANES - 1) // LANES
    for item in numba.prange(nj * nb):
        j = item // nb
        k0 = (item % nb) * LANES
        px = np.empty(LANES)
        py = np.empty(LANES)
        pp = np.empty(LANES)
        c = np.empty(LANES)
        s = np.empty(LANES)
        dist = np.zeros(LANES)
        act = np.zeros(LANES, dtype=np.bool_)
        ok = np.zeros(LANES, dtype=np.bool_)
        fr = np.zeros(LANES, dtype=np.bool_)
        fm = np.zeros(LANES, dtype=np.bool_)
        for q in range(LANES):
            k = k0 + q
            if k < npsi:
                px[q] = x
                py[q] = yg[j]
                pp[q] = pg[k]
                c[q] = math.cos(pp[q])
                s[q] = math.sin(pp[q])
                act[q] = True
                fr[q] = not _circles_hit_cs(
                    px[q], py[q], c[q], s[q], offsets, radius, dfv, x0, y0, res
                )
                fm[q] = not _circles_hit_cs(
                    px[q], -py[q], c[q], -s[q], offsets, radius, dfv, x0, y0, res
                )
            else:
                px[q] = 1.0
                py[q] = 0.0
                pp[q] = 0.0
                c[q] = 1.0
                s[q] = 0.0
        for _ in range(n_max):
            n_act = 0
            for q in range(LANES):
                if act[q]:
                    if px[q] <= x_stop + 1e-12:
                        ok[q] = True
                        act[q] = False
                    elif dist[q] > max_len:
                        act[q] = False
                    else:
                        n_act += 1
            if n_act == 0:
                break
            for q in range(LANES):
                if not act[q]:
                    continue
                kap = curvature_law(px[q], py[q], pp[q], d, kmax, ga, gb)
                sig = step
                if c[q] > 1e-3 and px[q] - sig * c[q] < x_stop:
                    sig = max((px[q] - x_stop) / c[q], 1e-6)
                h = 0.5 * kap * sig
                h2 = h * h
                sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0))
                sh = h * sinc
                ch = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0))
                chord = sinc * sig
                cq = c[q]
                sq = s[q]
                px[q] -= chord * (cq * ch + sq * sh)
                py[q] -= chord * (sq * ch - cq * sh)
                pp[q] -= 2.0 * h
                dist[q] += sig
                c2 = ch * ch - sh * sh
                s2 = 2.0 * sh * ch
                c[q] = cq * c2 + sq * s2
                s[q] = sq * c2 - cq * s2
            for q in range(LANES):
                if act[q]:
                    if fr[q] and _circles_hit_cs(
                        px[q], py[q], c[q], s[q], offsets, radius, dfv, x0, y0, res
                    ):
                        fr[q] = False
                    if fm[q] and _circles_hit_cs(
                        px[q], -py[q], c[q], -s[q], offsets, radius, dfv, x0, y0, res
                    ):
                        fm[q] = False
        for q in range(LANES):
            k = k0 + q
            if k >= npsi:
                continue
            r = ok[q] and abs(py[q]) <= eps_y and abs(pp[q]) <= eps_psi
            out_r[j, k] = r
            out_c[j, k] = r and fr[q]
            out_r[ny - 1 - j, npsi - 1 - k] = r
            out_c[ny - 1 - j, npsi - 1 - k] = r and fm[q]
