"""Exception hierarchy of reachpark.

Every exception raised on misuse subclasses :class:`ReachparkError` and a built-in,
so callers can catch either. Failures of an algorithm on valid input (no path found,
solver did not converge) are *data* on result objects, not exceptions.
"""

from __future__ import annotations

__all__ = [
    "CacheMismatchError",
    "ConfigError",
    "OutputError",
    "ReachparkError",
    "ScenarioError",
]


class ReachparkError(Exception):
    """Base class of every exception raised by reachpark."""


class ConfigError(ReachparkError, ValueError):
    """A parameter or configuration value is invalid.

    The message names the parameter, the value given and what was expected.
    """


class ScenarioError(ConfigError):
    """A scenario file (or built-in scenario name) is invalid or unknown."""


class CacheMismatchError(ReachparkError, ValueError):
    """A cached result was computed for other parameters than the ones requested."""


class OutputError(ReachparkError, OSError):
    """An output cannot be written without losing data.

    The file is not one this command writes (another program's file, another study's
    results), or another process is writing it right now. Nothing was changed.
    """
