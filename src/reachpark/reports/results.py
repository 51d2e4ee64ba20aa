"""Our results beside the paper's: the comparison rows, their table and a text form."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

from reachpark.reports.entries import VARIANT_NO_STANDSTILL, ReportEntry
from reachpark.reports.paper_reference import paper_values
from reachpark.reports.table import Cell, Table, format_ratio, format_value

__all__ = [
    "EXTRA_METRICS",
    "STANDSTILL_LABELS",
    "TABLE_METRICS",
    "final_position_error",
    "paper_comparison",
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
    """The results table beside the paper's: one row per main run, and one per run of
    the paper's behaviour (no standstill steering), after its main run.

    Each row has ``scenario``, ``name``, ``standstill`` (``"yes (ours)"`` or ``"no
    (paper)"``), ``status``, and for every key of
    :data:`TABLE_METRICS` the keys ``<key>``, ``<key>_paper``, ``<key>_ratio``
    (ours / paper, None where the paper gives no value), plus ``final_pos_m`` (distance
    of the final rear-axle position from the goal), ``final_psi_rad`` and the keys of
    :data:`EXTRA_METRICS`. The
    ``gear_shifts`` column is the plan's (the paper's Fig. 7 caption counts the plan's);
    ``gear_shifts_driven`` is the closed loop's.
    """
    entries = list(entries)
    main = [e for e in entries if not e.variant]
    off = {e.scenario: e for e in entries if e.variant == VARIANT_NO_STANDSTILL}
    ordered = [x for e in main for x in (e, off.get(e.scenario)) if x is not None]
    rows = []
    for e in ordered:
        m = e.metrics
        paper = paper_values(e.scenario)
        row: dict[str, Any] = {
            "scenario": e.scenario,
            "name": e.name,
            "standstill": STANDSTILL_LABELS[e.variant],
            "status": e.status,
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


def results_table(rows: Sequence[dict[str, Any]], notes: Sequence[str] = ()) -> Table:
    """The rows of :func:`paper_comparison` as a :class:`Table` (ours, paper, ratio per
    metric)."""
    columns = ["scenario", "standstill steering", "status"]
    for _, label, unit in TABLE_METRICS:
        columns += [f"{label}{f' [{unit}]' if unit else ''}", "paper", "ours/paper"]
    columns += ["final position error [m]", "final heading error [rad]"]
    columns += [f"{label}{f' [{unit}]' if unit else ''}" for _, label, unit in EXTRA_METRICS]
    body = []
    classes = []
    for r in rows:
        cells: list[Cell | str] = [
            Cell(r["scenario"], strong=True),
            r.get("standstill", STANDSTILL_LABELS[""]),
            r["status"],
        ]
        for key, _, _ in TABLE_METRICS:
            cells += [
                format_value(r[key]),
                format_value(r[f"{key}_paper"]),
                format_ratio(r[f"{key}_ratio"]),
            ]
        cells += [format_value(r["final_pos_m"]), format_value(r["final_psi_rad"])]
        cells += [format_value(r.get(k)) for k, _, _ in EXTRA_METRICS]
        body.append(cells)
        classes.append(
            "variant" if r.get("standstill") == STANDSTILL_LABELS[VARIANT_NO_STANDSTILL] else ""
        )
    return Table(columns, body, left=3, notes=notes, row_classes=classes, css_class="results")


def results_text(entries: Sequence[ReportEntry]) -> str:
    """The results table beside the paper's as plain text (for the terminal)."""
    f = format_value
    rows = paper_comparison(entries)
    head = (
        f"{'scenario':10s} {'standstill':10s} {'status':10s} {'latRMSE':>8s} {'paper':>6s} "
        f"{'hdgRMSE':>8s} {'paper':>6s} {'latMax':>7s} {'paper':>6s} {'hdgMax':>7s} {'paper':>6s} "
        f"{'shifts':>6s} {'paper':>5s} {'final[m]':>8s} {'stops':>5s} {'park[s]':>7s}"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['scenario']:10s} {r['standstill']:10s} {r['status']:10s} "
            f"{f(r['rmse_lat_m']):>8s} {f(r['rmse_lat_m_paper']):>6s} "
            f"{f(r['rmse_psi_rad']):>8s} {f(r['rmse_psi_rad_paper']):>6s} "
            f"{f(r['max_lat_m']):>7s} {f(r['max_lat_m_paper']):>6s} "
            f"{f(r['max_psi_rad']):>7s} {f(r['max_psi_rad_paper']):>6s} "
            f"{f(r['gear_shifts']):>6s} {f(r['gear_shifts_paper']):>5s} "
            f"{f(r['final_pos_m']):>8s} {f(r['stops_not_at_cusps']):>5s} "
            f"{f(r['time_to_park_s']):>7s}"
        )
    return "\n".join(lines)
