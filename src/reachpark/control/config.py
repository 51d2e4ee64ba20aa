"""Configuration of the tracking controller (feedforward, lateral controllers,
longitudinal).

Every tunable of the controller lives here, in frozen validated dataclasses; the
defaults are the values the project's tracking results are reported with. Limits of
the vehicle itself (steering, steering rate, speed, acceleration, lags) come from
:class:`reachpark.vehicle.VehicleParams`; the fields here are *fractions* of them or
controller gains.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar

from reachpark._validate import check_bool, check_in, check_int, check_positive, check_range, fail
from reachpark.config import ParamTable, from_mapping
from reachpark.control.registry import CONTROLLERS, ESTIMATORS

__all__ = [
    "MPC_SOLVERS",
    "ControllerConfig",
    "FeedforwardConfig",
    "LQRConfig",
    "LongitudinalConfig",
    "MPCConfig",
    "PurePursuitConfig",
    "StanleyConfig",
]


def _pos(obj: Any, owner: str, names: tuple[str, ...], *, allow_zero: bool = False) -> None:
    for n in names:
        object.__setattr__(obj, n, check_positive(owner, n, getattr(obj, n), allow_zero=allow_zero))


def _frac(obj: Any, owner: str, names: tuple[str, ...]) -> None:
    for n in names:
        object.__setattr__(obj, n, check_range(owner, n, getattr(obj, n), 0.0, 1.0, lo_open=True))


_bool = check_bool


#: The QP solvers of the MPC (:attr:`MPCConfig.solver`).
MPC_SOLVERS = ("daqp", "osqp")


@dataclass(frozen=True)
class MPCConfig:
    """Linear time-varying MPC on the path-error model, solved with DAQP or OSQP.

    States ``(e_lat, e_psi, delta)`` (lateral error, heading error, actual front-wheel
    angle), input the steering command ``u`` through the actuator's first-order lag.

    Parameters
    ----------
    dt : float
        MPC sample time [s]; must be an integer multiple of the plant step. Default
        0.05 s: at parking speed (<= 1 m/s) the car moves 5 cm per sample, the steering
        lag (0.1 s) is still resolved, and one solve every 5 plant steps keeps a whole
        run far inside its time budget.
    horizon : int
        Number of MPC steps ``N`` (default 25, i.e. 1.25 s or about 1.25 m at 1 m/s).
    q_lat, q_psi, q_steer : float
        Stage weights on the deviation of lateral error [1/m^2], heading error and
        steering [1/rad^2] from the feedforward's values. The heading weight is the
        larger (default 350 against 60): correcting a lateral error costs heading error,
        and the heading target (3 mrad RMSE) is the tighter of the two relative to the
        lateral one (1 cm); measured on the paper's scenarios over seeds 0-19.
    lat_speed_ref : float
        Below this speed [m/s] the lateral weight falls with ``(|v| / lat_speed_ref)^2``:
        at low speed a lateral error can only be removed with a large heading error
        (``e_lat' = v e_psi``), so the MPC stops fighting lateral drift there and keeps
        the heading (default 0.4; 0 disables it: measured worse heading, as constant
        weights do not account for the small steering authority at low speed).
    r_steer : float
        Weight on the command's deviation from the feedforward steering.
    r_rate : float
        Weight on ``(u - delta)^2``, proportional to the actuator's steering rate.
    terminal_weight : float
        Scale of the terminal cost ``x' P x`` with ``P`` from ``control.dlqr`` of the
        model at the speed predicted at the horizon's end (0 disables it).
    terminal_min_speed : float
        Speed floor [m/s] of the model used for the terminal cost (at zero speed the
        error model is not stabilisable).
    steer_margin, rate_margin : float
        Fractions of ``max_steer`` / ``max_steer_rate`` used as HARD constraints.
    solver : {"daqp", "osqp"}
        The QP solver of every step (the same problem either way). ``"daqp"``
        (default): the QP condensed to the ``N`` input moves, solved by DAQP's dual
        active set from the last step's active set shifted by one step
        (:mod:`reachpark.control.mpc_condensed`); exact up to rounding, and its time per
        step does not grow on the steps where ADMM converges slowly. ``"osqp"``: the
        sparse QP with states and inputs as variables, solved by OSQP's ADMM to the
        tolerances ``eps_abs``, ``eps_rel`` (:mod:`reachpark.control.mpc_qp`).
    daqp_iter_limit : int
        DAQP's iteration limit (each iteration adds or removes one constraint of the
        ``3 N``; default 1000). A step that reaches it falls back as a failed solve does.
    eps_abs, eps_rel : float
        OSQP tolerances.
    max_iter : int
        OSQP iteration limit (default 4000). With 400, 27 ("harsh") and 46
        ("mismatch") of the about 470 MPC steps of ``reachpark simulate 7m-bottom
        --seed 3 --disturbance harsh --estimator ekf`` ended at the limit or "solved
        inaccurate" and fell back to the last solved sequence; with 4000, none. A
        converged step needs far fewer iterations, so the limit costs time only on the
        steps that need it.
    polishing : bool
        OSQP solution polishing (the 1.x name of ``polish``).
    check_termination : int
        OSQP: check the termination criteria every this many iterations.
    offset_estimation : bool
        Estimate a constant steering offset (and speed scale error) online with a
        recursive least-squares fit of the measured heading increments, and compensate
        it. A constant wheel misalignment otherwise leaves a steady lateral error.
    offset_window : float
        Length [s] of the heading increment used per estimator update (longer windows
        average out measurement noise).
    offset_forgetting : float
        RLS forgetting factor per update, in (0, 1].
    offset_max : float
        Bound [rad] of the steering offset estimate (also its prior standard deviation).
    scale_max : float
        Bound of the speed scale error estimate (also its prior standard deviation).
    offset_meas_std : float
        Assumed standard deviation [rad] of the unexplained heading increment per
        estimator window (process disturbance and measurement noise).
    steer_dead_time : float
        Nominal transport delay [s] of the steering command (default 0: none). When
        positive, the error state is predicted over it with the commands in flight and
        the problem solved from there (:mod:`reachpark.control.delay`).
    identify_dead_time : bool
        Identify the steering dead time online from the commanded against the measured
        steering angle, starting from ``steer_dead_time``, and predict over the
        estimate (:class:`~reachpark.control.delay.DeadTimeIdentifier`; default True:
        nobody measures the delay of a car's power steering for it).
    max_dead_time : float
        Largest dead time [s] the identification considers (default 0.15 s: the EPS
        delays of the production profile, 0.1 s, plus margin).
    """

    dt: float = 0.05
    horizon: int = 25
    q_lat: float = 60.0
    q_psi: float = 350.0
    q_steer: float = 0.2
    lat_speed_ref: float = 0.4
    r_steer: float = 0.05
    r_rate: float = 0.3
    terminal_weight: float = 1.0
    terminal_min_speed: float = 0.1
    steer_margin: float = 1.0
    rate_margin: float = 1.0
    solver: str = "daqp"
    daqp_iter_limit: int = 1000
    eps_abs: float = 1e-5
    eps_rel: float = 1e-5
    max_iter: int = 4000
    polishing: bool = False
    check_termination: int = 10
    offset_estimation: bool = True
    offset_window: float = 0.5
    offset_forgetting: float = 0.998
    offset_max: float = math.radians(3.0)
    scale_max: float = 0.1
    offset_meas_std: float = 0.002
    steer_dead_time: float = 0.0
    identify_dead_time: bool = True
    max_dead_time: float = 0.15

    def __post_init__(self) -> None:
        o = "MPCConfig"
        _pos(
            self,
            o,
            (
                "dt",
                "eps_abs",
                "eps_rel",
                "terminal_min_speed",
                "offset_window",
                "offset_max",
                "scale_max",
                "offset_meas_std",
            ),
        )
        _pos(
            self,
            o,
            (
                "q_lat",
                "q_psi",
                "q_steer",
                "r_steer",
                "terminal_weight",
                "lat_speed_ref",
                "steer_dead_time",
                "max_dead_time",
            ),
            allow_zero=True,
        )
        _pos(self, o, ("r_rate",))
        _frac(self, o, ("steer_margin", "rate_margin", "offset_forgetting"))
        object.__setattr__(self, "horizon", check_int(o, "horizon", self.horizon, minimum=2))
        object.__setattr__(self, "max_iter", check_int(o, "max_iter", self.max_iter, minimum=1))
        check_in(o, "solver", self.solver, MPC_SOLVERS)
        it = check_int(o, "daqp_iter_limit", self.daqp_iter_limit, minimum=1)
        object.__setattr__(self, "daqp_iter_limit", it)
        object.__setattr__(
            self,
            "check_termination",
            check_int(o, "check_termination", self.check_termination, minimum=0),
        )
        for n in ("polishing", "offset_estimation", "identify_dead_time"):
            object.__setattr__(self, n, _bool(o, n, getattr(self, n)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MPCConfig:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class LQRConfig:
    """Gain-scheduled discrete LQR on the MPC's error model (``controller.type = "lqr"``).

    States ``(e_lat, e_psi, delta)`` as deviations from the feedforward, input the
    steering command through the actuator lag, discretised at ``dt`` (the MPC's model
    at the feedforward steering 0). The gain ``K`` of ``control.dlqr`` is tabulated
    over the speed, per direction, once at construction and interpolated linearly in
    ``|v|``; the command is ``u = delta_ff - offset - K x`` clipped to the limits.
    The defaults are the MPC's weights: the LQR is then the MPC with an infinite
    horizon and no constraints (the stage cost is the same).

    Parameters
    ----------
    dt : float
        Control sample time [s] (default 0.05 s, as the MPC).
    q_lat, q_psi, q_steer : float
        Weights on the lateral [1/m^2] and heading errors and the wheel angle
        [1/rad^2] (defaults 60, 350, 0.2, the MPC's).
    r_steer : float
        Weight on the command's deviation from the feedforward (default 0.05).
    r_rate : float
        Weight on ``(u - delta)^2``, proportional to the actuator's steering rate
        (default 0.3); it enters ``dlqr`` as the cross term ``N``.
    lat_speed_ref : float
        Below this speed [m/s] the lateral weight falls with ``(|v| / lat_speed_ref)^2``,
        as in the MPC (default 0.4; 0 disables it).
    min_speed : float
        Lowest speed [m/s] of the gain table: at standstill the error model is not
        stabilisable; slower speeds use this gain (default 0.1).
    n_speeds : int
        Speeds in the gain table, from ``min_speed`` to ``vehicle.max_speed`` (default
        20: between neighbours the gains differ by a few per cent).
    steer_margin, rate_margin : float
        Fractions of ``max_steer`` / ``max_steer_rate`` the command may use (default 1,
        as the MPC's hard constraints).
    steer_dead_time : float
        Nominal steering dead time [s], predicted over as in the MPC (default 0).
    """

    dt: float = 0.05
    q_lat: float = 60.0
    q_psi: float = 350.0
    q_steer: float = 0.2
    r_steer: float = 0.05
    r_rate: float = 0.3
    lat_speed_ref: float = 0.4
    min_speed: float = 0.1
    n_speeds: int = 20
    steer_margin: float = 1.0
    rate_margin: float = 1.0
    steer_dead_time: float = 0.0

    def __post_init__(self) -> None:
        o = "LQRConfig"
        _pos(self, o, ("dt", "min_speed", "r_rate"))
        _pos(
            self,
            o,
            ("q_lat", "q_psi", "q_steer", "r_steer", "lat_speed_ref", "steer_dead_time"),
            allow_zero=True,
        )
        _frac(self, o, ("steer_margin", "rate_margin"))
        object.__setattr__(self, "n_speeds", check_int(o, "n_speeds", self.n_speeds, minimum=2))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LQRConfig:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class StanleyConfig:
    """Stanley steering (``controller.type = "stanley"``).

    Forward: ``delta = delta_ff - e_psi - atan(k e_f / (v_soft + |v|))`` with ``e_f``
    the front axle's cross-track error from the reference's front-axle path. Reverse,
    the mirrored geometry (heading flipped, the rear axle leads):
    ``delta = delta_ff + e_psi - atan(k_reverse e_lat / (v_soft + |v|))`` with the rear
    axle's cross-track error. Errors are deviations from the feedforward.

    Parameters
    ----------
    dt : float
        Control sample time [s] (default 0.05 s).
    k : float
        Cross-track gain [1/s] forward (default 1.0): the front axle's error decays
        like ``exp(-k s / (v_soft + |v|))`` over the travelled distance ``s``, an
        e-folding distance of 1 m at 0.5 m/s; the rear axle follows it within about
        a wheelbase (its error has a second pole at ``-1 / l`` per metre), so larger
        gains gain little.
    k_reverse : float
        Cross-track gain [1/s] in reverse (default 0.25). With the rear axle as the
        control point the linearised error obeys, per travelled distance,
        ``e'' + e' / l + k e / (l (v_soft + |v|)) = 0``: its poles sum to ``-1 / l``
        whatever the gain (an e-folding distance of at least ``2 l``, 5.3 m), and the
        damping is ``sqrt((v_soft + |v|) / (k l)) / 2``: 0.62 at 0.5 m/s, 0.44 at
        standstill with the defaults (measured overshoot of a lateral step: 9 % at
        0.5 m/s, 15 % at 0.2 m/s). The forward gain would leave 0.31.
    softening_speed : float
        ``v_soft`` [m/s]: keeps the gain finite at standstill (default 0.5).
    feedforward : bool
        Add the feedforward steering (taken one actuator lag ahead); without it the
        law is the classic one and leaves a steady error on arcs (default True).
    steer_margin, rate_margin : float
        Fractions of ``max_steer`` / ``max_steer_rate`` the command may use (default 1).
    """

    dt: float = 0.05
    k: float = 1.0
    k_reverse: float = 0.25
    softening_speed: float = 0.5
    feedforward: bool = True
    steer_margin: float = 1.0
    rate_margin: float = 1.0

    def __post_init__(self) -> None:
        o = "StanleyConfig"
        _pos(self, o, ("dt", "k", "k_reverse", "softening_speed"))
        _frac(self, o, ("steer_margin", "rate_margin"))
        object.__setattr__(self, "feedforward", _bool(o, "feedforward", self.feedforward))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StanleyConfig:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class PurePursuitConfig:
    """Pure pursuit of the rear axle (``controller.type = "pure_pursuit"``).

    The target is where the reference polyline leaves the circle of radius
    ``L = max(min_lookahead, lookahead_gain |v|)`` around the rear axle, ahead along
    the driving direction (past the part's end: on the end's tangent); the arc to it
    has curvature ``2 sin(alpha) / L`` (``alpha`` the target's bearing from the
    heading, flipped in reverse), the steering ``atan`` of that times the wheelbase.
    Linearised on a straight the lateral error obeys, per travelled distance,
    ``e'' + 2 e' / L + 2 e / L^2 = 0``: damping 0.71 whatever ``L``, in both
    directions (the mirrored car is kinematically the same).

    Parameters
    ----------
    dt : float
        Control sample time [s] (default 0.05 s).
    min_lookahead : float
        Smallest look-ahead distance [m] (default 1.0 m: the error decays over about
        ``L``, and the actuator lag, ``|v| T`` = 0.1 m at 1 m/s, stays small
        against it).
    lookahead_gain : float
        ``k_v`` [s]: look-ahead per unit speed (default 1.5 s, so ``L`` = 1 m up to
        0.67 m/s and 1.5 m at 1 m/s; with ``L`` = 1 m at 1 m/s the actuator lag
        raised the overshoot of a lateral step from 4 % to 17 %).
    feedforward : bool
        Replace the pure pursuit curvature of the reference itself (the same law seen
        from the reference pose) by the feedforward's, taken one actuator lag ahead:
        on the reference the command is then the feedforward, off it pure pursuit
        corrects (default True).
    steer_margin, rate_margin : float
        Fractions of ``max_steer`` / ``max_steer_rate`` the command may use (default 1).
    """

    dt: float = 0.05
    min_lookahead: float = 1.0
    lookahead_gain: float = 1.5
    feedforward: bool = True
    steer_margin: float = 1.0
    rate_margin: float = 1.0

    def __post_init__(self) -> None:
        o = "PurePursuitConfig"
        _pos(self, o, ("dt", "min_lookahead"))
        _pos(self, o, ("lookahead_gain",), allow_zero=True)
        _frac(self, o, ("steer_margin", "rate_margin"))
        object.__setattr__(self, "feedforward", _bool(o, "feedforward", self.feedforward))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PurePursuitConfig:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class FeedforwardConfig:
    """Feedforward: a time-parameterised reference that the vehicle can follow.

    Parameters
    ----------
    method : {"ocp", "curvature"}
        ``"ocp"``: spatial optimal control problem per driving segment, solved with
        CasADi/IPOPT. ``"curvature"``: the simple law ``atan(kappa l)`` through a
        rate-limited filter (also the fallback when IPOPT fails).
    steer_margin : float
        Fraction of ``max_steer`` the feedforward may use (default 0.9: the feedback
        keeps 10 % of authority), except where the plan itself asks for more (up to the
        limit): following such a plan needs it.
    rate_margin : float
        Fraction of ``max_steer_rate`` the feedforward may use (default 0.5: with
        smoothed plans the car steers while driving, and the feedback needs the rest;
        0.7 measured 183 MPC fallbacks on the paper's scenarios over seeds 1-10; see
        ``benchmarks/bench_references.py``).
    speed_margin, accel_margin : float
        Fractions of ``max_speed`` and ``max_accel`` of the speed profile (default
        1.0 and 0.45; the powertrain lag and the speed feedback need acceleration
        headroom; higher values measured worse heading tracking, from the larger
        speed-tracking transients).
    ds : float
        Target interval length [m] of the spatial OCP; the number of intervals is
        rounded up to a multiple of ``interval_quantum`` so that few problem
        structures are built (and re-used warm).
    interval_quantum : int
        See ``ds``.
    max_intervals : int
        Upper bound of intervals per segment.
    q_lat, q_psi : float
        OCP weights on lateral [1/m^2] and heading error (both 1000 by default: the
        feedforward's own heading deviation from the plan counts in the tracking
        error).
    r_rate : float
        OCP weight on the steering's arc-length derivative ``(d delta / ds)^2``.
    steer_window : float
        Length [m] over which the path's steering change bounds the speed: the speed is
        at most ``rate_margin * max_steer_rate * steer_window / |delta change|``, so the
        feedforward can follow curvature changes of the plan closely.
    jump_heading_error : float
        Heading-error budget [rad] at a quick change of the plan's steering: a jump of
        ``D`` rad driven at speed ``v`` with the rate ``r`` leaves a heading error of
        about ``D^2 v / (4 l r)``, so the speed there is at most
        ``4 l r jump_heading_error / D^2`` (``D`` measured over ``jump_window``).
    jump_window : float
        Window [m] over which steering jumps are measured.
    standstill_jump : float
        With standstill steering on, a steering jump of the plan larger than this [rad]
        is driven as stop, steer at standstill, go on. Default 0 (off): plans are
        smoothed (:mod:`reachpark.planning.smoother`), so their steering is continuous
        within each driving segment and the car stops only at cusps; a value such as
        0.35 (20 deg) suits raw Hybrid A* paths (``planner.smoother.enabled = false``).
    plan_rate_margin : float
        The speed is also at most ``plan_rate_margin * max_steer_rate / |d delta/ds|``
        with ``delta`` the plan's own steering (:meth:`reachpark.path.Path.steering_support`),
        so the plan, driven at the profile, never asks for more than the car's steering
        rate, even where the feedforward departs from it (default 0.9).
    min_speed : float
        Speed floor [m/s] used only to integrate the time along the profile near
        standstill (the profile itself reaches 0 at cusps).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT tolerance.
    """

    method: str = "ocp"
    steer_margin: float = 0.9
    rate_margin: float = 0.5
    speed_margin: float = 1.0
    accel_margin: float = 0.45
    ds: float = 0.05
    interval_quantum: int = 50
    max_intervals: int = 600
    q_lat: float = 1000.0
    q_psi: float = 1000.0
    r_rate: float = 0.05
    steer_window: float = 0.4
    jump_heading_error: float = 0.01
    jump_window: float = 0.1
    standstill_jump: float = 0.0
    plan_rate_margin: float = 0.9
    min_speed: float = 0.02
    max_iter: int = 300
    tol: float = 1e-7

    def __post_init__(self) -> None:
        o = "FeedforwardConfig"
        check_in(o, "method", self.method, ("ocp", "curvature"))
        _frac(
            self,
            o,
            ("steer_margin", "rate_margin", "speed_margin", "accel_margin", "plan_rate_margin"),
        )
        _pos(
            self, o, ("ds", "steer_window", "min_speed", "tol", "jump_heading_error", "jump_window")
        )
        _pos(self, o, ("standstill_jump",), allow_zero=True)
        _pos(self, o, ("q_lat", "q_psi", "r_rate"), allow_zero=True)
        for n, lo in (("interval_quantum", 2), ("max_intervals", 2), ("max_iter", 1)):
            object.__setattr__(self, n, check_int(o, n, getattr(self, n), minimum=lo))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FeedforwardConfig:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class LongitudinalConfig:
    """Speed reference and speed tracking through the powertrain lag.

    Parameters
    ----------
    nu : float
        Gain [1/s] of the paper's law ``v^d = -nu x`` on the final reverse maneuver;
        must satisfy ``0 < nu < 2 / Ts`` (checked against the plant step). Default 1.5:
        ``nu tau`` (0.45 with the default powertrain lag) keeps the loop well damped.
    stop_tolerance : float
        Distance [m] to a part's end within which it counts as driven (the car brakes
        earlier, at its braking distance through the powertrain lag). Not used by the
        final stop (see ``approach_distance``).
    k_stop : float
        Gain [1/s] of the approach to a segment end: ``|v^d| <= k_stop * distance``.
    start_speed : float
        Speed [m/s] demanded when a segment starts from standstill, before the speed
        profile's ramp takes over.
    creep_speed : float
        Lowest speed [m/s] of the final approach: the paper's ``nu x`` decays towards
        zero, and a car creeping ever slower reaches its stop point late and, with
        wheel ticks, between two ticks its speed reading falls to zero. The car creeps
        at ``max(creep_speed, creep_tick_rate * tick size)`` until the stopping law
        brakes.
    creep_tick_rate : float
        Wheel ticks per second [1/s] at creep speed (with wheel ticks): so the speed is
        measured often (ticks of 2 cm at the default 4/s: 0.08 m/s, of 4 cm: 0.16 m/s).
    approach_distance : float
        Distance to go [m] (along the final part, from the pose estimate) from which on
        the final stop is driven by the wheel odometry: the stop point is fixed in
        wheel-distance coordinates (the mean, over the approach, of the distance
        driven plus the estimated distance to go, the distance scale-corrected by the
        estimated speed scale), the distance to go counts down with the wheel ticks,
        and the car brakes when it equals the braking distance through the powertrain
        lag (:class:`~reachpark.control.longitudinal.StopApproach`).
    observer_everywhere : bool
        With wheel ticks, the speed loop and the braking law read the wheel observer's
        speed (the powertrain model between ticks, set at each tick) on every part, not
        only on the final one; False: the tick-timing speed outside the final part.
    kp, ki, kd : float
        PID gains of the speed loop (acceleration command from the speed error); the
        reference's own acceleration is fed forward.
    ka : float
        Gain of the acceleration feedback (reference minus measured acceleration). With
        the powertrain lag ``tau`` the speed error obeys ``tau e'' + (1 + ka) e' + kp e
        = 0``; the defaults (``kp`` 4, ``ka`` 0.5) give about 3.7 rad/s at damping 0.7
        (the old loop without it: 2.2 rad/s; the car lagged its profile and crept at
        the ends of segments, where the process disturbances act at full strength).
    """

    #: removed parameters and what took their place (:func:`reachpark.config.removed_fields`)
    REMOVED_FIELDS: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "x_stop": "the final stop aims at the plan's end, driven from the wheel "
            "odometry within controller.longitudinal.approach_distance of it"
        }
    )

    nu: float = 1.5
    stop_tolerance: float = 0.01
    k_stop: float = 2.5
    start_speed: float = 0.1
    creep_speed: float = 0.05
    creep_tick_rate: float = 4.0
    approach_distance: float = 0.5
    observer_everywhere: bool = True
    kp: float = 4.0
    ki: float = 0.0
    kd: float = 0.0
    ka: float = 0.5

    def __post_init__(self) -> None:
        o = "LongitudinalConfig"
        _pos(
            self,
            o,
            (
                "nu",
                "stop_tolerance",
                "k_stop",
                "start_speed",
                "creep_speed",
                "approach_distance",
                "kp",
            ),
        )
        _pos(self, o, ("creep_tick_rate",), allow_zero=True)
        _pos(self, o, ("ki", "kd", "ka"), allow_zero=True)
        v = _bool(o, "observer_everywhere", self.observer_everywhere)
        object.__setattr__(self, "observer_everywhere", v)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LongitudinalConfig:
        """Build from a mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)


@dataclass(frozen=True)
class ControllerConfig:
    """The whole tracking controller.

    Parameters
    ----------
    type : str
        The lateral controller, a name registered in
        :data:`reachpark.control.registry.CONTROLLERS` (default ``"mpc"``; a
        controller of one's own once its plugin is loaded, :mod:`reachpark.plugins`).
    params : table
        Free-form parameters of a registered controller of one's own, passed to its
        factory as keyword arguments (``controller.params.k_lat = 0.5``); empty for the
        built-in controllers, whose parameters are the tables below.
    mpc, lqr, stanley, pure_pursuit
        The built-in lateral controllers' parameters (only the one named by ``type`` is
        used).
    feedforward, longitudinal
        Sub-configurations.
    standstill_steering : bool
        At each cusp, after stopping, steer at standstill (within the rate limit) to the
        next segment's initial feedforward steering before moving (default). ``False``
        is the paper's behaviour (no re-alignment of the wheels at gear shifts), which
        the paper names as the cause of its largest deviations.
    align_tolerance : float
        Standstill steering ends when the wheel angle is within this [rad] of its target.
    align_timeout : float
        ... or after this long [s] at standstill.
    max_deviation : float
        Abort the run (status ``"diverged"``) when the lateral error exceeds this [m].
    estimator : str
        Pose the controller acts on, a name of
        :data:`reachpark.control.registry.ESTIMATORS`: ``"none"`` the latest raw pose
        fix (held between fixes), ``"ekf"`` the pose EKF of
        :mod:`reachpark.simulation.estimator` (tuned by ``plant.ekf``), ``"auto"``
        (default) the EKF when the pose fixes are sparse (fewer than one per plant
        step) or late, else the raw fix.

    Examples
    --------
    >>> ControllerConfig(type="lqr").type
    'lqr'
    >>> ControllerConfig(type="mpc", params={"k": 1.0})
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: ControllerConfig.params = {'k': 1.0}: expected an empty table ...
    """

    type: str = "mpc"
    params: ParamTable = field(default_factory=ParamTable)
    mpc: MPCConfig = field(default_factory=MPCConfig)
    lqr: LQRConfig = field(default_factory=LQRConfig)
    stanley: StanleyConfig = field(default_factory=StanleyConfig)
    pure_pursuit: PurePursuitConfig = field(default_factory=PurePursuitConfig)
    feedforward: FeedforwardConfig = field(default_factory=FeedforwardConfig)
    longitudinal: LongitudinalConfig = field(default_factory=LongitudinalConfig)
    standstill_steering: bool = True
    align_tolerance: float = 0.002
    align_timeout: float = 5.0
    max_deviation: float = 1.0
    estimator: str = "auto"

    def __post_init__(self) -> None:
        o = "ControllerConfig"
        check_in(o, "estimator", self.estimator, ESTIMATORS.names())
        check_in(o, "type", self.type, CONTROLLERS.names())
        if not isinstance(self.params, ParamTable):
            if not isinstance(self.params, Mapping):
                raise fail(o, "params", repr(self.params), "a table of parameters")
            object.__setattr__(self, "params", ParamTable(self.params))
        if self.params and self.type in CONTROLLERS.builtins:
            raise fail(
                o,
                "params",
                repr(dict(self.params)),
                f"an empty table for the built-in controller {self.type!r} (its parameters "
                f"are controller.{self.type}.*)",
            )
        for n, t in (
            ("mpc", MPCConfig),
            ("lqr", LQRConfig),
            ("stanley", StanleyConfig),
            ("pure_pursuit", PurePursuitConfig),
            ("feedforward", FeedforwardConfig),
            ("longitudinal", LongitudinalConfig),
        ):
            if not isinstance(getattr(self, n), t):
                raise fail(o, n, repr(getattr(self, n)), f"a {t.__name__}")
        object.__setattr__(
            self, "standstill_steering", _bool(o, "standstill_steering", self.standstill_steering)
        )
        _pos(self, o, ("align_tolerance", "align_timeout", "max_deviation"))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ControllerConfig:
        """Build from a nested mapping (:func:`reachpark.config.from_mapping`)."""
        return from_mapping(cls, data)
