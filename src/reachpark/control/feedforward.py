"""Feedforward: a reference the vehicle can drive, computed per driving segment.

For every single-direction segment of the plan:

1. a speed profile along the arc length (:func:`reachpark.control.longitudinal.
   speed_profile`): speed and acceleration limits, slow where the plan's steering
   changes fast, standstill at both ends; on the final reverse maneuver the paper's
   ``v^d = -nu x``;
2. a *spatial* optimal control problem (CasADi ``Opti``, IPOPT, ``expand=True``) in
   the arc length ``s`` of the plan, with the states lateral error ``e_lat``, heading
   error ``e_psi`` relative to the plan and the front-wheel angle ``delta``, and the
   input ``w = d delta / ds``::

       e_lat' = d (1 - kappa e_lat) tan(e_psi)
       e_psi' = d ((1 - kappa e_lat) tan(delta) / (l cos(e_psi)) - kappa)
       delta' = w

   (``d`` = +1 forward / -1 reverse, ``kappa`` the plan's mean curvature per
   interval, RK4 per interval), minimising ``int q_lat e_lat^2 + q_psi e_psi^2 +
   r w^2 ds`` subject to ``|delta| <= steer_margin * max_steer`` and the steering rate
   ``|w| v(s) <= rate_margin * max_steer_rate`` with ``v(s)`` from step 1. The segment
   starts on the plan (``e = 0``); its initial steering is free when the car may steer
   at standstill, else it is the previous segment's final steering.

One problem structure is built per number of intervals (the count is rounded up to a
multiple of ``FeedforwardConfig.interval_quantum``) and re-solved warm with new
parameters; built problems are cached for the process.

Fallback (``FeedforwardConfig.method="curvature"``, or when IPOPT fails): the paper's
``delta = atan(kappa l)`` of the plan, saturated at the margin, through a rate-limited
filter along the speed profile, with zero reference errors. The result says so
(``fallback_used``, ``message``).
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from reachpark.control.config import ControllerConfig, FeedforwardConfig
from reachpark.control.longitudinal import SpeedProfile, speed_profile
from reachpark.path import Path
from reachpark.vehicle import VehicleParams

__all__ = ["Feedforward", "SegmentReference", "compute_feedforward"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class SegmentReference:
    """The feedforward of one driving segment, on its arc-length grid.

    Attributes
    ----------
    index : int
        Number of the driving segment (``path.segment_slices()``) this part belongs to.
    part : int
        Part number within the segment (0 unless split): with
        ``FeedforwardConfig.standstill_jump > 0`` (off by default) and standstill
        steering, a segment is split where the plan's steering jumps by more than that;
        the car stops there and steers at standstill.
    direction : int
        +1 forward, -1 reverse.
    path_slice : slice
        The segment's samples in the input path.
    s : ndarray
        Arc length from the segment start [m] (grid nodes).
    x, y, psi : ndarray
        The plan at the nodes (heading unwrapped).
    kappa : ndarray
        The plan's mean curvature over the interval starting at each node (from the
        heading change; last value repeated).
    e_lat, e_psi : ndarray
        Feedforward lateral / heading offsets from the plan [m, rad].
    delta : ndarray
        Feedforward front-wheel angle [rad].
    steer_rate : ndarray
        Feedforward steering rate over time [rad/s] (per interval, last repeated).
    v, v_cap : ndarray
        Speed profile and its bound without the start ramp [m/s] (magnitudes).
    t : ndarray
        Time from the segment start [s].
    local_from : float or None
        Arc length where the final (local) stage starts within this segment.
    ipopt_status : str
        IPOPT's return status, or ``"not run"``.
    solve_time_s : float
        Wall time of the OCP solve [s].
    fallback_used : bool
        True if this segment uses the curvature fallback.
    """

    index: int
    part: int
    direction: int
    path_slice: slice
    s: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    psi: NDArray[np.float64]
    kappa: NDArray[np.float64]
    e_lat: NDArray[np.float64]
    e_psi: NDArray[np.float64]
    delta: NDArray[np.float64]
    steer_rate: NDArray[np.float64]
    v: NDArray[np.float64]
    v_cap: NDArray[np.float64]
    t: NDArray[np.float64]
    local_from: float | None
    ipopt_status: str
    solve_time_s: float
    fallback_used: bool

    @property
    def length(self) -> float:
        """Segment length [m]."""
        return float(self.s[-1])

    @property
    def x_ref(self) -> NDArray[np.float64]:
        """Feedforward pose x (plan shifted by ``e_lat``)."""
        return self.x - self.e_lat * np.sin(self.psi)

    @property
    def y_ref(self) -> NDArray[np.float64]:
        """Feedforward pose y."""
        return self.y + self.e_lat * np.cos(self.psi)

    @property
    def psi_ref(self) -> NDArray[np.float64]:
        """Feedforward heading."""
        return self.psi + self.e_psi


@dataclass(frozen=True, eq=False)
class Feedforward:
    """Feedforward of a whole path.

    Attributes
    ----------
    segments : tuple of SegmentReference
    success : bool
        True if every segment has a feedforward (always, thanks to the fallback,
        unless the path has no drivable segment).
    status : str
        ``"optimal"`` (IPOPT solved every segment), ``"fallback"`` (some segment uses
        the curvature fallback, by choice or after an IPOPT failure), ``"empty"``.
    message : str
    fallback_used : bool
    solve_time_s : float
        Total wall time of all OCP solves (and problem builds) [s].
    stats : dict
        Per-segment IPOPT status and solve times, build time.
    """

    segments: tuple[SegmentReference, ...]
    success: bool
    status: str
    message: str
    fallback_used: bool
    solve_time_s: float
    stats: dict[str, Any] = field(default_factory=dict)

    def timeline(self, align_rate: float | None = None) -> dict[str, NDArray[np.float64]]:
        """The reference over time: ``t, x, y, psi, v (signed), delta, steer_rate,
        segment``, segments one after the other with a standstill steering phase at
        each cusp lasting ``|delta change| / align_rate`` (none if ``align_rate`` is
        None)."""
        keys = ("t", "x", "y", "psi", "v", "delta", "steer_rate", "segment")
        out: dict[str, list[NDArray[np.float64]]] = {k: [] for k in keys}
        t0 = 0.0
        prev: SegmentReference | None = None
        for seg in self.segments:
            if prev is not None and align_rate:
                t0 += abs(seg.delta[0] - prev.delta[-1]) / align_rate
            out["t"].append(t0 + seg.t)
            out["x"].append(seg.x_ref)
            out["y"].append(seg.y_ref)
            out["psi"].append(seg.psi_ref)
            out["v"].append(seg.direction * seg.v)
            out["delta"].append(seg.delta)
            out["steer_rate"].append(seg.steer_rate)
            out["segment"].append(np.full(len(seg.s), float(seg.index)))
            t0 += float(seg.t[-1])
            prev = seg
        return {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in out.items()}


# --------------------------------------------------------------------------- OCP
class _SpatialOCP:
    """One CasADi Opti problem structure with ``n`` intervals (built once)."""

    def __init__(self, n: int, max_iter: int, tol: float) -> None:
        t0 = time.perf_counter()
        self.n = n
        opti = ca.Opti()
        X = opti.variable(3, n + 1)
        W = opti.variable(1, n)
        p_ds = opti.parameter()
        p_kap = opti.parameter(1, n)
        p_vel = opti.parameter(1, n)
        p_dir = opti.parameter()
        p_l = opti.parameter()
        p_d0 = opti.parameter(2)
        p_rate = opti.parameter()  # steering-rate bound [rad/s]
        p_dlim = opti.parameter(1, n + 1)  # steering bound per node
        p_w = opti.parameter(3)  # q_lat, q_psi, r_rate

        x = ca.MX.sym("x", 3)
        w = ca.MX.sym("w")
        k = ca.MX.sym("k")
        h = ca.MX.sym("h")
        dr = ca.MX.sym("d")
        lb = ca.MX.sym("l")

        def f(z: Any) -> Any:
            one = 1 - k * z[0]
            return ca.vertcat(
                dr * one * ca.tan(z[1]),
                dr * (one * ca.tan(z[2]) / (lb * ca.cos(z[1])) - k),
                w,
            )

        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        step = ca.Function("step", [x, w, k, h, dr, lb], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        stepn = step.map(n)
        nxt = stepn(
            X[:, :n], W, p_kap, ca.repmat(p_ds, 1, n), ca.repmat(p_dir, 1, n), ca.repmat(p_l, 1, n)
        )
        opti.subject_to(X[:, 1:] == nxt)
        opti.subject_to(X[0:2, 0] == 0)
        opti.subject_to(opti.bounded(p_d0[0], X[2, 0], p_d0[1]))
        opti.subject_to(opti.bounded(-p_dlim, X[2, :], p_dlim))
        opti.subject_to(opti.bounded(-p_rate, W * p_vel, p_rate))
        opti.subject_to(opti.bounded(-1.2, X[1, :], 1.2))
        cost = p_ds * (
            p_w[0] * ca.sumsqr(X[0, :]) + p_w[1] * ca.sumsqr(X[1, :]) + p_w[2] * ca.sumsqr(W)
        )
        opti.minimize(cost)
        opti.solver(
            "ipopt",
            {"expand": True, "print_time": False},
            {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": tol},
        )
        self.opti, self.X, self.W = opti, X, W
        self.p = dict(
            ds=p_ds,
            kap=p_kap,
            vel=p_vel,
            dir=p_dir,
            l=p_l,
            d0=p_d0,
            rate=p_rate,
            dlim=p_dlim,
            w=p_w,
        )
        self.build_time = time.perf_counter() - t0

    def solve(
        self, values: dict[str, Any], x0: NDArray[np.float64], w0: NDArray[np.float64]
    ) -> tuple[bool, str, NDArray[np.float64] | None, NDArray[np.float64] | None]:
        opti = self.opti
        for key, val in values.items():
            opti.set_value(self.p[key], val)
        opti.set_initial(self.X, x0)
        opti.set_initial(self.W, w0)
        try:
            sol = opti.solve()
        except RuntimeError as exc:
            st = opti.stats().get("return_status", str(exc))
            return False, str(st), None, None
        st = str(sol.stats().get("return_status", "unknown"))
        xs = np.atleast_2d(np.asarray(sol.value(self.X), dtype=float))
        ws = np.atleast_1d(np.asarray(sol.value(self.W), dtype=float)).ravel()
        return True, st, xs, ws


_OCP_CACHE: dict[tuple[int, int, float], _SpatialOCP] = {}


def _get_ocp(n: int, cfg: FeedforwardConfig) -> tuple[_SpatialOCP, bool]:
    key = (n, cfg.max_iter, cfg.tol)
    ocp = _OCP_CACHE.get(key)
    if ocp is None:
        ocp = _SpatialOCP(n, cfg.max_iter, cfg.tol)
        _OCP_CACHE[key] = ocp
        return ocp, True
    return ocp, False


# ------------------------------------------------------------------- helpers
def _rate_limited(
    delta_path: NDArray[np.float64], dt: NDArray[np.float64], rate: float, d0: float
) -> NDArray[np.float64]:
    out = np.empty_like(delta_path)
    d = d0
    out[0] = d
    for i in range(len(delta_path) - 1):
        step = rate * dt[i]
        d = d + min(max(delta_path[i + 1] - d, -step), step)
        out[i + 1] = d
    return out


def _step_steer(path: Path, sl: slice, wheelbase: float) -> NDArray[np.float64]:
    """Steering ``atan(kappa l)`` of every step between samples, the curvature taken
    from the heading change (so the sampling convention of ``kappa`` does not matter)."""
    s = path.s[sl]
    psi = np.unwrap(path.psi[sl])
    ds = np.diff(s)
    d = float(path.direction[sl.start])
    ok = ds > 1e-9
    k = np.zeros(len(ds))
    k[ok] = d * np.diff(psi)[ok] / ds[ok]
    if not np.all(ok) and np.any(ok):
        idx = np.flatnonzero(ok)
        k = np.interp(np.arange(len(ds)), idx, k[idx])
    return np.arctan(k * wheelbase)


def _split_at_jumps(
    path: Path, sl: slice, vehicle: VehicleParams, cfg: ControllerConfig
) -> list[slice]:
    """Split a driving segment where the plan's steering jumps by more than
    ``standstill_jump`` within ``jump_window`` (only with standstill steering)."""
    ff = cfg.feedforward
    if not cfg.standstill_steering or ff.standstill_jump <= 0 or sl.stop - sl.start < 3:
        return [sl]
    s = path.s[sl]
    dstep = _step_steer(path, sl, vehicle.wheelbase)
    if len(dstep) < 2:
        return [sl]
    mid = 0.5 * (s[1:] + s[:-1])
    jumps = np.abs(np.diff(dstep))  # jumps[m] sits at sample m + 1
    hw = 0.5 * ff.jump_window
    cuts: list[int] = []
    for m in np.argsort(-jumps, kind="stable"):
        if jumps[m] < 0.1 * ff.standstill_jump:
            break
        j = int(m) + 1
        change = abs(np.interp(s[j] + hw, mid, dstep) - np.interp(s[j] - hw, mid, dstep))
        if change <= ff.standstill_jump:
            continue
        if any(abs(s[j] - s[c]) < ff.jump_window for c in cuts):
            continue
        if s[j] - s[0] > ff.jump_window and s[-1] - s[j] > ff.jump_window:
            cuts.append(j)
    cuts.sort()
    bounds = [sl.start] + [sl.start + c for c in cuts] + [sl.stop]
    # parts share their boundary sample: [a, b + 1)
    return [slice(a, min(b + 1, sl.stop)) for a, b in itertools.pairwise(bounds)]


def _intervals(length: float, cfg: FeedforwardConfig) -> int:
    q = cfg.interval_quantum
    n = max(q, math.ceil(length / cfg.ds / q) * q)
    return min(n, max(q, cfg.max_intervals // q * q))


@dataclass(frozen=True, eq=False)
class _Grid:
    """The plan of one segment part resampled on the OCP's ``n + 1`` nodes."""

    s: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    psi: NDArray[np.float64]
    #: Mean curvature per interval (from the heading change) and per node.
    kap_mid: NDArray[np.float64]
    kappa: NDArray[np.float64]
    h: float


def _segment_grid(path: Path, sl: slice, d: int, length: float, n: int) -> _Grid:
    """Resample the plan of ``sl`` on ``n`` equal intervals of arc length."""
    s_raw = path.s[sl] - path.s[sl.start]
    sg = np.linspace(0.0, length, n + 1)
    su, iu = np.unique(s_raw, return_index=True)
    psi_u = np.unwrap(path.psi[sl])[iu]
    xs = np.interp(sg, su, path.x[sl][iu])
    ys = np.interp(sg, su, path.y[sl][iu])
    ps = np.interp(sg, su, psi_u)
    h = length / n
    kap_mid = d * np.diff(ps) / h
    # curvature per node: that of the interval starting there (from the headings,
    # whatever the sampling convention of the plan's kappa)
    ks = np.concatenate([kap_mid, kap_mid[-1:]])
    return _Grid(s=sg, x=xs, y=ys, psi=ps, kap_mid=kap_mid, kappa=ks, h=h)


def _steer_bounds(
    ks: NDArray[np.float64], l: float, dmax: float, max_steer: float, parks: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Steering bound per node and the plan's steering within it.

    The bound is the margin where the plan allows it, the plan's own steering (up to
    the limit) where it asks for more (a plan at full lock leaves no margin). A part
    that ``parks`` (the local stage) ends with the plan's final wheel angle.
    """
    draw = np.abs(np.arctan(ks * l))
    dneed = np.maximum(draw, np.concatenate([draw[1:], draw[-1:]]))
    dneed = np.maximum(dneed, np.concatenate([draw[:1], draw[:-1]]))
    dlim = np.clip(dneed, dmax, max_steer)
    dpath = np.clip(np.arctan(ks * l), -dlim, dlim)
    if parks:
        # park with the plan's final wheel angle (straight wheels with the quartic
        # law): the OCP would otherwise keep some steering over the last
        # centimetres, where errors hardly cost anything any more
        dlim[-1] = min(dlim[-1], abs(float(dpath[-1])) + math.radians(0.5))
    return dlim, dpath


def _local_from(
    path: Path, sl: slice, last_segment: bool, d: int, local_start: int | None, last_rev: bool
) -> float | None:
    """Arc length within the part where the final (local) stage starts, if it does."""
    if not (last_segment and d < 0):
        return None
    if local_start is None:
        return 0.0 if last_rev else None
    if sl.start <= local_start < sl.stop - 1:
        return float(path.s[local_start] - path.s[sl.start])
    if local_start < sl.start + 1:
        return 0.0
    return None


def _initial_steer_range(
    cfg: ControllerConfig, prev_delta: float, dmax: float
) -> tuple[float, float]:
    """Bounds of the part's initial steering: free with standstill steering, else the
    previous part's final steering (within the margin)."""
    d0lo, d0hi = (-dmax, dmax) if cfg.standstill_steering else (prev_delta, prev_delta)
    d0lo, d0hi = max(d0lo, -dmax), min(d0hi, dmax)
    if d0lo > d0hi:
        d0lo = d0hi = float(np.clip(prev_delta, -dmax, dmax))
    return d0lo, d0hi


def _solve_segment_ocp(
    ocp: _SpatialOCP,
    grid: _Grid,
    d: int,
    vmid: NDArray[np.float64],
    dlim: NDArray[np.float64],
    d0: tuple[float, float],
    delta_fb: NDArray[np.float64],
    l: float,
    rate: float,
    ff: FeedforwardConfig,
) -> tuple[bool, str, NDArray[np.float64] | None, float]:
    """Solve the spatial OCP warm-started from the fallback: ``(ok, IPOPT status,
    states, solve time)``."""
    n = len(grid.s) - 1
    x0 = np.vstack([np.zeros(n + 1), np.zeros(n + 1), delta_fb])
    w0 = np.diff(delta_fb) / grid.h
    t0 = time.perf_counter()
    ok, status, xsol, _wsol = ocp.solve(
        dict(
            ds=grid.h,
            kap=grid.kap_mid[None, :],
            vel=vmid[None, :],
            dir=float(d),
            l=l,
            d0=[d0[0], d0[1]],
            rate=rate,
            dlim=dlim[None, :],
            w=[ff.q_lat, ff.q_psi, ff.r_rate],
        ),
        x0,
        w0,
    )
    solve_t = time.perf_counter() - t0
    ok = ok and xsol is not None and bool(np.all(np.isfinite(xsol)))
    return ok, status, xsol, solve_t


def _rate_over_time(delta: NDArray[np.float64], dt: NDArray[np.float64]) -> NDArray[np.float64]:
    """Steering rate per interval over time (last value repeated)."""
    rate_t = np.zeros(len(delta))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(dt > 0, np.diff(delta) / dt, 0.0)
    rate_t[:-1] = r
    rate_t[-1] = r[-1] if len(r) else 0.0
    return rate_t


def _plan_steer_slope(seg: Path, wheelbase: float, s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|d delta/ds|`` of the plan's own steering at the nodes ``s``: the steepest
    support interval (:meth:`Path.steering_support`) within one node spacing of each
    node, so a short steep interval between two nodes caps both. The first and last
    interval count as flat: the part starts and ends at standstill, where the car may
    steer (a part cut at a steering jump starts with it). So does a jump: an interval
    at least 4x as steep as both its neighbours and changing the steering by more than
    0.05 rad (the joint of two arcs of a raw Hybrid A* path, or of such a path and the
    clothoid), which no speed makes drivable; the heading-error budget of
    ``jump_heading_error`` sets the speed there."""
    out = np.zeros(len(s))
    sp, d = seg.steering_support(wheelbase)
    if len(sp) < 4 or len(s) < 2:
        return out
    slope = np.abs(np.diff(d)) / np.maximum(np.diff(sp), 1e-9)
    around = np.maximum(slope[:-2], slope[2:])
    jump = (slope[1:-1] > 4.0 * around) & (np.abs(np.diff(d))[1:-1] > 0.05)
    slope[1:-1][jump] = 0.0
    h = float(np.max(np.diff(s)))
    lo = np.searchsorted(s, sp[1:-2] - h, side="left")
    hi = np.searchsorted(s, sp[2:-1] + h, side="right")
    for k, (i, j) in enumerate(zip(lo, hi, strict=True), start=1):
        if j > i:
            np.maximum(out[i:j], slope[k], out=out[i:j])
    return out


def _segment_reference(
    path: Path,
    k: int,
    p_no: int,
    sl: slice,
    local_from: float | None,
    prev_delta: float,
    vehicle: VehicleParams,
    cfg: ControllerConfig,
    stats: dict[str, Any],
    messages: list[str],
) -> SegmentReference | None:
    """Feedforward of one segment part (None if it is too short to drive); adds the
    time of a problem build to ``stats`` and an IPOPT failure to ``messages``."""
    ff = cfg.feedforward
    l = vehicle.wheelbase
    dmax = ff.steer_margin * vehicle.max_steer
    rate = ff.rate_margin * vehicle.max_steer_rate
    s_raw = path.s[sl] - path.s[sl.start]
    length = float(s_raw[-1]) if len(s_raw) else 0.0
    if len(s_raw) < 2 or length < 1e-3:
        return None
    d = int(path.direction[sl.start])
    n = _intervals(length, ff)
    grid = _segment_grid(path, sl, d, length, n)
    dlim, dpath = _steer_bounds(grid.kappa, l, dmax, vehicle.max_steer, local_from is not None)
    prof: SpeedProfile = speed_profile(
        grid.s,
        dpath,
        vehicle,
        ff,
        x=grid.x if local_from is not None else None,
        nu=cfg.longitudinal.nu if local_from is not None else None,
        local_from=local_from,
        initial_steer=None if cfg.standstill_steering else prev_delta,
        steer_slope=_plan_steer_slope(path[sl], l, grid.s),
    )
    vmid = 0.5 * (prof.v[1:] + prof.v[:-1])
    dt = np.diff(prof.t)
    d0lo, d0hi = _initial_steer_range(cfg, prev_delta, dmax)
    # initial guess / fallback
    d_start = float(dpath[0]) if cfg.standstill_steering else d0lo
    delta_fb = _rate_limited(dpath, dt, rate, d_start)
    status, solve_t, used_fb = "not run", 0.0, True
    e_lat, e_psi, delta = np.zeros(n + 1), np.zeros(n + 1), delta_fb
    if ff.method == "ocp":
        ocp, built = _get_ocp(n, ff)
        if built:
            stats["build_time_s"] += ocp.build_time
        ok, status, xsol, solve_t = _solve_segment_ocp(
            ocp, grid, d, vmid, dlim, (d0lo, d0hi), delta_fb, l, rate, ff
        )
        if ok and xsol is not None:
            e_lat, e_psi, delta = xsol[0].copy(), xsol[1].copy(), xsol[2].copy()
            used_fb = False
        else:
            messages.append(f"segment {k}.{p_no}: IPOPT failed ({status}); curvature fallback used")
            log.warning("feedforward segment %d: IPOPT status %s, using fallback", k, status)
    return SegmentReference(
        index=k,
        part=p_no,
        direction=d,
        path_slice=sl,
        s=grid.s,
        x=grid.x,
        y=grid.y,
        psi=grid.psi,
        kappa=grid.kappa,
        e_lat=e_lat,
        e_psi=e_psi,
        delta=delta,
        steer_rate=_rate_over_time(delta, dt),
        v=prof.v,
        v_cap=prof.v_cap,
        t=prof.t,
        local_from=local_from,
        ipopt_status=status,
        solve_time_s=solve_t,
        fallback_used=used_fb,
    )


def compute_feedforward(
    path: Path,
    vehicle: VehicleParams,
    config: ControllerConfig | None = None,
    *,
    local_start: int | None = None,
    initial_steer: float = 0.0,
) -> Feedforward:
    """Feedforward reference of every driving segment of ``path``.

    Parameters
    ----------
    path : Path
        The plan.
    vehicle : VehicleParams
    config : ControllerConfig, optional
        Uses ``config.feedforward``, ``config.longitudinal.nu`` and
        ``config.standstill_steering``.
    local_start : int, optional
        Index of the path sample where the final reverse (clothoid) stage starts; None:
        the whole last segment if it is reverse.
    initial_steer : float
        Wheel angle of the car at the start (the first segment starts with it unless
        the car may steer at standstill).

    Returns
    -------
    Feedforward
        Never raises on solver failure; see ``status``, ``fallback_used``.
    """
    cfg = config or ControllerConfig()
    ff = cfg.feedforward
    t_all = time.perf_counter()
    slices = path.segment_slices()
    last_rev = len(slices) > 0 and int(path.direction[slices[-1].start]) < 0
    segs: list[SegmentReference] = []
    stats: dict[str, Any] = {"segments": [], "build_time_s": 0.0}
    prev_delta = float(initial_steer)
    messages: list[str] = []
    parts: list[tuple[int, int, slice]] = []
    for k, sl0 in enumerate(slices):
        for p_no, sl in enumerate(_split_at_jumps(path, sl0, vehicle, cfg)):
            parts.append((k, p_no, sl))
    for k, p_no, sl in parts:
        d = int(path.direction[sl.start])
        local_from = _local_from(path, sl, k == len(slices) - 1, d, local_start, last_rev)
        seg = _segment_reference(
            path, k, p_no, sl, local_from, prev_delta, vehicle, cfg, stats, messages
        )
        if seg is None:
            continue
        stats["segments"].append(
            {
                "index": k,
                "part": p_no,
                "intervals": len(seg.s) - 1,
                "ipopt_status": seg.ipopt_status,
                "solve_time_s": seg.solve_time_s,
                "fallback_used": seg.fallback_used,
            }
        )
        segs.append(seg)
        prev_delta = float(seg.delta[-1])
    total = time.perf_counter() - t_all
    fb = any(sg.fallback_used for sg in segs)
    if not segs:
        return Feedforward((), False, "empty", "path has no drivable segment", False, total, stats)
    if ff.method == "curvature":
        status, msg = "fallback", "curvature feedforward (method='curvature')"
    elif fb:
        status, msg = "fallback", "; ".join(messages)
    else:
        status, msg = "optimal", f"IPOPT solved {len(segs)} segment(s)"
    return Feedforward(tuple(segs), True, status, msg, fb, total, stats)
