"""reachpark: reachable-set based planning and tracking for automated vertical parking.

The stable entry points:

* :func:`load_scenario` -- a built-in scenario (the paper's six) or a TOML file;
* :func:`load_tpcap` -- a case in the TPCAP benchmark format (world frame);
* :func:`compute_reachable_set` -- S_r and S_cfr of a scenario's lot;
* :func:`plan` / :class:`Planner` -- the start-to-goal plan;
* :func:`simulate` -- plan and track on the disturbed plant.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from reachpark._version import __version__
from reachpark.errors import CacheMismatchError, ConfigError, ReachparkError, ScenarioError

if TYPE_CHECKING:
    from reachpark.path import Path
    from reachpark.planning.pipeline import Plan, Planner, plan
    from reachpark.planning.plan import PlannerLike
    from reachpark.planning.reachable import ReachableSet
    from reachpark.scenario import Scenario, builtin_scenarios, load_scenario
    from reachpark.simulation.run import SimulationResult, simulate
    from reachpark.tpcap import load_tpcap
    from reachpark.vehicle import VehicleParams


#: Public names imported on first use (PEP 562): ``import reachpark`` stays cheap, so
#: the command line starts without loading numba, shapely, CasADi or OSQP.
_LAZY: dict[str, str] = {
    "Path": "reachpark.path",
    "Plan": "reachpark.planning.pipeline",
    "Planner": "reachpark.planning.pipeline",
    "PlannerLike": "reachpark.planning.plan",
    "plan": "reachpark.planning.pipeline",
    "ReachableSet": "reachpark.planning.reachable",
    "Scenario": "reachpark.scenario",
    "builtin_scenarios": "reachpark.scenario",
    "load_scenario": "reachpark.scenario",
    "SimulationResult": "reachpark.simulation.run",
    "simulate": "reachpark.simulation.run",
    "load_tpcap": "reachpark.tpcap",
    "VehicleParams": "reachpark.vehicle",
}

__all__ = [
    "CacheMismatchError",
    "ConfigError",
    "Path",
    "Plan",
    "Planner",
    "PlannerLike",
    "ReachableSet",
    "ReachparkError",
    "Scenario",
    "ScenarioError",
    "SimulationResult",
    "VehicleParams",
    "__version__",
    "builtin_scenarios",
    "compute_reachable_set",
    "load_scenario",
    "load_tpcap",
    "plan",
    "simulate",
]


def __getattr__(name: str) -> Any:
    """Import a public name on first access (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'reachpark' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


def compute_reachable_set(
    scenario: Scenario,
    *,
    resolution: tuple[float, float, float] | None = None,
    body: str | None = None,
    progress: Any = None,
) -> ReachableSet:
    """S_r and S_cfr of a scenario's lot.

    Parameters
    ----------
    scenario : Scenario
        Lot, vehicle and local-planner parameters.
    resolution : (dx [m], dy [m], dpsi [deg]), optional
        Grid spacing; default the scenario's (0.1 m, 0.1 m, 1 deg).
    body : {"exact", "circles2", "circles3", "circles4", "circles6", "circles8"}, optional
        Body model of the collision test; default the scenario's (``"circles2"``).
    progress : callable, optional
        ``progress(done, total)`` per x slice.

    Returns
    -------
    ReachableSet
        With the axes ``x``, ``y``, ``psi`` and the masks ``reachable`` and
        ``collision_free`` of shape ``(len(x), len(y), len(psi))``.
    """
    import dataclasses

    from reachpark.planning.reachable import compute_reachable_set_for_lot

    cfg = scenario.planner.reachable
    changes: dict[str, Any] = {}
    if resolution is not None:
        if len(resolution) != 3:
            raise ConfigError(f"resolution = {resolution!r}: expected (dx, dy, dpsi_deg)")
        changes.update(
            resolution_x=resolution[0], resolution_y=resolution[1], resolution_psi_deg=resolution[2]
        )
    if body is not None:
        changes["body"] = body
    cfg = dataclasses.replace(cfg, **changes) if changes else cfg
    return compute_reachable_set_for_lot(
        scenario.build_lot(), scenario.vehicle, scenario.planner.clothoid, cfg, progress=progress
    )
