"""Tuned values as a configuration file: dotted-name overrides written as TOML with
nested tables, which ``reachpark simulate --config FILE`` reads back as the same
overrides.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from reachpark.errors import ConfigError
from reachpark.studies.definition import Study
from reachpark.studies.tune_storage import StoredBest

__all__ = [
    "best_config_toml",
    "config_toml",
    "fixed_config",
    "overrides_to_toml",
]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        import json

        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ConfigError(f"{v!r}: cannot be written as a TOML value")


def fixed_config(study: Study) -> dict[str, Any]:
    """What every trial of ``study`` shares besides its tuned parameters: ``plugins``
    (normalised, :mod:`reachpark.plugins`; only when there are any) and the fixed
    ``[overrides]``, by dotted name."""
    plugins = list(dict.fromkeys(p for s in study.scenarios for p in s.plugins))
    return {**({"plugins": plugins} if plugins else {}), **study.overrides}


def config_toml(config: Mapping[str, Any], *, comment: str = "") -> str:
    """A complete configuration (dotted names, ``plugins``) as a ``--config`` file.

    Examples
    --------
    >>> print(config_toml({"controller.type": "lqr", "controller.lqr.q_lat": 30.0}), end="")
    [controller]
    type = "lqr"
    <BLANKLINE>
    [controller.lqr]
    q_lat = 30.0
    """
    return overrides_to_toml(config, comment=comment)


def overrides_to_toml(overrides: Mapping[str, Any], *, comment: str = "") -> str:
    """Dotted-name overrides as TOML with nested tables.

    ``{"controller.mpc.horizon": 25}`` becomes ``[controller.mpc]`` / ``horizon = 25``,
    which ``reachpark simulate --config FILE`` reads back as the same overrides.
    """
    tables: dict[str, list[tuple[str, Any]]] = {}
    for name, value in overrides.items():
        table, _, key = name.rpartition(".")
        tables.setdefault(table, []).append((key, value))
    lines = [f"# {c}" if c else "#" for c in comment.splitlines()] if comment else []
    for key, value in tables.pop("", []):
        lines.append(f"{key} = {_toml_value(value)}")
    for table in sorted(tables):
        if lines:
            lines.append("")
        lines.append(f"[{table}]")
        for key, value in tables[table]:
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def best_config_toml(study: Study, best: StoredBest) -> str:
    """The complete configuration of a stored best trial (:func:`fixed_config` and its
    parameters) as a ``--config`` file, as ``reachpark tune --out`` writes it."""
    head = f"best trial {best.best_trial} of study {study.name!r}: objective {best.best_value:.6g}"
    return config_toml({**fixed_config(study), **best.params}, comment=head)
