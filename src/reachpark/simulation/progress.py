"""Progress along one driving part: the running-index projection of the estimated
pose onto the part's polyline, the speed demand there, and the predicted progress
over the lateral controller's horizon."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.control.config import ControllerConfig, LongitudinalConfig
from reachpark.control.feedforward import SegmentReference
from reachpark.control.lateral import Preview
from reachpark.interpolation import interp_scalar, interp_scalar_pair
from reachpark.vehicle import VehicleParams

__all__ = ["SegmentTrack", "demand_accel", "horizon_preview", "speed_demand"]


class SegmentTrack:
    """Per-segment reference with a running-index projection (scalar math)."""

    def __init__(self, ref: SegmentReference, v_start: float) -> None:
        self.ref = ref
        self.d = ref.direction
        self.s = ref.s
        self.xs = ref.x.tolist()
        self.ys = ref.y.tolist()
        self.ps = ref.psi.tolist()
        self.sl = ref.s.tolist()
        self.n = len(self.xs)
        self.length = ref.length
        self.local_from = ref.local_from
        self.i = 0
        self.v_prof = np.maximum(ref.v, v_start)
        self.v_cap = ref.v_cap
        self.x_path = ref.x
        # the profiles as lists: read at one arc length several times per plant step
        self.v_prof_l = self.v_prof.tolist()
        self.v_cap_l = ref.v_cap.tolist()

    def project(self, px: float, py: float) -> tuple[float, float, float]:
        """(arc length, lateral error, plan heading) of a point; moves the index."""
        xs, ys, n = self.xs, self.ys, self.n
        i = self.i
        t = 0.0
        dx = dy = 0.0
        for _ in range(64):
            dx = xs[i + 1] - xs[i]
            dy = ys[i + 1] - ys[i]
            l2 = dx * dx + dy * dy or 1e-18
            t = ((px - xs[i]) * dx + (py - ys[i]) * dy) / l2
            if t > 1.0 and i < n - 2:
                i += 1
            elif t < 0.0 and i > 0:
                # step back only if the previous piece is really closer
                i -= 1
                dx2 = xs[i + 1] - xs[i]
                dy2 = ys[i + 1] - ys[i]
                l22 = dx2 * dx2 + dy2 * dy2 or 1e-18
                t2 = ((px - xs[i]) * dx2 + (py - ys[i]) * dy2) / l22
                if t2 > 1.0:
                    i += 1
                    t = 0.0
                    break
            else:
                break
        self.i = i
        tp = min(max(t, 0.0), 1.0)
        pp = self.ps[i] + tp * (self.ps[i + 1] - self.ps[i])
        xr = xs[i] + t * dx
        yr = ys[i] + t * dy
        e_lat = -(px - xr) * math.sin(pp) + (py - yr) * math.cos(pp)
        s = self.sl[i] + t * math.sqrt(dx * dx + dy * dy)
        return s, e_lat, pp


def speed_demand(
    seg: SegmentTrack,
    s: float,
    x_meas: float,
    final: bool,
    cfg: ControllerConfig,
    vehicle: VehicleParams,
) -> tuple[float, bool]:
    """Magnitude of the speed demand and whether the local (nu x) law applies."""
    lon = cfg.longitudinal
    cap, prof = interp_scalar_pair(s, seg.sl, seg.v_cap_l, seg.v_prof_l)
    vmag = min(cap, prof)
    local = seg.local_from is not None and s >= seg.local_from
    if local:
        vmag = min(vmag, lon.nu * max(x_meas, 0.0), vehicle.max_speed)
    if not (final and local):
        vmag = min(vmag, lon.k_stop * max(seg.length - s, 0.0))
    return vmag, local


def demand_accel(
    seg: SegmentTrack,
    s: float,
    v_car: float,
    v_here: float,
    x_meas: float,
    final: bool,
    cfg: ControllerConfig,
    vehicle: VehicleParams,
    h: float = 0.05,
) -> float:
    """Acceleration magnitude ``d(v^2 / 2) / ds`` of the speed demand at ``s`` (braking
    scaled by ``v_car / v_here`` when the car is slower than the demand)."""
    v2, _ = speed_demand(seg, s + h, x_meas, final, cfg, vehicle)
    a = (v2 * v2 - v_here * v_here) / (2.0 * h)
    if a < 0.0 and v_here > 0.0:
        a *= min(1.0, v_car / v_here)
    return a


def horizon_preview(
    seg: SegmentTrack,
    s_p: float,
    v_meas: float,
    mx: float,
    stop_cap: bool,
    lon: LongitudinalConfig,
    kk: np.ndarray,
    dt_m: float,
    a_pred: float,
) -> Preview:
    """The reference over the controller's horizon: the predicted progress (speed
    profile, local law and, with ``stop_cap``, the part end's ``k_stop`` cap, the
    feasible acceleration ``a_pred``) from arc length ``s_p`` at speed ``v_meas`` and
    the plan and feedforward interpolated at it; ``kk = arange(horizon)``, ``dt_m`` the
    controller's step, ``mx`` the estimated x (the local law).

    One compiled pass (:func:`_progress`) does the arithmetic of the numpy expressions
    it replaced, operation for operation, so the preview is the same doubles."""
    n_h = len(kk)
    local = seg.local_from is not None
    x_off = mx - interp_scalar(s_p, seg.sl, seg.xs) if local else 0.0
    par = tuple(
        float(p)
        for p in (
            s_p,
            abs(v_meas),
            lon.start_speed,
            dt_m,
            a_pred,
            seg.local_from if local else 0.0,
            lon.nu,
            lon.k_stop if stop_cap else -1.0,
            seg.length,
            x_off,
        )
    )
    sk, vk = np.empty(n_h + 1), np.empty(n_h)
    _progress(seg.s, seg.v_cap, seg.v_prof, seg.x_path, local, par, sk, vk)
    r = seg.ref
    return Preview(
        s=sk,
        v=seg.d * vk,
        kappa=np.interp(sk, r.s, r.kappa),
        delta_ff=np.interp(sk, r.s, r.delta),
        e_lat_ff=np.interp(sk, r.s, r.e_lat),
        e_psi_ff=np.interp(sk, r.s, r.e_psi),
    )


@njit(cache=True)
def _progress(
    s: NDArray[np.float64],
    v_cap: NDArray[np.float64],
    v_prof: NDArray[np.float64],
    x_path: NDArray[np.float64],
    local: bool,
    par: tuple[float, ...],
    sk: NDArray[np.float64],
    vk: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled (checked against the numpy form in the tests)
    """The predicted speeds ``vk`` per interval and arc lengths ``sk`` of
    :func:`horizon_preview`, in place: two passes of the caps at the arc lengths the
    speeds reach, then the arc lengths of the final speeds. ``par = (s_p, |v_meas|,
    start_speed, dt_m, a_pred, local_from, nu, k_stop (negative: no stop cap), length,
    mx - x_plan(s_p))``."""
    s_p, v0, v_start, dt_m, a_pred, s_loc, nu, k_stop, length, x_off = par
    n_h = vk.shape[0]
    vk[:] = max(v0, v_start)
    for _ in range(2):
        sk[0] = s_p + 0.0
        acc = 0.0
        for k in range(n_h):
            acc += vk[k] * dt_m
            sk[k + 1] = s_p + acc
        at = sk[:-1]
        cap = np.minimum(np.interp(at, s, v_cap), np.interp(at, s, v_prof))
        if local:
            xk = np.interp(at, s, x_path) + x_off
            cap = np.where(at >= s_loc, np.minimum(cap, nu * np.maximum(xk, 0.0)), cap)
        if k_stop >= 0.0:
            cap = np.minimum(cap, k_stop * np.maximum(length - at, 0.0))
        for k in range(n_h):
            vk[k] = min(cap[k], v0 + a_pred * (k + 0.5) * dt_m)
    acc = 0.0
    sk[0] = s_p + 0.0
    for k in range(n_h):
        acc += vk[k] * dt_m
        sk[k + 1] = s_p + acc
