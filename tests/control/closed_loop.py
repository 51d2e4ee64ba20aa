"""A small closed loop for the lateral controllers, independent of the tracking loop.

References are straights and circular arcs (forward or reverse), whose tracking errors
have closed forms; the plant is the kinematic bicycle of the rear axle (exact arcs per
step) with the steering actuator of :class:`reachpark.vehicle.VehicleParams`
(first-order lag, rate and angle limits), driven at a constant speed and stepped at
``ts``; the controller is
called every ``controller.dt`` and its command held in between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reachpark.control.feedforward import SegmentReference
from reachpark.control.lateral import LateralRequest, Preview
from reachpark.vehicle import VehicleParams

__all__ = ["Arc", "LoopLog", "request_at", "run_loop"]


@dataclass(frozen=True)
class Arc:
    """The reference: from ``start`` (rear-axle pose), ``length`` metres driven in
    ``direction`` at curvature ``kappa`` (0: a straight; the geometric curvature,
    positive turning left when driving forward), at ``speed`` m/s."""

    direction: int = 1
    kappa: float = 0.0
    length: float = 20.0
    speed: float = 0.5
    psi0: float = 0.0
    ds: float = 0.05

    @property
    def start(self) -> tuple[float, float, float]:
        """Start pose: (1, 2) with heading ``psi0``."""
        return (1.0, 2.0, self.psi0)

    def pose(self, s):
        """Plan pose at arc length ``s`` (exact)."""
        x0, y0, p0 = self.start
        s = np.asarray(s, dtype=float)
        psi = p0 + self.direction * self.kappa * s
        if self.kappa == 0.0:
            return (
                x0 + self.direction * s * math.cos(p0),
                y0 + self.direction * s * math.sin(p0),
                psi,
            )
        return (
            x0 + (np.sin(psi) - math.sin(p0)) / self.kappa,
            y0 - (np.cos(psi) - math.cos(p0)) / self.kappa,
            psi,
        )

    def errors(self, x: float, y: float, psi: float) -> tuple[float, float, float]:
        """(arc length, e_lat, e_psi) of a rear-axle pose, in closed form."""
        x0, y0, p0 = self.start
        d, k = self.direction, self.kappa
        if k == 0.0:
            s = d * ((x - x0) * math.cos(p0) + (y - y0) * math.sin(p0))
            e_lat = -(x - x0) * math.sin(p0) + (y - y0) * math.cos(p0)
            return s, e_lat, math.remainder(psi - p0, 2 * math.pi)
        cx, cy = x0 - math.sin(p0) / k, y0 + math.cos(p0) / k
        r = math.hypot(x - cx, y - cy)
        phi = math.atan2(y - cy, x - cx)
        psi_plan = phi + math.copysign(math.pi / 2, k)
        e_psi = math.remainder(psi - psi_plan, 2 * math.pi)
        psi_plan = psi - e_psi
        # arc length from the heading turned since the start (arcs shorter than pi / |kappa|)
        s = math.remainder(psi_plan - p0, 2 * math.pi) / (d * k)
        return s, math.copysign(1.0, k) * (1.0 / abs(k) - r), e_psi

    def reference(self, vehicle: VehicleParams) -> SegmentReference:
        n = round(self.length / self.ds)
        s = np.linspace(0.0, self.length, n + 1)
        x, y, psi = self.pose(s)
        z = np.zeros_like(s)
        delta = np.full_like(s, math.atan(self.kappa * vehicle.wheelbase))
        return SegmentReference(
            index=0,
            part=0,
            direction=self.direction,
            path_slice=slice(0, n + 1),
            s=s,
            x=np.asarray(x),
            y=np.asarray(y),
            psi=np.asarray(psi),
            kappa=np.full_like(s, self.kappa),
            e_lat=z,
            e_psi=z.copy(),
            delta=delta,
            steer_rate=z.copy(),
            v=np.full_like(s, self.speed),
            v_cap=np.full_like(s, self.speed),
            t=s / self.speed,
            local_from=None,
            ipopt_status="not run",
            solve_time_s=0.0,
            fallback_used=False,
        )


def request_at(arc, ref, controller, pose, steer, *, t=0.0, v=None, offset=0.0):
    """The controller's request at a pose (closed-form errors, preview along ``arc``)."""
    v = arc.direction * arc.speed if v is None else v
    s, e_lat, e_psi = arc.errors(*pose)
    n = controller.horizon
    sk = s + abs(v) * controller.dt * np.arange(n + 1)
    z = np.zeros(n + 1)
    prev = Preview(
        s=sk,
        v=np.full(n, v),
        kappa=np.interp(sk, ref.s, ref.kappa),
        delta_ff=np.interp(sk, ref.s, ref.delta),
        e_lat_ff=z,
        e_psi_ff=z.copy(),
    )
    return LateralRequest(
        t=t,
        pose=tuple(float(p) for p in pose),
        v=v,
        steer=steer,
        direction=arc.direction,
        s=s,
        e_lat=e_lat,
        e_psi=e_psi,
        reference=ref,
        preview=prev,
        offset=offset,
    )


@dataclass
class LoopLog:
    """Per plant step: time, travelled distance, errors, wheel angle, command."""

    t: np.ndarray
    s: np.ndarray
    e_lat: np.ndarray
    e_psi: np.ndarray
    steer: np.ndarray
    cmd: np.ndarray


def run_loop(
    controller,
    vehicle,
    arc,
    *,
    e_lat0=0.0,
    e_psi0=0.0,
    steer0=None,
    distance=None,
    ts=0.01,
    steer_offset=0.0,
    offset_estimate=0.0,
):
    """Drive ``arc`` from its start displaced by ``e_lat0`` (left of the heading) and
    turned by ``e_psi0``; the wheel starts at ``steer0`` (default: the arc's steering)."""
    ref = arc.reference(vehicle)
    x, y, psi = (float(p) for p in arc.pose(0.0))
    x -= e_lat0 * math.sin(psi)
    y += e_lat0 * math.cos(psi)
    psi += e_psi0
    delta = math.atan(arc.kappa * vehicle.wheelbase) if steer0 is None else steer0
    v = arc.direction * arc.speed
    T, rate, dmax, l = (
        vehicle.steer_time_constant,
        vehicle.max_steer_rate,
        vehicle.max_steer,
        vehicle.wheelbase,
    )
    every = round(controller.dt / ts)
    n = round((distance or arc.length - 2.0) / (arc.speed * ts))
    controller.reset()
    out = {k: np.empty(n) for k in ("t", "s", "e_lat", "e_psi", "steer", "cmd")}
    u = delta
    for k in range(n):
        if k % every == 0:
            req = request_at(
                arc, ref, controller, (x, y, psi), delta, t=k * ts, offset=offset_estimate
            )
            u = controller.command(req).steer
        s, e_lat, e_psi = arc.errors(x, y, psi)
        for key, val in (
            ("t", k * ts),
            ("s", s),
            ("e_lat", e_lat),
            ("e_psi", e_psi),
            ("steer", delta),
            ("cmd", u),
        ):
            out[key][k] = val
        # kinematics: the exact arc of the wheel angle held over the step (so that a car
        # on an arc stays on it), then the actuator
        c = math.tan(delta + steer_offset) / l
        dpsi = ts * v * c
        if abs(dpsi) > 1e-9:
            x += (math.sin(psi + dpsi) - math.sin(psi)) / c
            y -= (math.cos(psi + dpsi) - math.cos(psi)) / c
        else:
            x += ts * v * math.cos(psi + 0.5 * dpsi)
            y += ts * v * math.sin(psi + 0.5 * dpsi)
        psi += dpsi
        r = (u - delta) / T if T > 0 else (u - delta) / ts
        r = min(max(r, -rate), rate)
        delta = min(max(delta + ts * r, -dmax), dmax)
    return LoopLog(**out)
