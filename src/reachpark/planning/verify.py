"""Verification of every plan before it is returned.

Checks, with the *exact* rectangular footprint (grown by the planner's safety margin)
against the exact restricted areas:
collision-free at every sample and between samples (resampled at ``step`` <= 5 cm),
curvature within the steering limit, the final pose within the tolerances, and the last
stage a single reverse maneuver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from reachpark.errors import ConfigError
from reachpark.lot import Lot
from reachpark.path import Path
from reachpark.vehicle import VehicleParams

if TYPE_CHECKING:
    from reachpark.scenario import PlannerConfig, Scenario

__all__ = [
    "Verification",
    "check_plan_scenario",
    "check_same_problem",
    "min_clearance",
    "verify_path",
    "verify_plan",
]


@dataclass(frozen=True)
class Verification:
    """Outcome of :func:`verify_path`.

    Attributes
    ----------
    ok : bool
        Every check passed.
    failures : tuple of str
        One line per failed check.
    min_clearance_m : float
        Smallest exact distance of the footprint to a restricted area along the path.
    n_checked : int
        Number of poses checked.
    """

    ok: bool
    failures: tuple[str, ...] = ()
    min_clearance_m: float = float("nan")
    n_checked: int = 0
    details: dict[str, float] = field(default_factory=dict)


def verify_path(
    path: Path,
    lot: Lot,
    vehicle: VehicleParams,
    *,
    step: float = 0.05,
    goal: tuple[float, float, float] = (0.0, 0.0, 0.0),
    eps_xy: float | None = None,
    eps_psi: float | None = None,
    local_start: int | None = None,
    curvature_tol: float = 1e-6,
    margin: float = 0.0,
    clearance: bool = True,
) -> Verification:
    """Check a path against the lot and the vehicle's limits.

    Parameters
    ----------
    path : Path
        The path to check.
    lot : Lot
        Restricted areas and workspace.
    vehicle : VehicleParams
        Footprint and steering limit.
    step : float
        Resampling step of the collision check [m].
    goal, eps_xy, eps_psi : optional
        Final pose and tolerances (checked when the tolerances are given).
    local_start : int, optional
        Index where the final single reverse maneuver begins (checked when given).
    margin : float
        Safety margin [m] the footprint is grown by on every side (the planners'
        ``safety_margin``).
    clearance : bool
        Compute ``min_clearance_m`` (the exact distance of every footprint of about
        400 evenly spaced poses; NaN when False, for callers that need only the checks).
    """
    failures: list[str] = []
    fine = path.resample(step)
    poses = fine.poses
    stride = _clearance_stride(len(poses))
    if clearance:
        free, clear = lot.footprint_check(poses, vehicle, margin, clearance_stride=stride)
    else:
        free, clear = lot.footprint_free(poses, vehicle, margin), np.empty(0)
    if not free.all():
        bad = poses[~free][0]
        failures.append(
            f"footprint collides with a restricted area at ({bad[0]:.3f}, {bad[1]:.3f}, "
            f"{np.degrees(bad[2]):.1f} deg) ({int((~free).sum())} of {len(poses)} poses)"
        )
    kmax = float(np.max(np.abs(path.kappa))) if len(path) else 0.0
    if kmax > vehicle.max_curvature + curvature_tol:
        failures.append(
            f"curvature {kmax:.4f} 1/m exceeds the steering limit ({vehicle.max_curvature:.4f} 1/m)"
        )
    gaps: NDArray[np.float64] = np.hypot(np.diff(fine.x), np.diff(fine.y))
    if len(gaps) and gaps.max() > step * 1.05 + 1e-9:
        failures.append(f"path has a gap of {gaps.max():.3f} m between samples")
    if eps_xy is not None and eps_psi is not None:
        end = path.end
        dxy = float(np.hypot(end[0] - goal[0], end[1] - goal[1]))
        dpsi = float(abs((end[2] - goal[2] + np.pi) % (2 * np.pi) - np.pi))
        if dxy > eps_xy or dpsi > eps_psi:
            failures.append(
                f"final pose off the goal by {dxy:.4f} m / {dpsi:.4f} rad "
                f"(tolerance {eps_xy} m / {eps_psi:.4f} rad)"
            )
    if local_start is not None:
        local = path.direction[local_start:]
        if len(local) == 0 or np.any(local != -1):
            failures.append("the last stage is not a single reverse maneuver")
    return Verification(
        ok=not failures,
        failures=tuple(failures),
        min_clearance_m=float(clear.min()) if len(clear) else float("nan"),
        n_checked=len(poses),
        details={"max_abs_curvature": kmax},
    )


def _clearance_stride(n: int) -> int:
    """Every how many of ``n`` resampled poses the clearance is measured (about 400)."""
    return max(1, n // 400)


def min_clearance(
    path: Path, lot: Lot, vehicle: VehicleParams, *, step: float = 0.05, margin: float = 0.0
) -> float:
    """The ``min_clearance_m`` :func:`verify_path` gives ``path`` with the same
    ``step`` and ``margin`` (NaN for an empty path), without its checks.

    Examples
    --------
    >>> import numpy as np
    >>> from reachpark.path import Path
    >>> from reachpark.scenario import load_scenario
    >>> sc = load_scenario("7m-bottom")
    >>> xs = np.linspace(6.0, 0.0, 40)
    >>> p = Path.from_poses(np.column_stack([xs, np.zeros(40), np.zeros(40)]), -1)
    >>> lot = sc.build_lot()
    >>> min_clearance(p, lot, sc.vehicle) == verify_path(p, lot, sc.vehicle).min_clearance_m
    True
    """
    poses = path.resample(step).poses
    clear = lot.footprint_clearance(poses[:: _clearance_stride(len(poses))], vehicle, margin)
    return float(clear.min()) if len(clear) else float("nan")


def verify_plan(
    path: Path,
    lot: Lot,
    vehicle: VehicleParams,
    planner: PlannerConfig,
    *,
    local_start: int | None = None,
    clearance: bool = True,
) -> Verification:
    """:func:`verify_path` of a start-to-goal plan with the planner's settings: the
    footprint grown by ``planner.safety_margin``, resampled at ``planner.verify_step``,
    ending at the goal within the local planner's tolerances (``clearance``: as in
    :func:`verify_path`)."""
    return verify_path(
        path,
        lot,
        vehicle,
        step=planner.verify_step,
        margin=planner.safety_margin,
        goal=(0.0, 0.0, 0.0),
        eps_xy=math.hypot(planner.clothoid.eps_y, planner.clothoid.x_stop),
        eps_psi=planner.clothoid.eps_psi,
        local_start=local_start,
        clearance=clearance,
    )


def check_plan_scenario(plan: Any, scenario: Scenario) -> None:
    """Refuse to track ``plan`` in ``scenario`` unless it was planned for the same lot,
    vehicle and goal (in the parking frame, as planned).

    A plan of another lot would be tracked past that lot's obstacles, and one of
    another vehicle with a body and steering limit it was not planned for.

    Raises
    ------
    ConfigError
        The plan is in the world frame (a copy made by ``Plan.in_frame("world")``), or
        its scenario's lot (geometry, goal, origin) or vehicle differ from
        ``scenario``'s.

    Examples
    --------
    >>> from reachpark.scenario import load_scenario
    >>> from types import SimpleNamespace
    >>> a, b = load_scenario("7m-free"), load_scenario("7m-top")
    >>> check_plan_scenario(SimpleNamespace(scenario=a, frame="parking"), a)
    >>> check_plan_scenario(SimpleNamespace(scenario=a, frame="parking"), b)
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: plan: planned for the lot of scenario '7m-free', not the lot...
    """
    if plan.frame != "parking":
        raise ConfigError(
            f"plan: frame = {plan.frame!r}: expected a plan in the parking frame (as "
            "planned; Plan.in_frame('world') copies are for output only)"
        )
    check_same_problem(plan.scenario, scenario, what="plan")


def check_same_problem(own: Scenario, scenario: Scenario, *, what: str = "plan") -> None:
    """Refuse ``own`` (the scenario a plan or a planner was made for) unless its lot
    and vehicle are ``scenario``'s; ``what`` names the argument in the message."""
    for part, mine, theirs in (
        ("lot", own.lot, scenario.lot),
        ("vehicle", own.vehicle, scenario.vehicle),
    ):
        if mine != theirs:
            detail = (
                "its obstacles, slot or goal differ"
                if part == "lot"
                else "its dimensions or steering limits differ"
            )
            verb = "planned" if what == "plan" else "made"
            raise ConfigError(
                f"{what}: {verb} for the {part} of scenario {own.name!r}, not the {part} of "
                f"{scenario.name!r} ({detail}); plan this scenario, or track the {what} in "
                "its own scenario"
            )
