"""Tracking metrics: pure functions on arrays (no I/O, no plotting).

Conventions:

* the lateral error is the signed cross-track distance of the rear-axle centre from
  the reference path's polyline, positive to the left of the path's heading (the
  vehicle's nose direction, whatever the driving direction); the first and last piece
  of a polyline are extended as straight lines, so a vehicle that stopped a little
  short of (or beyond) a cusp is measured across the track, not along it;
* each sample is associated with the segment being driven (``segment`` index array),
  never with the nearest point of another segment: around a cusp the two segments
  overlap and a nearest-point search over the whole path would pick either;
* the heading error is ``wrap(psi - psi_ref)``;
* RMSE and maxima are over all plant samples of the run (time-weighted, standstill
  phases included).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.geometry import wrap_angle
from reachpark.path import Path

__all__ = [
    "cross_track",
    "final_error",
    "gear_shifts",
    "max_abs",
    "max_ref_steer_jump",
    "max_ref_steer_rate",
    "max_steer_rate",
    "nearest_point_rmse",
    "rmse",
    "steer_rate_rms",
    "stops_not_at_cusps",
    "summarize",
    "time_to_park",
    "tracking_errors",
]


def rmse(a: ArrayLike) -> float:
    """Root mean square of ``a`` (NaN for an empty array)."""
    x = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def max_abs(a: ArrayLike) -> float:
    """Largest magnitude of ``a`` (NaN for an empty array)."""
    x = np.asarray(a, dtype=float)
    return float(np.max(np.abs(x))) if x.size else math.nan


def cross_track(
    x: ArrayLike,
    y: ArrayLike,
    psi: ArrayLike,
    ref_x: ArrayLike,
    ref_y: ArrayLike,
    ref_psi: ArrayLike,
    *,
    chunk: int = 2048,
) -> tuple[NDArray[np.float64], ...]:
    """Nearest point of a polyline for many poses.

    Parameters
    ----------
    x, y, psi : array_like, shape (M,)
        Poses.
    ref_x, ref_y, ref_psi : array_like, shape (P,)
        Polyline of the reference (headings interpolated linearly along each piece).

    Returns
    -------
    e_lat, e_psi, x_ref, y_ref, psi_ref, s_ref : ndarray, shape (M,)
        Signed lateral error, wrapped heading error, the reference point and its arc
        length along the polyline.
    """
    px, py, pp = (np.asarray(a, dtype=float).ravel() for a in (x, y, psi))
    rx, ry = np.asarray(ref_x, dtype=float), np.asarray(ref_y, dtype=float)
    rp = np.unwrap(np.asarray(ref_psi, dtype=float))
    m = len(px)
    out = [np.empty(m) for _ in range(6)]
    if m == 0:
        return tuple(out)
    if len(rx) == 1:
        rx, ry, rp = np.repeat(rx, 2), np.repeat(ry, 2), np.repeat(rp, 2)
        rx = rx + np.array([0.0, 1e-9]) * np.cos(rp)
        ry = ry + np.array([0.0, 1e-9]) * np.sin(rp)
    dx, dy = np.diff(rx), np.diff(ry)
    l2 = dx * dx + dy * dy
    l2 = np.where(l2 > 0, l2, 1e-18)
    seg_len = np.sqrt(l2)
    s_cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    npieces = len(dx)
    for a in range(0, m, chunk):
        b = min(m, a + chunk)
        qx = px[a:b, None] - rx[None, :-1]
        qy = py[a:b, None] - ry[None, :-1]
        t = (qx * dx + qy * dy) / l2
        lo = np.zeros(npieces)
        hi = np.ones(npieces)
        lo[0] = -np.inf
        hi[-1] = np.inf
        tc = np.clip(t, lo, hi)
        ex = qx - tc * dx
        ey = qy - tc * dy
        d2 = ex * ex + ey * ey
        j = np.argmin(d2, axis=1)
        r = np.arange(b - a)
        tj = tc[r, j]
        xr = rx[j] + tj * dx[j]
        yr = ry[j] + tj * dy[j]
        pr = rp[j] + np.clip(tj, 0.0, 1.0) * (rp[j + 1] - rp[j])
        out[0][a:b] = -(px[a:b] - xr) * np.sin(pr) + (py[a:b] - yr) * np.cos(pr)
        out[1][a:b] = wrap_angle(pp[a:b] - pr)
        out[2][a:b] = xr
        out[3][a:b] = yr
        out[4][a:b] = pr
        out[5][a:b] = s_cum[j] + tj * seg_len[j]
    return tuple(out)


def tracking_errors(
    x: ArrayLike,
    y: ArrayLike,
    psi: ArrayLike,
    path: Path,
    segment: ArrayLike,
) -> dict[str, NDArray[np.float64]]:
    """Errors of every sample against the path segment being driven.

    Parameters
    ----------
    x, y, psi : array_like, shape (M,)
        Rear-axle poses of the run.
    path : Path
        The reference (plan).
    segment : array_like of int, shape (M,)
        Index (into ``path.segment_slices()``) of the segment driven at each sample.

    Returns
    -------
    dict
        ``e_lat, e_psi, x_ref, y_ref, psi_ref`` arrays of shape (M,).
    """
    px, py, pp = (np.asarray(a, dtype=float) for a in (x, y, psi))
    seg = np.asarray(segment, dtype=int)
    keys = ("e_lat", "e_psi", "x_ref", "y_ref", "psi_ref")
    out = {k: np.full(len(px), np.nan) for k in keys}
    slices = path.segment_slices()
    for j in np.unique(seg):
        if j < 0 or j >= len(slices):
            continue
        sl = slices[j]
        mask = seg == j
        res = cross_track(px[mask], py[mask], pp[mask], path.x[sl], path.y[sl], path.psi[sl])
        for k, v in zip(keys, res[:5], strict=True):
            out[k][mask] = v
    return out


def nearest_point_rmse(
    x: ArrayLike, y: ArrayLike, psi: ArrayLike, path: Path
) -> tuple[float, float]:
    """Lateral and heading RMSE with every sample matched to the nearest point of the
    *whole* path (the alternative definition to :func:`tracking_errors`' segment
    matching).

    Around a cusp the two segments overlap, so a sample of the segment being driven
    may be matched to a point of the other one, whose heading is that of another part
    of the maneuver; the paper does not say which definition it uses.

    Parameters
    ----------
    x, y, psi : array_like, shape (M,)
        Rear-axle poses of the run.
    path : Path
        The reference (plan).

    Returns
    -------
    (float, float)
        Lateral RMSE [m] and heading RMSE [rad] (NaN for no samples).

    Examples
    --------
    >>> import numpy as np
    >>> from reachpark.path import Path
    >>> ref = Path.from_poses([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]], 1)
    >>> lat, hdg = nearest_point_rmse([2.0, 5.0], [0.1, -0.1], [0.02, -0.02], ref)
    >>> round(lat, 6), round(hdg, 6)
    (0.1, 0.02)
    """
    e_lat, e_psi, *_ = cross_track(x, y, psi, path.x, path.y, path.psi)
    return rmse(e_lat), rmse(e_psi)


def final_error(
    pose: Sequence[float], goal: Sequence[float] = (0.0, 0.0, 0.0)
) -> tuple[float, float, float]:
    """Final parking error ``(longitudinal, lateral, heading)`` in the goal's frame."""
    gx, gy, gp = (float(g) for g in goal)
    dx, dy = float(pose[0]) - gx, float(pose[1]) - gy
    c, s = math.cos(gp), math.sin(gp)
    return c * dx + s * dy, -s * dx + c * dy, float(wrap_angle(float(pose[2]) - gp))


def gear_shifts(v: ArrayLike, eps: float = 1e-4) -> int:
    """Number of changes of the direction of motion in a speed log (standstill
    samples, ``|v| <= eps``, are skipped)."""
    sv = np.sign(np.asarray(v, dtype=float))
    sv = sv[np.abs(np.asarray(v, dtype=float)) > eps]
    return int(np.count_nonzero(np.diff(sv) != 0)) if len(sv) > 1 else 0


def max_steer_rate(t: ArrayLike, steer: ArrayLike) -> float:
    """Largest ``|d steer / dt|`` of a log [rad/s] (finite differences)."""
    tt, d = np.asarray(t, dtype=float), np.asarray(steer, dtype=float)
    if len(tt) < 2:
        return 0.0
    dt = np.diff(tt)
    return float(np.max(np.abs(np.diff(d)) / np.where(dt > 0, dt, np.inf)))


def _motion_runs(v: NDArray[np.float64], eps: float) -> list[int]:
    """Signs of the successive runs of motion of a speed log (standstill between)."""
    moving = np.abs(v) > eps
    signs: list[int] = []
    prev = False
    for m, sv in zip(moving, np.sign(v), strict=True):
        if m and not prev:
            signs.append(int(sv))
        elif m and signs and int(sv) != signs[-1]:
            signs.append(int(sv))  # a direction change without standstill sample
        prev = bool(m)
    return signs


def stops_not_at_cusps(v: ArrayLike, eps: float = 1e-4) -> int:
    """Number of standstills between two runs of motion in the *same* direction (a
    stop inside a driving segment); stops at a direction change do not count.

    Examples
    --------
    >>> stops_not_at_cusps([0, 1, 1, 0, 1, 0, -1, 0])
    1
    """
    signs = _motion_runs(np.asarray(v, dtype=float), eps)
    return int(sum(a == b for a, b in itertools.pairwise(signs)))


def max_ref_steer_jump(path: Path, wheelbase: float, window: float = 0.1) -> float:
    """Largest change of the reference steering ``atan(kappa l)`` over ``window`` [m]
    of arc length within a driving segment of ``path`` [rad] (cusps excluded)."""
    out = 0.0
    for seg in path.segments():
        if len(seg) < 2:
            continue
        s = seg.s - seg.s[0]
        su, iu = np.unique(s, return_index=True)
        d = np.arctan(seg.kappa[iu] * wheelbase)
        ahead = np.interp(np.minimum(su + window, su[-1]), su, d)
        out = max(out, float(np.max(np.abs(ahead - d))))
    return out


def max_ref_steer_rate(
    seg: Path, wheelbase: float, s_profile: ArrayLike, t_profile: ArrayLike
) -> float:
    """Largest rate [rad/s] of the reference steering of one driving segment
    (:meth:`Path.steering_support <reachpark.path.Path.steering_support>`)
    when it is driven on the timing ``t(s)`` of a speed profile (``s`` from the
    segment's start), the first and last interval excluded: they are driven from and
    to standstill, where the car may steer at standstill (at the cusps).

    Examples
    --------
    >>> import numpy as np
    >>> from reachpark.path import Path
    >>> s = np.linspace(0.0, 1.0, 11)
    >>> seg = Path(s, s, 0 * s, 0 * s, 0.1 * s, np.ones(11, dtype=int))
    >>> round(max_ref_steer_rate(seg, 1.0, [0.0, 1.0], [0.0, 2.0]), 4)  # 0.5 m/s
    0.05
    """
    sp, d = seg.steering_support(wheelbase)
    if len(sp) < 3:
        return 0.0
    t = np.interp(sp, np.asarray(s_profile, dtype=float), np.asarray(t_profile, dtype=float))
    dt = np.diff(t)
    rate = np.abs(np.diff(d)) / np.maximum(dt, 1e-12)
    return float(rate[1:-1].max(initial=0.0))


def steer_rate_rms(t: ArrayLike, steer: ArrayLike) -> float:
    """Time-weighted RMS of the steering rate of a log [rad/s]."""
    tt, d = np.asarray(t, dtype=float), np.asarray(steer, dtype=float)
    dt = np.diff(tt)
    ok = dt > 0
    if not ok.any():
        return 0.0
    r = np.diff(d)[ok] / dt[ok]
    return float(np.sqrt(np.sum(r * r * dt[ok]) / np.sum(dt[ok])))


def time_to_park(t: ArrayLike, v: ArrayLike, eps: float = 1e-4) -> float:
    """Time from the first sample until the car stands for good [s]."""
    tt, vv = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    moving = np.flatnonzero(np.abs(vv) > eps)
    if not len(tt):
        return math.nan
    if not len(moving):
        return 0.0
    return float(tt[min(moving[-1] + 1, len(tt) - 1)] - tt[0])


def summarize(
    *,
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    psi: ArrayLike,
    v: ArrayLike,
    steer: ArrayLike,
    e_lat: ArrayLike,
    e_psi: ArrayLike,
    stage: ArrayLike,
    collision_free: bool | None = None,
    solve_ms: ArrayLike = (),
    mpc_failures: int = 0,
    wall_s: float = math.nan,
    goal: Sequence[float] = (0.0, 0.0, 0.0),
    path: Path | None = None,
    wheelbase: float | None = None,
) -> dict[str, Any]:
    """All metrics of a run as a flat dict.

    Keys: ``rmse_lat_m, rmse_psi_rad, max_lat_m, max_psi_rad`` (whole run),
    the same with suffixes ``_global`` / ``_local`` (stage 0 / stage 1),
    ``final_long_m, final_lat_m, final_psi_rad, gear_shifts, collision_free,
    max_steer_rate_rad_s, duration_s, mpc_solve_ms_median, mpc_solve_ms_p99,
    mpc_failures, wall_s``, ``stops_not_at_cusps, steer_rate_rms_rad_s,
    final_steer_rad, time_to_park_s`` and (with ``path`` and ``wheelbase``: the plan
    tracked) ``max_ref_steer_jump_rad``.
    """
    el, ep = np.asarray(e_lat, dtype=float), np.asarray(e_psi, dtype=float)
    st = np.asarray(stage, dtype=int)
    tt = np.asarray(t, dtype=float)
    ms = np.asarray(solve_ms, dtype=float)
    out: dict[str, Any] = {
        "rmse_lat_m": rmse(el),
        "rmse_psi_rad": rmse(ep),
        "max_lat_m": max_abs(el),
        "max_psi_rad": max_abs(ep),
    }
    for name, code in (("global", 0), ("local", 1)):
        mk = st == code
        out[f"rmse_lat_m_{name}"] = rmse(el[mk])
        out[f"rmse_psi_rad_{name}"] = rmse(ep[mk])
        out[f"max_lat_m_{name}"] = max_abs(el[mk])
        out[f"max_psi_rad_{name}"] = max_abs(ep[mk])
    xs, ys, ps = np.asarray(x, float), np.asarray(y, float), np.asarray(psi, float)
    if len(xs):
        fl, fa, fp = final_error((xs[-1], ys[-1], ps[-1]), goal)
    else:
        fl = fa = fp = math.nan
    out.update(
        final_long_m=fl,
        final_lat_m=fa,
        final_psi_rad=fp,
        gear_shifts=gear_shifts(v),
        collision_free=collision_free,
        max_steer_rate_rad_s=max_steer_rate(tt, steer),
        duration_s=float(tt[-1] - tt[0]) if len(tt) else 0.0,
        mpc_solve_ms_median=float(np.median(ms)) if ms.size else math.nan,
        mpc_solve_ms_p99=float(np.percentile(ms, 99)) if ms.size else math.nan,
        mpc_failures=int(mpc_failures),
        wall_s=float(wall_s),
    )
    vv = np.asarray(v, dtype=float)
    sv = np.asarray(steer, dtype=float)
    out.update(
        stops_not_at_cusps=stops_not_at_cusps(vv),
        steer_rate_rms_rad_s=steer_rate_rms(tt, sv),
        final_steer_rad=float(sv[-1]) if len(sv) else math.nan,
        time_to_park_s=time_to_park(tt, vv),
        max_ref_steer_jump_rad=(
            max_ref_steer_jump(path, wheelbase)
            if path is not None and wheelbase is not None
            else math.nan
        ),
    )
    return out
