"""The report's section on objects that appear (beyond the paper): the runs of the
scenarios with events, what each is built to show and what the closed loop did (stops
for objects, replans, the clearance it kept, where it ended).

The runs are :data:`~reachpark.reports.entries.VARIANT_EVENTS` entries; the expected
outcome of a built-in one is :data:`reachpark.studies.reproduction.EVENT_OUTCOMES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from reachpark.reports.entries import FIGURE_CAPTIONS, VARIANT_EVENTS, ReportEntry
from reachpark.reports.render import prose
from reachpark.reports.results import final_position_error
from reachpark.reports.section import Figure, Section
from reachpark.reports.table import Cell, Table, format_value
from reachpark.studies.reproduction import EVENT_OUTCOMES

__all__ = ["event_entries", "events_as_expected", "events_section", "events_text"]

#: ``(metric, column)`` of the table, after scenario, expected and status.
_COLUMNS = (
    ("stops_for_objects", "stops for objects"),
    ("stops_for_lot", "stops for the lot"),
    ("replans", "replans"),
    ("replans_succeeded", "replans planned"),
    ("min_clearance_m", "min clearance [m]"),
    ("object_contacts", "contacts"),
)


def event_entries(entries: Sequence[ReportEntry]) -> list[ReportEntry]:
    """The runs of scenarios with objects that appear."""
    return [e for e in entries if e.variant == VARIANT_EVENTS]


def _as_expected(e: ReportEntry) -> bool | None:
    """The run ended as its scenario is built to (None: no stated outcome)."""
    want = EVENT_OUTCOMES.get(e.scenario)
    return None if want is None else e.status == want


def events_as_expected(entries: Sequence[ReportEntry]) -> bool:
    """Every event run with a stated outcome ended with it, and none touched an
    object."""
    return all(
        _as_expected(e) is not False and not (e.metrics.get("object_contacts") or 0)
        for e in event_entries(entries)
    )


def _row(e: ReportEntry) -> list[Cell | str]:
    ok = _as_expected(e)
    status = Cell(e.status, cls="" if ok is None else ("ok" if ok else "fail"))
    cells: list[Cell | str] = [e.scenario, EVENT_OUTCOMES.get(e.scenario, "–"), status]
    cells += [format_value(e.metrics.get(k)) for k, _ in _COLUMNS]
    cells.append(format_value(final_position_error(e.metrics)))
    return cells


def events_section(entries: Sequence[ReportEntry]) -> Section | None:
    """The section (None without event runs)."""
    runs = event_entries(entries)
    if not runs:
        return None
    columns = ["scenario", "built to end", "status", *(c for _, c in _COLUMNS)]
    columns.append("final position error [m]")
    table = Table(columns, [_row(e) for e in runs], left=3)
    figs = [
        Figure(e.figures["tracking"], f"{e.scenario}: {FIGURE_CAPTIONS['tracking']}")
        for e in runs
        if "tracking" in e.figures
    ]
    return Section("Objects that appear", prose("events"), figs, "events", [table], columns=3)


def events_text(entries: Sequence[ReportEntry]) -> str:
    """The event runs as plain text for the terminal ("" without any)."""
    runs = event_entries(entries)
    if not runs:
        return ""
    head = (
        f"{'objects that appear':22s} {'built to':9s} {'status':10s} {'stops':>5s} "
        f"{'replans':>7s} {'clear[m]':>8s} {'contacts':>8s} {'final[m]':>8s}"
    )
    lines = [head]
    for e in runs:
        m: dict[str, Any] = e.metrics
        lines.append(
            f"{e.scenario:22s} {EVENT_OUTCOMES.get(e.scenario, '–'):9s} {e.status:10s} "
            f"{format_value(m.get('stops_for_objects')):>5s} "
            f"{format_value(m.get('replans')):>7s} "
            f"{format_value(m.get('min_clearance_m')):>8s} "
            f"{format_value(m.get('object_contacts')):>8s} "
            f"{format_value(final_position_error(m)):>8s}"
        )
    return "\n".join(lines)
