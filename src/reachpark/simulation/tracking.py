"""Closed-loop tracking of a planned path: feedforward, a lateral controller, speed
control, sensors and a pose estimator against the simulated car.

:class:`TrackingLoop` is the stepper (in the style of SciPy's ``OdeSolver``: set up
once, then :meth:`~TrackingLoop.step` until ``running`` is False, then
:meth:`~TrackingLoop.result`); :func:`track` is the convenience that runs it. The
feedforward (:func:`reachpark.control.compute_feedforward`) cuts the plan into driving
*parts*: its single-direction segments, and, when the car may steer at standstill,
these again where the plan's steering jumps by more than
``FeedforwardConfig.standstill_jump``. Per plant step ``Ts`` the loop reads the sensors
(:class:`~reachpark.simulation.sensors.Sensors`: odometry every step, pose fixes at
their own rate and latency), updates the pose estimator
(:mod:`reachpark.simulation.estimator`, ``controller.estimator``), runs the phase it is
in, logs, and steps the plant (:class:`~reachpark.simulation.plant.Plant`):

* ALIGN (``ControllerConfig.standstill_steering``): before the first part and at every
  cusp or steering jump, the standing car steers, within the vehicle's rate limit, to
  the next part's initial feedforward steering (less the estimated steering offset);
  then the gear is selected and the part starts (:meth:`~TrackingLoop.next_part`);
* DRIVE a part: the estimated pose is projected on the part's polyline (a running
  index, never onto another part); the speed demand is the part's profile, on the
  final reverse maneuver the paper's ``v^d = -nu x``, near a part's end at most
  ``k_stop * distance``; every ``dt`` of the lateral controller (its command held in
  between, the zero-order hold an MPC model assumes) the controller gets a
  :class:`~reachpark.control.lateral.LateralRequest` (errors, measured speed and
  steering, the preview over its horizon) and returns the steering command;
* STOP: the car brakes when the distance to go equals its braking distance through the
  powertrain lag (plus ``stop_tolerance``); the final stop from the wheel odometry
  (:mod:`~reachpark.simulation.final_stop`: creep, then brake on the stop point). It
  stands when the wheel speed reads 0 (with wheel ticks: no tick for the sensor's
  ``odometry_timeout`` since the brakes came on).

A run ends with a :class:`~reachpark.simulation.outcome.TrackingStatus`. Only
``"parked"`` is a success: the final maneuver completed and the car stands, at rest,
within ``goal_tolerance`` (:class:`~reachpark.simulation.outcome.GoalTolerance`,
``simulation.goal_tolerance`` of a scenario) of the plan's last pose, and (with a
collision check) the trajectory is free. Otherwise: ``"off_goal"`` / ``"not_at_rest"``
(completed, but not there or not standing; the message has the errors),
``"collision"``, ``"timeout"`` (the simulated duration reached
``PlantConfig.max_duration``), ``"diverged"`` (lateral error above
``ControllerConfig.max_deviation``), ``"controller_failed"`` (a non-finite steering
command) or ``"no_feedforward"``. Failures are data:
:func:`track` raises only on invalid arguments.

Plugging in a controller
------------------------
The lateral controller is any object with the
:class:`~reachpark.control.lateral.LateralController` interface (``dt``, ``horizon``,
``reset()``, ``command(request) -> LateralCommand``). Register a factory under a name
(then ``controller.type = "name"`` selects it in a scenario file) or hand an instance
to :func:`track` / :class:`TrackingLoop` as ``lateral=``. A proportional law on the
errors, on top of the feedforward steering:

>>> import numpy as np
>>> from reachpark.control import ControllerConfig, FeedforwardConfig
>>> from reachpark.control.lateral import LateralCommand
>>> from reachpark.path import Path
>>> from reachpark.simulation import DisturbanceConfig
>>> from reachpark.vehicle import VehicleParams
>>> class PLaw:
...     dt, horizon = 0.05, 0
...     def reset(self):
...         pass
...     def command(self, req):
...         fb = -req.direction * (1.0 * req.e_lat + 2.0 * req.e_psi)
...         return LateralCommand(steer=float(req.preview.delta_ff[0]) + fb, source="p")
>>> s = np.linspace(0.0, 2.0, 41)
>>> path = Path(s, 6.0 - s, 0 * s, 0 * s, 0 * s, -np.ones(41, dtype=int))
>>> cfg = ControllerConfig(feedforward=FeedforwardConfig(method="curvature"))
>>> r = track(path, vehicle=VehicleParams(), controller=cfg, lateral=PLaw(),
...           disturbance=DisturbanceConfig.profile("none"))
>>> str(r.status), r.stats["mpc_sources"]["p"] > 0
('parked', True)

The same loop stepped by hand (e.g. to inspect or perturb the state between steps):

>>> loop = TrackingLoop(path, vehicle=VehicleParams(), controller=cfg, lateral=PLaw(),
...                     disturbance=DisturbanceConfig.profile("none"))
>>> while loop.running:
...     loop.step()
>>> loop.result().success
True
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from reachpark.control.config import ControllerConfig
from reachpark.control.feedforward import compute_feedforward
from reachpark.control.lateral import LateralCommand, LateralController, LateralRequest, Preview
from reachpark.control.longitudinal import SpeedController
from reachpark.control.mpc import OffsetEstimator
from reachpark.control.registry import make_controller
from reachpark.errors import ConfigError
from reachpark.path import Path
from reachpark.simulation import metrics as _metrics
from reachpark.simulation.config import GoalTolerance
from reachpark.simulation.disturbance import DisturbanceConfig, realise
from reachpark.simulation.estimator import PoseEstimator, make_estimator, resolve_estimator
from reachpark.simulation.final_stop import FinalStop
from reachpark.simulation.outcome import COLLISION_FIRST, TrackingStatus, judge_stop
from reachpark.simulation.plant import Plant, PlantConfig
from reachpark.simulation.progress import (
    SegmentTrack,
    demand_accel,
    horizon_preview,
    speed_demand,
)
from reachpark.simulation.result import (
    EXTRA_COLUMNS,
    LOG_COLUMNS,
    Phase,
    TrackingResult,
    loop_metrics,
    piece_errors,
)
from reachpark.simulation.sensors import Sensors
from reachpark.simulation.watch import Action, Watch
from reachpark.vehicle import VehicleParams

__all__ = ["LOG_COLUMNS", "Phase", "TrackingLoop", "TrackingResult", "TrackingStatus", "track"]

log = logging.getLogger(__name__)

_DRIVE, _STOP, _ALIGN, _DONE, _HOLD = (int(p) for p in Phase)
#: The columns of a logged row (TrackingLoop._log_step), in its order.
_COLUMNS = (*LOG_COLUMNS[:8], *EXTRA_COLUMNS)


class TrackingLoop:
    """The closed loop as a stepper: one :meth:`step` per plant step.

    Parameters
    ----------
    path, vehicle, controller, plant, disturbance, seed, local_start, initial_pose,
    initial_steer
        As for :func:`track`.
    lateral : LateralController, optional
        The steering controller; default: ``make_controller(controller.type, vehicle,
        controller)``.
    estimator : PoseEstimator, optional
        Default: the one ``controller.estimator`` names, tuned by ``plant.ekf``.
    car : Plant, optional
        The simulated car (anything with ``x, y, psi, v, steer, odo`` and
        ``step(steer_cmd, accel_cmd, gear)``); default: a :class:`Plant` of the true car
        ``plant.vehicle`` (None: ``vehicle``) with the seeded disturbances.
    goal : tuple of float, optional
        The pose to park at ``(x, y, psi)`` (default: the plan's last pose); the final
        errors are measured from it.
    goal_tolerance : GoalTolerance, optional
        When the stopped car counts as parked (default :class:`GoalTolerance()`).
    watch : Watch, optional
        Perception of objects that appear, the safety monitor and replanning
        (:class:`~reachpark.simulation.watch.Watch`); None: nothing appears.

    Attributes
    ----------
    running : bool
        False once the run has ended (then :meth:`result`).
    status : TrackingStatus or None
        None while running.
    k : int
        Index of the next plant step.
    """

    def __init__(
        self,
        path: Path,
        *,
        vehicle: VehicleParams,
        controller: ControllerConfig | None = None,
        plant: PlantConfig | None = None,
        disturbance: DisturbanceConfig | None = None,
        seed: int = 0,
        local_start: int | None = None,
        initial_pose: tuple[float, float, float] | None = None,
        initial_steer: float = 0.0,
        lateral: LateralController | None = None,
        estimator: PoseEstimator | None = None,
        car: Plant | None = None,
        goal: tuple[float, float, float] | None = None,
        goal_tolerance: GoalTolerance | None = None,
        watch: Watch | None = None,
    ) -> None:
        self._wall0 = time.perf_counter()
        self.watch = watch
        self.cfg = cfg = controller or ControllerConfig()
        self.pcfg = pcfg = plant or PlantConfig()
        self.dcfg = disturbance if disturbance is not None else DisturbanceConfig.profile("mild")
        if not isinstance(path, Path) or len(path) < 2:
            raise ConfigError(f"path = {path!r}: expected a reachpark.path.Path with >= 2 samples")
        if local_start is not None and not 0 <= int(local_start) < len(path):
            raise ConfigError(
                f"local_start = {local_start!r}: expected an index in [0, {len(path)})"
            )
        self.path, self.vehicle, self.seed = path, vehicle, seed
        if goal_tolerance is not None and not isinstance(goal_tolerance, GoalTolerance):
            raise ConfigError(
                f"goal_tolerance = {goal_tolerance!r}: expected a GoalTolerance or None"
            )
        self.goal_tolerance = goal_tolerance or GoalTolerance()
        g = np.asarray(path.end if goal is None else goal, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ConfigError(f"goal = {goal!r}: expected a finite pose (x, y, psi)")
        self.goal: tuple[float, float, float] = (float(g[0]), float(g[1]), float(g[2]))
        self.ts = ts = pcfg.ts
        self.lateral = lateral if lateral is not None else make_controller(cfg.type, vehicle, cfg)
        ratio = self.lateral.dt / ts
        self._every = round(ratio)
        if self._every < 1 or abs(ratio - self._every) > 1e-9 * max(1.0, ratio):
            who = "MPCConfig.dt" if lateral is None and cfg.type == "mpc" else "controller dt"
            raise ConfigError(
                f"{who} = {self.lateral.dt!r}: expected an integer multiple of "
                f"PlantConfig.ts = {ts!r}"
            )
        lon = cfg.longitudinal
        if not lon.nu * ts < 2.0:
            raise ConfigError(
                f"LongitudinalConfig.nu = {lon.nu!r}: expected nu < 2 / Ts = {2 / ts}"
            )
        self.running = True
        self.status: TrackingStatus | None = None
        self.message = ""
        self.k = 0
        self.pose_est: tuple[float, float, float] = (math.nan, math.nan, math.nan)
        self.ff = ff = compute_feedforward(
            path, vehicle, cfg, local_start=local_start, initial_steer=initial_steer
        )
        if not ff.success:
            self._finish(TrackingStatus.NO_FEEDFORWARD, ff.message)
            return
        self._setup(initial_pose, initial_steer, estimator, car)

    def _setup(
        self,
        initial_pose: tuple[float, float, float] | None,
        initial_steer: float,
        estimator: PoseEstimator | None,
        car: Plant | None,
    ) -> None:
        cfg, pcfg, vehicle, ts = self.cfg, self.pcfg, self.vehicle, self.ts
        lon = cfg.longitudinal
        self.segs = [SegmentTrack(r, lon.start_speed) for r in self.ff.segments]
        self._pieces: list[tuple[int, Path]] = [(0, self.path)]
        self._n_max = math.ceil(pcfg.max_duration / ts)
        self.dist = dist = realise(self.dcfg, self.seed, self._n_max + 1, ts)
        pose0 = initial_pose if initial_pose is not None else tuple(self.path.start)
        true_car = pcfg.vehicle if pcfg.vehicle is not None else vehicle
        self.car = car if car is not None else Plant(true_car, pcfg, dist, pose0, initial_steer)
        self.sensors = Sensors(dist, ts)
        dc = self.dcfg
        self.estimator_name = resolve_estimator(cfg.estimator, dc.pose_rate, dc.pose_latency, ts)
        self.estimator = (
            estimator
            if estimator is not None
            else make_estimator(self.estimator_name, vehicle, pcfg.ekf, ts)
        )
        self.offsets = OffsetEstimator(cfg.mpc, vehicle, ts)
        # an estimator with its own offset / scale estimates replaces the RLS fit
        self._own_offsets = hasattr(self.estimator, "offset") and hasattr(self.estimator, "scale")
        self._own_gain = self._own_offsets and hasattr(self.estimator, "gain")
        self.speed = SpeedController(lon, vehicle, ts)
        self.final_stop = FinalStop(lon, vehicle, ts, self.sensors.ticks)
        #: the speed loop reads the wheel observer in every part (wheel ticks on)
        self._observed = self.sensors.ticks is not None and lon.observer_everywhere
        # the loop's own steering at standstill uses the vehicle's limits
        T = vehicle.steer_time_constant
        self._dmax = cfg.mpc.steer_margin * vehicle.max_steer
        rate = cfg.mpc.rate_margin * vehicle.max_steer_rate
        self._du_max = T * rate if T > 1e-9 else rate * ts
        self._a_pred = cfg.feedforward.accel_margin * vehicle.max_accel
        self._kk = np.arange(self.lateral.horizon)
        # one row per plant step (columns _COLUMNS), made arrays by result()
        self._rows: list[tuple[float, ...]] = []
        # with standstill steering the car first steers (standing) to the first part's
        # initial feedforward steering: j = -1 is that alignment phase
        self.j = -1 if cfg.standstill_steering else 0
        self.seg = self.segs[0]
        self._final_j = len(self.segs) - 1
        self.phase = _ALIGN if cfg.standstill_steering else _DRIVE
        self.steer_cmd = self.car.steer
        self.gear = self.seg.d
        self.stage = 0
        self.v_des = self.a_cmd = 0.0
        self._align_t0 = 0.0
        self._stop_t0 = 0.0
        self.sources: dict[str, int] = {"mpc": 0, "shifted": 0, "feedforward": 0}
        self.solve_ms: list[float] = []
        self.cpu_ms: list[float] = []
        self.failures = 0

    # ------------------------------------------------------------------ stepping
    def step(self) -> None:
        """Advance the loop by one plant step (sense, estimate, control, log, move)."""
        if not self.running:
            raise RuntimeError("TrackingLoop.step: the run has ended")
        k, car = self.k, self.car
        t = k * self.ts
        odo = self.sensors.odometry(car)
        fix = self.sensors.pose_fix(k, car)
        est = self.offsets
        mx, my, mp = self.estimator.update(k, odo, fix)
        self.pose_est = (mx, my, mp)
        if self._own_offsets:
            est.offset, est.scale = self.estimator.offset, self.estimator.scale  # type: ignore[attr-defined]
            if self._own_gain:
                est.gain = self.estimator.gain  # type: ignore[attr-defined]
        v_meas, d_meas = odo[0], odo[1]
        if self.j == self._final_j or self._observed:
            # the final stop counts the wheel distance in every phase; with ticks the
            # wheel observer runs in every part
            driving = self.phase == _DRIVE
            self.final_stop.sense(t, odo, driving, self.speed.accel, self.gear, est.scale)
        self.v_des = self.a_cmd = 0.0
        if (
            self.watch is not None
            and self.phase == _DRIVE
            and k % self.watch.config.check_every == 0
            and self.watch.must_stop(t, (mx, my, mp), v_meas, d_meas, self.seg.d, self._ahead())
        ):
            self.phase = _HOLD
        if self.phase == _HOLD:
            self._hold(t, mx, my, mp, v_meas)
        if self.phase == _DRIVE and self._drive(k, t, mx, my, mp, v_meas, d_meas):
            self._log_step(t, mx, my, mp)
            return
        if self.phase == _STOP:
            self._stop(t, mp, v_meas)
        if self.phase == _ALIGN:
            self._align(t, mp, d_meas)
        self._log_step(t, mx, my, mp)
        if self.phase == _DONE:
            self.running = False
            return
        if not self._own_offsets:
            est.update(mp, v_meas, d_meas)
        car.step(self.steer_cmd, self.a_cmd, self.gear)
        self.k = k + 1
        if self.k > self._n_max:
            msg = f"simulated duration reached {self.pcfg.max_duration} s"
            self._finish(TrackingStatus.TIMEOUT, msg)

    def run(self) -> TrackingLoop:
        """Step until the run ends; returns ``self``."""
        while self.running:
            self.step()
        return self

    def _finish(self, status: TrackingStatus, message: str) -> None:
        self.status, self.message, self.running = status, message, False

    def _arrive(self, message: str, t: float) -> None:
        """The final maneuver is done: parked, off the goal or still moving; or a final
        correction from the estimated pose (:meth:`.Watch.at_goal`) when it is too far."""
        if self.watch is not None:
            res = self.watch.at_goal(t, self.pose_est, self.goal)
            if res is not None and self._switch(res, t, self.pose_est[2]):
                return
        car = self.car
        status, where = judge_stop((car.x, car.y, car.psi), self.goal, car.v, self.goal_tolerance)
        self._finish(status, f"{message}: {where}")

    # ------------------------------------------------------------------ phases
    def _drive(
        self, k: int, t: float, mx: float, my: float, mp: float, v_meas: float, d_meas: float
    ) -> bool:
        """DRIVE: speed and steering commands along the part; True if it diverged."""
        cfg, vehicle, seg = self.cfg, self.vehicle, self.seg
        lon = cfg.longitudinal
        final = self.j == self._final_j
        s_p, e_lat, psi_p = seg.project(mx, my)
        if abs(e_lat) > cfg.max_deviation:
            msg = f"lateral error {e_lat:.3f} m above max_deviation at t = {t:.2f} s"
            self._finish(TrackingStatus.DIVERGED, msg)
            return True
        vmag, local = speed_demand(seg, s_p, mx, final, cfg, vehicle)
        self.stage = 1 if local else 0
        scale, fs = self.offsets.scale, self.final_stop
        # the final stop: distance to go from the wheel odometry, creep speed, the
        # speed from the wheel observer
        v_sp, creep = (fs.v if self._observed else v_meas), False
        if final:
            v_sp, (vmag, creep) = fs.v, fs.demand(seg.length - s_p, vmag)
        self.v_des = seg.d * vmag
        tau = vehicle.powertrain_tau
        # reference acceleration (feedforward of the speed loop)
        if creep:
            a_ff = a_ref = 0.0
        elif local and vmag >= lon.nu * max(mx, 0.0) - 1e-12:
            a_ff = -lon.nu * v_sp * math.cos(mp)
            a_ref = a_ff
        else:
            # the demand's acceleration d(v^2 / 2)/ds here and a powertrain lag ahead
            # (the acceleration responds tau late, so the demand of tau later is fed
            # forward); braking is scaled by the car's speed over the demand's, so a
            # car below the profile is not braked by it
            va = abs(v_sp)
            a_ref = seg.d * demand_accel(seg, s_p, va, vmag, mx, final, cfg, vehicle)
            s1 = s_p + va * tau
            v1, _ = speed_demand(seg, s1, mx, final, cfg, vehicle)
            a_ff = seg.d * demand_accel(seg, s1, va, v1, mx, final, cfg, vehicle)
        self.a_cmd = self.speed.command(self.v_des, v_sp, a_ff, a_ref)
        # brake when the distance to go is what braking through the powertrain lag
        # needs (about v tau / 2 + v^2 / (2 a_max) from a steady speed)
        va = abs(v_sp)
        if final:
            brake = fs.must_brake(seg.d, self.speed.accel, scale)
        else:
            d_brake = max(
                0.5 * va * tau + va * va / (2.0 * vehicle.max_accel), 0.2 * lon.stop_tolerance
            )
            brake = s_p >= seg.length - d_brake
        if brake:
            self.phase = _STOP
            self._stop_t0 = t
        elif k % self._every == 0:
            req = LateralRequest(
                t=t,
                pose=(mx, my, mp),
                v=v_meas,
                steer=d_meas,
                direction=seg.d,
                s=s_p,
                e_lat=e_lat,
                e_psi=math.remainder(mp - psi_p, 2 * math.pi),
                reference=seg.ref,
                preview=self._preview(s_p, v_meas, mx, final, local),
                offset=self.offsets.offset,
                scale=self.offsets.scale,
                gain=self.offsets.gain,
            )
            c0 = time.thread_time()
            cmd = self.lateral.command(req)
            self.cpu_ms.append((time.thread_time() - c0) * 1e3)
            self._record(cmd)
            if not math.isfinite(cmd.steer):
                who = type(self.lateral).__name__
                msg = f"{who} returned steering {cmd.steer!r} at t = {t:.2f} s ({cmd.source})"
                self._finish(TrackingStatus.CONTROLLER_FAILED, msg)
                return True
            self.steer_cmd = cmd.steer
        return False

    def _preview(self, s_p: float, v_meas: float, mx: float, final: bool, local: bool) -> Preview:
        """The reference over the controller's horizon (:func:`horizon_preview`)."""
        stop_cap, lon = not (final and local), self.cfg.longitudinal
        return horizon_preview(
            self.seg, s_p, v_meas, mx, stop_cap, lon, self._kk, self.lateral.dt, self._a_pred
        )

    def _record(self, cmd: LateralCommand) -> None:
        self.sources[cmd.source] = self.sources.get(cmd.source, 0) + 1
        self.solve_ms.append(cmd.solve_ms)
        if not cmd.solved:
            self.failures += 1

    def _stop(self, t: float, mp: float, v_meas: float) -> None:
        """STOP: brake firmly; at standstill end the run, align, or start the next part.
        With standstill steering, the car straightens its wheels after the final stop
        (the run ends when they are straight)."""
        self.v_des = 0.0
        # the brakes hold the car at standstill; from wheel ticks, standstill is no tick
        # for the sensor's timeout since the brakes came on (a speed reading of 0 alone
        # may be a car creeping between two ticks)
        amax = self.vehicle.max_accel
        settled = t - self._stop_t0 >= self.sensors.standstill_dwell
        if v_meas != 0.0 or not settled:
            self.a_cmd = -math.copysign(amax, v_meas if v_meas != 0.0 else self.gear)
        else:
            self.a_cmd = 0.0
        if v_meas == 0.0 and settled:
            if self.cfg.standstill_steering:
                self.phase = _ALIGN
                self._align_t0 = t
            elif self.j == self._final_j:
                self.phase = _DONE
                self._arrive(f"final maneuver completed at t = {t:.2f} s", t)
            else:
                self.next_part(mp)

    def _align(self, t: float, mp: float, d_meas: float) -> None:
        """ALIGN: steer at standstill to the next part's initial feedforward steering
        (after the final stop: to straight wheels)."""
        final = self.j == self._final_j
        ref = 0.0 if final else float(self.segs[self.j + 1].ref.delta[0])
        target = ref - self.offsets.offset
        target = min(max(target, -self._dmax), self._dmax)
        du = self._du_max
        self.steer_cmd = d_meas + min(max(target - d_meas, -du), du)
        cfg = self.cfg
        if abs(d_meas - target) <= cfg.align_tolerance or t - self._align_t0 > cfg.align_timeout:
            if final:
                self.phase = _DONE
                self._arrive(f"final maneuver completed, wheels straight at t = {t:.2f} s", t)
            else:
                self.next_part(mp)

    # ------------------------------------------------------------------ objects
    def _ahead(self, speed: float | None = None) -> NDArray[np.float64]:
        """Reference poses of the part from the car's progress over the monitor's
        horizon at ``speed`` (default: the car's), every 0.1 m or so."""
        seg, w = self.seg, self.watch
        v = self.car.v if speed is None else speed
        s0 = seg.sl[seg.i]
        r = seg.ref
        i0, i1 = np.searchsorted(r.s, [s0, s0 + w.monitor.horizon(v)])  # type: ignore[union-attr]
        idx = np.arange(i0, min(i1 + 1, len(r.s)))
        if len(idx) > 2:
            ds = max(float(r.s[idx[-1]] - r.s[idx[0]]) / max(len(idx) - 1, 1), 1e-6)
            idx = idx[:: max(1, int(0.1 / ds))]
        return np.column_stack([r.x[idx], r.y[idx], r.psi[idx]])

    def _hold(self, t: float, mx: float, my: float, mp: float, v_meas: float) -> None:
        """HOLD: stopped for an object: brake to standstill, then drive on when the way
        is clear, switch to a new plan, or end the run blocked."""
        w = self.watch
        self.v_des = 0.0
        if v_meas != 0.0:
            self.a_cmd = w.brake(v_meas)  # type: ignore[union-attr]
            return
        action, res = w.at_standstill(  # type: ignore[union-attr]
            t, (mx, my, mp), self.car.steer, self.seg.d, self._ahead(self.vehicle.max_speed)
        )
        if action == Action.RESUME:
            self.phase = _DRIVE
            self.speed.reset()
            self.lateral.reset()
        elif action == Action.REPLANNED:
            self._switch(res, t, mp)
        elif action == Action.BLOCKED:
            self.phase = _DONE
            self._finish(
                TrackingStatus.BLOCKED,
                f"blocked by {w.reason}: standing since the stop, no plan from here at "  # type: ignore[union-attr]
                f"t = {t:.2f} s ({len(w.replans)} replans)",  # type: ignore[union-attr]
            )

    def _switch(self, res: Any, t: float, mp: float) -> bool:
        """Track ``res.path`` from here on (False: no feedforward, nothing changed)."""
        ff = compute_feedforward(
            res.path, self.vehicle, self.cfg, local_start=res.local_start,
            initial_steer=self.car.steer,
        )
        if not ff.success:
            log.info("replanned path without feedforward (%s): waiting", ff.message)
            return False
        self.path, self.ff = res.path, ff
        self.segs = [SegmentTrack(r, self.cfg.longitudinal.start_speed) for r in ff.segments]
        self._pieces.append((len(self._rows), res.path))
        self._final_j = len(self.segs) - 1
        self.j = -1
        self.seg = self.segs[0]
        self.gear = self.seg.d
        if self.cfg.standstill_steering:
            self.phase = _ALIGN
            self._align_t0 = t
        else:
            self.next_part(mp)
        return True

    def next_part(self, psi: float) -> None:
        """Start the next driving part (gear, resets of the controllers)."""
        self.j += 1
        self.seg = self.segs[self.j]
        self.gear = self.seg.d
        self.phase = _DRIVE
        if self.j == self._final_j or self._observed:
            self.final_stop.restart()
        self.lateral.reset()
        self.speed.reset()
        self.offsets.restart_window(psi)

    def _log_step(self, t: float, mx: float, my: float, mp: float) -> None:
        car = self.car
        self._rows.append(
            (
                t,
                car.x,
                car.y,
                car.psi,
                car.v,
                car.steer,
                self.steer_cmd,
                self.gear,
                self.stage,
                self.seg.ref.index,
                self.phase,
                self.v_des,
                self.a_cmd,
                mx,
                my,
                mp,
            )
        )

    # ------------------------------------------------------------------ result
    def result(
        self, collision_check: Callable[[NDArray[np.float64]], NDArray[np.bool_]] | None = None
    ) -> TrackingResult:
        """The :class:`TrackingResult` of the ended run (errors, metrics, statistics).

        Parameters
        ----------
        collision_check : callable, optional
            ``poses (N, 3) -> bool array`` (True = free), applied to the trajectory.
        """
        if self.running:
            raise RuntimeError("TrackingLoop.result: the run has not ended (call step())")
        if self.status == TrackingStatus.NO_FEEDFORWARD:
            stats = {"feedforward_status": self.ff.status}
            return TrackingResult(False, self.status, self.message, {}, {}, stats, self.ff)
        status, message = self.status, self.message
        cols = np.array(self._rows, dtype=float).reshape(-1, len(_COLUMNS)).T.copy()
        logs = dict(zip(_COLUMNS, cols, strict=True))
        logs.update(piece_errors(logs, self._pieces))
        coll_free: bool | None = None
        if collision_check is not None:
            poses = np.column_stack([logs["x"], logs["y"], logs["psi"]])
            free = np.asarray(collision_check(poses), dtype=bool)
            coll_free = bool(np.all(free))
            if not coll_free and status in COLLISION_FIRST:
                status = TrackingStatus.COLLISION
                message = (
                    f"trajectory not collision-free at {int(np.count_nonzero(~free))} "
                    f"samples; {message}"
                )
        wall = time.perf_counter() - self._wall0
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
            solve_ms=self.solve_ms,
            mpc_failures=self.failures,
            wall_s=wall,
            goal=self.goal,
            path=self.path,
            wheelbase=self.vehicle.wheelbase,
        )
        mets.update(loop_metrics(logs, self.ts))
        mets["max_ref_steer_rate_rad_s"] = max(
            (
                _metrics.max_ref_steer_rate(
                    self.path[part.path_slice],
                    self.vehicle.wheelbase,
                    part.s - part.s[0],
                    part.t,
                )
                for part in self.ff.segments
            ),
            default=0.0,
        )
        if self.watch is not None:
            status, message = self._judge_objects(logs, mets, status, message)
        return TrackingResult(
            success=status == TrackingStatus.PARKED,
            status=TrackingStatus(status),
            message=message,
            log=logs,
            metrics=mets,
            stats=self._stats(wall),
            feedforward=self.ff,
        )

    def _judge_objects(
        self, logs: dict[str, NDArray[np.float64]], mets: dict[str, Any], status: Any, msg: str
    ) -> tuple[Any, str]:
        """The watch's metrics into ``mets``; a run that touched an object collided."""
        mets.update(self.watch.metrics(logs["t"], logs["x"], logs["y"], logs["psi"]))  # type: ignore[union-attr]
        hits = mets["object_contacts"]
        if hits and status in COLLISION_FIRST:
            return TrackingStatus.COLLISION, f"touched an object at {hits} samples; {msg}"
        return status, msg

    def _stats(self, wall: float) -> dict[str, Any]:
        ff, dist = self.ff, self.dist
        ms, cpu = np.asarray(self.solve_ms), np.asarray(self.cpu_ms)
        stats: dict[str, Any] = {
            "feedforward_status": ff.status,
            "feedforward_message": ff.message,
            "feedforward_fallback": ff.fallback_used,
            "feedforward_solve_s": ff.solve_time_s,
            "feedforward_ipopt": [s.ipopt_status for s in ff.segments],
            "controller": self.cfg.type,
            "mpc_steps": len(ms),
            "mpc_solve_ms": ms,
            "mpc_solve_ms_median": float(np.median(ms)) if ms.size else math.nan,
            "mpc_solve_ms_p99": float(np.percentile(ms, 99)) if ms.size else math.nan,
            "mpc_cpu_ms_median": float(np.median(cpu)) if cpu.size else math.nan,
            "mpc_cpu_ms_p99": float(np.percentile(cpu, 99)) if cpu.size else math.nan,
            "mpc_failures": self.failures,
            "mpc_sources": dict(self.sources),
            "steer_offset_true": dist.steer_offset,
            "steer_offset_est": self.offsets.offset,
            "speed_scale_true": dist.speed_scale,
            "speed_scale_est": self.offsets.scale,
            "estimator": self.estimator_name,
            "disturbance": self.dcfg.name,
            "disturbance_scale": self.dcfg.scale,
            "seed": self.seed,
            "wall_s": wall,
        }
        if self.watch is not None:
            stats["stops_for_objects"] = list(self.watch.stops)
            stats["replans"] = list(self.watch.replans)
        for name in ("fixes", "dropped"):
            if hasattr(self.estimator, name):
                stats[f"estimator_{name}"] = getattr(self.estimator, name)
        return stats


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
    lateral: LateralController | None = None,
    estimator: PoseEstimator | None = None,
    goal: tuple[float, float, float] | None = None,
    goal_tolerance: GoalTolerance | None = None,
    watch: Watch | None = None,
) -> TrackingResult:
    """Simulate the closed loop on ``path`` (runs a :class:`TrackingLoop` to its end).

    Parameters
    ----------
    path : Path
        The plan (rear-axle poses, direction per sample, cusps repeated).
    vehicle : VehicleParams
        The controller's nominal vehicle.
    controller : ControllerConfig, optional
    plant : PlantConfig, optional
        Step, duration, the true car (``plant.vehicle``), the EKF's tuning.
    disturbance : DisturbanceConfig, optional
        Default: the ``"mild"`` profile.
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
    lateral : LateralController, optional
        A steering controller object (default: built from ``controller.type``).
    estimator : PoseEstimator, optional
        A pose estimator object (default: the one ``controller.estimator`` names).
    goal : tuple of float, optional
        The pose to park at ``(x, y, psi)`` (default: the plan's last pose); the final
        errors are measured from it.
    goal_tolerance : GoalTolerance, optional
        When the stopped car counts as parked (default :class:`GoalTolerance()`).
    watch : Watch, optional
        Objects that appear, the safety monitor and replanning.

    Returns
    -------
    TrackingResult
    """
    loop = TrackingLoop(
        path,
        vehicle=vehicle,
        controller=controller,
        plant=plant,
        disturbance=disturbance,
        seed=seed,
        local_start=local_start,
        initial_pose=initial_pose,
        initial_steer=initial_steer,
        lateral=lateral,
        estimator=estimator,
        goal=goal,
        goal_tolerance=goal_tolerance,
        watch=watch,
    )
    return loop.run().result(collision_check)
