"""What a closed-loop run ended with: the status, and when a stop counts as parked.

A run that completes its final maneuver has only *stopped*. It is *parked* when the
car stands within :class:`GoalTolerance` of the goal pose and touched nothing; every
other ending has its own :class:`TrackingStatus`, and the message carries the numbers
(:func:`judge_stop`).

Default tolerance: 0.10 m of the rear-axle centre from the goal and 2 deg of heading.
The paper gives no acceptance criterion; ISO 16787:2017 (assisted parking systems,
performance requirements and test procedures) defines the test procedure for the end
position, but its acceptance values were not available to this project, so the
defaults are this project's choice, sized on the paper's geometry (Table I): the 2.9 m
slot leaves 0.505 m on each side of the 1.89 m car; 0.10 m is a fifth of that, and
2 deg turns the 4.325 m body by at most 0.10 m at its far end. Both are dotted
parameters (``simulation.goal_tolerance.position``, ``.heading_deg``, ``.speed``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from reachpark._validate import check_positive
from reachpark.errors import ConfigError

__all__ = ["GoalTolerance", "SimulationConfig", "TrackingStatus", "judge_stop"]


class TrackingStatus(StrEnum):
    """Outcome of a closed-loop run (a ``str``: JSON stays readable).

    Only ``PARKED`` is a success.
    """

    #: at rest within the goal tolerance, no collision
    PARKED = "parked"
    #: the final maneuver completed, but the car stands outside the goal tolerance
    OFF_GOAL = "off_goal"
    #: the final maneuver completed, but the car is still moving
    NOT_AT_REST = "not_at_rest"
    #: the driven trajectory left the free space
    COLLISION = "collision"
    #: the simulated duration reached ``plant.max_duration``
    TIMEOUT = "timeout"
    #: the lateral error exceeded ``controller.max_deviation``
    DIVERGED = "diverged"
    #: no feedforward could be computed for the plan
    NO_FEEDFORWARD = "no_feedforward"


@dataclass(frozen=True)
class GoalTolerance:
    """When a stopped car counts as parked (``simulation.goal_tolerance``).

    Parameters
    ----------
    position : float
        Largest distance of the rear-axle centre from the goal position [m]
        (default 0.10 m; see the module docs for the source).
    heading_deg : float
        Largest heading error [deg] (default 2 deg).
    speed : float
        Largest speed [m/s] that counts as at rest (default 0.01 m/s).

    Examples
    --------
    >>> GoalTolerance().heading
    0.03490658503988659
    >>> GoalTolerance(position=-1.0)
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: GoalTolerance.position = -1.0: expected a number > 0
    """

    position: float = 0.10
    heading_deg: float = 2.0
    speed: float = 0.01

    def __post_init__(self) -> None:
        for name in ("position", "heading_deg", "speed"):
            object.__setattr__(
                self, name, check_positive("GoalTolerance", name, getattr(self, name))
            )

    @property
    def heading(self) -> float:
        """The heading tolerance [rad]."""
        return math.radians(self.heading_deg)


@dataclass(frozen=True)
class SimulationConfig:
    """How a closed-loop run is judged (the scenario's ``simulation`` table).

    Parameters
    ----------
    goal_tolerance : GoalTolerance
        When a stopped car counts as parked.
    """

    goal_tolerance: GoalTolerance = field(default_factory=GoalTolerance)

    def __post_init__(self) -> None:
        if not isinstance(self.goal_tolerance, GoalTolerance):
            raise ConfigError(
                f"SimulationConfig.goal_tolerance = {self.goal_tolerance!r}: "
                "expected a GoalTolerance"
            )


def judge_stop(
    pose: Sequence[float],
    goal: Sequence[float],
    speed: float,
    tolerance: GoalTolerance,
) -> tuple[TrackingStatus, str]:
    """Status and message of a car that completed its final maneuver.

    Parameters
    ----------
    pose, goal : sequence of float
        Final and goal rear-axle poses ``(x, y, psi)``.
    speed : float
        Final speed [m/s].
    tolerance : GoalTolerance

    Returns
    -------
    status : TrackingStatus
        ``PARKED``, ``NOT_AT_REST`` or ``OFF_GOAL``.
    message : str
        The final errors and, when off, the tolerance they exceed.

    Examples
    --------
    >>> st, msg = judge_stop((0.3, 0.05, 0.0), (0.0, 0.0, 0.0), 0.0, GoalTolerance())
    >>> str(st)
    'off_goal'
    >>> print(*msg.split("; "), sep="\\n")
    stopped 0.304 m (long 0.300, lat 0.050) and 0.00 deg from the goal
    tolerance 0.100 m / 2.00 deg
    """
    gx, gy, gp = (float(g) for g in goal)
    dx, dy = float(pose[0]) - gx, float(pose[1]) - gy
    c, s = math.cos(gp), math.sin(gp)
    e_long, e_lat = c * dx + s * dy, -s * dx + c * dy
    e_psi = math.remainder(float(pose[2]) - gp, 2.0 * math.pi)
    dist = math.hypot(dx, dy)
    where = (
        f"{dist:.3f} m (long {e_long:.3f}, lat {e_lat:.3f}) and "
        f"{math.degrees(e_psi):.2f} deg from the goal"
    )
    tol = f"tolerance {tolerance.position:.3f} m / {tolerance.heading_deg:.2f} deg"
    if abs(speed) > tolerance.speed:
        return TrackingStatus.NOT_AT_REST, (
            f"still moving at {speed:.3f} m/s (at rest: <= {tolerance.speed} m/s), {where}"
        )
    if dist > tolerance.position or abs(e_psi) > tolerance.heading:
        return TrackingStatus.OFF_GOAL, f"stopped {where}; {tol}"
    return TrackingStatus.PARKED, f"parked {where}"
