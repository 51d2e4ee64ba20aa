"""Sections of the comparison runs (:mod:`reachpark.studies.comparison`): the paper's
method beside the new defaults, the estimator on and off, the controllers, the
robustness curves of a sweep, and the tuned controllers on held-out seeds.

Each builder takes study rows (plain dicts) and figure paths and returns a
:class:`~reachpark.reports.sections.Section` (None when there is nothing to show); the
tables are :class:`~reachpark.reports.table.Table` objects, the text is in
``templates/prose.html``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

from markupsafe import Markup

from reachpark.errors import ConfigError
from reachpark.paper_reference import PAPER_RESULTS
from reachpark.reports.entries import ReportEntry
from reachpark.reports.labels import PROJECT_PROFILE_NOTE
from reachpark.reports.plots import save_figure
from reachpark.reports.render import prose, prose_text
from reachpark.reports.results import final_position_error
from reachpark.reports.sections import Figure, Section
from reachpark.reports.table import Cell, Table, format_parameter, format_value
from reachpark.simulation.disturbance import DEPRECATED_PROFILES
from reachpark.studies.comparison import (
    CONTROLLER_PROFILES,
    CONTROLLERS,
    ESTIMATOR_PROFILES,
    rows_where,
)
from reachpark.studies.holdout import read_holdout
from reachpark.studies.plots import plot_holdout, plot_robustness, robustness_curves
from reachpark.studies.sweep import read_results

__all__ = [
    "controllers_section",
    "estimator_section",
    "mean_metric",
    "paper_method_section",
    "robustness_section",
    "sweep_facts",
    "sweep_robustness_section",
    "tuned_holdout_section",
    "tuned_holdout_table_section",
]

Row = Mapping[str, Any]

#: Error columns of the estimator and controller tables: (key, header).
_ERROR_COLUMNS = (
    ("rmse_lat_m", "lateral RMSE [m]"),
    ("rmse_psi_rad", "heading RMSE [rad]"),
    ("max_lat_m", "lateral max [m]"),
    ("max_psi_rad", "heading max [rad]"),
    ("final_pos_m", "final position error [m]"),
    ("final_psi_abs_rad", "final heading error [rad]"),
    ("steer_rate_rms_rad_s", "steering-rate RMS [rad/s]"),
)


def _value(row: Row, key: str) -> float | None:
    if key == "final_pos_m":
        return final_position_error(dict(row))
    if key == "final_psi_abs_rad":
        v = row.get("final_psi_rad")
        return abs(float(v)) if isinstance(v, int | float) else None
    v = row.get(key)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return None
    return float(v)


def mean_metric(rows: Sequence[Row], key: str) -> float | None:
    """Mean of a metric over the rows that have a finite value (None if none has).

    Examples
    --------
    >>> mean_metric([{"rmse_lat_m": 0.01}, {"rmse_lat_m": 0.03}, {"rmse_lat_m": None}],
    ...             "rmse_lat_m")
    0.02
    """
    vals = [v for v in (_value(r, key) for r in rows) if v is not None]
    return sum(vals) / len(vals) if vals else None


def _ok_cell(rows: Sequence[Row]) -> Cell:
    ok = sum(bool(r.get("success")) and r.get("collision_free") is not False for r in rows)
    return Cell(f"{ok}/{len(rows)}", cls="ok" if ok == len(rows) else "fail")


def _seeds(rows: Sequence[Row]) -> int:
    return len({r.get("seed") for r in rows})


# ----------------------------------------------------------------- paper method
def _method_row(scenario: str, label: str, ok: bool, status: str, m: Row) -> list[Cell | str]:
    return [
        Cell(scenario, strong=True),
        label,
        Cell(status, cls="ok" if ok else "fail"),
        format_value(m.get("n_collision_free")),
        format_value(m.get("plan_gear_shifts")),
        format_value(m.get("path_length_m")),
        *(format_value(_value(m, k)) for k, _ in _ERROR_COLUMNS[:5]),
    ]


def paper_method_section(
    entries: Sequence[ReportEntry], rows: Sequence[Row], figures: Sequence[Figure]
) -> Section | None:
    """The paper's method (rows of study ``"paper_method"``) beside the new defaults
    (the main entries), per scenario; ``figures``: the S_cfr of both body models."""
    paper = {r["scenario"]: r for r in rows_where(rows, study="paper_method")}
    if not paper:
        return None
    body = []
    for e in entries:
        if e.variant or e.scenario not in paper:
            continue
        body.append(_method_row(e.scenario, "new defaults", e.success, e.status, e.metrics))
        p = paper[e.scenario]
        body.append(_method_row(e.scenario, "paper's method", p["success"], p["status"], p))
    columns = [
        "scenario",
        "method",
        "status",
        "|S_cfr|",
        "gear shifts",
        "path length [m]",
        *(h for _, h in _ERROR_COLUMNS[:5]),
    ]
    table = Table(columns, body, left=3, notes=[prose_text("paper_method_note")])
    return Section(
        "Paper's method vs new defaults",
        prose("paper_method"),
        figures,
        "paper-method",
        [table],
        columns=2,
    )


# -------------------------------------------------------------------- estimator
def estimator_section(rows: Sequence[Row]) -> Section | None:
    """The pose estimator off and on per disturbance profile (study ``"estimator"``)."""
    est = rows_where(rows, study="estimator")
    if not est:
        return None
    body = []
    for scen in dict.fromkeys(r["scenario"] for r in est):
        for prof in ESTIMATOR_PROFILES:
            for e in ("none", "ekf"):
                group = rows_where(est, scenario=scen, profile=prof, estimator=e)
                if not group:
                    continue
                body.append(
                    [
                        Cell(scen, strong=True),
                        prof,
                        e,
                        _ok_cell(group),
                        *(format_value(mean_metric(group, k)) for k, _ in _ERROR_COLUMNS),
                    ]
                )
    columns = ["scenario", "profile", "estimator", "parked", *(h for _, h in _ERROR_COLUMNS)]
    n = _seeds(est)
    table = Table(columns, body, left=4, notes=[prose_text("estimator_note", n)])
    return Section("Pose estimator on and off", prose("estimator", n), (), "estimator", [table])


# ------------------------------------------------------------------ controllers
def _status_table(rows: Sequence[Row]) -> Table:
    check = rows_where(rows, study="controllers", profile="mild", seed=0)
    scenarios = list(dict.fromkeys(r["scenario"] for r in check))
    body = []
    for c in CONTROLLERS:
        cells: list[Cell | str] = [Cell(c, strong=True)]
        for s in scenarios:
            r = rows_where(check, scenario=s, controller=c)
            if not r:
                cells.append("–")
                continue
            ok = bool(r[0]["success"]) and r[0].get("collision_free") is True
            text = r[0]["status"] + (
                "" if r[0].get("collision_free") is not False else ", collision"
            )
            cells.append(Cell(text, cls="ok" if ok else "fail"))
        body.append(cells)
    return Table(
        ["controller", *scenarios],
        body,
        left=1,
        title=prose_text("controllers_check_title"),
        notes=[prose_text("controllers_check_note")],
    )


def controllers_section(rows: Sequence[Row], figures: Sequence[Figure] = ()) -> Section | None:
    """Errors and solve times per controller and profile, and the status of every
    controller in every scenario (study ``"controllers"``)."""
    ctrl = rows_where(rows, study="controllers")
    if not ctrl:
        return None
    cases = [s for s in dict.fromkeys(r["scenario"] for r in ctrl) if s in PAPER_RESULTS]
    body = []
    for scen in cases:
        for prof in CONTROLLER_PROFILES:
            for c in CONTROLLERS:
                group = rows_where(ctrl, scenario=scen, profile=prof, controller=c)
                if not group:
                    continue
                body.append(
                    [
                        Cell(scen, strong=True),
                        prof,
                        c,
                        _ok_cell(group),
                        *(format_value(mean_metric(group, k)) for k, _ in _ERROR_COLUMNS),
                        format_value(mean_metric(group, "mpc_solve_ms_median")),
                    ]
                )
    columns = [
        "scenario",
        "profile",
        "controller",
        "parked",
        *(h for _, h in _ERROR_COLUMNS),
        "solve time median [ms]",
    ]
    n = _seeds(rows_where(ctrl, scenario=cases[0])) if cases else 0
    tables = (
        [Table(columns, body, left=4, notes=[prose_text("controllers_note", n)])] if body else []
    )
    tables.append(_status_table(ctrl))
    return Section("Controller comparison", prose("controllers", n), figures, "controllers", tables)


# ------------------------------------------------------------------- robustness
def sweep_facts(rows: Sequence[Row], curves: Sequence[Row]) -> dict[str, Any]:
    """What the robustness text says about a sweep, from its rows: the swept scales
    (``scale_min``, ``scale_max``), the ``controllers``, ``estimators`` and ``profiles``
    recorded in the rows (empty where the file does not record them), ``paper_cases``
    (the paper's values of the scenarios swept) and ``profile_note``."""

    def values(key: str) -> list[str]:
        vals = [r.get(key) for r in rows if r.get(key) not in (None, "")]
        return [DEPRECATED_PROFILES.get(str(v), str(v)) for v in dict.fromkeys(vals)]

    scales = [float(s) for c in curves for s in c["scales"]]
    scenarios = list(dict.fromkeys(c["scenario"] for c in curves))
    return {
        "scale_min": f"{min(scales):g}" if scales else "–",
        "scale_max": f"{max(scales):g}" if scales else "–",
        "controllers": values("controller.type"),
        "estimators": values("controller.estimator"),
        "profiles": values("disturbance.profile"),
        "paper_cases": [
            {
                "name": s,
                "lat": PAPER_RESULTS[s]["rmse_lat_m"],
                "psi": PAPER_RESULTS[s]["rmse_psi_rad"],
            }
            for s in scenarios
            if s in PAPER_RESULTS
        ],
        "profile_note": PROJECT_PROFILE_NOTE,
    }


def robustness_section(
    curves: Sequence[Row],
    figures: Sequence[Figure],
    source: str,
    rows: Sequence[Row] = (),
) -> Section:
    """Robustness curves of a sweep (:func:`reachpark.studies.plots.robustness_curves`):
    p50 / p95 of the lateral and heading RMSE per disturbance scale and controller, with
    the scale at which they cross the paper's values."""
    table = _robustness_table(curves)
    n = max((max(c["n"]) for c in curves if c["n"]), default=0)
    return Section(
        "Robustness to the disturbance scale",
        prose("robustness", source, n, sweep_facts(rows, curves)),
        figures,
        "robustness",
        [table],
    )


def _robustness_table(curves: Sequence[Row], unit: str = "×") -> Table:
    """p50 / p95 per point of each curve, the paper's value and the crossings."""
    scales = sorted({s for c in curves for s in c["scales"]})
    known = {c: i for i, c in enumerate(CONTROLLERS)}
    scen_order = {s: i for i, s in enumerate(dict.fromkeys(c["scenario"] for c in curves))}
    curves = sorted(
        curves,
        key=lambda c: (scen_order[c["scenario"]], known.get(c["controller"], len(known))),
    )
    body = []
    for c in curves:
        by_scale = dict(zip(c["scales"], zip(c["p50"], c["p95"], strict=True), strict=True))
        cells: list[Cell | str] = [Cell(c["scenario"], strong=True), c["controller"], c["label"]]
        for s in scales:
            q = by_scale.get(s)
            cells.append("–" if q is None else f"{format_value(q[0])} / {format_value(q[1])}")
        cells += [
            format_value(c.get("paper")),
            _crossing(c.get("cross_p50")),
            _crossing(c.get("cross_p95")),
        ]
        body.append(cells)
    columns = [
        "scenario",
        "controller",
        "metric",
        *(f"{float(s):g}{unit} p50 / p95" for s in scales),
        "paper",
        "p50 crosses at",
        "p95 crosses at",
    ]
    n = max((max(c["n"]) for c in curves if c["n"]), default=0)
    return Table(columns, body, left=3, notes=[prose_text("robustness_note", n)])


#: The robustness sweep's axes besides the scale: (parameter, unit, title, figure).
_AXES = (
    ("disturbance.odometry_resolution", " m", "Along the wheel-tick size", "ticks"),
    ("disturbance.steer_dead_time", " s", "Along an unknown steering dead time", "dead-time"),
)


def _axis_sections(rows: Sequence[Row], out: FsPath) -> list[Section]:
    """A subsection per further axis the sweep varies (each alone, at scale 1)."""
    subs = []
    for par, unit, title, name in _AXES:
        if len({str(r.get(par)) for r in rows if r.get(par) not in (None, "")}) < 2:
            continue
        curves = robustness_curves(rows, parameter=par)
        if not any(c["scales"] for c in curves):
            continue
        fig_path = save_figure(plot_robustness(curves), out / "figures" / f"robustness-{name}.png")
        caption = f"{title.lower()}: " + prose_text("robustness_caption")
        fig = Figure(fig_path.relative_to(out).as_posix(), caption)
        intro = prose("robustness_axis", par)
        subs.append(
            Section(title, intro, [fig], f"robustness-{name}", [_robustness_table(curves, unit)])
        )
    return subs


def _crossing(v: Any) -> str:
    if v is None:
        return "not crossed"
    if isinstance(v, str):
        return v
    return f"{format_value(float(v))}×"


def sweep_robustness_section(
    path: str | os.PathLike[str], out_dir: str | os.PathLike[str]
) -> Section:
    """The robustness section of a sweep results file (``reachpark sweep
    examples/robustness.toml --out FILE``): curves computed, figure written to
    ``out_dir/figures/robustness.png``.

    Raises
    ------
    ConfigError
        If the file holds no run with ``disturbance.scale`` and ``controller.type``.
    """

    src = FsPath(path)
    rows = read_results(src)
    curves = robustness_curves(rows)
    if not any(c["scales"] for c in curves):
        raise ConfigError(
            f"sweep = {str(path)!r}: no runs with 'disturbance.scale' and 'controller.type' "
            "(expected the results of a sweep like examples/robustness.toml)"
        )
    out = FsPath(out_dir)
    fig_path = save_figure(plot_robustness(curves), out / "figures" / "robustness.png")
    fig = Figure(fig_path.relative_to(out).as_posix(), prose_text("robustness_caption"))
    section = robustness_section(curves, [fig], src.name, rows)
    section.subsections = tuple(_axis_sections(rows, out))
    return section


# ------------------------------------------------------- tuned on held-out seeds
def _pct(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{100 * v:+.1f} %"


def _change(new: Any, old: Any) -> float | None:
    if not isinstance(new, int | float) or not isinstance(old, int | float) or not old > 0:
        return None
    return float(new) / float(old) - 1.0


def _seed_span(text: str) -> str:
    """``"1000:1025"`` as ``"1000 to 1024"`` (other seed lists as they are)."""
    a, sep, b = str(text).partition(":")
    if sep and a.isdigit() and b.isdigit():
        return f"{a} to {int(b) - 1}"
    return str(text)


def _param(v: Any) -> str:
    return format_parameter(v) if isinstance(v, bool | str) else format_value(v)


def _pair(r: Row, a: str, b: str) -> str:
    return f"{format_value(r[a])} / {format_value(r[b])}"


def _holdout_rows(rows: Sequence[Row]) -> list[list[Cell | str]]:
    """Two rows per study (defaults, tuned) of the main table."""
    body: list[list[Cell | str]] = []
    for study in dict.fromkeys(r["study"] for r in rows):
        pair = {r["variant"]: r for r in rows if r["study"] == study}
        base = pair.get("defaults")
        for variant in ("defaults", "tuned"):
            r = pair.get(variant)
            if r is None:
                continue
            parked = (r["n_completed"] or 0) - (r["n_collisions"] or 0)
            change = _change(r["objective"], base["objective"]) if base and r is not base else None
            body.append(
                [
                    Cell(r["controller"], strong=True),
                    variant,
                    Cell(f"{parked}/{r['n_runs']}", cls="ok" if parked == r["n_runs"] else "fail"),
                    format_value(r["objective"]),
                    Cell(_pct(change), cls="" if change is None else "ok" if change < 0 else "fail")
                    if variant == "tuned"
                    else "",
                    f"{r['n_better']}/{r['n_pairs']}" if variant == "tuned" else "",
                    _pair(r, "rmse_lat_p50_m", "rmse_lat_p95_m"),
                    _pair(r, "rmse_psi_p50_rad", "rmse_psi_p95_rad"),
                    format_value(r["max_lat_m"]),
                    format_value(r["final_pos_p95_m"]),
                    format_value(r["final_psi_p95_rad"]),
                ]
            )
    return body


def _holdout_studies_table(rows: Sequence[Row]) -> Table:
    body = []
    for study in dict.fromkeys(r["study"] for r in rows):
        pair = {r["variant"]: r for r in rows if r["study"] == study}
        d, t = pair.get("defaults"), pair.get("tuned")
        head = t or d
        assert head is not None
        tuning = _change(head["tuning_best"], head["tuning_baseline"])
        held = _change(t["objective"], d["objective"]) if d and t else None
        tuned = (t or {}).get("params", {})
        params = ", ".join(f"{k.rsplit('.', 1)[-1]} {_param(v)}" for k, v in tuned.items())
        body.append(
            [
                Cell(head["controller"], strong=True),
                Cell(study, code=True),
                format_value(head["n_trials"]),
                _seed_span(head["tuning_seeds"]),
                f"{format_value(head['tuning_baseline'])} → {format_value(head['tuning_best'])}",
                _pct(tuning),
                _seed_span(head["holdout_seeds"]),
                f"{format_value(d['objective'] if d else None)} → "
                f"{format_value(t['objective'] if t else None)}",
                _pct(held),
                params or "–",
            ]
        )
    columns = [
        "controller",
        "study",
        "trials",
        "tuning seeds",
        "objective (tuning seeds)",
        "change",
        "held-out seeds",
        "objective (held-out)",
        "change",
        "tuned values",
    ]
    return Table(
        columns,
        body,
        left=2,
        title=prose_text("tuned_holdout_studies_title"),
        notes=[prose_text("tuned_holdout_studies_note")],
    )


def _joined(rows: Sequence[Row], key: str, quote: bool = False) -> str:
    vals = list(dict.fromkeys(str(r[key]) for r in rows))
    if key == "profile":  # files written before a profile was renamed say the old name
        vals = list(dict.fromkeys(DEPRECATED_PROFILES.get(v, v) for v in vals))
    if key.endswith("seeds"):
        vals = [_seed_span(v) for v in vals]
    return " / ".join(f'"{v}"' if quote else v for v in vals)


def _holdout_finding(rows: Sequence[Row]) -> Markup:
    """The paragraph that counts the controllers the tuning helped on held-out seeds."""
    pairs = []
    for study in dict.fromkeys(r["study"] for r in rows):
        pair = {r["variant"]: r for r in rows if r["study"] == study}
        if "defaults" in pair and "tuned" in pair:
            pairs.append((pair["defaults"], pair["tuned"]))

    def moved(key: str, sign: float) -> int:  # pairs with sign * (tuned - defaults) < 0
        return sum(
            1
            for d, t in pairs
            if isinstance(d[key], float)
            and isinstance(t[key], float)
            and sign * (t[key] - d[key]) < 0
        )

    return prose(
        "tuned_holdout_finding",
        len(pairs),
        moved("objective", 1.0),
        moved("rmse_lat_p50_m", 1.0),
        moved("rmse_psi_p50_rad", -1.0),
    )


def tuned_holdout_table_section(
    rows: Sequence[Row], figures: Sequence[Figure] = (), source: str = ""
) -> Section:
    """Defaults and tuned parameters of each tuning study on its held-out seeds (rows of
    :func:`reachpark.studies.holdout.read_holdout`)."""
    columns = [
        "controller",
        "parameters",
        "parked",
        "objective",
        "change",
        "tuned better",
        "lateral RMSE p50 / p95 [m]",
        "heading RMSE p50 / p95 [rad]",
        "lateral max [m]",
        "final position p95 [m]",
        "final heading p95 [rad]",
    ]
    n = _joined(rows, "n_holdout_seeds")
    main = Table(columns, _holdout_rows(rows), left=2, notes=[prose_text("tuned_holdout_note", n)])
    intro = prose(
        "tuned_holdout",
        source,
        list(dict.fromkeys(r["study"] for r in rows)),
        _joined(rows, "n_trials"),
        _joined(rows, "tuning_seeds"),
        _joined(rows, "holdout_seeds"),
        _joined(rows, "profile", quote=True),
        " and ".join(dict.fromkeys(s for r in rows for s in str(r["scenarios"]).split())),
        _joined(rows, "objective_terms"),
    )
    intro += _holdout_finding(rows)
    return Section(
        "Tuned controllers on held-out seeds",
        intro,
        figures,
        "tuned-holdout",
        [main, _holdout_studies_table(rows)],
    )


def tuned_holdout_section(path: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> Section:
    """The section of a comparison file of ``reachpark holdout`` (figure written to
    ``out_dir/figures/tuned_holdout.png``).

    Raises
    ------
    ConfigError
        If the file is not a comparison file of ``reachpark holdout``.
    """

    src = FsPath(path)
    rows = read_holdout(src)
    out = FsPath(out_dir)
    fig_path = save_figure(plot_holdout(rows), out / "figures" / "tuned_holdout.png")
    fig = Figure(fig_path.relative_to(out).as_posix(), prose_text("tuned_holdout_caption"))
    return tuned_holdout_table_section(rows, [fig], src.name)
