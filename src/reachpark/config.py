"""Build, override and serialise nested frozen configuration dataclasses.

Every configuration object of reachpark is a frozen dataclass; a run is one tree of
them (see :class:`reachpark.scenario.Scenario`). This module turns mappings (from
TOML) into such trees with strict validation, applies dotted-name overrides such as
``{"controller.mpc.horizon": 30}``, and turns trees back into plain mappings.

It is the one path of every configuration source: scenario files, ``--config``
files, study files and the API (:meth:`reachpark.Scenario.with_overrides`). A bad
value gets the same message from all of them, naming the full dotted path, the value
and what was expected (``controller.mpc.horizon = -3: expected an integer >= 2``):
the validators of the dataclasses raise a :class:`~reachpark.errors.ConfigError`
about their own field (``param``), and :func:`anchor` prefixes it with the field's
path as the error leaves each level of the tree. Unknown names get the closest valid
ones (:func:`suggest`); :func:`flatten` and :func:`unflatten` convert between dotted
names and nested tables.

A dataclass may keep a renamed parameter readable: its class attribute
``RENAMED_FIELDS`` maps the old name to the new one (:func:`renamed_fields`); an old
name given in a mapping or an override is read as the new one with a
:class:`FutureWarning` (both names at once are an error). A removed parameter is
named in ``REMOVED_FIELDS`` with what took its place (:func:`removed_fields`): giving
it is an error that says so, not a guess at a similar name.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import json
import math
import types
import typing
import warnings
from collections.abc import Container, Iterable, Mapping
from typing import Any, TypeVar

from reachpark.errors import ConfigError

__all__ = [
    "ParamTable",
    "anchor",
    "apply_overrides",
    "check_names",
    "config_hash",
    "dotted_fields",
    "flatten",
    "from_mapping",
    "renamed_fields",
    "suggest",
    "to_mapping",
    "unflatten",
    "unknown_name",
]

T = TypeVar("T")

#: Value types of a free-form parameter table (what TOML can hold, tables excepted).
_SCALARS = (bool, int, float, str)


class ParamTable(Mapping[str, Any]):
    """A read-only, hashable, picklable table of free-form parameters.

    The type of fields such as ``controller.params``: parameters that reachpark does
    not know by name (the gains of a user's controller), addressed like every other
    parameter (``controller.params.k_lat``) in scenario files, overrides, sweeps and
    tuning studies. Keys are identifiers; values are numbers, booleans, strings or
    lists of them.

    Examples
    --------
    >>> p = ParamTable({"k_lat": 0.5, "k_psi": 1.5})
    >>> p["k_lat"], dict(p)
    (0.5, {'k_lat': 0.5, 'k_psi': 1.5})
    >>> ParamTable({"k lat": 1.0})
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: 'k lat' = 1.0: expected an identifier as the name of a parameter
    """

    __slots__ = ("_items",)

    def __init__(self, data: Mapping[str, Any] | None = None) -> None:
        items: list[tuple[str, Any]] = []
        for key, value in (data or {}).items():
            if not isinstance(key, str) or not key.isidentifier():
                raise ConfigError(
                    f"{key!r} = {value!r}: expected an identifier as the name of a parameter"
                )
            items.append((key, _param_value(key, value)))
        self._items = tuple(items)

    def __getitem__(self, key: str) -> Any:
        for k, v in self._items:
            if k == key:
                return v
        raise KeyError(key)

    def __iter__(self) -> typing.Iterator[str]:
        return (k for k, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._items)))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mapping) and dict(self) == dict(other)

    def __reduce__(self) -> tuple[Any, ...]:
        return (ParamTable, (dict(self._items),))

    def __repr__(self) -> str:
        return f"ParamTable({dict(self._items)!r})"


def _param_value(key: str, value: Any) -> Any:
    """A free-form parameter's value, checked (lists become tuples)."""
    if isinstance(value, list | tuple):
        if all(isinstance(v, _SCALARS) for v in value):
            return tuple(value)
    elif isinstance(value, _SCALARS):
        return value
    elif hasattr(value, "item") and callable(value.item):  # a numpy scalar (a study's value)
        return _param_value(key, value.item())
    raise ConfigError(
        param=key, detail=f" = {value!r}: expected a number, boolean, string or a list of them"
    )


def _is_table_type(tp: Any) -> bool:
    """True for the annotation of a free-form table field (``ParamTable``)."""
    return tp is ParamTable or typing.get_origin(tp) is Mapping


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _public_fields(cls: type) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if not f.name.startswith("_") and f.init]


def renamed_fields(cls: type) -> Mapping[str, str]:
    """Old parameter names of the dataclass ``cls`` that are still read, each mapped to
    its new name (the class attribute ``RENAMED_FIELDS``; empty if it has none).

    Examples
    --------
    >>> from reachpark.planning.config import HybridAStarConfig
    >>> renamed_fields(HybridAStarConfig)["time_limit_s"]
    'wall_time_limit_s'
    """
    return getattr(cls, "RENAMED_FIELDS", None) or {}


def removed_fields(cls: type) -> Mapping[str, str]:
    """Parameters of the dataclass ``cls`` that were removed, each mapped to what took
    its place (the class attribute ``REMOVED_FIELDS``; empty if it has none).

    Examples
    --------
    >>> from reachpark.control.config import LongitudinalConfig
    >>> "x_stop" in removed_fields(LongitudinalConfig)
    True
    """
    return getattr(cls, "REMOVED_FIELDS", None) or {}


def _removed(cls: type, name: str) -> ConfigError | None:
    why = removed_fields(cls).get(name)
    return None if why is None else ConfigError(param=name, detail=f": removed; {why}")


def _current_name(cls: type, name: str, given: Iterable[str] = ()) -> str:
    """``name``, or the new name of the renamed parameter ``name`` of ``cls`` (with a
    :class:`FutureWarning`); ``given`` are the other names of the same table."""
    new = renamed_fields(cls).get(name)
    if new is None:
        return name
    if new in given:
        raise ConfigError(
            param=name, detail=f": renamed {new!r}; expected one of the two names, not both"
        )
    warnings.warn(
        f"{cls.__name__}: parameter {name!r} is deprecated, read as {new!r}",
        FutureWarning,
        stacklevel=4,
    )
    return new


def suggest(name: str, choices: Iterable[str], n: int = 3) -> tuple[str, ...]:
    """The names of ``choices`` closest to the misspelt ``name`` (at most ``n``).

    Dotted names are compared whole and, failing that, by their last component
    (``horizn`` finds ``controller.mpc.horizon``).

    Examples
    --------
    >>> suggest("horizn", ["controller.mpc.horizon", "vehicle.wheelbase"])
    ('controller.mpc.horizon',)
    """
    pool = list(dict.fromkeys(choices))
    close = difflib.get_close_matches(name, pool, n=n, cutoff=0.5)
    if not close:
        tail = name.rsplit(".", 1)[-1]
        by_tail = {c.rsplit(".", 1)[-1]: c for c in pool}
        close = [by_tail[t] for t in difflib.get_close_matches(tail, list(by_tail), n=n)]
    return tuple(close)


def unknown_name(
    name: str,
    choices: Iterable[str],
    what: str = "parameter",
    *,
    listed: Iterable[str] | None = None,
) -> ConfigError:
    """The error for the unknown key ``name``: the closest of ``choices``, or else the
    valid keys (``listed``, default ``choices``).

    Examples
    --------
    >>> str(unknown_name("horizn", ["horizon", "dt"]))
    "horizn: unknown parameter; did you mean 'horizon'?"
    """
    pool = list(dict.fromkeys(choices))
    close = suggest(name, pool)
    if close:
        return ConfigError(param=name, detail=f": unknown {what}; ", suggestions=close)
    shown = sorted(dict.fromkeys(listed if listed is not None else pool))
    more = f", ... ({len(shown)} in all)" if len(shown) > 12 else ""
    return ConfigError(
        param=name, detail=f": unknown {what}; expected one of {', '.join(shown[:12])}{more}"
    )


def flatten(
    table: Mapping[str, Any], leaves: Container[str] = (), prefix: str = ""
) -> dict[str, Any]:
    """Nested tables to dotted names (``{"a": {"b": 1}} -> {"a.b": 1}``).

    A table at a name in ``leaves`` is a value, not a level (a study's range spec).

    Examples
    --------
    >>> flatten({"controller": {"mpc": {"horizon": 30}}, "seed": 1})
    {'controller.mpc.horizon': 30, 'seed': 1}
    """
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and name not in leaves:
            out.update(flatten(value, leaves, name + "."))
        else:
            out[name] = value
    return out


def unflatten(dotted: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted names to nested tables, the inverse of :func:`flatten`.

    Examples
    --------
    >>> unflatten({"controller.mpc.horizon": 30, "seed": 1})
    {'controller': {'mpc': {'horizon': 30}}, 'seed': 1}
    """
    out: dict[str, Any] = {}
    for key, value in dotted.items():
        *heads, leaf = key.split(".")
        node = out
        for h in heads:
            node = node.setdefault(h, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{key}: {h} is given both as a value and as a table")
        node[leaf] = value
    return out


def anchor(exc: ConfigError, prefix: str, cls: type | None = None) -> ConfigError:
    """``exc`` (raised while building the field ``prefix``, of type ``cls``) anchored at
    ``prefix``: its parameter name becomes ``prefix.name``.

    This is the one place where messages get their full dotted path. Errors of the
    validators (:mod:`reachpark._validate`) carry the field name they are about;
    a message written by hand is re-anchored from its leading dotted name, dropping
    the owner the class named itself by (``vehicle.wheelbase``, ``MPCConfig.horizon``).

    Examples
    --------
    >>> e = ConfigError(param="horizon", detail=" = -3: expected an integer >= 2")
    >>> str(anchor(anchor(e, "mpc"), "controller"))
    'controller.mpc.horizon = -3: expected an integer >= 2'
    """
    if not prefix:
        return exc
    if exc.param:
        return ConfigError(
            param=f"{prefix}.{exc.param}",
            detail=exc.detail,
            suggestions=tuple(f"{prefix}.{s}" for s in exc.suggestions),
        )
    msg = str(exc)
    name = msg.split(" ", 1)[0].rstrip(":")
    tail = msg[len(name) :]
    parts = name.split(".")
    head = prefix.rsplit(".", 1)[-1]
    owners = {head} | ({cls.__name__} if cls is not None else set())
    for k in range(len(parts) - 1, 0, -1):
        if parts[k - 1] in owners:
            return ConfigError(param=f"{prefix}.{'.'.join(parts[k:])}", detail=tail)
    named = tail.startswith((" =", ":")) or not tail
    if name and named and parts[0].split("[", 1)[0].isidentifier():
        return ConfigError(param=f"{prefix}.{name}", detail=tail)
    return ConfigError(f"{prefix}: {msg}")


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _convert(tp: Any, value: Any, where: str) -> Any:
    """Convert a TOML value to the annotated type ``tp`` (recursively)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if _is_table_type(tp):
        if not isinstance(value, Mapping):
            raise _bad(where, value, "a table of parameters")
        try:
            return ParamTable(value)
        except ConfigError as exc:
            raise anchor(exc, where) from None
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors: list[ConfigError] = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _convert(a, value, where)
            except ConfigError as exc:
                errors.append(exc)
        if errors:
            raise errors[0]
        raise _bad(where, value, "a valid value")
    if _is_dataclass_type(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise _bad(where, value, f"a table of {tp.__name__} fields")
        try:
            return _build(tp, value)
        except ConfigError as exc:
            raise anchor(exc, where, tp) from None
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise _bad(where, value, "a list")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise _bad(where, value, f"a list of {len(args)} values")
        return tuple(
            _convert(a, v, f"{where}[{i}]")
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is typing.Literal:
        if value not in args:
            raise _bad(where, value, f"one of {', '.join(map(repr, args))}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise _bad(where, value, "true or false")
        return value
    if tp is int:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
            or int(value) != value
        ):
            raise _bad(where, value, "an integer")
        return int(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _bad(where, value, "a number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise _bad(where, value, "a string")
        return value
    return value


def _bad(where: str, value: Any, expected: str) -> ConfigError:
    return ConfigError(param=where, detail=f" = {value!r}: expected {expected}")


def _build(cls: type[T], data: Mapping[str, Any]) -> T:
    """``cls`` from ``data``; errors name the fields relative to ``cls``."""
    hints = _hints(cls)
    names = [f.name for f in _public_fields(cls)]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        key = _current_name(cls, key, data)
        if key not in names:
            raise _removed(cls, key) or unknown_name(key, names + dotted_fields(cls), listed=names)
        kwargs[key] = _convert(hints[key], value, key)
    return cls(**kwargs)


def from_mapping(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build the dataclass ``cls`` from ``data``, recursively and strictly.

    Unknown keys raise :class:`ConfigError` naming the closest valid ones; values are
    type-checked against the annotations and then validated by the dataclass itself.
    Every message names the full dotted path of the parameter (:func:`anchor`).

    Parameters
    ----------
    cls : type
        A (frozen) dataclass type.
    data : mapping
        Field values; nested dataclasses as nested mappings.
    where : str
        Dotted path of ``cls`` in the whole tree (e.g. ``"controller.mpc"``).

    Examples
    --------
    >>> from reachpark.control.config import MPCConfig
    >>> from_mapping(MPCConfig, {"horizon": 30}).horizon
    30
    >>> from_mapping(MPCConfig, {"horizon": -3}, "controller.mpc")
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: controller.mpc.horizon = -3: expected an integer >= 2
    """
    try:
        return _build(cls, data)
    except ConfigError as exc:
        raise anchor(exc, where, cls) from None


def to_mapping(obj: Any) -> Any:
    """Turn a dataclass tree into plain dicts, lists and scalars (JSON/TOML-ready)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in _public_fields(type(obj))}
    if isinstance(obj, tuple | list):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, Mapping):
        return {str(k): to_mapping(v) for k, v in obj.items()}
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalar
        return obj.item()
    return obj


def dotted_fields(obj_or_cls: Any, prefix: str = "") -> list[str]:
    """All leaf parameter names of a dataclass tree as dotted names."""
    cls = obj_or_cls if isinstance(obj_or_cls, type) else type(obj_or_cls)
    hints = _hints(cls)
    out: list[str] = []
    for f in _public_fields(cls):
        name = f"{prefix}{f.name}"
        tp = hints[f.name]
        value = None if isinstance(obj_or_cls, type) else getattr(obj_or_cls, f.name)
        if value is not None and dataclasses.is_dataclass(value):
            out.extend(dotted_fields(value, name + "."))
        elif value is None and _is_dataclass_type(_tree_type(tp)):
            out.extend(dotted_fields(_tree_type(tp), name + "."))
        else:
            out.append(name)
    return out


def _tree_type(tp: Any) -> Any:
    """The dataclass of an (optional) dataclass annotation, else ``tp``."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        classes = [a for a in typing.get_args(tp) if _is_dataclass_type(a)]
        if len(classes) == 1:
            return classes[0]
    return tp


def check_names(obj: Any, names: Iterable[str]) -> None:
    """Raise :class:`ConfigError` for the first dotted name that is no parameter of the
    dataclass tree ``obj`` (a leaf or a sub-tree), naming the closest valid ones."""
    for name in names:
        node: Any = obj
        parts = name.split(".")
        for i, part in enumerate(parts):
            cls = node if isinstance(node, type) else type(node)
            fields = [f.name for f in _public_fields(cls)] if _is_dataclass_type(cls) else []
            part = renamed_fields(cls).get(part, part)
            if part not in fields:
                where = ".".join(parts[:i])
                if not fields:
                    raise ConfigError(param=name, detail=": not a parameter (a value, not a table)")
                rest = ".".join(parts[i:])
                error = (_removed(cls, part) if i == len(parts) - 1 else None) or unknown_name(
                    rest, fields + dotted_fields(node), listed=fields
                )
                raise anchor(error, where)
            if _is_table_type(_hints(cls)[part]):
                if len(parts) > i + 2 or not all(p.isidentifier() for p in parts[i + 1 :]):
                    raise ConfigError(
                        param=name, detail=": expected a table's name and one key after it"
                    )
                break
            value = getattr(node, part, None) if not isinstance(node, type) else None
            node = value if dataclasses.is_dataclass(value) else _tree_type(_hints(cls)[part])


def apply_overrides(obj: T, overrides: Mapping[str, Any]) -> T:
    """Return a copy of the dataclass tree ``obj`` with dotted-name overrides applied.

    Messages name the full dotted path from ``obj`` (:func:`anchor`).

    Examples
    --------
    >>> from reachpark.vehicle import VehicleParams
    >>> apply_overrides(VehicleParams(), {"max_speed": 0.8}).max_speed
    0.8
    >>> apply_overrides(VehicleParams(), {"max_speed": "fast"})
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: max_speed = 'fast': expected a number
    """
    dotted = flatten(overrides)
    heads = {k.split(".", 1)[0] for k in dotted}
    dotted = {
        ".".join((_current_name(type(obj), k.split(".", 1)[0], heads), *k.split(".")[1:])): v
        for k, v in dotted.items()
    }
    check_names(obj, dotted)
    hints = _hints(type(obj))
    changes: dict[str, Any] = {}
    for head, value in unflatten(dotted).items():
        current = getattr(obj, head)
        if isinstance(value, dict) and dataclasses.is_dataclass(current):
            try:
                changes[head] = apply_overrides(current, value)
            except ConfigError as exc:
                raise anchor(exc, head, type(current)) from None
        elif isinstance(value, dict) and isinstance(current, ParamTable):
            changes[head] = _convert(hints[head], {**current, **value}, head)  # merged
        else:
            changes[head] = _convert(hints[head], value, head)
    try:
        return dataclasses.replace(obj, **changes)  # type: ignore[type-var]
    except TypeError as exc:
        raise ConfigError(str(exc)) from None


def config_hash(obj: Any, *, length: int = 16) -> str:
    """A stable hash of a configuration tree (or any JSON-able value)."""
    blob = json.dumps(to_mapping(obj), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:length]
