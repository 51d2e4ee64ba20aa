"""Closed-loop simulation: the simulated car, its sensors, the pose estimator, the
tracking loop and its metrics.

The configuration classes (:mod:`reachpark.simulation.config`) are imported eagerly
(they are plain data); every other name loads its module on first use (PEP 562), so that
loading a scenario does not import the tracking loop, CasADi or OSQP.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from reachpark.simulation.config import (
    DisturbanceConfig,
    EKFConfig,
    GoalTolerance,
    PlantConfig,
    SimulationConfig,
)

if TYPE_CHECKING:
    from reachpark.simulation.disturbance import DisturbanceRealisation, realise
    from reachpark.simulation.estimator import HeldFix, PoseEKF, PoseEstimator
    from reachpark.simulation.metrics import summarize, tracking_errors
    from reachpark.simulation.outcome import TrackingStatus
    from reachpark.simulation.plant import Plant
    from reachpark.simulation.sensors import Sensors
    from reachpark.simulation.tracking import (
        LOG_COLUMNS,
        Phase,
        TrackingLoop,
        TrackingResult,
        track,
    )

#: Names loaded on first use -> their module.
_LAZY = {
    "DisturbanceRealisation": "disturbance",
    "realise": "disturbance",
    "HeldFix": "estimator",
    "PoseEKF": "estimator",
    "PoseEstimator": "estimator",
    "summarize": "metrics",
    "tracking_errors": "metrics",
    "Plant": "plant",
    "Sensors": "sensors",
    "LOG_COLUMNS": "tracking",
    "Phase": "tracking",
    "TrackingLoop": "tracking",
    "TrackingResult": "tracking",
    "TrackingStatus": "outcome",
    "track": "tracking",
}

__all__ = [
    "LOG_COLUMNS",
    "DisturbanceConfig",
    "DisturbanceRealisation",
    "EKFConfig",
    "GoalTolerance",
    "HeldFix",
    "Phase",
    "Plant",
    "PlantConfig",
    "PoseEKF",
    "PoseEstimator",
    "Sensors",
    "SimulationConfig",
    "TrackingLoop",
    "TrackingResult",
    "TrackingStatus",
    "realise",
    "summarize",
    "track",
    "tracking_errors",
]


def __getattr__(name: str) -> Any:
    """Import a public name on first access (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
