"""Lateral controllers by name, in the style of SciPy's ``METHODS`` tables.

``controller.type`` in a scenario names an entry of :data:`CONTROLLERS`; the tracking
loop builds it with :func:`make_controller`. The built-in factories import their
numerics only when called, so this module is light enough for configuration code.

A controller of one's own is any object with the small
:class:`~reachpark.control.lateral.LateralController` interface (``dt``, ``horizon``,
``reset()``, ``command(request)``), registered under a new name:

>>> from reachpark.control.lateral import LateralCommand
>>> class Straight:
...     '''Always steers straight ahead (a test double).'''
...     def __init__(self, vehicle, config):
...         self.dt, self.horizon = config.mpc.dt, 0
...     def reset(self):
...         pass
...     def command(self, request):
...         return LateralCommand(steer=0.0, source="straight")
>>> register_controller("straight", Straight)
>>> "straight" in controller_names()
True
>>> unregister_controller("straight")
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from reachpark.errors import ConfigError

if TYPE_CHECKING:
    from reachpark.control.config import ControllerConfig
    from reachpark.control.lateral import LateralController
    from reachpark.vehicle import VehicleParams

__all__ = [
    "BUILTIN_CONTROLLERS",
    "CONTROLLERS",
    "ControllerFactory",
    "controller_names",
    "make_controller",
    "register_controller",
    "unregister_controller",
]

ControllerFactory = Callable[["VehicleParams", "ControllerConfig"], "LateralController"]


def _mpc(vehicle: VehicleParams, config: ControllerConfig) -> LateralController:
    from reachpark.control.mpc import MPCController

    return MPCController(vehicle, config)


def _lqr(vehicle: VehicleParams, config: ControllerConfig) -> LateralController:
    from reachpark.control.lqr import LQRController

    return LQRController(vehicle, config)


def _stanley(vehicle: VehicleParams, config: ControllerConfig) -> LateralController:
    from reachpark.control.stanley import StanleyController

    return StanleyController(vehicle, config)


def _pure_pursuit(vehicle: VehicleParams, config: ControllerConfig) -> LateralController:
    from reachpark.control.pure_pursuit import PurePursuitController

    return PurePursuitController(vehicle, config)


#: Name -> factory ``(vehicle, controller_config) -> LateralController``.
CONTROLLERS: dict[str, ControllerFactory] = {
    "mpc": _mpc,
    "lqr": _lqr,
    "stanley": _stanley,
    "pure_pursuit": _pure_pursuit,
}

#: The names that come with reachpark (they cannot be unregistered).
BUILTIN_CONTROLLERS: tuple[str, ...] = tuple(CONTROLLERS)


def controller_names() -> tuple[str, ...]:
    """The registered controller names, in registration order."""
    return tuple(CONTROLLERS)


def register_controller(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Make ``factory`` available as ``controller.type = name``.

    Parameters
    ----------
    name : str
        A new name (an existing one only with ``replace=True``).
    factory : callable
        ``factory(vehicle, controller_config)`` returning a
        :class:`~reachpark.control.lateral.LateralController`.
    replace : bool
        Allow replacing a registered name.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ConfigError(f"controller name {name!r}: expected an identifier string")
    if not callable(factory):
        raise ConfigError(f"controller factory {factory!r}: expected a callable")
    if name in CONTROLLERS and not replace:
        raise ConfigError(f"controller {name!r}: already registered (pass replace=True)")
    CONTROLLERS[name] = factory


def unregister_controller(name: str) -> None:
    """Remove a registered controller (the built-in ones cannot be removed)."""
    if name in BUILTIN_CONTROLLERS:
        raise ConfigError(f"controller {name!r}: a built-in controller cannot be unregistered")
    CONTROLLERS.pop(name, None)


def make_controller(
    name: str, vehicle: VehicleParams, config: ControllerConfig
) -> LateralController:
    """Build the registered controller ``name``.

    Raises
    ------
    ConfigError
        ``name`` is not registered.
    """
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise ConfigError(
            f"controller.type = {name!r}: expected one of {', '.join(map(repr, CONTROLLERS))}"
        ) from None
    return factory(vehicle, config)
