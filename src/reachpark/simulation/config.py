"""Configuration of how a closed-loop run is judged (the scenario's ``simulation`` table).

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
from dataclasses import dataclass, field

from reachpark._validate import check_positive
from reachpark.errors import ConfigError

__all__ = ["GoalTolerance", "SimulationConfig"]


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
