"""Exception hierarchy of reachpark.

Every exception raised on misuse subclasses :class:`ReachparkError` and a built-in,
so callers can catch either. Failures of an algorithm on valid input (no path found,
solver did not converge) are *data* on result objects, not exceptions.
"""

from __future__ import annotations

__all__ = [
    "CacheMismatchError",
    "ConfigError",
    "MissingDependencyError",
    "OutputError",
    "PluginError",
    "ReachparkError",
    "ScenarioError",
]


class ReachparkError(Exception):
    """Base class of every exception raised by reachpark."""


class ConfigError(ReachparkError, ValueError):
    """A parameter or configuration value is invalid.

    The message names the parameter, the value given and what was expected.

    Parameters
    ----------
    message : str
        The whole message (used as is when ``param`` is empty).
    param : str
        Dotted name of the parameter, relative to the object that raised the error;
        :func:`reachpark.config.anchor` prefixes it with the path of that object in
        the configuration tree.
    detail : str
        The message after the name (``" = -3: expected an integer >= 2"``).
    owner : str
        Shown before ``param`` until the error is anchored (``"MPCConfig"``).
    suggestions : tuple of str
        Close valid names (relative like ``param``), shown as ``did you mean ...?``.

    Examples
    --------
    >>> str(ConfigError(param="horizon", detail=" = -3: expected an integer >= 2"))
    'horizon = -3: expected an integer >= 2'
    """

    def __init__(
        self,
        message: str = "",
        *,
        param: str = "",
        detail: str = "",
        owner: str = "",
        suggestions: tuple[str, ...] = (),
    ) -> None:
        self.param = param
        self.detail = detail
        self.owner = owner
        self.suggestions = tuple(suggestions)
        if param:
            hint = f"did you mean {', '.join(map(repr, self.suggestions))}?" if suggestions else ""
            message = f"{owner + '.' if owner else ''}{param}{detail}{hint}"
        super().__init__(message)


class ScenarioError(ConfigError):
    """A scenario file (or built-in scenario name) is invalid or unknown."""


class MissingDependencyError(ReachparkError, ImportError):
    """An optional dependency (an extra such as ``study`` or ``dataframe``) is not
    installed; the message says how to install it."""


class PluginError(ConfigError):
    """A plugin (a module or file that registers extensions) cannot be loaded."""


class CacheMismatchError(ReachparkError, ValueError):
    """A cached result was computed for other parameters than the ones requested."""


class OutputError(ReachparkError, OSError):
    """An output cannot be written without losing data.

    The file is not one this command writes (another program's file, another study's
    results), or another process is writing it right now. Nothing was changed.
    """
