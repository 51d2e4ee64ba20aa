"""Progress along one driving part: the running-index projection of the estimated
pose onto the part's polyline, and the speed demand there."""

from __future__ import annotations

import math

import numpy as np

from reachpark.control.config import ControllerConfig
from reachpark.control.feedforward import SegmentReference
from reachpark.interpolation import interp_scalar
from reachpark.vehicle import VehicleParams

__all__ = ["SegmentTrack", "demand_accel", "speed_demand"]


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
    sg = seg.sl
    vmag = min(interp_scalar(s, sg, seg.v_cap_l), interp_scalar(s, sg, seg.v_prof_l))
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
