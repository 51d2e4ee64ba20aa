"""Lateral controllers by name, in the style of SciPy's ``METHODS`` tables.

``controller.type`` in a scenario names an entry of :data:`CONTROLLERS` (a
:class:`reachpark.registry.Registry`); the tracking loop builds it with
:func:`make_controller`. The built-in factories are imported only when used, so this
module is light enough for configuration code.

A controller of one's own is any object with the small
:class:`~reachpark.control.lateral.LateralController` interface (``dt``, ``horizon``,
``reset()``, ``command(request)``), registered under a new name, or declared as an
entry point of the group ``reachpark.controllers`` by an installed package. Its
factory is called as ``factory(vehicle, controller_config, **controller.params)``:
the free-form table ``controller.params`` of a scenario (``controller.params.k_lat =
0.5``) is how its gains are set, overridden, swept and tuned.

>>> from reachpark.control.config import ControllerConfig
>>> from reachpark.control.lateral import LateralCommand
>>> from reachpark.vehicle import VehicleParams
>>> class Straight:
...     '''Steers a constant angle (a test double).'''
...     def __init__(self, vehicle, config, angle=0.0):
...         self.dt, self.horizon, self.angle = 0.05, 0, angle
...     def reset(self):
...         pass
...     def command(self, request):
...         return LateralCommand(steer=self.angle, source="straight")
>>> register_controller("straight", Straight)
>>> "straight" in controller_names()
True
>>> cfg = ControllerConfig(type="straight", params={"angle": 0.1})
>>> make_controller("straight", VehicleParams(), cfg).angle
0.1
>>> make_controller("straight", VehicleParams(), ControllerConfig(type="straight",
...                 params={"angel": 0.1}))
Traceback (most recent call last):
...
reachpark.errors.ConfigError: controller.params.angel = 0.1: not a parameter of ... (it takes angle)
>>> unregister_controller("straight")
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Protocol

from reachpark.errors import ConfigError
from reachpark.registry import ENTRY_POINT_GROUPS, Registry

if TYPE_CHECKING:
    from reachpark.vehicle import VehicleParams

__all__ = [
    "BUILTIN_CONTROLLERS",
    "CONTROLLERS",
    "ESTIMATORS",
    "ControllerFactory",
    "ControllerSettings",
    "EstimatorFactory",
    "controller_names",
    "make_controller",
    "register_controller",
    "unregister_controller",
]

#: ``(vehicle, controller_config, **params)`` -> a
#: :class:`~reachpark.control.lateral.LateralController` (typed ``Any`` here: this
#: module is configuration, it imports no controller).
ControllerFactory = Callable[..., Any]

#: Name -> factory ``(vehicle, controller_config, **params) -> LateralController``.
CONTROLLERS: Registry[ControllerFactory] = Registry(
    "controller",
    "controller.type",
    builtins={
        "mpc": "reachpark.control.mpc:MPCController",
        "lqr": "reachpark.control.lqr:LQRController",
        "stanley": "reachpark.control.stanley:StanleyController",
        "pure_pursuit": "reachpark.control.pure_pursuit:PurePursuitController",
    },
    group=ENTRY_POINT_GROUPS["controllers"],
    lazy_strings=True,
)

EstimatorFactory = Callable[..., Any]

#: ``controller.estimator`` name -> factory ``(vehicle, ekf_config, ts) ->
#: PoseEstimator`` (:mod:`reachpark.simulation.estimator`; entry-point group
#: ``reachpark.estimators``).
ESTIMATORS: Registry[EstimatorFactory] = Registry(
    "estimator",
    "controller.estimator",
    builtins={
        # "auto": the loop picks "ekf" when pose fixes are sparse or late, else "none"
        # (reachpark.simulation.estimator.resolve_estimator); built alone: a held fix
        "auto": "reachpark.simulation.estimator:held_fix",
        "none": "reachpark.simulation.estimator:held_fix",
        "ekf": "reachpark.simulation.estimator:PoseEKF",
    },
    group=ENTRY_POINT_GROUPS["estimators"],
    lazy_strings=True,
)


class ControllerSettings(Protocol):
    """What :func:`make_controller` reads of a
    :class:`~reachpark.control.config.ControllerConfig` (its ``controller.params``);
    the registry is below the configs, so it names the need, not the class."""

    @property
    def params(self) -> Mapping[str, Any]: ...


#: The names that come with reachpark (they cannot be unregistered).
BUILTIN_CONTROLLERS: tuple[str, ...] = CONTROLLERS.builtins


def controller_names() -> tuple[str, ...]:
    """The registered controller names (built-ins, then entry points and registrations)."""
    return CONTROLLERS.names()


def register_controller(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Make ``factory`` available as ``controller.type = name``.

    Parameters
    ----------
    name : str
        A new name (an existing one only with ``replace=True``; never a built-in one).
    factory : callable
        ``factory(vehicle, controller_config, **params)`` returning a
        :class:`~reachpark.control.lateral.LateralController` (a class with that
        constructor will do); ``params`` are ``controller.params``.
    replace : bool
        Allow replacing a registered name.
    """
    if not callable(factory):
        raise ConfigError(f"controller factory {factory!r}: expected a callable")
    CONTROLLERS.register(name, factory, replace=replace)


def unregister_controller(name: str) -> None:
    """Remove a registered controller (the built-in ones cannot be removed)."""
    CONTROLLERS.unregister(name)


def _check_params(name: str, factory: ControllerFactory, params: dict[str, Any]) -> None:
    """``controller.params`` must fit the factory's keyword arguments."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin or C callable: let the call decide
        return
    try:
        sig.bind(None, None, **params)
    except TypeError:
        takes = [
            p.name
            for p in list(sig.parameters.values())[2:]
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
        ]
        bad = next((k for k in params if k not in takes), next(iter(params), ""))
        what = f"it takes {', '.join(takes)}" if takes else "it takes no parameters"
        raise ConfigError(
            param=f"controller.params.{bad}",
            detail=f" = {params.get(bad)!r}: not a parameter of the controller {name!r} ({what})",
        ) from None


def make_controller(name: str, vehicle: VehicleParams, config: ControllerSettings) -> Any:
    """Build the registered controller ``name`` with ``config.params`` as keyword
    arguments.

    Parameters
    ----------
    name : str
        A registered controller name (``controller.type``).
    vehicle : VehicleParams
        The vehicle the controller steers.
    config : ControllerConfig
        The controller's configuration (anything with ``params`` will do).

    Returns
    -------
    LateralController
        What the factory returns.

    Raises
    ------
    ConfigError
        ``name`` is not registered, or ``controller.params`` names an argument the
        factory does not take.
    """
    factory = CONTROLLERS.get_entry(name)
    params = dict(getattr(config, "params", {}) or {})
    _check_params(name, factory, params)
    return factory(vehicle, config, **params)
