"""How thorough a test run is: ``default`` (the README's test command) or ``thorough``.

A few long checks run a smaller sample in the default run and their full sample when
``REACHPARK_TEST_PROFILE=thorough``; they carry the ``thorough`` mark, and CI
(``.ci/run``) runs them again that way after the README's command. The default sample
is a prefix of the thorough one where the test draws from a seeded generator, and a
subset of its variants where the test is parametrised (:func:`variants`), so the
default run checks a subset of what the thorough run checks, never something else.
Hypothesis tests without their own ``max_examples`` take 100 examples by default and
500 in the thorough profile (``tests/conftest.py`` loads the profile).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TypeVar

T = TypeVar("T")

__all__ = ["PROFILES", "PROFILE_ENV", "count", "profile", "variants"]

PROFILE_ENV = "REACHPARK_TEST_PROFILE"
PROFILES = ("default", "thorough")


def profile() -> str:
    """The profile named by ``$REACHPARK_TEST_PROFILE`` (``default`` when unset).

    Raises
    ------
    ValueError
        The variable names no profile.
    """
    name = os.environ.get(PROFILE_ENV, "").strip() or "default"
    if name not in PROFILES:
        raise ValueError(f"{PROFILE_ENV} = {name!r}: expected one of {', '.join(PROFILES)}")
    return name


def count(default: int, thorough: int) -> int:
    """``default`` in the default profile, ``thorough`` in the thorough one.

    >>> count(100, 400) in (100, 400)
    True
    """
    return thorough if profile() == "thorough" else default


def variants(every: Sequence[T], default: Sequence[T]) -> list[T]:
    """The parameters of a test with long variants: those of ``every`` that are in
    ``default`` in the default profile, all of ``every`` in the thorough one (in
    ``every``'s order both times).

    Raises
    ------
    ValueError
        ``default`` names a value that is not in ``every``, or none.

    >>> variants(["a", "b", "c"], ["c", "a"]) in (["a", "c"], ["a", "b", "c"])
    True
    """
    missing = [v for v in default if v not in every]
    if missing or not default:
        raise ValueError(f"default variants {list(default)!r}: expected some of {list(every)!r}")
    return list(every) if profile() == "thorough" else [v for v in every if v in default]
