"""The report's content: a list of sections (title, intro, tables, figures).

One section macro renders every :class:`Section`, the built-in ones (built here from
the report entries by :func:`builtin_sections`) and those other parts of the project
add (:meth:`reachpark.reports.html.Report.add_section`). A new section is a few lines:
its tables as :class:`~reachpark.reports.table.Table`, its figures as :class:`Figure`,
its text as a macro of ``templates/prose.html``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from markupsafe import Markup

from reachpark.paper_reference import PAPER_GEAR_SHIFTS, PAPER_RESULTS
from reachpark.presets import PAPER_WAY_UNSTATED
from reachpark.reports.entries import (
    FIGURE_CAPTIONS,
    VARIANT_NO_STANDSTILL,
    VARIANT_PAPER_WAY,
    ReportEntry,
    slug,
)
from reachpark.reports.event_section import events_section
from reachpark.reports.labels import (
    PROJECT_PROFILE_NOTE,
    differing_parameters,
    flatten,
    method_label,
    parameter_label,
    parameter_value,
    run_label,
)
from reachpark.reports.render import prose, prose_text
from reachpark.reports.results import (
    TABLE_METRICS,
    final_position_error,
    results_table,
)
from reachpark.reports.section import Figure, Section
from reachpark.reports.table import Cell, Table, format_parameter, format_value

__all__ = ["Figure", "Section", "builtin_sections", "flatten"]


def _status(e: ReportEntry) -> Cell:
    return Cell(e.status or ("ok" if e.success else "failed"), cls="ok" if e.success else "fail")


def _method_cell(e: ReportEntry) -> Cell:
    """The planning stage of a run; a fallback is marked and coloured."""
    label = method_label(e.method, e.fallback, e.guarded)
    return Cell(label, cls="fail" if e.fallback or e.guarded else "")


def _ms(v: Any) -> str:
    return format_value(1e3 * v) if isinstance(v, float) else format_value(None)


def report_facts(entries: Sequence[ReportEntry]) -> dict[str, Any]:
    """What the report's text says about the runs it shows, from the runs themselves.

    Keys: ``n_runs``; ``scenarios``, ``controllers``, ``estimators``, ``profiles``,
    ``selection`` (the values over the runs, in first-seen order); ``labels`` (short
    labels of the parameters that differ between the runs); ``paper_cases`` (the
    scenarios the paper reports tracking for); ``reproduction`` (all of the paper's six
    scenarios are there); ``no_standstill``, ``paper_way`` (such variants are present);
    ``profile_note``; ``paper_way_settings`` (what :data:`reachpark.presets.PAPER_WAY`
    sets that the paper does not state).
    """

    def values(key: str) -> list[str]:
        return list(
            dict.fromkeys(
                parameter_value(flatten(e.parameters or {}).get(key))
                for e in entries
                if e.parameters
            )
        )

    scenarios = list(dict.fromkeys(e.scenario for e in entries))
    keys = differing_parameters([e.parameters or {} for e in entries])
    return {
        "n_runs": len(entries),
        "scenarios": scenarios,
        "controllers": values("controller.type"),
        "estimators": values("controller.estimator"),
        "profiles": values("disturbance.name"),
        "selection": values("planner.selection.mode"),
        "labels": [parameter_label(k) for k in keys],
        "paper_cases": [s for s in scenarios if s in PAPER_RESULTS],
        "reproduction": set(PAPER_GEAR_SHIFTS) <= set(scenarios),
        "no_standstill": any(e.variant == VARIANT_NO_STANDSTILL for e in entries),
        "paper_way": any(e.variant == VARIANT_PAPER_WAY for e in entries),
        "profile_note": PROJECT_PROFILE_NOTE,
        "paper_way_settings": [f"{k} = {v}" for k, v in PAPER_WAY_UNSTATED.items()],
    }


def results_section(entries: Sequence[ReportEntry], rows: list[dict[str, Any]]) -> Section:
    """Our tracking errors, beside the paper's where it reports them."""
    ok = sum(e.success for e in entries)
    f = report_facts(entries)
    return Section(
        "Results beside the paper" if f["paper_cases"] else "Results",
        prose("results", f),
        anchor="results",
        tables=[results_table(rows, notes=[prose_text("results_note", f)])],
        notes=prose("results_runs", ok, len(entries)),
    )


def reachable_sets_section(entries: Sequence[ReportEntry]) -> Section | None:
    """The reachable-set figures (paper Figs. 5-6)."""
    figs = []
    for e in entries:
        which = "S_r" if "free" in e.scenario else "S_cfr"
        for k in ("rs2d", "rs3d"):
            if k in e.figures:
                figs.append(Figure(e.figures[k], f"{e.scenario}: {FIGURE_CAPTIONS[k]} ({which})"))
    if not figs:
        return None
    return Section("Reachable sets", prose("reachable_sets"), figs, "reachable-sets", columns=2)


_PLANNING_COLUMNS = (
    "scenario",
    "plan",
    "planning",
    "gear shifts",
    "paper",
    "path length [m]",
    "|S_r|",
    "|S_cfr|",
    "candidates tried",
    "t reachable set [ms]",
    "t selection [ms]",
    "t Hybrid A* [ms]",
    "t clothoid [ms]",
    "t total [ms]",
)


def planning_section(entries: Sequence[ReportEntry]) -> Section | None:
    """Plans of the main runs: figures (paper Fig. 7) and a table of their statistics."""
    main = [e for e in entries if not e.variant]
    keys = differing_parameters([e.parameters or {} for e in main])
    figs = []
    for e in main:
        if "plan" in e.figures:
            cap = Markup("<b>{}</b>: {} gear shift(s), planned by {}").format(
                _heading(e, keys),
                format_value(e.plan_gear_shifts),
                method_label(e.method, e.fallback, e.guarded),
            )
            if e.scenario in PAPER_GEAR_SHIFTS:
                cap += Markup(" (paper: {})").format(PAPER_GEAR_SHIFTS[e.scenario])
            figs.append(Figure(e.figures["plan"], cap))
    if not figs:
        return None
    rows = []
    for e in main:
        m = e.metrics
        rows.append(
            [
                Cell(_heading(e, keys), strong=True),
                "planned" if m.get("plan_success", e.success) is not False else "failed",
                _method_cell(e),
                format_value(e.plan_gear_shifts),
                format_value(PAPER_GEAR_SHIFTS.get(e.scenario)),
                format_value(m.get("path_length_m")),
                format_value(m.get("n_reachable")),
                format_value(m.get("n_collision_free")),
                format_value(m.get("candidates_tried")),
                *(
                    _ms(m.get(f"plan_time_{k}_s"))
                    for k in ("reachable_set", "selection", "global", "local", "total")
                ),
            ]
        )
    f = report_facts(entries)
    table = Table(_PLANNING_COLUMNS, rows, left=3, notes=[prose_text("planning_note", f)])
    return Section("Path planning", prose("planning", f), figs, "planning", [table], columns=3)


def _heading(e: ReportEntry, keys: Sequence[str]) -> str:
    """The scenario, with what distinguishes the run (``keys``) in brackets."""
    label = run_label(e.parameters or {}, keys)
    return f"{e.scenario} ({label})" if label else e.scenario


def tracking_section(entries: Sequence[ReportEntry]) -> Section | None:
    """Closed-loop tracking of each main run (paper Figs. 9-10), each headed by its
    scenario and what distinguishes it from the other runs shown."""
    shown_entries = [
        e for e in entries if not e.variant and {"tracking", "steering"} & set(e.figures)
    ]
    keys = differing_parameters([e.parameters or {} for e in shown_entries])
    subs = []
    for e in shown_entries:
        head = _heading(e, keys)
        figs = [
            Figure(e.figures[k], f"{head}: {FIGURE_CAPTIONS[k]}")
            for k in ("tracking", "steering", "errors")
            if k in e.figures
        ]
        shown = {k: format_value(e.metrics.get(k)) for k, _, _ in TABLE_METRICS}
        shown["duration_s"] = format_value(e.metrics.get("duration_s"))
        status = _status(e).text
        planned = method_label(e.method, e.fallback, e.guarded)
        intro = prose("tracking_run", status, e.success, shown, planned)
        subs.append(Section(head, intro, figs, f"tracking-{slug(e.name)}"))
    if not subs:
        return None
    f = report_facts(shown_entries)
    return Section("Path tracking", prose("tracking", f), anchor="tracking", subsections=subs)


def _comparison_rows(entries: Sequence[ReportEntry]) -> list[list[Cell | str]]:
    main = {e.scenario: e for e in entries if not e.variant}
    rows: list[list[Cell | str]] = []
    for off in (e for e in entries if e.variant == VARIANT_NO_STANDSTILL):
        pair = ((main.get(off.scenario), "yes (ours)"), (off, "no (paper)"))
        for e, label in pair:
            if e is None:
                continue
            m = e.metrics
            rows.append(
                [Cell(e.scenario, strong=True), label, _status(e)]
                + [format_value(m.get(k)) for k, _, _ in TABLE_METRICS]
                + [format_value(final_position_error(m)), format_value(m.get("duration_s"))]
            )
    return rows


def standstill_section(entries: Sequence[ReportEntry]) -> Section | None:
    """The same plans tracked with and without steering at standstill at the cusps."""
    rows = _comparison_rows(entries)
    if not rows:
        return None
    columns = (
        ["scenario", "standstill steering", "status"]
        + [f"{label}{f' [{u}]' if u else ''}" for _, label, u in TABLE_METRICS]
        + ["final position error [m]", "duration [s]"]
    )
    figs = [
        Figure(e.figures["comparison"], f"{e.scenario}: {FIGURE_CAPTIONS['comparison']}")
        for e in entries
        if not e.variant and "comparison" in e.figures
    ]
    figs += [
        Figure(e.figures["steering"], f"{e.name}: {FIGURE_CAPTIONS['steering']}")
        for e in entries
        if e.variant == VARIANT_NO_STANDSTILL and "steering" in e.figures
    ]
    table = Table(columns, rows, left=3)
    return Section("Standstill steering at cusps", prose("standstill"), figs, "standstill", [table])


def animation_section(entries: Sequence[ReportEntry]) -> Section | None:
    """The animated maneuvers."""
    figs = [
        Figure(e.figures["animation"], f"{e.name}: {FIGURE_CAPTIONS['animation']}")
        for e in entries
        if "animation" in e.figures
    ]
    return Section("Animation", prose("animation"), figs, "animation") if figs else None


def runs_section(entries: Sequence[ReportEntry], metric_keys: Sequence[str]) -> Section:
    """Every metric of every run, and the runs' messages."""
    cols = [k for k in metric_keys if k != "mpc_solve_ms_p99"]
    rows = []
    for e in entries:
        href = f"{e.run_dir}/" if e.run_dir else None
        rows.append(
            [
                Cell(e.name, href=href),
                _method_cell(e),
                _status(e),
                *(format_value(e.metrics.get(c)) for c in cols),
            ]
        )
    metrics = Table(
        ["run", "planning", "status", *cols], rows, left=3, notes=[prose_text("runs_note")]
    )
    messages = Table(
        ["run", "message"],
        [[Cell(e.name, strong=True), e.message] for e in entries],
        left=2,
        title="messages",
        collapsed=True,
        in_summary=False,
    )
    return Section("All runs", anchor="runs", tables=[metrics, messages])


def _parameter_groups(entries: Sequence[ReportEntry]) -> list[Table]:
    base = entries[0].parameters or {}
    tables = []
    for g in ("vehicle", "planner", "controller", "plant", "disturbance"):
        flat = flatten({g: base[g]}) if isinstance(base.get(g), Mapping) else {}
        if not flat:
            continue
        rows = [[Cell(k, code=True), format_parameter(v)] for k, v in flat.items()]
        title = prose_text("parameters_group", g, len(rows), entries[0].name)
        tables.append(
            Table(
                ["parameter", "value"],
                rows,
                title=title,
                collapsed=g != "vehicle",
                in_summary=False,
            )
        )
    return tables


def _per_run_value(key: str, v: Any) -> str:
    if key == "lot.obstacle_zones" and isinstance(v, list):
        zones = [f"{z.get('name')}: {z.get('polygon')}" for z in v if isinstance(z, dict)]
        return "; ".join(zones) or "none"
    return format_parameter(v)


def _per_run_table(entries: Sequence[ReportEntry]) -> Table | None:
    flats = [flatten(e.parameters or {}) for e in entries]
    keys = list(dict.fromkeys(k for f in flats for k in f))
    varying = [
        k
        for k in keys
        if k not in ("name", "description", "source") and len({repr(f.get(k)) for f in flats}) > 1
    ]
    lot_keys = [k for k in keys if k.startswith(("lot.", "start."))]
    show = [k for k in dict.fromkeys([*lot_keys, "seed", *varying]) if k in keys]
    if not show:
        return None
    rows = [
        [e.name, *(_per_run_value(k, f.get(k)) for k in show)]
        for e, f in zip(entries, flats, strict=True)
    ]
    columns = ["run", *(Cell(k, code=True) for k in show)]
    return Table(columns, rows, title=prose_text("parameters_per_run"), in_summary=False)


def parameters_section(entries: Sequence[ReportEntry], info: Mapping[str, Any]) -> Section:
    """The meta items, the first run's parameters and what differs between the runs."""
    items = [[k, str(v)] for k, v in info.items() if v not in (None, "")]
    tables = [Table(["item", "value"], items, left=2, in_summary=False)]
    if entries:
        tables += _parameter_groups(entries)
        per_run = _per_run_table(entries)
        if per_run is not None:
            tables.append(per_run)
    return Section("Parameters", anchor="parameters", tables=tables)


def builtin_sections(
    entries: Sequence[ReportEntry],
    rows: list[dict[str, Any]],
    info: Mapping[str, Any],
    metric_keys: Sequence[str],
) -> list[Section]:
    """The built-in sections, in order (those without content left out)."""
    makers: list[Callable[[], Section | None]] = [
        lambda: results_section(entries, rows),
        lambda: reachable_sets_section(entries),
        lambda: planning_section(entries),
        lambda: tracking_section(entries),
        lambda: standstill_section(entries),
        lambda: events_section(entries),
        lambda: animation_section(entries),
        lambda: runs_section(entries, metric_keys),
        lambda: parameters_section(entries, info),
    ]
    return [s for s in (make() for make in makers) if s is not None]
