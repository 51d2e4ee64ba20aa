"""How thorough a test run is: ``default`` (the README's test command) or ``thorough``.

A few long checks run a smaller sample in the default run and their full sample when
``REACHPARK_TEST_PROFILE=thorough``; they carry the ``thorough`` mark, and CI
(``.ci/run``) runs them again that way after the README's command. The default sample
is a prefix of the thorough one where the test draws from a seeded generator, so the
default run checks a subset of what the thorough run checks, never something else.
Hypothesis tests without their own ``max_examples`` take 100 examples by default and
500 in the thorough profile (``tests/conftest.py`` loads the profile).
"""

from __future__ import annotations

import os

__all__ = ["PROFILES", "PROFILE_ENV", "count", "profile"]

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
