"""The final stop of a run, as the tracking loop drives it from the wheel odometry.

On the final part (with wheel ticks and ``controller.longitudinal.observer_everywhere``,
the default: on every part, where the speed loop reads :attr:`FinalStop.v` too) the
loop hands its odometry to :class:`FinalStop` every step. With
wheel ticks the wheel's distance and speed come from the
:class:`~reachpark.simulation.wheel_ticks.WheelObserver` while the car drives (the
powertrain model between ticks, set at each tick: the speed loop and the stopping law
see the speed now, not the mean over the last tick interval), from the ticks' own
reading in the other phases; with exact odometry from the odometry itself. The
distance is counted, scale-corrected, into the
:class:`~reachpark.control.longitudinal.StopApproach`, which fixes the stop point in
wheel-distance coordinates, floors the speed demand at the creep speed and says when
to brake.

Examples
--------
Exact odometry, creeping at 5 cm/s towards the plan's end 0.1 m ahead: no brake yet;
6.6 mm before it the brakes come on (the braking distance through the powertrain lag
from 5 cm/s is 6.7 mm).

>>> from reachpark.control.config import LongitudinalConfig
>>> from reachpark.vehicle import VehicleParams
>>> stop = FinalStop(LongitudinalConfig(), VehicleParams(), 0.01, None)
>>> stop.sense(0.0, (-0.05, 0.0, 0.0), True, 0.0, -1, 0.0)
>>> stop.demand(0.1, 0.01)  # (demand, creeping)
(0.05, True)
>>> stop.must_brake(-1, 0.0, 0.0)
False
>>> stop.sense(0.01, (-0.05, 0.0, -0.0934), True, 0.0, -1, 0.0)
>>> _ = stop.demand(0.0066, 0.0)
>>> stop.must_brake(-1, 0.0, 0.0)
True
"""

from __future__ import annotations

from reachpark.control.config import LongitudinalConfig
from reachpark.control.longitudinal import StopApproach
from reachpark.simulation.wheel_ticks import TickOdometry, WheelObserver
from reachpark.vehicle import VehicleParams

__all__ = ["FinalStop"]


class FinalStop:
    """Wheel distance and speed of the final part, its approach and stopping law.

    Parameters
    ----------
    config : LongitudinalConfig
    vehicle : VehicleParams
        The controller's model of the car.
    ts : float
        Plant step [s].
    ticks : TickOdometry or None
        The car's wheel-tick odometry (None: exact odometry).

    Attributes
    ----------
    approach : StopApproach
        The final stop's approach (new at each :meth:`restart`).
    v : float
        The wheel speed [m/s] (signed) for the speed loop and the stopping law.
    """

    __slots__ = ("_args", "approach", "observer", "ticks", "v")

    def __init__(
        self,
        config: LongitudinalConfig,
        vehicle: VehicleParams,
        ts: float,
        ticks: TickOdometry | None,
    ) -> None:
        self.ticks = ticks
        self._args = (config, vehicle, ts, ticks.resolution if ticks is not None else 0.0)
        self.observer = WheelObserver(ts)
        self.approach = StopApproach(*self._args)
        self.v = 0.0

    def restart(self) -> None:
        """The final part begins (the car stands)."""
        self.approach = StopApproach(*self._args)
        self.observer.reset(0.0, 0.0, self.ticks.edge_count if self.ticks is not None else 0)
        self.v = 0.0

    def sense(
        self,
        t: float,
        odo: tuple[float, float, float],
        driving: bool,
        accel: float,
        gear: int,
        scale: float,
    ) -> None:
        """One step's odometry ``(v, steer, ds)`` at time ``t``; ``driving``: the loop
        is in its DRIVE phase with the speed loop's ``accel`` (its lag model, signed);
        ``scale``: the estimated speed scale error."""
        ticks = self.ticks
        if ticks is None:
            travel, self.v = odo[2], odo[0]
        else:
            obs = self.observer
            s0 = obs.s
            if driving:
                obs.update(accel, ticks, t)
            else:
                obs.reset(s0 + odo[2], odo[0], ticks.edge_count)
            travel, self.v = obs.s - s0, obs.v
        self.approach.advance(gear * travel * (1.0 + scale))

    def demand(self, d_est: float, vmag: float) -> tuple[float, bool]:
        """The speed demand's magnitude given the pose estimate's distance to go
        ``d_est`` and the demand ``vmag`` of the profile and the paper's law, and
        whether the creep speed sets it."""
        stop = self.approach
        stop.locate(d_est)
        v = stop.demand(vmag)
        return v, v > vmag

    def must_brake(self, gear: int, accel: float, scale: float) -> bool:
        """True when the brakes must come on (see
        :meth:`~reachpark.control.longitudinal.StopApproach.must_brake`)."""
        return self.approach.must_brake(abs(self.v), gear * accel, scale)
