"""Closed-loop simulation: the simulated car, its sensors, the pose estimator, the
tracking loop and its metrics."""

from __future__ import annotations

from reachpark.simulation.config import GoalTolerance, SimulationConfig
from reachpark.simulation.disturbance import DisturbanceConfig, DisturbanceRealisation, realise
from reachpark.simulation.estimator import EKFConfig, HeldFix, PoseEKF, PoseEstimator
from reachpark.simulation.metrics import summarize, tracking_errors
from reachpark.simulation.outcome import TrackingStatus
from reachpark.simulation.plant import Plant, PlantConfig
from reachpark.simulation.sensors import Sensors
from reachpark.simulation.tracking import (
    LOG_COLUMNS,
    Phase,
    TrackingLoop,
    TrackingResult,
    track,
)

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
