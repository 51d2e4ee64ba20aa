"""Small helpers to validate frozen configuration dataclasses (internal).

Every check raises a :class:`~reachpark.errors.ConfigError` anchored at the field it
checks (``param``), so the configuration loader can name the field's full dotted path
whatever ``owner`` the class shows when it is built directly.
"""

from __future__ import annotations

import math
from typing import Any

from reachpark.errors import ConfigError

__all__ = [
    "MAX_SEED",
    "check_bool",
    "check_finite",
    "check_in",
    "check_int",
    "check_positive",
    "check_range",
    "check_seed",
    "check_type",
    "fail",
    "short_repr",
]


def fail(owner: str, name: str, value: str, expected: str) -> ConfigError:
    """The error ``owner.name = value: expected ...``, anchored at the field ``name``
    (:func:`reachpark.config.anchor` replaces ``owner`` by the field's full path)."""
    return ConfigError(param=name, detail=f" = {value}: expected {expected}", owner=owner)


def check_finite(owner: str, name: str, value: Any) -> float:
    """Return ``value`` as float, raising :class:`ConfigError` if it is not finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise fail(owner, name, repr(value), "a finite number") from None
    if isinstance(value, bool) or not math.isfinite(v):
        raise fail(owner, name, repr(value), "a finite number")
    return v


def check_positive(owner: str, name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as float, raising if it is not (strictly) positive."""
    v = check_finite(owner, name, value)
    if v < 0 or (v == 0 and not allow_zero):
        expected = "a number >= 0" if allow_zero else "a number > 0"
        raise fail(owner, name, repr(value), expected)
    return v


def check_range(
    owner: str,
    name: str,
    value: Any,
    lo: float,
    hi: float,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """Return ``value`` as float, raising if it lies outside ``[lo, hi]`` (or open ends)."""
    v = check_finite(owner, name, value)
    bad = (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi))
    if bad:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise fail(owner, name, repr(value), f"a number in {lb}{lo}, {hi}{rb}")
    return v


def check_int(owner: str, name: str, value: Any, *, minimum: int = 0) -> int:
    """Return ``value`` as int, raising if it is not an integer >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value:
        raise fail(owner, name, repr(value), f"an integer >= {minimum}")
    if int(value) < minimum:
        raise fail(owner, name, repr(value), f"an integer >= {minimum}")
    return int(value)


#: The largest seed: seeds are written as 64-bit signed integers (Parquet, NPZ), and
#: every random generator of the loop takes them as they are.
MAX_SEED = 2**63 - 1


def check_seed(owner: str, name: str, value: Any, *, maximum: int = MAX_SEED) -> int:
    """Return ``value`` as an int seed in ``0 .. maximum``, raising otherwise.

    An integer-valued float is accepted only where it is exact (below 2**53): a
    larger float names another seed than the one written.

    Examples
    --------
    >>> check_seed("", "seed", 7)
    7
    >>> check_seed("", "seed", 2**64)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: seed = 18446744073709551616: expected an integer seed ...
    """
    expected = f"an integer seed from 0 to {maximum}"
    if isinstance(value, float) and value.is_integer() and abs(value) <= 2**53:
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= maximum:
        raise fail(owner, name, short_repr(value), expected)
    return value


def check_in(owner: str, name: str, value: Any, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise."""
    if value not in choices:
        raise fail(owner, name, repr(value), f"one of {', '.join(map(repr, choices))}")
    return value


def short_repr(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check_type(name: str, value: Any, types: type | tuple[type, ...], expected: str) -> Any:
    """Return ``value`` if it is an instance of ``types`` (bool never passes for a
    number), else raise :class:`ConfigError` naming ``expected``."""
    number = isinstance(types, type) and types in (int, float)
    if not isinstance(value, types) or (number and isinstance(value, bool)):
        raise fail("", name, short_repr(value), expected)
    return value


def check_bool(owner: str, name: str, value: Any) -> bool:
    """Return ``value`` if it is a bool (``"no"``, ``0``, ``None`` are refused)."""
    if not isinstance(value, bool):
        raise fail(owner, name, short_repr(value), "True or False")
    return value
