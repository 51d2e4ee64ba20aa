"""What a closed-loop run ended with: the status, and when a stop counts as parked.

A run that completes its final maneuver has only *stopped*. It is *parked* when the
car stands within :class:`GoalTolerance` of the goal pose and touched nothing; every
other ending has its own :class:`TrackingStatus`, and the message carries the numbers
(:func:`judge_stop`).

The tolerance and its source: :class:`~reachpark.simulation.config.GoalTolerance`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import StrEnum

from reachpark.simulation.config import GoalTolerance

__all__ = ["COLLISION_FIRST", "TrackingStatus", "judge_stop"]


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
    #: the lateral controller returned a non-finite (NaN or infinite) steering command
    CONTROLLER_FAILED = "controller_failed"
    #: no feedforward could be computed for the plan
    NO_FEEDFORWARD = "no_feedforward"
    #: an object blocks the way for good: the car stands, no plan around it
    BLOCKED = "blocked"


#: Endings a collision overrides: a run that touched the lot or an object on the way
#: is a ``COLLISION`` whether it then parked, stood off the goal, stood blocked by the
#: lot or ran out of time (a diverged or failed controller keeps its own status).
COLLISION_FIRST: frozenset[TrackingStatus] = frozenset(
    {
        TrackingStatus.PARKED,
        TrackingStatus.OFF_GOAL,
        TrackingStatus.NOT_AT_REST,
        TrackingStatus.BLOCKED,
        TrackingStatus.TIMEOUT,
    }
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
