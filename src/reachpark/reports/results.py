"""Our results beside the paper's: the comparison rows, their table and a text form."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from reachpark.paper_reference import paper_values
from reachpark.presets import PAPER_WAY
from reachpark.reports.entries import VARIANT_NO_STANDSTILL, VARIANT_PAPER_WAY, ReportEntry
from reachpark.reports.labels import (
    differing_parameters,
    flatten,
    method_label,
    parameter_label,
    parameter_value,
)
from reachpark.reports.table import Cell, Table, format_ratio, format_value

__all__ = [
    "EXTRA_METRICS",
    "ROW_VARIANTS",
    "STANDSTILL_LABELS",
    "TABLE_METRICS",
    "final_position_error",
    "paper_comparison",
    "paper_deviations",
    "ratio",
    "results_table",
    "results_text",
]

#: Columns of the results table: (metric key, label, unit).
TABLE_METRICS: tuple[tuple[str, str, str], ...] = (
    ("rmse_lat_m", "lateral RMSE", "m"),
    ("rmse_psi_rad", "heading RMSE", "rad"),
    ("max_lat_m", "lateral max", "m"),
    ("max_psi_rad", "heading max", "rad"),
    ("gear_shifts", "gear shifts", ""),
)

#: Further columns of the results table (no paper value): (metric key, label, unit).
EXTRA_METRICS: tuple[tuple[str, str, str], ...] = (
    ("stops_not_at_cusps", "stops not at cusps", ""),
    ("final_steer_rad", "final steering", "rad"),
    ("max_ref_steer_rate_rad_s", "plan steering rate", "rad/s"),
    ("time_to_park_s", "time to park", "s"),
)

#: ``standstill`` label of a results row: the main run, the paper's behaviour.
STANDSTILL_LABELS = {"": "yes (ours)", VARIANT_NO_STANDSTILL: "no (paper)"}

#: Variants that get a row of the results table, in their order after the main run.
ROW_VARIANTS = ("", VARIANT_NO_STANDSTILL, VARIANT_PAPER_WAY)


def paper_deviations(parameters: Mapping[str, Any]) -> list[str]:
    """What a run's configuration does differently from the paper's method the paper's
    way (:data:`reachpark.presets.PAPER_WAY`), as ``"label value"`` items.

    Examples
    --------
    >>> paper_deviations({"planner": {"selection": {"mode": "goal_set"}}})[:1]
    ['selection goal_set']
    """
    flat = flatten(parameters or {})
    return [
        f"{parameter_label(k)} {parameter_value(flat.get(k))}"
        for k, v in PAPER_WAY.items()
        if flat.get(k) != v
    ]


def ratio(ours: Any, paper: Any) -> float | None:
    """``ours / paper``, or None when either is missing, not finite, or paper is 0.

    Examples
    --------
    >>> ratio(0.01, 0.02)
    0.5
    >>> ratio(0.01, None) is None
    True
    """
    try:
        o, p = float(ours), float(paper)
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(o) and math.isfinite(p)) or p == 0:
        return None
    return o / p


def final_position_error(metrics: dict[str, Any]) -> float | None:
    """Distance of the final rear-axle position from the goal [m] (None if unknown)."""
    try:
        return math.hypot(float(metrics["final_long_m"]), float(metrics["final_lat_m"]))
    except (KeyError, TypeError, ValueError):
        return None


def paper_comparison(entries: Iterable[ReportEntry]) -> list[dict[str, Any]]:
    """The results table beside the paper's: one row per main run, then one per run of
    the paper's behaviour (no standstill steering) and one per run of the paper's
    method the paper's way, after its main run.

    Each row has ``scenario``, ``name``, ``variant``, ``standstill`` (``"yes (ours)"``
    or ``"no (paper)"``), ``method`` (the planning stage, marked when it is a
    fallback), ``fallback``, ``deviations`` (:func:`paper_deviations`), ``status``,
    ``parameters``, and for every key of :data:`TABLE_METRICS` the keys ``<key>``,
    ``<key>_paper``, ``<key>_ratio`` (ours / paper, None where the paper gives no
    value), plus ``final_pos_m`` (distance of the final rear-axle position from the
    goal), ``final_psi_rad`` and the keys of :data:`EXTRA_METRICS`. The
    ``gear_shifts`` column is the plan's (the paper's Fig. 7 caption counts the plan's);
    ``gear_shifts_driven`` is the closed loop's.
    """
    entries = list(entries)
    main = [e for e in entries if not e.variant]
    by_variant = {v: {e.scenario: e for e in entries if e.variant == v} for v in ROW_VARIANTS[1:]}
    ordered = [
        x
        for e in main
        for x in (e, *(by_variant[v].get(e.scenario) for v in ROW_VARIANTS[1:]))
        if x is not None
    ]
    rows = []
    for e in ordered:
        m = e.metrics
        paper = paper_values(e.scenario)
        row: dict[str, Any] = {
            "scenario": e.scenario,
            "name": e.name,
            "variant": e.variant,
            "standstill": STANDSTILL_LABELS[VARIANT_NO_STANDSTILL if e.variant else ""],
            "method": method_label(e.method, e.fallback, e.guarded),
            "fallback": e.fallback,
            "guarded": e.guarded,
            "deviations": paper_deviations(e.parameters),
            "status": e.status,
            "parameters": e.parameters,
        }
        for key, _, _ in TABLE_METRICS:
            ours = e.plan_gear_shifts if key == "gear_shifts" else m.get(key)
            row[key] = ours
            row[f"{key}_paper"] = paper.get(key)
            row[f"{key}_ratio"] = ratio(ours, paper.get(key))
        row["gear_shifts_driven"] = m.get("gear_shifts")
        row["final_pos_m"] = final_position_error(m)
        row["final_psi_rad"] = m.get("final_psi_rad")
        for key, _, _ in EXTRA_METRICS:
            row[key] = m.get(key)
        rows.append(row)
    return rows


def _label_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Parameters that tell the rows apart, besides those of the paper's method (which
    the ``vs the paper's method`` column says)."""
    keys = differing_parameters([r.get("parameters") or {} for r in rows])
    return [k for k in keys if k not in PAPER_WAY]


def _differs_cell(r: dict[str, Any]) -> str:
    if r.get("variant") == VARIANT_PAPER_WAY:
        return "none: the paper's method, the paper's way"
    return ", ".join(r.get("deviations") or ()) or "none"


def results_table(rows: Sequence[dict[str, Any]], notes: Sequence[str] = ()) -> Table:
    """The rows of :func:`paper_comparison` as a :class:`Table`.

    First the scenario and the parameters that differ between the runs (controller,
    estimator, disturbance profile, ...; see
    :func:`reachpark.reports.labels.differing_parameters`); where a row is of a paper
    case, what its configuration does differently from the paper's method the paper's
    way; the planning stage (marked ``⚠ fallback`` when a fallback planned the run) and
    the status; then each metric, with the paper's value and the ratio only for the
    metrics the paper gives a value for in some row.
    """
    labels = _label_columns(rows)
    has_paper = {
        key: any(r.get(f"{key}_paper") is not None for r in rows) for key, _, _ in TABLE_METRICS
    }
    paper_case = any(has_paper.values())
    columns: list[Cell | str] = ["scenario", *(parameter_label(k) for k in labels)]
    if paper_case:
        columns.append("vs the paper's method")
    columns += ["planning", "status"]
    left = len(columns)
    for key, label, unit in TABLE_METRICS:
        columns.append(f"{label}{f' [{unit}]' if unit else ''}")
        if has_paper[key]:
            columns += ["paper", "ours/paper"]
    columns += ["final position error [m]", "final heading error [rad]"]
    columns += [f"{label}{f' [{unit}]' if unit else ''}" for _, label, unit in EXTRA_METRICS]
    body = []
    classes = []
    for r in rows:
        flat = flatten(r.get("parameters") or {})
        cells: list[Cell | str] = [Cell(r["scenario"], strong=True)]
        cells += [parameter_value(flat.get(k)) for k in labels]
        if paper_case:
            cells.append(_differs_cell(r))
        marked = r.get("fallback") or r.get("guarded")
        cells.append(Cell(r.get("method") or "–", cls="fail" if marked else ""))
        cells.append(r["status"])
        for key, _, _ in TABLE_METRICS:
            cells.append(format_value(r[key]))
            if has_paper[key]:
                cells += [format_value(r[f"{key}_paper"]), format_ratio(r[f"{key}_ratio"])]
        cells += [format_value(r["final_pos_m"]), format_value(r["final_psi_rad"])]
        cells += [format_value(r.get(k)) for k, _, _ in EXTRA_METRICS]
        body.append(cells)
        cls = "variant" if r.get("variant") else ""
        classes.append(f"{cls} fallback".strip() if r.get("fallback") else cls)
    return Table(columns, body, left=left, notes=notes, row_classes=classes, css_class="results")


def results_text(entries: Sequence[ReportEntry]) -> str:
    """The results table beside the paper's as plain text (for the terminal): per row
    the scenario, what distinguishes the run (its variant or the parameters that
    differ), the planning stage (``⚠ fallback`` marked), the status and the metrics with
    the paper's values (``–`` where it gives none)."""
    f = format_value
    rows = paper_comparison(entries)
    labels = _label_columns(rows)

    def label(r: dict[str, Any]) -> str:
        flat = flatten(r.get("parameters") or {})
        parts = [r["variant"]] if r.get("variant") else []
        parts += [f"{parameter_label(k)} {parameter_value(flat.get(k))}" for k in labels]
        return ", ".join(parts) or "main run"

    width = max([10, *(len(label(r)) for r in rows)])
    head = (
        f"{'scenario':10s} {'run':{width}s} {'planning':20s} {'status':10s} "
        f"{'latRMSE':>8s} {'paper':>6s} {'hdgRMSE':>8s} {'paper':>6s} {'latMax':>7s} "
        f"{'paper':>6s} {'hdgMax':>7s} {'paper':>6s} {'shifts':>6s} {'paper':>5s} "
        f"{'final[m]':>8s} {'stops':>5s} {'park[s]':>7s}"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['scenario']:10s} {label(r):{width}s} {r['method']:20s} {r['status']:10s} "
            f"{f(r['rmse_lat_m']):>8s} {f(r['rmse_lat_m_paper']):>6s} "
            f"{f(r['rmse_psi_rad']):>8s} {f(r['rmse_psi_rad_paper']):>6s} "
            f"{f(r['max_lat_m']):>7s} {f(r['max_lat_m_paper']):>6s} "
            f"{f(r['max_psi_rad']):>7s} {f(r['max_psi_rad_paper']):>6s} "
            f"{f(r['gear_shifts']):>6s} {f(r['gear_shifts_paper']):>5s} "
            f"{f(r['final_pos_m']):>8s} {f(r['stops_not_at_cusps']):>5s} "
            f"{f(r['time_to_park_s']):>7s}"
        )
    return "\n".join(lines)
