"""Tracking control: feedforward (CasADi/IPOPT), lateral controllers (LTV-MPC on DAQP or
OSQP, LQR, Stanley, pure pursuit; :mod:`reachpark.control.registry`), longitudinal
control.

The configuration classes are imported eagerly (they are plain data); the numerics
(CasADi, DAQP, OSQP, python-control) load on first use of a name that needs them, so that
configuration code and the command line start fast.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from reachpark.control.config import (
    ControllerConfig,
    FeedforwardConfig,
    LongitudinalConfig,
    LQRConfig,
    MPCConfig,
    PurePursuitConfig,
    StanleyConfig,
)
from reachpark.control.lateral import LateralCommand, LateralController, LateralRequest, Preview
from reachpark.control.registry import (
    CONTROLLERS,
    controller_names,
    make_controller,
    register_controller,
    unregister_controller,
)

if TYPE_CHECKING:
    from reachpark.control.feedforward import Feedforward, SegmentReference, compute_feedforward
    from reachpark.control.longitudinal import (
        SpeedController,
        SpeedProfile,
        final_speed_law,
        speed_profile,
    )
    from reachpark.control.lqr import LQRController
    from reachpark.control.mpc import LateralMPC, MPCController, MPCStep, OffsetEstimator
    from reachpark.control.pure_pursuit import PurePursuitController
    from reachpark.control.stanley import StanleyController

#: Names loaded on first use -> their module.
_LAZY = {
    "Feedforward": "feedforward",
    "SegmentReference": "feedforward",
    "compute_feedforward": "feedforward",
    "SpeedController": "longitudinal",
    "SpeedProfile": "longitudinal",
    "final_speed_law": "longitudinal",
    "speed_profile": "longitudinal",
    "LQRController": "lqr",
    "LateralMPC": "mpc",
    "MPCController": "mpc",
    "MPCStep": "mpc",
    "OffsetEstimator": "mpc",
    "PurePursuitController": "pure_pursuit",
    "StanleyController": "stanley",
}

__all__ = [
    "CONTROLLERS",
    "ControllerConfig",
    "Feedforward",
    "FeedforwardConfig",
    "LQRConfig",
    "LQRController",
    "LateralCommand",
    "LateralController",
    "LateralMPC",
    "LateralRequest",
    "LongitudinalConfig",
    "MPCConfig",
    "MPCController",
    "MPCStep",
    "OffsetEstimator",
    "Preview",
    "PurePursuitConfig",
    "PurePursuitController",
    "SegmentReference",
    "SpeedController",
    "SpeedProfile",
    "StanleyConfig",
    "StanleyController",
    "compute_feedforward",
    "controller_names",
    "final_speed_law",
    "make_controller",
    "register_controller",
    "speed_profile",
    "unregister_controller",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
