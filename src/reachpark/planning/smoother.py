"""Smoothing of the global stage into a path a car can drive at speed.

Hybrid A*'s motion primitives are arcs at a few fixed curvatures, so its curvature
(and the reference steering ``atan(kappa l)``) jumps inside a driving segment; a
tracker must then stop and steer at standstill, or drive the jump slowly and leave a
heading error. :func:`smooth_global_stage` replaces every driving segment of such a
path by the solution of a small nonlinear program (CasADi ``Opti``, IPOPT/MUMPS,
``expand=True``), warm-started from the raw segment, with ``N`` intervals of equal
length ``h = L / N`` (``L`` free):

* states per node: ``x, y, psi, kappa``; curvature piecewise linear in the arc
  length; ``psi' = d kappa``, ``(x, y)' = d (cos psi, sin psi)`` (``d`` the driving
  direction), integrated with the midpoint rule (chord shortened by ``1 - dpsi^2/24``);
* both end poses fixed (start, cusps, intermediate pose are kept exactly);
* ``|kappa| <= tan(steer_fraction * max_steer) / l``;
* curvature rate ``|dkappa/ds| <= rate / (l v(s) cos^2(delta))`` with ``rate =
  rate_fraction * max_steer_rate`` and ``v(s)`` the planned speed profile (speed
  limit, acceleration from and braking to standstill at the segment's ends): this is
  the steering rate the car can follow at that speed, so slow stretches near cusps
  may bend sharply and the tracker needs no stop inside a segment;
* collision: every corner of the footprint moves by less than the exact clearance of
  the raw pose's footprint (less ``clearance_margin``) from its raw position. The
  footprint being convex and the displacement of its points affine in the point, the
  largest displacement is at a corner, so every node's footprint stays in free space
  (Apollo's iterative anchoring smoother uses free boxes around the raw path in the
  same spirit);
* cost: ``w_rate int kappa'^2 + w_kappa int kappa^2 + w_dev mean |p - p_raw|^2 +
  w_length L``.

**Junction at the intermediate pose.** The curvature at the end of the global stage is
*constrained* to the local planner's initial curvature, so the reference steering is
continuous where the Hybrid A* stage meets the clothoid. Where the last segment is too
short for that (the problem is infeasible, or meets it only by creeping: speed scale
below ``junction_min_speed_scale``), it is smoothed again together with the first
``junction_extension`` metres of the local stage, ending on a pose of the clothoid
with the clothoid's curvature there; the rest of the clothoid is kept as it is
(:attr:`SmoothingResult.local`). The final maneuver is still one reverse maneuver: the
clothoid's law depends on the pose only, so the kept rest is the rollout from that
pose, and it reaches the goal within the tolerances (the joined plan is verified
again). On 7m-bottom a 1.25 m reverse segment from the cusp must turn from -31.5 to
+31.5 deg: alone it needs a 5 % speed scale, with 2 m of the clothoid it drives at the
planned speed (steering jump 39 deg -> 3 deg, ``benchmarks/bench_references.py``).
This is cheaper and more local than the alternatives: re-ranking intermediate poses
by the curvature the global stage could meet needs the global path, which does not
exist at selection time, and iterating the clearance bounds (Apollo's iterative
anchoring) widens the corridor but cannot lengthen a segment. Where both attempts
fail, the segment is smoothed without the constraint (``junction: false``).

The output is verified like every plan (exact footprint at ``verify_step``, curvature
limit); a segment that fails to solve or to verify keeps the raw path, and
:class:`SmoothingResult` says which and why. One problem structure is built per
interval count (rounded up to a multiple of ``size_quantum``) and re-solved with new
parameters.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from reachpark.planning.config import SmootherConfig

__all__ = ["SmootherConfig", "SmoothingResult", "SmoothingStatus", "smooth_global_stage"]

log = logging.getLogger(__name__)


class SmoothingStatus(StrEnum):
    """Outcome of :func:`smooth_global_stage`."""

    SMOOTHED = "smoothed"  # every segment long enough was smoothed and verified
    PARTIAL = "partial"  # some segments kept their raw shape (failed to solve / verify)
    RAW = "raw"  # nothing smoothed: the raw path is returned
    DISABLED = "disabled"  # planner.smoother.enabled = False


@dataclass(frozen=True, eq=False)
class SmoothingResult:
    """The smoothed global stage.

    Attributes
    ----------
    success : bool
        True if the returned path is the smoothed one (status ``smoothed``/``partial``).
    status : SmoothingStatus
    message : str
    path : Path
        The path to use: smoothed where that succeeded and verified, else raw.
    raw : Path
        The input path.
    seconds : float
        Wall time (problem builds, solves, verification) [s].
    stats : dict
        Per segment: ``intervals``, ``ipopt_status``, ``solve_s``, ``used``
        (``"smoothed"``, ``"raw"``) and ``reason``; for the segment into the junction
        ``junction`` (met or not), ``junction_mode`` (``"end"``, ``"extended"``,
        ``"none"``) and ``junction_extension_m``.
    local : Path or None
        The local stage still to drive after ``path``: the ``local`` argument, or its
        remainder when the junction was moved onto it (``junction_mode =
        "extended"``); ``Path.concatenate([path, local])`` is the whole plan.
    """

    success: bool
    status: SmoothingStatus
    message: str
    path: Any
    raw: Any
    seconds: float
    stats: dict[str, Any] = field(default_factory=dict)
    local: Any = None

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures for the plan's ``stats``."""
        return {
            "status": str(self.status),
            "message": self.message,
            "seconds": self.seconds,
            **self.stats,
        }


# ----------------------------------------------------------------- problem
class _SegmentNLP:
    """One Opti problem with ``n`` intervals, built once and re-solved."""

    def __init__(self, n: int, max_iter: int, tol: float) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.n = n
        opti = ca.Opti()
        Z = opti.variable(4, n + 1)  # x, y, psi, kappa
        L = opti.variable()
        S = opti.variable(1, n)  # speed scale of the planned speed per interval
        E = opti.variable(1, n + 1)  # curvature beyond the soft bound
        p = {
            "start": opti.parameter(3),
            "end": opti.parameter(3),
            "raw": opti.parameter(3, n + 1),
            "clear": opti.parameter(1, n + 1),
            "vel": opti.parameter(1, n),
            "k0": opti.parameter(2),  # bounds of the initial curvature
            "kn": opti.parameter(2),  # bounds of the final curvature
            "kmax": opti.parameter(),
            "ksoft": opti.parameter(),
            "rate": opti.parameter(),
            "dir": opti.parameter(),
            "l": opti.parameter(),
            "lbound": opti.parameter(2),
            "corners": opti.parameter(2, 4),
            "w": opti.parameter(6),
            "smin": opti.parameter(),
        }
        h = L / n
        x, y, psi, k = Z[0, :], Z[1, :], Z[2, :], Z[3, :]
        dpsi = p["dir"] * h * 0.5 * (k[:n] + k[1:])
        pm = psi[:n] + 0.5 * dpsi
        chord = p["dir"] * h * (1 - dpsi**2 / 24)
        opti.subject_to(psi[1:] == psi[:n] + dpsi)
        opti.subject_to(x[1:] == x[:n] + chord * ca.cos(pm))
        opti.subject_to(y[1:] == y[:n] + chord * ca.sin(pm))
        opti.subject_to(Z[0:3, 0] == p["start"])
        opti.subject_to(Z[0:3, n] == p["end"])
        opti.subject_to(opti.bounded(-p["kmax"], k, p["kmax"]))
        opti.subject_to(opti.bounded(-p["ksoft"] - E, k, p["ksoft"] + E))
        opti.subject_to(E >= 0)
        opti.subject_to(opti.bounded(p["k0"][0], k[0], p["k0"][1]))
        opti.subject_to(opti.bounded(p["kn"][0], k[n], p["kn"][1]))
        opti.subject_to(opti.bounded(p["lbound"][0], L, p["lbound"][1]))
        # steering rate at the planned speed: l v |dk| <= h rate (1 + (l k)^2)
        dk = k[1:] - k[:n]
        km = 0.5 * (k[1:] + k[:n])
        cap = h * p["rate"] * (1 + (p["l"] * km) ** 2)
        opti.subject_to(opti.bounded(-cap, p["l"] * p["vel"] * S * dk, cap))
        opti.subject_to(opti.bounded(p["smin"], S, 1))
        # every footprint corner stays within the raw footprint's clearance
        c, s = ca.cos(psi), ca.sin(psi)
        cr, sr = ca.cos(p["raw"][2, :]), ca.sin(p["raw"][2, :])
        for j in range(4):
            cx, cy = p["corners"][0, j], p["corners"][1, j]
            ex = x - p["raw"][0, :] + (c - cr) * cx - (s - sr) * cy
            ey = y - p["raw"][1, :] + (s - sr) * cx + (c - cr) * cy
            opti.subject_to(ex**2 + ey**2 <= p["clear"] ** 2)
        dev = (x - p["raw"][0, :]) ** 2 + (y - p["raw"][1, :]) ** 2
        w = p["w"]
        cost = w[0] * ca.sumsqr(dk) / h + w[1] * h * ca.sumsqr(k) + w[2] * ca.sum2(dev) / (n + 1)
        # time lost by slowing down below the planned speed (where bending needs it)
        lost = h * ca.sum2(1 / S - 1)
        excess = h * ca.sumsqr(E)
        opti.minimize(cost + w[3] * L + w[4] * lost + w[5] * excess)
        opti.solver(
            "ipopt",
            {"expand": True, "print_time": False},
            {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": tol},
        )
        self.opti, self.Z, self.L, self.S, self.E, self.p = opti, Z, L, S, E, p
        self.build_time = time.perf_counter() - t0

    def solve(
        self, values: dict[str, Any], z0: NDArray[np.float64], l0: float
    ) -> tuple[bool, str, NDArray[np.float64] | None, float]:
        opti = self.opti
        for key, val in values.items():
            opti.set_value(self.p[key], val)
        opti.set_initial(self.Z, z0)
        opti.set_initial(self.L, l0)
        opti.set_initial(self.S, 1.0)
        opti.set_initial(self.E, 0.0)
        try:
            sol = opti.solve()
        except RuntimeError as exc:
            return False, str(opti.stats().get("return_status", exc)), None, math.nan
        st = str(sol.stats().get("return_status", "unknown"))
        self.last_scale = np.atleast_1d(np.asarray(sol.value(self.S), dtype=float))
        return True, st, np.asarray(sol.value(self.Z), dtype=float), float(sol.value(self.L))


_NLP_CACHE: dict[tuple[int, int, float], _SegmentNLP] = {}


def _get_nlp(n: int, cfg: SmootherConfig) -> tuple[_SegmentNLP, bool]:
    key = (n, cfg.max_iter, cfg.tol)
    nlp = _NLP_CACHE.get(key)
    if nlp is None:
        nlp = _NLP_CACHE[key] = _SegmentNLP(n, cfg.max_iter, cfg.tol)
        return nlp, True
    return nlp, False


# ----------------------------------------------------------------- helpers
def planned_speed(
    s: NDArray[np.float64], length: float, v_max: float, a_max: float, *, stop_at_end: bool = True
) -> NDArray[np.float64]:
    """Speed magnitude along a segment: ``v_max``, accelerating from standstill at
    ``a_max`` and (``stop_at_end``) braking to standstill at its end [m/s]."""
    v = np.minimum(v_max, np.sqrt(2.0 * a_max * np.maximum(s, 0.0)))
    if stop_at_end:
        v = np.minimum(v, np.sqrt(2.0 * a_max * np.maximum(length - s, 0.0)))
    return v


def _intervals(length: float, cfg: SmootherConfig) -> int:
    q = cfg.size_quantum
    n = max(q, math.ceil(length / cfg.ds / q) * q)
    return min(n, max(q, cfg.max_intervals // q * q))


def _resample(seg: Any, n: int) -> NDArray[np.float64]:
    """Raw segment at ``n + 1`` equally spaced arc lengths: rows x, y, psi, kappa."""
    s = seg.s - seg.s[0]
    su, iu = np.unique(s, return_index=True)
    sg = np.linspace(0.0, float(s[-1]), n + 1)
    rows = (seg.x, seg.y, np.unwrap(seg.psi), seg.kappa)
    return np.vstack([np.interp(sg, su, a[iu]) for a in rows])


def _densify(z: NDArray[np.float64], length: float, d: int, step: float):
    """Path through the nodes ``z`` (rows x, y, psi, kappa), each interval integrated
    in ``m`` sub-steps of its linear curvature (the node poses are kept exactly)."""
    from reachpark.path import Path

    n = z.shape[1] - 1
    h = length / n
    m = max(1, math.ceil(h / step))
    hs = h / m
    xs, ys, ps, ks = [z[0, :1]], [z[1, :1]], [z[2, :1]], [z[3, :1]]
    x, y, p = z[0, :-1].copy(), z[1, :-1].copy(), z[2, :-1].copy()
    for j in range(1, m + 1):
        ka = z[3, :-1] + (z[3, 1:] - z[3, :-1]) * (j - 0.5) / m
        dp = d * hs * ka
        ch = d * hs * (1 - dp**2 / 24)
        x = x + ch * np.cos(p + 0.5 * dp)
        y = y + ch * np.sin(p + 0.5 * dp)
        p = p + dp
        if j == m:
            x, y, p = z[0, 1:], z[1, 1:], z[2, 1:]
        xs.append(x)
        ys.append(y)
        ps.append(p)
        ks.append(z[3, :-1] + (z[3, 1:] - z[3, :-1]) * j / m)
    # interleave: sample (i, j) -> index i * m + j
    X = np.concatenate([xs[0], np.column_stack(xs[1:]).ravel()])
    Y = np.concatenate([ys[0], np.column_stack(ys[1:]).ravel()])
    P = np.concatenate([ps[0], np.column_stack(ps[1:]).ravel()])
    K = np.concatenate([ks[0], np.column_stack(ks[1:]).ravel()])
    s = hs * np.arange(len(X))
    return Path(s, X, Y, P, K, np.full(len(X), d, np.int8))


_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _smooth_segment(
    seg: Any,
    lot: Any,
    vehicle: Any,
    cfg: SmootherConfig,
    *,
    stop_at_end: bool,
    end_curvature: float | None,
    step: float,
    verify_step: float,
    margin: float = 0.0,
) -> tuple[Any | None, dict[str, Any]]:
    """One driving segment smoothed and verified, or None (and why)."""
    from reachpark.planning.verify import verify_path
    from reachpark.vehicle import footprint

    d = int(seg.direction[0])
    length = float(seg.length)
    n = _intervals(length, cfg)
    info: dict[str, Any] = {"intervals": n, "length_m": length}
    l = vehicle.wheelbase
    # IPOPT may cross a bound by its tolerance: keep the hard bound a hair inside
    kmax = math.tan(cfg.steer_fraction * vehicle.max_steer) / l * (1.0 - 1e-6)
    z0 = _resample(seg, n)
    z0[3] = np.clip(z0[3], -kmax, kmax)
    clear = lot.footprint_clearance(z0[:3].T, vehicle) - cfg.clearance_margin
    clear = np.maximum(clear, 1e-4)
    s_mid = (np.arange(n) + 0.5) * length / n
    vel = planned_speed(
        s_mid,
        length,
        cfg.speed_fraction * vehicle.max_speed,
        cfg.accel_fraction * vehicle.max_accel,
        stop_at_end=stop_at_end,
    )
    kn = (-kmax, kmax)
    if end_curvature is not None:
        kj = float(np.clip(end_curvature, -kmax, kmax))
        kn = (kj, kj)
        z0[3, -1] = kj
    corners = footprint(vehicle, np.zeros((1, 3)))[0].T  # (2, 4) in the body frame
    chord = float(np.hypot(*(z0[:2, -1] - z0[:2, 0])))
    values = {
        "start": z0[:3, 0],
        "end": z0[:3, -1],
        "raw": z0[:3],
        "clear": clear[None, :],
        "vel": vel[None, :],
        "k0": [-kmax, kmax],
        "kn": list(kn),
        "kmax": kmax,
        "rate": cfg.rate_fraction * vehicle.max_steer_rate,
        "dir": float(d),
        "l": l,
        "lbound": [max(chord, 0.8 * length), 1.5 * length],
        "corners": corners,
        "ksoft": min(kmax, math.tan(cfg.soft_steer_fraction * vehicle.max_steer) / l),
        "w": [cfg.w_rate, cfg.w_kappa, cfg.w_dev, cfg.w_length, cfg.w_time, cfg.w_excess],
        "smin": cfg.min_speed_scale,
    }
    nlp, built = _get_nlp(n, cfg)
    info["build_s"] = nlp.build_time if built else 0.0
    t0 = time.perf_counter()
    ok, status, z, length_opt = nlp.solve(values, z0, length)
    info["solve_s"] = time.perf_counter() - t0
    info["ipopt_status"] = status
    if not ok or z is None or status not in _OK or not np.all(np.isfinite(z)):
        info["reason"] = f"IPOPT: {status}"
        return None, info
    z[:3, 0], z[:3, -1] = z0[:3, 0], z0[:3, -1]
    z[3] = np.clip(z[3], -kmax, kmax)
    out = _densify(z, length_opt, d, step)
    ver = verify_path(out, lot, vehicle, step=verify_step, margin=margin, clearance=False)
    if not ver.ok:
        info["reason"] = f"verification: {ver.failures[0]}"
        return None, info
    info["length_smoothed_m"] = length_opt
    info["min_speed_scale"] = float(nlp.last_scale.min())
    return out, info


def _junction_segment(
    seg: Any,
    local: Any | None,
    k_end: float,
    lot: Any,
    vehicle: Any,
    cfg: SmootherConfig,
    **kw: Any,
) -> tuple[Any | None, dict[str, Any], Any | None]:
    """The last segment smoothed into the local stage: ``(path, info, rest)``.

    First with its end curvature fixed to ``k_end``; where that fails or must slow
    below ``junction_min_speed_scale`` of the planned speed, together with the first
    ``junction_extension`` metres of ``local`` (``rest`` is then the remainder of
    ``local``, else ``local`` itself); where both fail, without the constraint."""
    out, info = _smooth_segment(seg, lot, vehicle, cfg, end_curvature=k_end, **kw)
    solve_s = info["solve_s"]
    slow = out is not None and info["min_speed_scale"] < cfg.junction_min_speed_scale
    if out is not None and not slow:
        info.update(junction=True, junction_mode="end")
        return out, info, local
    tries: list[str] = [info.get("reason", f"speed scale {info.get('min_speed_scale', 0):.2f}")]
    if local is not None and cfg.junction_extension > 0 and len(local) > 4:
        ls = local.s - local.s[0]
        # keep at least half of the local stage as the clothoid's own
        i = int(np.searchsorted(ls, min(cfg.junction_extension, 0.5 * ls[-1])))
        i = min(max(i, 1), len(local) - 3)
        from reachpark.path import Path

        joined = Path.concatenate([seg, local[slice(0, i + 1)]])
        k_i = float(local.kappa[i])
        ext, e_info = _smooth_segment(joined, lot, vehicle, cfg, end_curvature=k_i, **kw)
        solve_s += e_info["solve_s"]
        if ext is not None:
            e_info.update(
                junction=True,
                junction_mode="extended",
                junction_extension_m=float(ls[i]),
                solve_s=solve_s,
            )
            return ext, e_info, local[slice(i, len(local))]
        tries.append(e_info["reason"])
    if slow:  # met, slowly: still better than a steering jump
        info.update(junction=True, junction_mode="end", solve_s=solve_s)
        return out, info, local
    out, info = _smooth_segment(seg, lot, vehicle, cfg, end_curvature=None, **kw)
    info.update(
        junction=False,
        junction_mode="none",
        junction_reason="; ".join(tries),
        solve_s=solve_s + info["solve_s"],
    )
    return out, info, local


def smooth_global_stage(
    path: Any,
    lot: Any,
    vehicle: Any,
    config: SmootherConfig | None = None,
    *,
    end_curvature: float | None = None,
    end_direction: int | None = None,
    local: Any | None = None,
    step: float = 0.05,
    verify_step: float = 0.05,
    margin: float = 0.0,
) -> SmoothingResult:
    """Smooth every driving segment of a global-stage path (see the module docstring).

    Parameters
    ----------
    path : Path
        The raw path (Hybrid A*'s, cusps repeated).
    lot : Lot
        Restricted areas (exact footprint clearance and verification).
    vehicle : VehicleParams
    config : SmootherConfig, optional
    end_curvature : float, optional
        Curvature the last segment must end with (the local planner's initial
        curvature at the junction); None: free. Applied when ``config.junction`` and
        the car drives through the junction (``end_direction`` equal to the last
        segment's direction); at a cusp the wheels are re-aligned at standstill.
    end_direction : int, optional
        Driving direction of what follows the path: when it equals the last segment's,
        the car does not stop at the path's end (the planned speed does not brake).
    local : Path, optional
        The local stage that follows (``end_curvature`` and ``end_direction`` default
        to its start's). Where the last segment is too short to meet its curvature,
        the junction is moved onto it (``SmoothingResult.local`` is what remains).
    step : float
        Sample spacing of the returned path [m].
    verify_step : float
        Resampling step of the exact-footprint verification [m].
    margin : float
        Safety margin of the footprint in that verification [m].

    Returns
    -------
    SmoothingResult
        Never raises on solver failure: segments that fail keep the raw shape.

    Examples
    --------
    >>> from reachpark.lot import Lot
    >>> from reachpark.path import Path
    >>> from reachpark.vehicle import VehicleParams
    >>> from shapely.geometry import box
    >>> lot = Lot((), box(-10.0, -10.0, 20.0, 10.0))
    >>> s = np.linspace(0.0, 4.0, 81)
    >>> k = np.where(s < 2.0, 0.2, -0.2)   # a curvature jump inside the segment
    >>> psi = np.where(s < 2.0, 0.2 * s, 0.8 - 0.2 * s)
    >>> raw = Path.from_poses(np.column_stack([s, np.zeros_like(s), psi]), 1, k)
    >>> raw = Path(raw.s, *np.array([np.cumsum(np.r_[0, np.cos(psi[:-1]) * 0.05]),
    ...     np.cumsum(np.r_[0, np.sin(psi[:-1]) * 0.05])]), psi, k, raw.direction)
    >>> res = smooth_global_stage(raw, lot, VehicleParams())
    >>> str(res.status), bool(np.abs(np.diff(res.path.kappa)).max() < 0.05)
    ('smoothed', True)
    """
    from reachpark.path import Path

    cfg = config or SmootherConfig()
    t0 = time.perf_counter()
    if not cfg.enabled:
        return SmoothingResult(
            False, SmoothingStatus.DISABLED, "smoothing disabled", path, path, 0.0, {}, local
        )
    if local is not None and len(local):
        end_curvature = float(local.kappa[0]) if end_curvature is None else end_curvature
        end_direction = int(local.direction[0]) if end_direction is None else end_direction
    segs = path.segments()
    parts, infos, rest, n_failed = _smooth_segments(
        segs,
        lot,
        vehicle,
        cfg,
        local=local,
        end_curvature=end_curvature,
        end_direction=end_direction,
        kw=dict(step=step, verify_step=verify_step, margin=margin),
    )
    n_smoothed = sum(f["used"] == "smoothed" for f in infos)
    if not n_smoothed:
        result_path, rest = path, local
    else:
        result_path = Path.concatenate(parts)
        if parts[-1] is segs[-1]:  # the last segment kept its raw shape
            rest = local
    seconds = time.perf_counter() - t0
    status, msg = _outcome(n_smoothed, n_failed, infos)
    ok = status in (SmoothingStatus.SMOOTHED, SmoothingStatus.PARTIAL)
    return SmoothingResult(ok, status, msg, result_path, path, seconds, {"segments": infos}, rest)


def _smooth_segments(
    segs: list[Any],
    lot: Any,
    vehicle: Any,
    cfg: SmootherConfig,
    *,
    local: Any | None,
    end_curvature: float | None,
    end_direction: int | None,
    kw: dict[str, Any],
) -> tuple[list[Any], list[dict[str, Any]], Any | None, int]:
    """Smooth each segment (the last one to the junction's curvature where the car
    drives through it): the parts (raw where smoothing failed), one info per segment
    (``"used"``: ``"raw"`` or ``"smoothed"``), what remains of the local stage and
    the number of segments whose smoothing failed."""
    rest = local
    n_failed = 0
    parts: list[Any] = []
    infos: list[dict[str, Any]] = []
    for i, seg in enumerate(segs):
        last = i == len(segs) - 1
        d = int(seg.direction[0])
        if len(seg) < 3 or seg.length < cfg.min_length:
            parts.append(seg)
            infos.append({"used": "raw", "reason": "shorter than min_length"})
            continue
        # the junction constraint holds where the car drives through it; at a cusp
        # the wheels are re-aligned at standstill anyway
        k_end = end_curvature if (last and cfg.junction and end_direction == d) else None
        seg_kw = dict(stop_at_end=not (last and end_direction == d), **kw)
        if k_end is None:
            out, info = _smooth_segment(seg, lot, vehicle, cfg, end_curvature=None, **seg_kw)
        else:
            out, info, rest = _junction_segment(seg, local, k_end, lot, vehicle, cfg, **seg_kw)
        if out is None:
            n_failed += 1
            parts.append(seg)
            info["used"] = "raw"
            log.info("smoother: segment %d keeps its raw shape: %s", i, info["reason"])
        else:
            parts.append(out)
            info["used"] = "smoothed"
        infos.append(info)
    return parts, infos, rest, n_failed


def _outcome(
    n_smoothed: int, n_failed: int, infos: list[dict[str, Any]]
) -> tuple[SmoothingStatus, str]:
    """Status and message of the smoothing from the segments' counts and infos."""
    if n_smoothed and not n_failed:
        return SmoothingStatus.SMOOTHED, f"{n_smoothed} segment(s) smoothed"
    if n_smoothed:
        return SmoothingStatus.PARTIAL, f"{n_smoothed} segment(s) smoothed, {n_failed} kept raw"
    reasons = [f["reason"] for f in infos if f.get("reason")]
    return SmoothingStatus.RAW, "raw path used: " + (
        "; ".join(reasons[:2]) if reasons else "nothing to smooth"
    )
