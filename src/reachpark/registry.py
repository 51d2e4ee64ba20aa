"""Named extension points: one small registry type for every "choose by name" table.

Planning methods, lateral controllers, pose estimators, disturbance profiles and body
models are each a :class:`Registry`: a read-only mapping ``name -> entry`` with the
dotted parameter that selects it (``controller.type``, ``controller.estimator``, ...),
the names that ship with reachpark (which cannot be removed) and an optional
`entry-point group <https://packaging.python.org/en/latest/specifications/entry-points/>`_
through which an installed package adds entries without being imported by hand:

.. code-block:: toml

    # pyproject.toml of a package of one's own
    [project.entry-points."reachpark.controllers"]
    proportional = "my_package.controller:Proportional"

The entry points of a group are listed the first time the registry is asked for its
names (which costs a scan of the installed distributions' metadata, not an import);
an entry point's object is imported when it is first used. Modules and files that
register entries by calling the registries' ``register`` functions are loaded with
:mod:`reachpark.plugins` (the ``plugins`` key of scenario and study files, the CLI's
``--plugin``).

Every command-line ``choices=`` and every "expected one of" message is generated from
these tables (:meth:`Registry.names`), so a registered entry is accepted everywhere.

Examples
--------
>>> colours = Registry("colour", "paint.colour", builtins={"red": 1, "green": 2})
>>> colours.register("blue", 3)
>>> colours.names()
('red', 'green', 'blue')
>>> colours["blue"]
3
>>> colours.get_entry("teal")
Traceback (most recent call last):
...
reachpark.errors.ConfigError: paint.colour = 'teal': expected one of 'red', 'green', 'blue'
>>> colours.unregister("red")
Traceback (most recent call last):
...
reachpark.errors.ConfigError: colour 'red': a built-in colour cannot be unregistered
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Iterator, Mapping
from importlib import metadata
from typing import Any, Generic, TypeVar

from reachpark.errors import ConfigError

__all__ = ["ENTRY_POINT_GROUPS", "Registry", "resolve_reference"]

log = logging.getLogger(__name__)

T = TypeVar("T")

#: The entry-point groups reachpark reads, by what they add.
ENTRY_POINT_GROUPS: dict[str, str] = {
    "controllers": "reachpark.controllers",
    "planners": "reachpark.planners",
    "estimators": "reachpark.estimators",
    "disturbances": "reachpark.disturbances",
}


def resolve_reference(ref: str) -> Any:
    """The object a ``"module:attribute"`` (or ``"module.attribute"``) string names.

    Raises
    ------
    ConfigError
        The module cannot be imported or has no such attribute.

    Examples
    --------
    >>> resolve_reference("math:pi") > 3
    True
    """
    module, sep, attr = ref.partition(":")
    if not sep:
        module, _, attr = ref.rpartition(".")
    if not module or not attr:
        raise ConfigError(f"{ref!r}: expected 'module:attribute'")
    try:
        obj: Any = importlib.import_module(module)
    except ImportError as exc:
        raise ConfigError(f"{ref!r}: cannot import {module!r} ({exc})") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(f"{ref!r}: module {module!r} has no attribute {attr!r}") from None
    return obj


class _Lazy:
    """An entry given by reference (a ``module:attribute`` string or an entry point)."""

    __slots__ = ("ref",)

    def __init__(self, ref: str | metadata.EntryPoint) -> None:
        self.ref = ref

    def load(self) -> Any:
        if isinstance(self.ref, str):
            return resolve_reference(self.ref)
        try:
            return self.ref.load()
        except Exception as exc:  # a broken third-party package: say which one
            raise ConfigError(
                f"entry point {self.ref.name} = {self.ref.value!r} (group {self.ref.group}): "
                f"cannot be loaded ({type(exc).__name__}: {exc})"
            ) from None


class Registry(Mapping[str, T], Generic[T]):
    """A name -> entry table of one kind of extension.

    Parameters
    ----------
    kind : str
        What an entry is, for messages (``"controller"``).
    param : str
        The dotted parameter that selects an entry (``"controller.type"``).
    builtins : mapping, optional
        The entries that ship with reachpark, in display order. A value that is a
        ``"module:attribute"`` string is imported on first use when ``lazy_strings``.
    group : str, optional
        Entry-point group read for more entries (``"reachpark.controllers"``).
    lazy_strings : bool
        Treat string entries as references to import (for tables of factories).
    """

    def __init__(
        self,
        kind: str,
        param: str,
        *,
        builtins: Mapping[str, Any] | None = None,
        group: str | None = None,
        lazy_strings: bool = False,
    ) -> None:
        self.kind, self.param, self.group = kind, param, group
        self._lazy_strings = lazy_strings
        self._entries: dict[str, Any] = {}
        self._scanned = group is None
        for name, entry in (builtins or {}).items():
            self._entries[name] = self._wrap(entry)
        self.builtins: tuple[str, ...] = tuple(self._entries)

    def _wrap(self, entry: Any) -> Any:
        return _Lazy(entry) if self._lazy_strings and isinstance(entry, str) else entry

    def _scan(self) -> None:
        """Add the entry points of :attr:`group` (once; registered names win)."""
        if self._scanned:
            return
        self._scanned = True
        for ep in metadata.entry_points(group=self.group):
            if ep.name in self._entries:
                log.warning(
                    "entry point %s = %r (group %s): the %s %r is already registered; ignored",
                    ep.name,
                    ep.value,
                    self.group,
                    self.kind,
                    ep.name,
                )
                continue
            self._entries[ep.name] = _Lazy(ep)

    def names(self) -> tuple[str, ...]:
        """Every registered name (built-ins first, then in registration order)."""
        self._scan()
        return tuple(self._entries)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __contains__(self, name: object) -> bool:
        return name in self.names()

    def __getitem__(self, name: str) -> T:
        self._scan()
        entry = self._entries[name]
        if isinstance(entry, _Lazy):
            entry = entry.load()
            self._entries[name] = entry
        return entry

    def get_entry(self, name: str) -> T:
        """The entry ``name``; an unknown name is a :class:`ConfigError` naming
        :attr:`param` and the valid names."""
        if not isinstance(name, str) or name not in self:
            raise ConfigError(f"{self.param} = {name!r}: {self.expected()}")
        return self[name]

    def expected(self) -> str:
        """``"expected one of 'a', 'b'"`` for messages."""
        return f"expected one of {', '.join(map(repr, self.names()))}"

    def register(self, name: str, entry: Any, *, replace: bool = False) -> None:
        """Add ``entry`` under the new ``name`` (an existing one only with ``replace``;
        the built-in ones never)."""
        if not isinstance(name, str) or not name.isidentifier():
            raise ConfigError(f"{self.kind} name {name!r}: expected an identifier string")
        if name in self.builtins:
            raise ConfigError(
                f"{self.kind} {name!r}: already registered as a built-in {self.kind}; "
                "choose another name"
            )
        if name in self and not replace:
            raise ConfigError(f"{self.kind} {name!r}: already registered (pass replace=True)")
        self._entries[name] = self._wrap(entry)

    def unregister(self, name: str) -> None:
        """Remove a registered entry (not a built-in one; an unknown name is ignored)."""
        if name in self.builtins:
            raise ConfigError(
                f"{self.kind} {name!r}: a built-in {self.kind} cannot be unregistered"
            )
        self._entries.pop(name, None)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {self.param!r}, names={list(self.names())})"
