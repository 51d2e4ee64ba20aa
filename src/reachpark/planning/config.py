"""Configuration of the planning stages: plain, frozen, validated dataclasses.

This module imports no numerics (no numba kernels, casadi, shapely), so that loading a
scenario stays cheap; the algorithm modules import their configuration from here (and
re-export it under its former names).

Examples
--------
>>> from reachpark.planning.config import BodyModel, ClothoidConfig, HybridAStarConfig
>>> ClothoidConfig().law_gains
(6.0, 12.0, 0.3)
>>> HybridAStarConfig(body="circles2").body is BodyModel.CIRCLES2
True
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from enum import StrEnum
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, ClassVar

from reachpark._validate import check_finite, check_in, check_int, check_positive, check_range
from reachpark.errors import ConfigError
from reachpark.registry import Registry

if TYPE_CHECKING:
    from reachpark.vehicle import VehicleParams

__all__ = [
    "BODY_MODELS",
    "CURVATURE_LAWS",
    "FALLBACKS",
    "SELECTION_MODES",
    "BodyModel",
    "ClothoidConfig",
    "HybridAStarConfig",
    "ReachableConfig",
    "SelectionConfig",
    "SmootherConfig",
    "parse_body",
]


class BodyModel(StrEnum):
    """Body model of a collision test."""

    EXACT = "exact"
    CIRCLES2 = "circles2"
    CIRCLES3 = "circles3"
    CIRCLES4 = "circles4"
    CIRCLES6 = "circles6"
    CIRCLES8 = "circles8"

    @property
    def n_circles(self) -> int:
        """Number of circles of a circle cover (0 for the exact footprint)."""
        return 0 if self is BodyModel.EXACT else int(self.value.removeprefix("circles"))


#: The body models by name (``planner.reachable.body``, ``planner.hybrid_astar.body``,
#: the CLI's ``--body``); built in only.
BODY_MODELS: Registry[BodyModel] = Registry(
    "body model", "planner.reachable.body", builtins={m.value: m for m in BodyModel}
)


def parse_body(owner: str, value: Any) -> BodyModel:
    """``value`` as a :class:`BodyModel`, or a :class:`ConfigError` naming ``owner.body``."""
    check_in(owner, "body", value, tuple(m.value for m in BodyModel))
    return BodyModel(value)


#: Gains ``(a, b)`` of the curvature law ``kappa = (a X psi - b y) / X**2`` by name.
#: ``"paper"``: the cubic ``y = c2 X^2 + c3 X^3`` (paper eq. (5)); ``"quartic"``: the
#: polynomial ``y = c3 X^3 + c4 X^4`` with zero curvature at the (virtual) goal.
CURVATURE_LAWS: dict[str, tuple[float, float]] = {"paper": (4.0, 6.0), "quartic": (6.0, 12.0)}


@dataclass(frozen=True)
class ClothoidConfig:
    """Parameters of the local planner and of its rollouts.

    Parameters
    ----------
    towing_distance : float
        Virtual towing distance ``d`` [m]. Default 0.02 m: the heading residual at the
        goal (about ``2 c2 d``) stays well inside ``eps_psi``, so S_r is bounded by the
        planner's real limits (saturation) rather than by the residual, and the set
        computed with the coarse step agrees with the paper's time-stepped rollouts on
        more than 99 % of the grid (0.05 m: 98.6 %; see tests/planning/test_reachable.py).
    eps_y : float
        Lateral tolerance at the goal ``epsilon_y`` [m]. Default 0.02 m.
    eps_psi : float
        Heading tolerance at the goal ``epsilon_psi`` [rad]. Default 0.5 deg, chosen with
        ``d`` (roughly ``eps_psi >= 2 |c2| d``) and below the 0.01 rad final-error target.
    x_stop : float
        The rollout stops at ``x <= x_stop`` [m] (the paper's ``while x > 0`` never ends
        with ``v = -nu x``). Default 0.005 m.
    step : float
        Arc-length step of the geometric rollout [m], for reachable sets and plans
        alike: a plan's local path is exactly the rollout the set tested, so every
        pose of S_cfr gives a local path that passes verification. Default 0.05 m: the
        curvature is constant over a step, and at 0.1 m these steps made the plan's
        own steering, driven at the planned speed, ask up to 0.77 rad/s near the goal
        (limit 0.5); at 0.05 m at most 0.35 rad/s on the paper's scenarios, for 1.7x
        the set's computing time (``tests/control/test_feedforward.py``).
    plan_step : float
        Sample spacing of a plan's local path along those arcs [m] (default 0.02 m).
    max_length : float
        Step budget as a travelled length [m]; a rollout that has not reached
        ``x <= x_stop`` by then fails.
    ts, nu : float
        Sampling time [s] and gain ``nu`` [1/s] of the paper's time-stepped rollout
        ``v = -nu x``; ``0 < nu Ts < 2`` is required (``|1 - nu Ts| < 1``).
    law : {"quartic", "paper"}
        Curvature law (:data:`CURVATURE_LAWS`). ``"paper"`` fits the cubic of the
        paper: its curvature at the goal is ``2 c2 != 0``, so the car parks with its
        wheels turned (up to 20 deg on the paper's scenarios). ``"quartic"`` (default)
        fits ``y = c3 X^3 + c4 X^4`` through the goal with zero slope *and* zero
        curvature, ``kappa = (6 X psi - 12 y) / X^2``: the closed loop along ``X``
        is the Euler equation ``X^2 y'' - a X y' + b y = 0`` with solutions ``X^m``,
        ``m^2 - (a + 1) m + b = 0``, i.e. ``m = 2, 3`` for the paper's law and
        ``m = 3, 4`` for the quartic, whose curvature falls linearly to zero at the
        goal. See ``benchmarks/bench_clothoid_laws.py`` for the comparison with a
        longer towing distance and a final straight stretch.
    final_taper : float
        The quartic law's curvature is scaled by ``(x / final_taper)**2`` over the last
        ``final_taper`` metres [m] (default 0.3; 0 switches it off; not applied to the
        paper's law). The law's gain grows as ``1 / X**2``: without the taper,
        millimetre residuals saturate it in the last decimetres and the plan's steering
        flips between the limits there (6m-free: -31.5 to +23.7 deg 0.17 m before the
        goal); with it the wheels run straight into the goal.
    steer_fraction : float
        The planner saturates the steering at this fraction of ``vehicle.max_steer``
        (default 0.85; Hybrid A* plans at 0.9): a reference that asks for the full
        steering limit leaves the tracking feedback nothing to work with, and the final
        reverse is the one part a car cannot leave. At 0.9 the clothoid asks for 0.875 of
        the curvature at the steering limit; a car that turns less than the model (the
        "mismatch" profile: steering gain -5 %, wheelbase +3 %, and a steering offset of
        up to 1.5 deg against the turn) reaches 0.87-0.92 of it at full lock, so it held
        its wheels at the limit for most of the turn and drifted wide (7m-bottom seed
        1007: 85 % of the final reverse at full lock, 11 cm off the plan, into the slot
        wall). At 0.85 (0.816 of it) the car keeps a reserve of 7-13 %, and the six
        paper cases keep their gear shifts (1, 1, 1 / 3, 1, 1 as at 0.9;
        ``reachpark plan CASE``); 0.8 costs two on 7m-top.
    """

    towing_distance: float = 0.02
    eps_y: float = 0.02
    eps_psi: float = math.radians(0.5)
    x_stop: float = 0.005
    step: float = 0.05
    plan_step: float = 0.02
    max_length: float = 30.0
    ts: float = 0.01
    nu: float = 0.5
    steer_fraction: float = 0.85
    law: str = "quartic"
    final_taper: float = 0.3

    @property
    def law_gains(self) -> tuple[float, float, float]:
        """``(a, b, x_t)``: the gains of the curvature law ``kappa = (a X psi - b y) /
        X**2`` and the length ``x_t`` of its final taper (``final_taper``; 0 for the
        paper's law, which has none)."""
        a, b = CURVATURE_LAWS[self.law]
        return a, b, (self.final_taper if self.law != "paper" else 0.0)

    def max_curvature(self, vehicle: VehicleParams) -> float:
        """Saturation of the planner's curvature, ``tan(steer_fraction max_steer) / l``."""
        return math.tan(self.steer_fraction * vehicle.max_steer) / vehicle.wheelbase

    def __post_init__(self) -> None:
        o = "planner.clothoid"
        for name in ("towing_distance", "x_stop"):
            object.__setattr__(
                self, name, check_positive(o, name, getattr(self, name), allow_zero=True)
            )
        object.__setattr__(
            self, "final_taper", check_positive(o, "final_taper", self.final_taper, allow_zero=True)
        )
        for name in ("eps_y", "eps_psi", "step", "plan_step", "max_length", "ts", "nu"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        if self.towing_distance == 0 and self.x_stop == 0:
            raise ConfigError(
                f"{o}.x_stop = 0 with {o}.towing_distance = 0: the curvature law is singular "
                "at x = 0; expected x_stop > 0 or towing_distance > 0"
            )
        if not 0 < self.nu * self.ts < 2:
            raise ConfigError(f"{o}.nu = {self.nu!r}: expected 0 < nu * ts < 2 (ts = {self.ts!r})")
        check_range(o, "step", self.step, 0.0, 1.0, lo_open=True)
        check_range(o, "steer_fraction", self.steer_fraction, 0.0, 1.0, lo_open=True)
        if self.law not in CURVATURE_LAWS:
            raise ConfigError(
                f"{o}.law = {self.law!r}: expected one of {', '.join(map(repr, CURVATURE_LAWS))}"
            )


@dataclass(frozen=True)
class ReachableConfig:
    """Grid and body model of a reachable-set computation.

    Parameters
    ----------
    resolution_x, resolution_y : float
        Grid spacing [m]. Default 0.1 m (paper-like).
    resolution_psi_deg : float
        Heading spacing [deg]. Default 1 deg.
    body : BodyModel or str
        Body model of the collision test: ``"exact"`` (default, the rectangular
        footprint), or a circle cover ``"circles2"`` (the paper's), ``"circles3"``,
        ``"circles4"``, ``"circles6"``, ``"circles8"``.
    safety_margin : float
        The body is grown by this much on every side [m] (default 0.0; use the same
        value as ``planner.hybrid_astar.safety_margin``; plans are verified with it).
    rollout_allowance : float
        Exact body only: extra growth [m] of the body in the set's collision test.
        Default 0.0: a plan's local path is the very rollout the set tested (same exact
        arcs of ``planner.clothoid.step``, only sampled more densely), so no allowance
        is needed (``tests/planning/test_reachable.py``). Every step is also
        checked with the body grown by what it sweeps (:mod:`reachpark.planning.collision`),
        so S_cfr is sound for the continuous motion of the plan's local path. Circle
        covers are checked at the rollout samples, as in the paper's Algorithm 1.
    x_range, y_range : (float, float) or None
        Grid bounds [m]; None = the paper's bounds for a corridor lot
        (x from the slot front + l_vl/2 to the far wall - l_vl/2, y over the corridor).
    psi_range_deg : (float, float)
        Heading bounds [deg]. Default (-90, 90).
    df_resolution : float
        Cell size of the distance field used by the circle test [m].
    """

    resolution_x: float = 0.1
    resolution_y: float = 0.1
    resolution_psi_deg: float = 1.0
    body: BodyModel = BodyModel.EXACT
    safety_margin: float = 0.0
    rollout_allowance: float = 0.0
    x_range: tuple[float, float] | None = None
    y_range: tuple[float, float] | None = None
    psi_range_deg: tuple[float, float] = (-90.0, 90.0)
    df_resolution: float = 0.025

    def __post_init__(self) -> None:
        o = "planner.reachable"
        for name in ("resolution_x", "resolution_y", "resolution_psi_deg", "df_resolution"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        object.__setattr__(self, "body", parse_body(o, self.body))
        for name in ("safety_margin", "rollout_allowance"):
            object.__setattr__(
                self, name, check_positive(o, name, getattr(self, name), allow_zero=True)
            )
        for name in ("x_range", "y_range", "psi_range_deg"):
            r = getattr(self, name)
            if r is not None:
                r = (float(r[0]), float(r[1]))
                if not (math.isfinite(r[0]) and math.isfinite(r[1]) and r[0] <= r[1]):
                    raise ConfigError(
                        f"{o}.{name} = {list(r)!r}: expected [low, high] with low <= high"
                    )
                object.__setattr__(self, name, r)


#: Ways of choosing the end of the global stage (see :class:`SelectionConfig`).
SELECTION_MODES = ("goal_set", "cost_j")

#: Stages that may follow a failed reachable-set stage, by name.
FALLBACKS = ("extended", "direct")


@dataclass(frozen=True)
class SelectionConfig:
    """Where the global stage ends: the mode, the weights of the cost J, the preferred
    heading, and the fallbacks.

    Parameters
    ----------
    mode : {"goal_set", "cost_j"}
        ``"goal_set"`` (default): the global search ends at any pose of S_cfr, at the
        least path cost plus the clothoid stage's cost from there, with ``tie_break``
        times J added; ``"cost_j"``: the paper's rule, the argmin of J is the goal of the
        global search (then the next best, up to ``max_candidates``).
    psi_pref_deg : float
        Preferred heading of the intermediate pose ``psi_pref`` [deg].
    a1, a2, a3, a4 : float
        Weights of J1 (heading change, per rad), J2 and J3 (distances, per m) and J4
        (distance from psi_pref, per rad). The paper weighs J4 most and "tunes the
        weights to match the units"; the defaults do the same.
    max_candidates : int
        How many ranked candidates the pipeline may try before it gives up.
    min_separation : float
        Candidates closer than this to a better-ranked one that failed are skipped
        [m, position distance] (they would fail for the same reason).
    tie_break : float
        ``goal_set`` mode: weight of J in the terminal cost [m per unit of J].
        Default 0.1 (J of 1 counts like 0.1 m of driving).
    fallbacks : tuple of str
        Stages tried in order when the reachable-set stage cannot plan: ``"extended"``
        (S_cfr on a grid reaching ``extended_depth`` further into the slot, a
        two-maneuver final approach) and ``"direct"`` (Hybrid A* straight to the
        goal). Default both; ``[]`` for none.
    extended_depth : float
        How much further into the slot than the paper's grid bounds the ``extended``
        stage's grid reaches [m]. Default 4.0 m.
    """

    mode: str = "goal_set"

    psi_pref_deg: float = 45.0
    a1: float = 0.5
    a2: float = 0.2
    a3: float = 0.2
    a4: float = 2.0
    max_candidates: int = 8
    min_separation: float = 0.3
    tie_break: float = 0.1
    fallbacks: tuple[str, ...] = FALLBACKS
    extended_depth: float = 4.0

    def __post_init__(self) -> None:
        o = "planner.selection"
        check_in(o, "mode", self.mode, SELECTION_MODES)
        fb = tuple(self.fallbacks)
        for f in fb:
            if f not in FALLBACKS:
                raise ConfigError(
                    f"{o}.fallbacks = {list(fb)!r}: {f!r} is not a fallback; expected "
                    f"names among {', '.join(FALLBACKS)}"
                )
        object.__setattr__(self, "fallbacks", fb)
        object.__setattr__(
            self, "tie_break", check_positive(o, "tie_break", self.tie_break, allow_zero=True)
        )
        object.__setattr__(
            self, "extended_depth", check_positive(o, "extended_depth", self.extended_depth)
        )
        object.__setattr__(self, "psi_pref_deg", check_finite(o, "psi_pref_deg", self.psi_pref_deg))
        for name in ("a1", "a2", "a3", "a4", "min_separation"):
            object.__setattr__(
                self, name, check_positive(o, name, getattr(self, name), allow_zero=True)
            )
        object.__setattr__(
            self, "max_candidates", check_int(o, "max_candidates", self.max_candidates, minimum=1)
        )

    @property
    def psi_pref(self) -> float:
        """``psi_pref`` [rad]."""
        return math.radians(self.psi_pref_deg)


@dataclass(frozen=True)
class HybridAStarConfig:
    """Parameters of :class:`HybridAStar` (SI units, radians).

    Parameters
    ----------
    xy_resolution : float
        Cell size of the search grid in x and y [m]; also the cell size of the 2-D
        grid heuristic. Default 0.25 m.
    yaw_resolution : float
        Heading cell size [rad], in (0, pi/2]; rounded so that a whole number of cells
        spans 2 pi. Default 5 deg.
    motion_length : float
        Arc length of one motion primitive [m]. At least the cell diagonal
        ``xy_resolution * sqrt(2)``, so that every primitive leaves its cell.
        Default 0.5 m (1.4 diagonals; at the planner's largest curvature the heading
        changes by 6.7 deg, more than ``yaw_resolution``).
    n_steer : int
        Steering angles per driving direction, odd (0 included), evenly spread over
        ``[-steer_fraction, steer_fraction] * vehicle.max_steer``. Default 5.
    steer_fraction : float
        Share of the steering limit the planner may use, in (0, 1]. Default 0.9: the
        tracking controller needs margin. Reeds-Shepp pieces use the same curvature.
    reverse_cost : float
        Multiplier (>= 1) of the length driven in reverse. Default 1.5.
    direction_change_cost : float
        Cost of each change of driving direction [m]. Default 3.0.
    steer_cost : float
        Cost per metre driven at full (planner) steering, proportional to
        ``|delta| / delta_max`` [m/m]. Default 0.2.
    steer_change_cost : float
        Cost of a change of the steering angle between consecutive primitives, per
        ``delta_max`` of change (``delta_max = steer_fraction * vehicle.max_steer``)
        [m]. Default 0.5.
    heuristic_weight : float
        Weight (>= 1) of the heuristic; above 1 trades optimality for speed.
        Default 1.2: with the exact footprint, 1.5 made the search greedy in tight
        corridors (7 gear shifts on 6m-top in ``cost_j`` mode, 3 with 1.2, in fewer
        expansions; ``benchmarks/bench_planning.py``).
    rs_interval : int
        An analytic Reeds-Shepp expansion is tried every ``rs_interval`` expansions.
        Default 5.
    rs_near_distance : float
        ...and at every expansion whose node is within this Reeds-Shepp distance of the
        goal [m]. Default 5.0.
    rs_max_candidates : int
        Reeds-Shepp words tried (cheapest first) per analytic expansion. Default 10.
    max_expansions : int
        Budget of node expansions per query: the search's stopping rule, counted work,
        so that a query gives the same result at any machine load (status
        ``"expansion_limit"`` when it is spent). Default 20000, which replaced the
        former 1.0 s wall-clock limit with the same plans as before on an idle machine.
        The solved queries use at most 6126 expansions on the paper's six scenarios
        (goal set 5961 and ``cost_j`` 6126 on 6m-top, ``PAPER_METHOD`` 4962, direct
        2031; the one failing query, ``cost_j``'s first candidate on 6m-top, exhausts
        its search space after 19714), 13422 on the built-in TPCAP cases (direct on
        "parallel") and 16571 on the 390 random aisle starts of
        ``benchmarks/bench_planning.py`` (``cost_j``; goal set 5811, direct 7811),
        where 4 of 417 queries spend the budget (``cost_j`` candidates on the 6.0 m
        aisle, each followed by one that plans) (``benchmarks/bench_budgets.py``).
        The direct method has the same budget.
    wall_time_limit_s : float or None
        Optional outer guard on the wall-clock time of one query's search [s] (the
        first call's JIT compilation excluded); None (default) is off. When it fires,
        the query fails with status ``"time_limit"`` and the plan says so (status
        ``"time_limit"``, its message and ``fallback_reasons``); results then depend
        on the machine and its load. The former ``time_limit_s`` is read as this
        parameter (deprecated; it was the default stopping rule, 1.0 s).
    collision_step : float
        Spacing of the collision samples along primitives and Reeds-Shepp pieces [m],
        in (0, 0.1]. Default 0.05.
    path_step : float
        Spacing of the samples of the returned path [m], in (0, 0.05]. Default 0.05
        (equal to ``collision_step``, so that every output sample is a checked pose).
    body : BodyModel or str
        Body model of the search's collision test: ``"exact"`` (default, the
        rectangular footprint) or a circle cover ``"circles2"`` ... ``"circles8"``.
    safety_margin : float
        The body is grown by this much on every side [m] (e.g. for tracking errors);
        the returned path is verified with the same margin. Default 0.0.
    distance_field_resolution : float
        Resolution of the lot's distance field used by the collision test [m].
        Default 0.025.
    verify_footprint : bool
        Check the returned path with the exact rectangular footprint; a violation turns
        the result into a failure with status ``"verification_failed"``. Default True.
    set_shot_offsets : tuple of float
        Goal sets: distances ahead (> 0) and behind (< 0) an expanded node, along its
        heading, at which an analytic Reeds-Shepp shot to the set's pose of closest
        heading is tried [m]. Default (1.0, 2.0, 3.0, -1.0, -2.0).
    set_max_heading_error : float
        Goal sets: largest heading difference between a node and a shot's target
        [rad]. Default 30 deg.
    set_probe_length : float
        Goal sets: at every expansion, arcs of the motion primitives' curvatures are
        driven this far forward and back from the node [m]; on each, the set pose (of
        the nearest grid point, within ``set_probe_heading_tolerance`` of the arc's
        heading) of least estimated cost is the target of an analytic Reeds-Shepp
        shot (not taken when the word ends less than ``motion_length`` after a cusp).
        It finds end poses where the set is a degree or two wide in heading and the
        node turns towards them, which the fixed offsets miss: on 7m-top the plan
        drives forward to such a pose and reverses into the slot, one gear shift
        instead of three (``benchmarks/bench_planning.py``). Default 3.0; 0 disables.
    set_probe_heading_tolerance : float
        Goal sets: largest heading difference between a probe arc and the set pose it
        finds [rad], in [0, pi/2]. Default 3 deg.
    set_patience : int
        Goal sets: expansions after the first end pose found before the best one found
        is taken (the search ends earlier when an end pose reaches the top of the open
        list). Default 300 (1000 gave the same gear shifts on the six scenarios,
        lengths within 0.05 m, in three times the expansions).
    set_direction_change_cost : float
        Goal sets: cost of each change of driving direction [m], the change into the
        reverse final stage after a forward move included. Default 4.0 (more than
        ``direction_change_cost``: on seeded random aisle starts it gave fewer gear
        shifts at about the same path length; ``benchmarks/bench_planning.py``).
    max_rejections : int
        Goal sets: end poses the caller may refuse before the query fails. Default 8.
    set_representatives : int
        Goal sets: representative poses (one per 0.5 m of y and 10 deg of heading with
        the least terminal cost; those closest to the start in Reeds-Shepp distance plus
        terminal cost are kept) to which the Reeds-Shepp part of the heuristic and the
        periodic analytic shots aim. Default 12.
    goal_patience : int
        Goal poses: expansions after the first analytic connection to the goal during
        which the search goes on for a cheaper one (it ends earlier when no open node
        promises less). Default 0: the first connection is taken (the classical
        Hybrid A*). In ``cost_j`` mode a patience of 2000 does find cheaper plans: with
        :data:`reachpark.presets.PAPER_METHOD` it takes 7m-top from 5 gear shifts to 1
        and 6m-bottom from 5 to 3 (``python benchmarks/bench_paper_method.py --tables
        1``).
    """

    xy_resolution: float = 0.25
    yaw_resolution: float = math.radians(5.0)
    motion_length: float = 0.5
    n_steer: int = 5
    steer_fraction: float = 0.9
    reverse_cost: float = 1.5
    direction_change_cost: float = 3.0
    steer_cost: float = 0.2
    steer_change_cost: float = 0.5
    heuristic_weight: float = 1.2
    rs_interval: int = 5
    rs_near_distance: float = 5.0
    rs_max_candidates: int = 10
    max_expansions: int = 20000
    wall_time_limit_s: float | None = None
    collision_step: float = 0.05
    path_step: float = 0.05
    body: BodyModel = BodyModel.EXACT
    safety_margin: float = 0.0
    distance_field_resolution: float = 0.025
    verify_footprint: bool = True
    set_shot_offsets: tuple[float, ...] = (1.0, 2.0, 3.0, -1.0, -2.0)
    set_max_heading_error: float = math.radians(30.0)
    set_probe_length: float = 3.0
    set_probe_heading_tolerance: float = math.radians(3.0)
    set_patience: int = 300
    set_direction_change_cost: float = 4.0
    max_rejections: int = 8
    set_representatives: int = 12
    goal_patience: int = 0

    RENAMED_FIELDS: ClassVar[Mapping[str, str]] = MappingProxyType(
        {"time_limit_s": "wall_time_limit_s"}
    )

    def __post_init__(self) -> None:
        o = "hybrid_astar"

        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        for name in ("xy_resolution", "motion_length", "distance_field_resolution"):
            put(name, check_positive(o, name, getattr(self, name)))
        if self.wall_time_limit_s is not None:
            put(
                "wall_time_limit_s",
                check_positive(o, "wall_time_limit_s", self.wall_time_limit_s),
            )
        put(
            "yaw_resolution",
            check_range(o, "yaw_resolution", self.yaw_resolution, 0.0, math.pi / 2, lo_open=True),
        )
        for name in (
            "direction_change_cost",
            "steer_cost",
            "steer_change_cost",
            "rs_near_distance",
            "safety_margin",
            "set_direction_change_cost",
        ):
            put(name, check_positive(o, name, getattr(self, name), allow_zero=True))
        put(
            "steer_fraction",
            check_range(o, "steer_fraction", self.steer_fraction, 0.0, 1.0, lo_open=True),
        )
        put("reverse_cost", check_range(o, "reverse_cost", self.reverse_cost, 1.0, math.inf))
        put(
            "heuristic_weight",
            check_range(o, "heuristic_weight", self.heuristic_weight, 1.0, math.inf),
        )
        put(
            "collision_step",
            check_range(o, "collision_step", self.collision_step, 0.0, 0.1, lo_open=True),
        )
        put("path_step", check_range(o, "path_step", self.path_step, 0.0, 0.05, lo_open=True))
        put("n_steer", check_int(o, "n_steer", self.n_steer, minimum=3))
        if self.n_steer % 2 == 0:
            raise ConfigError(
                f"{o}.n_steer = {self.n_steer!r}: expected an odd integer (0 steering included)"
            )
        put("rs_interval", check_int(o, "rs_interval", self.rs_interval, minimum=1))
        put(
            "rs_max_candidates",
            check_int(o, "rs_max_candidates", self.rs_max_candidates, minimum=1),
        )
        put("max_expansions", check_int(o, "max_expansions", self.max_expansions, minimum=1))
        put("set_patience", check_int(o, "set_patience", self.set_patience, minimum=0))
        put("goal_patience", check_int(o, "goal_patience", self.goal_patience, minimum=0))
        put("max_rejections", check_int(o, "max_rejections", self.max_rejections, minimum=1))
        put(
            "set_representatives",
            check_int(o, "set_representatives", self.set_representatives, minimum=1),
        )
        put(
            "set_max_heading_error",
            check_range(o, "set_max_heading_error", self.set_max_heading_error, 0.0, math.pi),
        )
        put(
            "set_probe_length",
            check_range(o, "set_probe_length", self.set_probe_length, 0.0, 10.0),
        )
        put(
            "set_probe_heading_tolerance",
            check_range(
                o, "set_probe_heading_tolerance", self.set_probe_heading_tolerance, 0.0, math.pi / 2
            ),
        )
        offs = tuple(float(v) for v in self.set_shot_offsets)
        if not offs or not all(math.isfinite(v) and abs(v) <= 10.0 for v in offs):
            raise ConfigError(
                f"{o}.set_shot_offsets = {list(self.set_shot_offsets)!r}: expected a "
                "non-empty list of distances within +-10 m"
            )
        put("set_shot_offsets", offs)
        put("body", parse_body(o, self.body))
        if not isinstance(self.verify_footprint, bool):
            raise ConfigError(
                f"{o}.verify_footprint = {self.verify_footprint!r}: expected true or false"
            )
        diag = self.xy_resolution * math.sqrt(2.0)
        if self.motion_length < diag:
            raise ConfigError(
                f"{o}.motion_length = {self.motion_length!r}: expected at least the cell "
                f"diagonal xy_resolution * sqrt(2) = {diag:.4f} m"
            )

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True)
class SmootherConfig:
    """Parameters of the global-stage smoother (``planner.smoother``).

    Parameters
    ----------
    enabled : bool
        Smooth the global stage (default True); False keeps Hybrid A*'s raw path.
    ds : float
        Target interval length [m] (default 0.2 m: 40 intervals for an 8 m segment).
    size_quantum : int
        The interval count is rounded up to a multiple of this, so few problem
        structures are built (default 10).
    max_intervals : int
        Upper bound of intervals per segment (default 200).
    min_length : float
        Segments shorter than this [m] keep their raw shape (default 0.3 m).
    steer_fraction, soft_steer_fraction : float
        Hard and soft curvature bounds as fractions of ``max_steer`` (default 1.0 and
        0.9): Hybrid A*'s shortest connections run at its own bound (0.9), and a
        curvature-continuous path through the same end poses generally needs a little
        more somewhere; curvature beyond the soft bound costs ``w_excess``, so the
        plan leaves the tracking feedback its margin wherever it can. A lower soft
        bound makes the problem slow stretches down rather than exceed it.
    rate_fraction : float
        Fraction of ``max_steer_rate`` the curvature rate may ask for at the planned
        speed (default 0.7; the feedforward, with its ``rate_margin``, slows down
        where the path bends faster than it may steer).
    speed_fraction, accel_fraction : float
        Fractions of ``max_speed`` / ``max_accel`` of the planned speed profile
        (default 1.0 / 0.45, the feedforward's margins).
    clearance_margin : float
        Safety distance [m] subtracted from the raw footprint's clearance (default
        0.02 m).
    junction : bool
        Constrain the final curvature of the global stage to the local planner's
        initial curvature (default True).
    junction_extension : float
        Where the last segment cannot meet the local stage's curvature at (at least
        ``junction_min_speed_scale`` of) the planned speed, it is smoothed again
        together with this many metres of the local stage [m] (default 2.0; 0: never):
        the junction moves onto the clothoid, whose remainder is kept (see the module
        docstring).
    junction_min_speed_scale : float
        Slowest speed scale a junction may need before the extension is tried
        (default 0.5).
    w_rate, w_kappa, w_dev, w_length, w_time, w_excess : float
        Cost weights: curvature rate, curvature, deviation from the raw path, length,
        time lost by slowing below the planned speed, curvature beyond the soft bound.
    min_speed_scale : float
        Lowest scale of the planned speed per interval (default 0.05). Where a
        segment must bend faster than the steering rate allows at the planned speed
        (a short segment into the junction), the problem slows that stretch down
        (at the cost ``w_time`` of the time lost) rather than fail.
    max_iter : int
        IPOPT iteration limit (default 150).
    tol : float
        IPOPT tolerance (default 1e-6).
    """

    enabled: bool = True
    ds: float = 0.2
    size_quantum: int = 10
    max_intervals: int = 200
    min_length: float = 0.3
    steer_fraction: float = 1.0
    soft_steer_fraction: float = 0.9
    rate_fraction: float = 0.7
    speed_fraction: float = 1.0
    accel_fraction: float = 0.45
    clearance_margin: float = 0.02
    junction: bool = True
    junction_extension: float = 2.0
    junction_min_speed_scale: float = 0.5
    w_rate: float = 1.0
    w_kappa: float = 0.1
    w_dev: float = 0.1
    w_length: float = 0.01
    w_time: float = 1.0
    w_excess: float = 1000.0
    min_speed_scale: float = 0.05
    max_iter: int = 150
    tol: float = 1e-6

    def __post_init__(self) -> None:
        o = "planner.smoother"
        for name in ("enabled", "junction"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{o}.{name} = {getattr(self, name)!r}: expected True or False")
        for name in ("ds", "min_length", "tol"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        for name in (
            "clearance_margin",
            "junction_extension",
            "w_rate",
            "w_kappa",
            "w_dev",
            "w_length",
            "w_time",
            "w_excess",
        ):
            object.__setattr__(
                self, name, check_positive(o, name, getattr(self, name), allow_zero=True)
            )
        for name in (
            "steer_fraction",
            "soft_steer_fraction",
            "rate_fraction",
            "speed_fraction",
            "accel_fraction",
            "min_speed_scale",
            "junction_min_speed_scale",
        ):
            check_range(o, name, getattr(self, name), 0.0, 1.0, lo_open=True)
        for name, lo in (("size_quantum", 1), ("max_intervals", 2), ("max_iter", 1)):
            object.__setattr__(self, name, check_int(o, name, getattr(self, name), minimum=lo))
