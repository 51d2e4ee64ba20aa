"""Build, override and serialise nested frozen configuration dataclasses.

Every configuration object of reachpark is a frozen dataclass; a run is one tree of
them (see :class:`reachpark.scenario.Scenario`). This module turns mappings (from
TOML) into such trees with strict validation, applies dotted-name overrides such as
``{"controller.mpc.horizon": 30}``, and turns trees back into plain mappings.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from reachpark.errors import ConfigError

__all__ = [
    "apply_overrides",
    "config_hash",
    "dotted_fields",
    "from_mapping",
    "to_mapping",
]

T = TypeVar("T")


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _public_fields(cls: type) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if not f.name.startswith("_") and f.init]


def _closest(name: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(name, choices, n=3, cutoff=0.5)
    if close:
        return f"did you mean {', '.join(map(repr, close))}?"
    return f"expected one of {', '.join(sorted(choices))}"


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _convert(tp: Any, value: Any, where: str) -> Any:
    """Convert a TOML value to the annotated type ``tp`` (recursively)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _convert(a, value, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"{where} = {value!r}: invalid value")
    if _is_dataclass_type(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} = {value!r}: expected a table of {tp.__name__} fields")
        return from_mapping(tp, value, where)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where} = {value!r}: expected a list")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{where} = {value!r}: expected a list of {len(args)} values")
        return tuple(
            _convert(a, v, f"{where}[{i}]")
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{where} = {value!r}: expected one of {', '.join(map(repr, args))}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: expected true or false")
        return value
    if tp is int:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
            or int(value) != value
        ):
            raise ConfigError(f"{where} = {value!r}: expected an integer")
        return int(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} = {value!r}: expected a number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string")
        return value
    return value


def from_mapping(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build the dataclass ``cls`` from ``data``, recursively and strictly.

    Unknown keys raise :class:`ConfigError` naming the closest valid ones; values are
    type-checked against the annotations and then validated by the dataclass itself.

    Parameters
    ----------
    cls : type
        A (frozen) dataclass type.
    data : mapping
        Field values; nested dataclasses as nested mappings.
    where : str
        Dotted prefix used in error messages (e.g. ``"controller.mpc"``).
    """
    hints = _hints(cls)
    names = [f.name for f in _public_fields(cls)]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        full = f"{where}.{key}" if where else key
        if key not in names:
            raise ConfigError(f"{full}: unknown parameter; {_closest(key, names)}")
        kwargs[key] = _convert(hints[key], value, full)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        msg = str(exc)
        if where and not msg.startswith(where):
            # Re-anchor the message at the full dotted name.
            head = where.rsplit(".", 1)[-1]
            if msg.startswith(head + "."):
                msg = where + msg[len(head) :]
            elif msg.startswith(cls.__name__ + "."):
                msg = where + msg[len(cls.__name__) :]
            else:
                msg = f"{where}: {msg}"
        raise ConfigError(msg) from None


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
        elif value is None and _is_dataclass_type(tp):
            out.extend(dotted_fields(tp, name + "."))
        else:
            out.append(name)
    return out


def _anchor(head: str, current: Any, msg: str) -> str:
    """Re-anchor the dotted name that starts ``msg`` (raised inside the field ``head``,
    whose value is ``current``) at ``head``, once: the dataclasses name their own fields
    by their usual owner (``vehicle.wheelbase``, ``planner.reachable.resolution_x``) or
    class (``MPCConfig.horizon``), and nested overrides by the bare field name."""
    token = msg.split(" ", 1)[0]
    name = token.rstrip(":")
    tail = msg[len(name) :]
    parts = name.split(".")
    for k in range(len(parts) - 1, 0, -1):
        if parts[k - 1] in (head, type(current).__name__):
            return f"{head}.{'.'.join(parts[k:])}{tail}"
    fields = {f.name for f in _public_fields(type(current))}
    if parts[0].split("[", 1)[0] in fields or parts[0].isidentifier():
        return f"{head}.{msg}"
    return f"{head}: {msg}"


def apply_overrides(obj: T, overrides: Mapping[str, Any]) -> T:
    """Return a copy of the dataclass tree ``obj`` with dotted-name overrides applied.

    Examples
    --------
    >>> from reachpark.vehicle import VehicleParams
    >>> apply_overrides(VehicleParams(), {"max_speed": 0.8}).max_speed
    0.8
    """
    nested: dict[str, Any] = {}
    for key, value in overrides.items():
        head, _, rest = key.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            nested[head] = value
    cls = type(obj)
    hints = _hints(cls)
    names = [f.name for f in _public_fields(cls)]
    changes: dict[str, Any] = {}
    for head, value in nested.items():
        if head not in names:
            valid = dotted_fields(obj)
            guess = difflib.get_close_matches(
                head, list(dict.fromkeys(names + valid)), n=3, cutoff=0.5
            )
            hint = (
                f"did you mean {', '.join(map(repr, guess))}?"
                if guess
                else (f"expected one of {', '.join(names)}")
            )
            raise ConfigError(f"{head}: unknown parameter; {hint}")
        current = getattr(obj, head)
        if isinstance(value, dict) and dataclasses.is_dataclass(current):
            try:
                changes[head] = apply_overrides(current, value)
            except ConfigError as exc:
                raise ConfigError(_anchor(head, current, str(exc))) from None
        else:
            changes[head] = _convert(hints[head], value, head)
    try:
        return dataclasses.replace(obj, **changes)  # type: ignore[type-var]
    except ConfigError:
        raise
    except TypeError as exc:
        raise ConfigError(str(exc)) from None


def config_hash(obj: Any, *, length: int = 16) -> str:
    """A stable hash of a configuration tree (or any JSON-able value)."""
    blob = json.dumps(to_mapping(obj), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:length]
