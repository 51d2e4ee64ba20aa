"""Planning methods by name, in the style of SciPy's ``solve_ivp(method=...)``.

:data:`METHODS` maps a name to a :class:`Method`: a factory
``factory(scenario, **options)`` of a planner bound to the scenario's lot, whose
``plan(start=None)`` returns a :class:`~reachpark.planning.pipeline.Plan`. The
built-in methods:

* ``"reachable"`` -- the reachable-set pipeline (:class:`~reachpark.planning.pipeline.Planner`),
  then its fallbacks (``planner.selection.fallbacks``);
* ``"extended"`` -- its two-maneuver fallback on its own (S_cfr on a grid reaching into
  the slot mouth), then the remaining fallbacks;
* ``"direct"`` -- Hybrid A* straight to the goal
  (:class:`~reachpark.planning.direct.DirectPlanner`).

:func:`plan` is the one entry point; :func:`make_planner` returns the planner for many
queries; :func:`register_method` adds a method, and so does an installed package that
declares an entry point of the group ``reachpark.planners`` (a :class:`Method` or a
factory; :mod:`reachpark.registry`).

Examples
--------
>>> sorted(METHODS)
['direct', 'extended', 'reachable']
>>> METHODS["direct"].perpendicular_only
False
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from reachpark.planning.plan import Plan, PlannerLike

from reachpark.errors import ConfigError
from reachpark.registry import ENTRY_POINT_GROUPS, Registry

__all__ = ["METHODS", "Method", "make_planner", "plan", "register_method"]


@dataclass(frozen=True)
class Method:
    """A planning method.

    Attributes
    ----------
    name : str
        Its name (the key of :data:`METHODS`, the CLI's ``--method``).
    factory : callable or str
        ``factory(scenario, **options)`` -> a planner with ``plan(start=None)``,
        ``lot`` and ``scenario``; or ``"module:attribute"`` naming it (imported on first
        use, so that listing the methods stays cheap).
    description : str
        One line for help texts.
    perpendicular_only : bool
        The method plans reverse perpendicular slots only (the reachable-set methods).
    options : tuple of str
        Keyword options the factory takes (others are dropped by :func:`make_planner`).
    """

    name: str
    factory: Callable[..., Any] | str
    description: str
    perpendicular_only: bool = False
    options: tuple[str, ...] = ()
    defaults: tuple[tuple[str, Any], ...] = ()

    def resolve(self) -> Callable[..., Any]:
        """The factory (imported if it is given by name)."""
        if callable(self.factory):
            return self.factory
        module, _, attr = self.factory.partition(":")
        return getattr(importlib.import_module(module), attr)


#: Name -> :class:`Method` (a :class:`reachpark.registry.Registry`).
METHODS: Registry[Method] = Registry(
    "planning method", "method", group=ENTRY_POINT_GROUPS["planners"]
)


def register_method(
    name: str,
    factory: Callable[..., Any] | str,
    *,
    description: str,
    perpendicular_only: bool = False,
    options: tuple[str, ...] = (),
    defaults: dict[str, Any] | None = None,
) -> Method:
    """Register (or replace) a planning method under ``name`` (a built-in one cannot
    be replaced).

    ``defaults`` are keyword arguments always passed to the factory (e.g. the stage a
    shared planner class starts with).
    """
    m = Method(
        name,
        factory,
        description,
        perpendicular_only,
        tuple(options),
        tuple((defaults or {}).items()),
    )
    METHODS.register(name, m, replace=True)
    return m


def _method(method: str | Method) -> Method:
    if isinstance(method, Method):
        return method
    entry: Any = METHODS.get_entry(method)
    if isinstance(entry, Method):
        return entry
    if not callable(entry):
        raise ConfigError(f"method = {method!r}: its entry point is neither a Method nor callable")
    doc = (getattr(entry, "__doc__", None) or "").strip().splitlines()
    return Method(method, entry, doc[0] if doc else method)


def make_planner(
    scenario: Any, method: str | Method = "reachable", **options: Any
) -> PlannerLike:
    """The planner of ``method`` bound to ``scenario``.

    Options the method does not take but a built-in method does (e.g.
    ``max_expansions`` for ``"reachable"``, ``cache_dir`` for ``"direct"``) are
    ignored, so that one set of options serves every method; options that are None are
    dropped; an option no method takes is refused.

    Raises
    ------
    ConfigError
        An option that neither this method nor a built-in one takes (named in the
        message).

    Examples
    --------
    >>> make_planner(None, "reachable", max_expansion=10)
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: make_planner(method='reachable'): unknown option max_expansion;...
    """
    m = _method(method)
    known = set(m.options).union(*(_method(b).options for b in METHODS.builtins))
    unknown = sorted(k for k in options if k not in known)
    if unknown:
        raise ConfigError(
            f"make_planner(method={m.name!r}): unknown option{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(unknown)}; expected one of {', '.join(sorted(known))}"
        )
    kw = {k: v for k, v in options.items() if v is not None and k in m.options}
    return m.resolve()(scenario, **dict(m.defaults), **kw)


def plan(
    scenario: Any,
    *,
    method: str | Method = "reachable",
    start: ArrayLike | None = None,
    psi_pref_deg: float | None = None,
    **options: Any,
) -> Plan:
    """Plan ``scenario`` with ``method`` from its (or a given) start pose.

    Parameters
    ----------
    scenario : Scenario
        Lot, vehicle and planner parameters.
    method : str or Method
        A key of :data:`METHODS`.
    start : array_like (x, y, psi [rad]), optional
        Start pose (parking frame); default the scenario's.
    psi_pref_deg : float, optional
        Overrides ``planner.selection.psi_pref_deg``.
    **options
        Passed to the method's factory (``reachable_set``, ``cache_dir``, ``progress``,
        ``max_expansions``, ``wall_time_limit_s``, ...).
    """
    if psi_pref_deg is not None:
        scenario = scenario.with_overrides({"planner.selection.psi_pref_deg": psi_pref_deg})
    return make_planner(scenario, method, **options).plan(start)


def _register_builtins() -> None:
    opts = ("reachable_set", "cache_dir", "progress", "fallbacks")
    _builtin(
        "reachable",
        "reachpark.planning.pipeline:Planner",
        description="reachable-set pipeline (S_cfr, Hybrid A*, one reverse clothoid), "
        "then its fallbacks",
        perpendicular_only=True,
        options=opts,
    )
    _builtin(
        "extended",
        "reachpark.planning.pipeline:Planner",
        description="two-maneuver final approach: S_cfr on a grid reaching into the slot",
        perpendicular_only=True,
        options=opts,
        defaults={"method": "extended"},
    )
    _builtin(
        "direct",
        "reachpark.planning.direct:DirectPlanner",
        description="Hybrid A* straight to the goal",
        options=("max_expansions", "wall_time_limit_s", "time_limit_s", "config"),
    )


def _builtin(name: str, factory: str, **kw: Any) -> None:
    register_method(name, factory, **kw)
    METHODS.builtins = (*METHODS.builtins, name)


_register_builtins()
