"""Closed-loop tracking of a planned path: feedforward + MPC + longitudinal control
against the disturbed plant.

The feedforward (:func:`reachpark.control.compute_feedforward`) cuts the plan into
driving *parts*: its single-direction segments, and, when the car may steer at
standstill, these again where the plan's steering jumps by more than
``FeedforwardConfig.standstill_jump``. The loop then runs, per plant step ``Ts``
(scalar math; the MPC runs every ``MPCConfig.dt / Ts`` plant steps and its command is
held in between, which is exactly the zero-order hold its model assumes; a faster MPC
measured no better, see the benchmark):

* ALIGN (``ControllerConfig.standstill_steering``): before the first part and at every
  cusp or steering jump, the standing car steers, within the rate limit, to the next
  part's initial feedforward steering (less the estimated steering offset); then the
  gear is selected and the part starts;
* DRIVE a part: the measured pose is projected on the part's polyline (a running
  index, never onto another part); the speed demand is the part's profile, on the
  final reverse maneuver the paper's ``v^d = -nu x``, near a part's end at most
  ``k_stop * distance``; the MPC computes the steering command;
* STOP: the car brakes when the distance to go equals its braking distance through the
  powertrain lag (plus ``stop_tolerance``); on the final maneuver when ``x <= x_stop``.

A run ends with status ``"parked"`` (final maneuver completed), ``"timeout"`` (the
simulated duration reached ``PlantConfig.max_duration``), ``"diverged"`` (lateral
error above ``ControllerConfig.max_deviation``) or ``"no_feedforward"``; with a
collision check, a completed run whose trajectory is not free has status
``"collision"``. Failures are data: :func:`track` raises only on invalid arguments.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from reachpark.control.config import ControllerConfig
from reachpark.control.feedforward import Feedforward, SegmentReference, compute_feedforward
from reachpark.control.longitudinal import SpeedController
from reachpark.control.mpc import LateralMPC, OffsetEstimator
from reachpark.errors import ConfigError
from reachpark.path import Path
from reachpark.simulation import metrics as _metrics
from reachpark.simulation.disturbance import DisturbanceConfig, realise
from reachpark.simulation.plant import Plant, PlantConfig
from reachpark.vehicle import VehicleParams

__all__ = ["LOG_COLUMNS", "TrackingResult", "track"]

log = logging.getLogger(__name__)

LOG_COLUMNS: tuple[str, ...] = (
    "t",
    "x",
    "y",
    "psi",
    "v",
    "steer",
    "steer_cmd",
    "direction",
    "x_ref",
    "y_ref",
    "psi_ref",
    "e_lat",
    "e_psi",
)

_DRIVE, _STOP, _ALIGN, _DONE = 0, 1, 2, 3


@dataclass(frozen=True, eq=False)
class TrackingResult:
    """Outcome of one closed-loop run.

    Attributes
    ----------
    success : bool
        True if the car completed the final maneuver (status ``"parked"``).
    status : str
        ``"parked"``, ``"timeout"``, ``"diverged"``, ``"collision"`` or
        ``"no_feedforward"``.
    message : str
    log : dict of ndarray
        Per plant step: the :data:`LOG_COLUMNS` plus ``stage`` (0 global / Hybrid-A*
        stage, 1 local / clothoid stage), ``segment`` (index into
        ``path.segment_slices()``), ``phase`` (0 drive, 1 stop, 2 standstill steering),
        ``v_des``, ``accel_cmd``.
    metrics : dict
        See :func:`reachpark.simulation.metrics.summarize`.
    stats : dict
        Feedforward solve time and status, MPC solve times (``mpc_solve_ms``: every
        step's wall time; median, p99; thread CPU time), failures and the source of
        each applied command, true and estimated steering offset and speed scale,
        wall time.
    feedforward : Feedforward or None
    """

    success: bool
    status: str
    message: str
    log: dict[str, NDArray[np.float64]]
    metrics: dict[str, Any]
    stats: dict[str, Any] = field(default_factory=dict)
    feedforward: Feedforward | None = None

    def log_table(self) -> dict[str, NDArray[np.float64]]:
        """The log's :data:`LOG_COLUMNS`, in exactly that order."""
        return {k: self.log[k] for k in LOG_COLUMNS}

    def to_csv_rows(self) -> list[list[Any]]:
        """Header row (:data:`LOG_COLUMNS`) then one row of floats per plant step."""
        cols = [self.log[k] for k in LOG_COLUMNS]
        rows: list[list[Any]] = [list(LOG_COLUMNS)]
        rows.extend([float(v) for v in r] for r in zip(*cols, strict=True))
        return rows


class _SegTrack:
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


def _speed_demand(
    seg: _SegTrack,
    s: float,
    x_meas: float,
    final: bool,
    cfg: ControllerConfig,
    vehicle: VehicleParams,
) -> tuple[float, bool]:
    """Magnitude of the speed demand and whether the local (nu x) law applies."""
    lon = cfg.longitudinal
    sg = seg.s
    vmag = min(float(np.interp(s, sg, seg.v_cap)), float(np.interp(s, sg, seg.v_prof)))
    local = seg.local_from is not None and s >= seg.local_from
    if local:
        vmag = min(vmag, lon.nu * max(x_meas, 0.0), vehicle.max_speed)
    if not (final and local):
        vmag = min(vmag, lon.k_stop * max(seg.length - s, 0.0))
    return vmag, local


def _demand_accel(
    seg: _SegTrack,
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
    v2, _ = _speed_demand(seg, s + h, x_meas, final, cfg, vehicle)
    a = (v2 * v2 - v_here * v_here) / (2.0 * h)
    if a < 0.0 and v_here > 0.0:
        a *= min(1.0, v_car / v_here)
    return a


def track(
    path: Path,
    *,
    vehicle: VehicleParams,
    controller: ControllerConfig | None = None,
    plant: PlantConfig | None = None,
    disturbance: DisturbanceConfig | None = None,
    seed: int = 0,
    local_start: int | None = None,
    collision_check: Callable[[NDArray[np.float64]], NDArray[np.bool_]] | None = None,
    initial_pose: tuple[float, float, float] | None = None,
    initial_steer: float = 0.0,
) -> TrackingResult:
    """Simulate the closed loop on ``path``.

    Parameters
    ----------
    path : Path
        The plan (rear-axle poses, direction per sample, cusps repeated).
    vehicle : VehicleParams
    controller : ControllerConfig, optional
    plant : PlantConfig, optional
    disturbance : DisturbanceConfig, optional
        Default: the ``"paper"`` profile.
    seed : int
        Seed of every random draw of the run (same seed: same run, bit for bit).
    local_start : int, optional
        Index of the path sample where the final single reverse (clothoid) stage
        begins; None: the whole last segment is the final maneuver if it is reverse.
    collision_check : callable, optional
        ``poses (N, 3) -> bool array`` (True = free), applied to the driven trajectory.
    initial_pose : tuple, optional
        Start pose of the car (default: the path's first pose).
    initial_steer : float
        Initial wheel angle [rad].

    Returns
    -------
    TrackingResult
    """
    wall0 = time.perf_counter()
    cfg = controller or ControllerConfig()
    pcfg = plant or PlantConfig()
    dcfg = disturbance if disturbance is not None else DisturbanceConfig.profile("paper")
    if not isinstance(path, Path) or len(path) < 2:
        raise ConfigError(f"path = {path!r}: expected a reachpark.path.Path with >= 2 samples")
    if local_start is not None and not 0 <= int(local_start) < len(path):
        raise ConfigError(f"local_start = {local_start!r}: expected an index in [0, {len(path)})")
    ts = pcfg.ts
    ratio = cfg.mpc.dt / ts
    m_every = round(ratio)
    if m_every < 1 or abs(ratio - m_every) > 1e-9 * max(1.0, ratio):
        raise ConfigError(
            f"MPCConfig.dt = {cfg.mpc.dt!r}: expected an integer multiple of PlantConfig.ts "
            f"= {ts!r}"
        )
    lon = cfg.longitudinal
    if not lon.nu * ts < 2.0:
        raise ConfigError(f"LongitudinalConfig.nu = {lon.nu!r}: expected nu < 2 / Ts = {2 / ts}")

    # ------------------------------------------------------------- feedforward
    ff = compute_feedforward(
        path, vehicle, cfg, local_start=local_start, initial_steer=initial_steer
    )
    if not ff.success:
        return TrackingResult(
            False, "no_feedforward", ff.message, {}, {}, {"feedforward_status": ff.status}, ff
        )
    segs = [_SegTrack(r, lon.start_speed) for r in ff.segments]
    n_steps_max = int(math.ceil(pcfg.max_duration / ts))
    dist = realise(dcfg, seed, n_steps_max + 1, ts)
    pose0 = initial_pose if initial_pose is not None else tuple(path.start)
    car = Plant(vehicle, pcfg, dist, pose0, steer=initial_steer)
    mpc = LateralMPC(vehicle, cfg.mpc)
    est = OffsetEstimator(cfg.mpc, vehicle, ts)
    spd = SpeedController(lon, vehicle, ts)
    noise = dist.noise.tolist() if dist.noise is not None else None

    n_h, dt_m = cfg.mpc.horizon, cfg.mpc.dt
    a_pred = cfg.feedforward.accel_margin * vehicle.max_accel
    kk = np.arange(n_h)
    du_max = mpc.du_max
    tau = vehicle.powertrain_tau

    L: dict[str, list[float]] = {
        k: []
        for k in (
            "t",
            "x",
            "y",
            "psi",
            "v",
            "steer",
            "steer_cmd",
            "direction",
            "stage",
            "segment",
            "phase",
            "v_des",
            "accel_cmd",
        )
    }

    # with standstill steering the car first steers (standing) to the first segment's
    # initial feedforward steering: j = -1 is that alignment phase
    j = -1 if cfg.standstill_steering else 0
    seg = segs[0]
    final_j = len(segs) - 1
    phase = _ALIGN if cfg.standstill_steering else _DRIVE
    steer_cmd = car.steer
    gear = seg.d
    status, message = "timeout", f"simulated duration reached {pcfg.max_duration} s"
    align_t0 = 0.0
    stage = 0
    sources = {"mpc": 0, "shifted": 0, "feedforward": 0}
    for k in range(n_steps_max + 1):
        t = k * ts
        # ---- measurement
        if noise is not None:
            nz = noise[k]
            mx, my, mp = car.x + nz[0], car.y + nz[1], car.psi + nz[2]
        else:
            mx, my, mp = car.x, car.y, car.psi
        v_meas, d_meas = car.v, car.steer
        final = j == final_j
        v_des = 0.0
        a_cmd = 0.0
        if phase == _DRIVE:
            s_p, e_lat, psi_p = seg.project(mx, my)
            if abs(e_lat) > cfg.max_deviation:
                status = "diverged"
                message = f"lateral error {e_lat:.3f} m above max_deviation at t = {t:.2f} s"
                _log_step(L, t, car, steer_cmd, gear, stage, seg, phase, v_des, a_cmd)
                break
            vmag, local = _speed_demand(seg, s_p, mx, final, cfg, vehicle)
            stage = 1 if local else 0
            v_des = seg.d * vmag
            # reference acceleration (feedforward of the speed loop)
            if local and vmag >= lon.nu * max(mx, 0.0) - 1e-12:
                a_ff = -lon.nu * v_meas * math.cos(mp)
                a_ref = a_ff
            else:
                # the demand's acceleration d(v^2 / 2)/ds here and a powertrain lag ahead
                # (the acceleration responds tau late, so the demand of tau later is fed
                # forward); braking is scaled by the car's speed over the demand's, so a
                # car below the profile is not braked by it
                va = abs(v_meas)
                a_ref = seg.d * _demand_accel(seg, s_p, va, vmag, mx, final, cfg, vehicle)
                s1 = s_p + va * tau
                v1, _ = _speed_demand(seg, s1, mx, final, cfg, vehicle)
                a_ff = seg.d * _demand_accel(seg, s1, va, v1, mx, final, cfg, vehicle)
            a_cmd = spd.command(v_des, v_meas, a_ff, a_ref)
            # brake when the distance to go is what braking through the powertrain lag
            # needs (about v tau / 2 + v^2 / (2 a_max) from a steady speed)
            va = abs(v_meas)
            if final and local:
                d_brake = lon.stop_tolerance
            else:
                d_brake = max(
                    0.5 * va * tau + va * va / (2.0 * vehicle.max_accel), 0.2 * lon.stop_tolerance
                )
            done = (final and local and mx <= lon.x_stop) or (s_p >= seg.length - d_brake)
            if done:
                phase = _STOP
            elif k % m_every == 0:
                e_psi = math.remainder(mp - psi_p, 2 * math.pi)
                # prediction of the progress along the horizon
                v0 = abs(v_meas)
                vk = np.full(n_h, max(v0, lon.start_speed))
                for _ in range(2):
                    sk = s_p + np.concatenate([[0.0], np.cumsum(vk * dt_m)])
                    cap = np.minimum(
                        np.interp(sk[:-1], seg.s, seg.v_cap), np.interp(sk[:-1], seg.s, seg.v_prof)
                    )
                    if seg.local_from is not None:
                        xk = np.interp(sk[:-1], seg.s, seg.x_path) + (
                            mx - float(np.interp(s_p, seg.s, seg.x_path))
                        )
                        cap = np.where(
                            sk[:-1] >= seg.local_from,
                            np.minimum(cap, lon.nu * np.maximum(xk, 0.0)),
                            cap,
                        )
                    if not (final and local):
                        cap = np.minimum(cap, lon.k_stop * np.maximum(seg.length - sk[:-1], 0.0))
                    vk = np.minimum(cap, v0 + a_pred * (kk + 0.5) * dt_m)
                sk = s_p + np.concatenate([[0.0], np.cumsum(vk * dt_m)])
                r = seg.ref
                res = mpc.step(
                    (e_lat, e_psi, d_meas),
                    seg.d * vk,
                    np.interp(sk, r.s, r.kappa),
                    np.interp(sk, r.s, r.delta),
                    np.interp(sk, r.s, r.e_lat),
                    np.interp(sk, r.s, r.e_psi),
                    offset=est.offset,
                    scale=est.scale,
                )
                sources[res.source] += 1
                steer_cmd = res.u
        if phase == _STOP:
            v_des = 0.0
            # brake firmly; the brakes hold the car at standstill
            a_cmd = -math.copysign(vehicle.max_accel, v_meas) if v_meas != 0.0 else 0.0
            if v_meas == 0.0:
                if final and not cfg.standstill_steering:
                    status, message = "parked", f"final maneuver completed at t = {t:.2f} s"
                    phase = _DONE
                elif cfg.standstill_steering:  # at the goal: straighten the wheels
                    phase = _ALIGN
                    align_t0 = t
                else:
                    j, seg = _next(j, segs)
                    gear = seg.d
                    phase = _DRIVE
                    mpc.reset()
                    spd.reset()
                    est.restart_window(mp)
        if phase == _ALIGN:
            target = (0.0 if final else float(segs[j + 1].ref.delta[0])) - est.offset
            target = min(max(target, -mpc.dmax), mpc.dmax)
            steer_cmd = d_meas + min(max(target - d_meas, -du_max), du_max)
            aligned = (
                abs(d_meas - target) <= cfg.align_tolerance or t - align_t0 > cfg.align_timeout
            )
            if aligned and final:
                status, message = (
                    "parked",
                    f"final maneuver completed, wheels straight at t = {t:.2f} s",
                )
                phase = _DONE
            elif aligned:
                j, seg = _next(j, segs)
                gear = seg.d
                phase = _DRIVE
                mpc.reset()
                spd.reset()
                est.restart_window(mp)
        _log_step(L, t, car, steer_cmd, gear, stage, seg, phase, v_des, a_cmd)
        if phase == _DONE:
            break
        est.update(mp, v_meas, d_meas)
        car.step(steer_cmd, a_cmd, gear)

    # ------------------------------------------------------------- evaluation
    logs = {k: np.asarray(v, dtype=float) for k, v in L.items()}
    err = _metrics.tracking_errors(
        logs["x"], logs["y"], logs["psi"], path, logs["segment"].astype(int)
    )
    logs.update(err)
    coll_free: bool | None = None
    if collision_check is not None:
        poses = np.column_stack([logs["x"], logs["y"], logs["psi"]])
        free = np.asarray(collision_check(poses), dtype=bool)
        coll_free = bool(np.all(free))
        if status == "parked" and not coll_free:
            status = "collision"
            message = f"trajectory not collision-free at {int(np.count_nonzero(~free))} samples"
    wall = time.perf_counter() - wall0
    mets = _metrics.summarize(
        t=logs["t"],
        x=logs["x"],
        y=logs["y"],
        psi=logs["psi"],
        v=logs["v"],
        steer=logs["steer"],
        e_lat=logs["e_lat"],
        e_psi=logs["e_psi"],
        stage=logs["stage"],
        collision_free=coll_free,
        solve_ms=mpc.solve_ms,
        mpc_failures=mpc.failures,
        wall_s=wall,
        path=path,
        wheelbase=vehicle.wheelbase,
    )
    ms = np.asarray(mpc.solve_ms)
    stats = {
        "feedforward_status": ff.status,
        "feedforward_message": ff.message,
        "feedforward_fallback": ff.fallback_used,
        "feedforward_solve_s": ff.solve_time_s,
        "feedforward_ipopt": [s.ipopt_status for s in ff.segments],
        "mpc_steps": len(ms),
        "mpc_solve_ms": ms,
        "mpc_solve_ms_median": float(np.median(ms)) if ms.size else math.nan,
        "mpc_solve_ms_p99": float(np.percentile(ms, 99)) if ms.size else math.nan,
        "mpc_cpu_ms_median": float(np.median(mpc.solve_cpu_ms)) if ms.size else math.nan,
        "mpc_cpu_ms_p99": float(np.percentile(mpc.solve_cpu_ms, 99)) if ms.size else math.nan,
        "mpc_failures": mpc.failures,
        "mpc_sources": sources,
        "steer_offset_true": dist.steer_offset,
        "steer_offset_est": est.offset,
        "speed_scale_true": dist.speed_scale,
        "speed_scale_est": est.scale,
        "disturbance": dcfg.name,
        "seed": seed,
        "wall_s": wall,
    }
    return TrackingResult(status == "parked", status, message, logs, mets, stats, ff)


def _next(j: int, segs: list[_SegTrack]) -> tuple[int, _SegTrack]:
    return j + 1, segs[j + 1]


def _log_step(
    L: dict[str, list[float]],
    t: float,
    car: Plant,
    steer_cmd: float,
    gear: int,
    stage: int,
    seg: _SegTrack,
    phase: int,
    v_des: float,
    a_cmd: float,
) -> None:
    L["t"].append(t)
    L["x"].append(car.x)
    L["y"].append(car.y)
    L["psi"].append(car.psi)
    L["v"].append(car.v)
    L["steer"].append(car.steer)
    L["steer_cmd"].append(steer_cmd)
    L["direction"].append(gear)
    L["stage"].append(stage)
    L["segment"].append(seg.ref.index)
    L["phase"].append(phase)
    L["v_des"].append(v_des)
    L["accel_cmd"].append(a_cmd)
