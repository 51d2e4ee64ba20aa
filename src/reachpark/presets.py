"""Named override tables: configurations that reproduce a published method.

:data:`PAPER_METHOD` is the method of the paper ("Reachable Set-based Path Planning
for Automated Vertical Parking System") as far as this toolkit can express it:

* the intermediate pose is the argmin of the cost J over S_cfr
  (``planner.selection.mode = "cost_j"``), the next best when it cannot be reached;
* S_cfr is computed with the paper's two-circle body (``planner.reachable.body =
  "circles2"``) and the paper's cubic curvature law (``planner.clothoid.law =
  "paper"``: the car parks with its wheels turned);
* the global stage is Hybrid A*'s raw path (``planner.smoother.enabled = false``);
* the local planner's clothoid may use 0.9 of the steering limit
  (``planner.clothoid.steer_fraction = 0.9``), not the default's 0.85 (this project's
  curvature reserve for a car that is not its model).

Hybrid A* itself keeps the exact footprint: the paper does not say how its search
checks collisions, and the two-circle cover (1.4 m radius) boxes the 6m-top start in
(every primitive from it collides). It searches ``goal_patience = 2000`` expansions past
its first analytic connection to the J-optimal pose for a cheaper one: the first
connection to that fixed pose often carries small back-and-forth corrections (5 gear
shifts on 7m-top and 6m-bottom against the paper's 3; with the patience 1 and 3). It
keeps the fallbacks (``planner.selection.fallbacks``), which the paper does not have.
None of these three is stated by the paper; :data:`PAPER_WAY_UNSTATED` lists them with
the other settings the paper leaves open (``python benchmarks/bench_paper_method.py``
measures their effect).

:data:`PAPER_WAY` adds the paper's tracking behaviour: no steering at standstill at the
cusps (``controller.standstill_steering = false``).

Examples
--------
>>> from reachpark.presets import PAPER_METHOD, paper_method
>>> from reachpark.scenario import load_scenario
>>> paper_method(load_scenario("7m-free")).planner.selection.mode
'cost_j'
>>> load_scenario("7m-free", dict(PAPER_METHOD)).planner.clothoid.law
'paper'
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from reachpark.scenario import Scenario

__all__ = ["PAPER_METHOD", "PAPER_WAY", "PAPER_WAY_UNSTATED", "PRESETS", "paper_method"]

#: Overrides (dotted keys) that turn a scenario's planner into the paper's method.
PAPER_METHOD: Mapping[str, Any] = MappingProxyType(
    {
        "planner.selection.mode": "cost_j",
        "planner.reachable.body": "circles2",
        "planner.clothoid.law": "paper",
        "planner.smoother.enabled": False,
        "planner.hybrid_astar.goal_patience": 2000,
        "planner.clothoid.steer_fraction": 0.9,
    }
)

#: The paper's method with the paper's tracking behaviour: :data:`PAPER_METHOD` and no
#: steering at standstill at the cusps (the paper's car did not re-align its wheels).
PAPER_WAY: Mapping[str, Any] = MappingProxyType(
    {**PAPER_METHOD, "controller.standstill_steering": False}
)

#: What :data:`PAPER_WAY` (and :data:`PAPER_METHOD`) set, or keep of the defaults,
#: that the paper does not state, with the effect of each (measured with
#: ``python benchmarks/bench_paper_method.py``).
PAPER_WAY_UNSTATED: Mapping[str, str] = MappingProxyType(
    {
        "planner.hybrid_astar.goal_patience": (
            "2000 (the paper states none; with 0 the plans of 7m-top and 6m-bottom take 5 "
            "gear shifts against the paper's 3, with 2000 they take 1 and 3)"
        ),
        "planner.clothoid.steer_fraction": (
            "0.9 (the paper states none; this project's default 0.85 keeps a curvature "
            "reserve for a car that is not its model, and takes the paper-way run of "
            "6m-bottom from 3 gear shifts to 5: its plan reaches a different intermediate "
            "pose, and the car tracking it without steering at standstill is stopped by the "
            "lot watch and replans)"
        ),
        "planner.hybrid_astar.body": (
            '"exact" (the paper does not say how its search checks collisions; with its two '
            "circles every primitive from the 6m-top start collides)"
        ),
        "planner.selection.fallbacks": (
            '["extended", "direct"] kept (the paper has none; the planning column shows '
            "whether one planned)"
        ),
        "controller.type": (
            '"mpc" with this project\'s weights (the paper gives feedforward plus feedback, '
            "no controller design)"
        ),
        "disturbance.profile": '"mild" (this project\'s bounds; the paper gives none)',
    }
)

#: The presets by name.
PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {"paper": PAPER_METHOD, "paper_way": PAPER_WAY}
)


def paper_method(scenario: Scenario) -> Scenario:
    """``scenario`` with the paper's planning method (:data:`PAPER_METHOD`).

    Parameters
    ----------
    scenario : Scenario
        Any scenario; its lot, vehicle, start and cost weights are kept.

    Returns
    -------
    Scenario
        A new scenario; ``scenario`` is not changed.
    """
    return scenario.with_overrides(dict(PAPER_METHOD))
