"""The report's section "Which real-car effect costs what" (ours, beyond the paper).

Its rows are those of :func:`reachpark.studies.effects.case_effect_rows`: on the
"mild" profile, each plant effect of the "production" profile alone, then all of them
together (the "production" profile), on the same few seeds, the controller told
nothing about the plant. This module only lays them out; ``reachpark reproduce`` runs
them in its process pool.

Examples
--------
>>> row = {"case": "7m-bottom", "effect": "wheel ticks 2 cm", "n": 1,
...        "p95_rmse_lat_m": 0.0047, "p95_rmse_psi_rad": 0.0022, "max_lat_m": 0.012,
...        "p95_final_pos_m": 0.014, "p95_final_psi_deg": 0.21, "statuses": "parked"}
>>> effects_section([row]).tables[0].body[0][-1].text
'parked'
>>> print(effects_text([row]).splitlines()[1])  # doctest: +NORMALIZE_WHITESPACE
7m-bottom  wheel ticks 2 cm    1  0.0047  0.0022  0.012  0.014  0.21  parked
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from reachpark.reports.render import prose
from reachpark.reports.section import Section
from reachpark.reports.table import Cell, Table, format_value

__all__ = ["effects_section", "effects_text"]

Row = Mapping[str, Any]

#: ``(row key, column)`` of the numeric columns.
_COLUMNS = (
    ("n", "seeds"),
    ("p95_rmse_lat_m", "lateral RMSE [m]"),
    ("p95_rmse_psi_rad", "heading RMSE [rad]"),
    ("max_lat_m", "max lateral [m]"),
    ("p95_final_pos_m", "final position [m]"),
    ("p95_final_psi_deg", "final heading [deg]"),
)


def _status(r: Row) -> Cell:
    text = str(r.get("statuses", "–"))
    return Cell(text, cls="ok" if text == "parked" else "fail")


def effects_section(rows: Sequence[Row]) -> Section | None:
    """The section (None without rows)."""
    if not rows:
        return None
    columns = ["case", "effect added to mild", *(c for _, c in _COLUMNS), "status"]
    body = [
        [str(r["case"]), str(r["effect"]), *(format_value(r.get(k)) for k, _ in _COLUMNS)]
        + [_status(r)]
        for r in rows
    ]
    seeds = max(int(r.get("n", 0)) for r in rows)
    notes = [
        "Ours, not the paper's: the paper's simulation has none of these effects. "
        + (
            "One seed per row: the values of that run."
            if seeds == 1
            else f"p95 over {seeds} seeds per row; max lateral is the largest of any run."
        )
    ]
    table = Table(columns, body, left=2, notes=notes)
    return Section("Which real-car effect costs what", prose("effects"), (), "effects", [table])


def effects_text(rows: Sequence[Row]) -> str:
    """The rows as plain text for the terminal ("" without any)."""
    if not rows:
        return ""
    head = (
        f"{'case':10s} {'real-car effect (ours, not the paper)':48s} {'n':>3s} "
        f"{'lat[m]':>7s} {'psi[rad]':>7s} {'maxlat':>6s} {'final[m]':>6s} {'[deg]':>5s}  status"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['case']:10s} {r['effect']:48s} {r.get('n', 0):>3d} "
            f"{format_value(r.get('p95_rmse_lat_m')):>7s} "
            f"{format_value(r.get('p95_rmse_psi_rad')):>7s} "
            f"{format_value(r.get('max_lat_m')):>6s} "
            f"{format_value(r.get('p95_final_pos_m')):>6s} "
            f"{format_value(r.get('p95_final_psi_deg')):>5s}  {r.get('statuses', '–')}"
        )
    return "\n".join(lines)
