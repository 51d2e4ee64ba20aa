"""What tells the runs of a report apart: the planning stage (and whether it is a
fallback) and the parameters that differ between the runs, as labels for rows,
headings and legends.

Plain functions on plain data (the parameters of ``Scenario.to_dict()``, flattened to
dotted names), so that tables, figures, the CLI and the text use the same words.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "FALLBACK_MARK",
    "LABEL_PARAMETERS",
    "PROJECT_PROFILE_NOTE",
    "differing_parameters",
    "flatten",
    "guarded_plan",
    "method_label",
    "parameter_label",
    "parameter_value",
    "run_label",
]

#: Marker of a run planned by a fallback stage (tables, legends, the CLI).
FALLBACK_MARK = "⚠"

#: Parameters that label a run, in this order (dotted name, short label): what a
#: reader asks first about two runs that differ.
LABEL_PARAMETERS: tuple[tuple[str, str], ...] = (
    ("controller.type", "controller"),
    ("controller.estimator", "estimator"),
    ("disturbance.name", "disturbance profile"),
    ("disturbance.scale", "disturbance scale"),
    ("planner.selection.mode", "selection"),
    ("planner.reachable.body", "body model"),
    ("planner.clothoid.law", "curvature law"),
    ("planner.smoother.enabled", "smoother"),
    ("planner.hybrid_astar.goal_patience", "goal patience"),
    ("controller.standstill_steering", "standstill steering"),
)

#: Parameters that never label a run (names, file paths, the lot's geometry: the lot
#: is the scenario column).
_NOT_LABELS = ("name", "description", "source", "seed")

#: Said wherever a built-in disturbance profile is used: its bounds are ours.
PROJECT_PROFILE_NOTE = "bounds of this project's choice; the paper gives none"


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings to dotted names.

    Examples
    --------
    >>> flatten({"a": {"b": 1}, "c": 2})
    {'a.b': 1, 'c': 2}
    """
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def guarded_plan(reasons: Any, message: str) -> bool:
    """Whether the wall-clock guard stopped a search of a plan (a result that depends on
    machine load): a failed stage's status (``fallback_reasons``) or the plan's message
    says so.

    Examples
    --------
    >>> guarded_plan([{"method": "reachable", "status": "time_limit"}], "planned")
    True
    >>> guarded_plan([], "planned: 1 gear shift(s)")
    False
    """
    statuses = [str(r.get("status")) for r in reasons or () if isinstance(r, Mapping)]
    return "time_limit" in statuses or "wall-clock guard" in str(message)


def method_label(method: str | None, fallback: bool, guarded: bool = False) -> str:
    """The planning stage of a run, marked when it is a fallback, and when the
    wall-clock guard stopped a search of it (``guarded``: the plan depends on load).

    Examples
    --------
    >>> method_label("reachable", False)
    'reachable'
    >>> method_label("extended", True)
    'extended ⚠ fallback'
    >>> method_label("extended", True, guarded=True)
    'extended ⚠ fallback ⚠ wall-clock guard'
    >>> method_label("", False)
    '–'
    """
    if not method:
        return "–"
    label = f"{method} {FALLBACK_MARK} fallback" if fallback else str(method)
    return f"{label} {FALLBACK_MARK} wall-clock guard" if guarded else label


def parameter_label(key: str) -> str:
    """The short label of a dotted parameter name (the name itself if it has none).

    Examples
    --------
    >>> parameter_label("controller.type"), parameter_label("controller.mpc.horizon")
    ('controller', 'controller.mpc.horizon')
    """
    return dict(LABEL_PARAMETERS).get(key, key)


def parameter_value(value: Any) -> str:
    """A parameter value as a label (``true``/``false``, ``6g`` numbers, ``–``).

    Examples
    --------
    >>> parameter_value(True), parameter_value(0.5), parameter_value(None), parameter_value("ekf")
    ('true', '0.5', '–', 'ekf')
    """
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(parameter_value(v) for v in value) + "]"
    return str(value)


def differing_parameters(parameters: Sequence[Mapping[str, Any]]) -> list[str]:
    """The dotted names whose values differ between the runs, labelling parameters
    (:data:`LABEL_PARAMETERS`) first, then the others in first-seen order; the lot and
    start pose are left out (they make the scenario).

    Parameters
    ----------
    parameters : sequence of mapping
        ``Scenario.to_dict()`` of each run (nested or flattened).

    Examples
    --------
    >>> a = {"controller": {"type": "mpc", "estimator": "none"}, "seed": 0}
    >>> b = {"controller": {"type": "lqr", "estimator": "none"}, "seed": 1}
    >>> differing_parameters([a, b])
    ['controller.type']
    """
    flats = [flatten(p or {}) for p in parameters]
    if len(flats) < 2:
        return []
    keys = list(dict.fromkeys(k for f in flats for k in f))
    varying = [
        k
        for k in keys
        if k not in _NOT_LABELS
        and not k.startswith(("lot.", "start.", "vehicle."))
        and len({repr(f.get(k)) for f in flats}) > 1
    ]
    first = [k for k, _ in LABEL_PARAMETERS if k in varying]
    return first + [k for k in varying if k not in first]


def run_label(parameters: Mapping[str, Any], keys: Sequence[str]) -> str:
    """A run's label from the parameters ``keys`` (e.g. :func:`differing_parameters`):
    ``"controller lqr, estimator ekf"``; empty when ``keys`` is.

    Examples
    --------
    >>> run_label({"controller": {"type": "lqr", "estimator": "ekf"}},
    ...           ["controller.type", "controller.estimator"])
    'controller lqr, estimator ekf'
    """
    flat = flatten(parameters or {})
    return ", ".join(f"{parameter_label(k)} {parameter_value(flat.get(k))}" for k in keys)
