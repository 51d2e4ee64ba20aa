"""Figures of sweeps and tuning sessions (matplotlib, Agg; no pyplot state).

Sweeps: each metric against each varied parameter, with the median over seeds and
its interquartile band (one panel per scenario, one line per combination of the other
parameters, or pooled when there are many); a heat map of the median for each pair of
parameters. Tuning: the optimisation history and the parameter importances
(``optuna.visualization.matplotlib`` when it works, else drawn here).

:func:`sweep_report_section` gives ``(title, html, images)`` for the HTML report.
"""

from __future__ import annotations

import base64
import html as _html
import io
import itertools
import logging
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.metric_table import METRIC, names
from reachpark.paper_reference import PAPER_RESULTS
from reachpark.studies.sweep import SweepResult, as_float

__all__ = [
    "AXIS_LABELS",
    "DEFAULT_METRICS",
    "ROBUSTNESS_AXES",
    "plot_heatmap",
    "plot_holdout",
    "plot_importances",
    "plot_metric_vs_parameter",
    "plot_optimization_history",
    "plot_robustness",
    "robustness_curves",
    "save_sweep_plots",
    "save_tuning_plots",
    "sweep_figures",
    "sweep_report_section",
    "tuning_figures",
    "tuning_report_section",
]

logger = logging.getLogger(__name__)

#: Metrics plotted when none are named (those present in the results).
DEFAULT_METRICS: tuple[str, ...] = names("plot")
_MAX_LINES = 6


def _figure(w: float = 6.4, h: float = 4.0, ncols: int = 1):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w * ncols if ncols > 1 else w, h), layout="constrained")
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    return fig, list(axes)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _sort_key(v: Any) -> tuple[int, Any]:
    if isinstance(v, bool | int | float) and not isinstance(v, bool):
        return (0, float(v))
    return (1, str(v))


def _values(rows: Sequence[Mapping[str, Any]], name: str) -> list[Any]:
    return sorted({r.get(name) for r in rows if r.get(name) is not None}, key=_sort_key)


def _numeric(vals: Sequence[Any]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals)


def _ok(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return [r for r in rows if r.get("status") != "error"]


def _stats(vals: list[float]) -> tuple[float, float, float]:
    v = [x for x in vals if x is not None and math.isfinite(x)]
    if not v:
        return (math.nan, math.nan, math.nan)
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return float(q1), float(med), float(q3)


def _metric_list(result: SweepResult, metrics: Sequence[str] | None) -> list[str]:
    if metrics is not None:
        return [m for m in metrics if m in result.columns]
    chosen = [m for m in (result.study.metrics or DEFAULT_METRICS) if m in result.columns]
    return chosen or [m for m in result.metrics if not m.endswith("wall_s")][:4]


def _success_rate(r: Mapping[str, Any]) -> float:
    return float(r.get("status") == "completed" and r.get("collision_free") is not False)


def plot_metric_vs_parameter(result: SweepResult, metric: str, parameter: str):
    """One metric against one varied parameter: median over seeds and IQR band.

    One panel per scenario; one line per combination of the other varied parameters
    (pooled into one line when there are more than six combinations). ``metric =
    "success_rate"`` plots the fraction of runs that completed without collision.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rows = _ok(result.rows) if metric != "success_rate" else list(result.rows)
    scenarios = list(dict.fromkeys(r["scenario"] for r in result.rows))
    others = [p for p in result.parameters if p != parameter]
    combos = sorted(
        {tuple(r.get(p) for p in others) for r in rows}, key=lambda c: tuple(map(_sort_key, c))
    )
    pooled = len(combos) > _MAX_LINES
    if pooled or not others:
        combos = [()]
    xs_all = _values(rows, parameter)
    numeric = _numeric(xs_all)
    fig, axes = _figure(4.8, 3.6, ncols=len(scenarios))
    for ax, scen in zip(axes, scenarios, strict=True):
        srows = [r for r in rows if r["scenario"] == scen]
        for combo in combos:
            crows = (
                srows
                if not combo
                else [r for r in srows if tuple(r.get(p) for p in others) == combo]
            )
            xs, lo, med, hi = [], [], [], []
            for i, xv in enumerate(xs_all):
                vals = [
                    _success_rate(r) if metric == "success_rate" else as_float(r.get(metric))
                    for r in crows
                    if r.get(parameter) == xv
                ]
                if metric == "success_rate":
                    q = (math.nan, float(np.mean(vals)), math.nan) if vals else (math.nan,) * 3
                else:
                    q = _stats(vals)  # type: ignore[arg-type]
                xs.append(float(xv) if numeric else i)
                lo.append(q[0])
                med.append(q[1])
                hi.append(q[2])
            label = ", ".join(
                f"{p.rsplit('.', 1)[-1]}={v}" for p, v in zip(others, combo, strict=True)
            )
            (line,) = ax.plot(xs, med, marker="o", ms=3, label=label or "median")
            if metric != "success_rate":
                ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
        ax.set_title(scen, fontsize=9)
        ax.set_xlabel(parameter)
        if not numeric:
            ax.set_xticks(range(len(xs_all)), [str(v) for v in xs_all])
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(metric + ("" if metric == "success_rate" else " (median, IQR over seeds)"))
    if combos != [()] and others:
        axes[-1].legend(fontsize=7)
    elif pooled:
        axes[0].annotate(
            f"pooled over {', '.join(others)}",
            (0.02, 0.97),
            xycoords="axes fraction",
            va="top",
            fontsize=7,
        )
    return fig


def plot_heatmap(result: SweepResult, metric: str, parameters: tuple[str, str]):
    """Median over seeds (and other parameters) of a metric over two parameters.

    Returns
    -------
    matplotlib.figure.Figure
    """
    p1, p2 = parameters
    rows = _ok(result.rows)
    scenarios = list(dict.fromkeys(r["scenario"] for r in result.rows))
    v1, v2 = _values(rows, p1), _values(rows, p2)
    fig, axes = _figure(4.8, 3.8, ncols=len(scenarios))
    for ax, scen in zip(axes, scenarios, strict=True):
        grid = np.full((len(v2), len(v1)), np.nan)
        for i, a in enumerate(v1):
            for j, b in enumerate(v2):
                vals = [
                    as_float(r.get(metric))
                    for r in rows
                    if r["scenario"] == scen and r.get(p1) == a and r.get(p2) == b
                ]
                grid[j, i] = _stats(vals)[1]  # type: ignore[arg-type]
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(
            range(len(v1)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in v1], fontsize=7
        )
        ax.set_yticks(
            range(len(v2)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in v2], fontsize=7
        )
        ax.set_xlabel(p1)
        ax.set_ylabel(p2)
        ax.set_title(scen, fontsize=9)
        if grid.size <= 100:
            for (j, i), val in np.ndenumerate(grid):
                if math.isfinite(val):
                    light = im.norm(val) > 0.6  # viridis is light at the top
                    ax.text(
                        i,
                        j,
                        f"{val:.3g}",
                        ha="center",
                        va="center",
                        fontsize=6,
                        color="k" if light else "w",
                    )
        fig.colorbar(im, ax=ax, label=f"{metric} (median)")
    return fig


def sweep_figures(result: SweepResult, metrics: Sequence[str] | None = None) -> dict[str, Any]:
    """Every sweep figure, by PNG file name.

    Returns
    -------
    dict of str to Figure
        ``<metric>_vs_<parameter>.png`` per metric and parameter (and
        ``success_rate_vs_<parameter>.png``), ``heatmap_<metric>_<p1>_<p2>.png`` per
        metric and pair of parameters.
    """
    figs: dict[str, Any] = {}
    params = list(result.parameters)
    ms = _metric_list(result, metrics)
    for p in params:
        for m in [*ms, "success_rate"]:
            figs[_safe(f"{m}_vs_{p}") + ".png"] = plot_metric_vs_parameter(result, m, p)
    for p1, p2 in itertools.combinations(params, 2):
        if len(_values(result.rows, p1)) > 1 and len(_values(result.rows, p2)) > 1:
            for m in ms:
                figs[_safe(f"heatmap_{m}_{p1}_{p2}") + ".png"] = plot_heatmap(result, m, (p1, p2))
    return figs


def _png(fig: Any, dpi: int = 110) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def save_sweep_plots(
    result: SweepResult, directory: str | FsPath, metrics: Sequence[str] | None = None
) -> list[FsPath]:
    """Write :func:`sweep_figures` as PNG files into ``directory``; returns the paths."""
    d = FsPath(directory)
    d.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in sweep_figures(result, metrics).items():
        p = d / name
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths


def sweep_report_section(
    results: SweepResult, metrics: Sequence[str] | None = None
) -> tuple[str, str, dict[str, bytes]]:
    """A report section of a sweep.

    Returns
    -------
    title : str
    html : str
        A summary table (median over seeds per scenario and point) and ``<img>`` tags
        whose ``src`` are the keys of ``images``.
    images : dict of str to bytes
        PNG files by name (write them next to the HTML, or inline them as data URIs).
    """
    st = results.study
    title = f"Sweep: {st.name}"
    ms = _metric_list(results, metrics)
    esc = _html.escape
    parts = [
        f"<p>{esc(st.description)}</p>" if st.description else "",
        f"<p>{esc(results.message)}. Scenarios: {esc(', '.join(st.scenario_labels))}; "
        f"seeds per point: {len(st.seeds)}; varied: "
        f"{esc(', '.join(results.parameters) or 'nothing')}.</p>",
    ]
    summ = results.summary(ms)
    head = ["scenario", *results.parameters, "completed", *ms]
    parts.append(
        "<table class='sweep'><thead><tr>"
        + "".join(f"<th>{esc(h)}</th>" for h in head)
        + "</tr></thead><tbody>"
    )

    def fmt(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.4g}"
        return esc(str(v))

    for e in summ:
        cells = [
            e["scenario"],
            *(e[p] for p in results.parameters),
            f"{e['completed']}/{e['runs']}",
        ]
        cells += [None if e.get(m) is None else f"{e[m]:.4g} ± {e[m + '_iqr'] / 2:.2g}" for m in ms]
        parts.append("<tr>" + "".join(f"<td>{fmt(c)}</td>" for c in cells) + "</tr>")
    parts.append("</tbody></table><p>Values: median ± half the interquartile range over seeds.</p>")
    images = {name: _png(fig) for name, fig in sweep_figures(results, ms).items()}
    for name in images:
        parts.append(
            f"<figure><img src='{esc(name)}' alt='{esc(name)}'>"
            f"<figcaption>{esc(name[:-4])}</figcaption></figure>"
        )
    return title, "\n".join(p for p in parts if p), images


# ------------------------------------------------------------------- robustness
#: Metrics of the robustness curves: (metric, label).
ROBUSTNESS_METRICS: tuple[tuple[str, str], ...] = tuple(
    (n, METRIC[n].title) for n in names("robustness")
)


#: The axes of the robustness sweep (``examples/robustness.toml``) and the base value
#: of each: a curve along one axis takes the runs with every other axis at its base.
ROBUSTNESS_AXES: dict[str, float] = {
    "disturbance.scale": 1.0,
    "disturbance.odometry_resolution": 0.0,
    "disturbance.steer_dead_time": 0.0,
}


#: The x-axis label of each robustness axis.
AXIS_LABELS: dict[str, str] = {
    "disturbance.scale": "disturbance scale (× the profile)",
    "disturbance.odometry_resolution": "wheel-tick size [m] (0: exact odometry)",
    "disturbance.steer_dead_time": "steering dead time unknown to the controller [s]",
}


def _at_base(row: Mapping[str, Any], parameter: str, base: Mapping[str, float]) -> bool:
    """Every axis of ``base`` but ``parameter`` is at its base value in ``row`` (or not
    in the row at all: a sweep of fewer axes)."""
    for k, v in base.items():
        x = row.get(k)
        if k != parameter and x is not None and x != "" and float(x) != v:
            return False
    return True


def _crossing(xs: Sequence[float], ys: Sequence[float], level: float | None) -> Any:
    """Where the piecewise-linear ``ys(xs)`` first rises above ``level``: a float, the
    text ``"< x0"`` when it starts above, or None when it never crosses."""
    if level is None:
        return None
    pts = [(x, y) for x, y in zip(xs, ys, strict=True) if math.isfinite(y)]
    if not pts:
        return None
    if pts[0][1] > level:
        return f"< {pts[0][0]:g}×"
    for (x0, y0), (x1, y1) in itertools.pairwise(pts):
        if y1 > level:
            return x0 + (level - y0) * (x1 - x0) / (y1 - y0)
    return None


def robustness_curves(
    rows: Sequence[Mapping[str, Any]],
    *,
    parameter: str = "disturbance.scale",
    group: str = "controller.type",
    metrics: Sequence[tuple[str, str]] = ROBUSTNESS_METRICS,
    base: Mapping[str, float] = ROBUSTNESS_AXES,
) -> list[dict[str, Any]]:
    """p50 and p95 over seeds of each metric against ``parameter``, per scenario and
    ``group`` value, with the scale at which they cross the paper's value.

    Only the runs with every other axis of ``base`` at its base value count (the
    sweep varies each axis alone; a row without an axis counts as at its base).

    Parameters
    ----------
    rows : sequence of dict
        Sweep rows (:func:`reachpark.studies.sweep.read_results`); rows with status
        ``"error"`` are left out, failed runs count with their errors.
    parameter, group : str
        The swept parameter (x axis) and the parameter of one curve each.
    metrics : sequence of (str, str)
        Metric key and label.
    base : mapping
        Axes of the sweep and their base values (default :data:`ROBUSTNESS_AXES`).

    Returns
    -------
    list of dict
        ``scenario``, ``controller`` (the ``group`` value), ``metric``, ``label``, ``parameter``,
        ``scales``, ``p50``, ``p95``, ``n`` (runs per point), ``paper`` (the paper's
        value or None), ``cross_p50``, ``cross_p95`` (see the crossing rule below).
        A crossing is the linearly interpolated scale where the curve first rises above
        the paper's value, ``"< x0"`` if it starts above it, None if it never does.

    Examples
    --------
    >>> rows = [{"scenario": "7m-bottom", "disturbance.scale": s, "controller.type": "mpc",
    ...          "seed": k, "rmse_lat_m": 0.01 * s, "rmse_psi_rad": 0.001 * s}
    ...         for s in (1.0, 3.0) for k in range(3)]
    >>> c = robustness_curves(rows)[0]
    >>> c["p50"], round(c["cross_p50"], 6)
    ([0.01, 0.03], 2.0)
    """

    ok = [r for r in _ok(rows) if r.get(parameter) is not None and _at_base(r, parameter, base)]
    out = []
    for scen in dict.fromkeys(r["scenario"] for r in ok):
        srows = [r for r in ok if r["scenario"] == scen]
        for g in _values(srows, group) or [None]:
            grows = [r for r in srows if r.get(group) == g]
            xs = [float(x) for x in _values(grows, parameter)]
            for key, label in metrics:
                p50, p95, n = [], [], []
                for x in xs:
                    v = [as_float(r.get(key)) for r in grows if float(r[parameter]) == x]
                    v = [a for a in v if a is not None and math.isfinite(a)]
                    q = np.percentile(v, [50, 95]) if v else (math.nan, math.nan)
                    p50.append(float(q[0]))
                    p95.append(float(q[1]))
                    n.append(len(v))
                paper = PAPER_RESULTS.get(scen, {}).get(key)
                out.append(
                    dict(
                        scenario=scen,
                        controller="all runs" if g is None else str(g),
                        metric=key,
                        label=label,
                        parameter=parameter,
                        scales=xs,
                        p50=p50,
                        p95=p95,
                        n=n,
                        paper=paper,
                        cross_p50=_crossing(xs, p50, paper),
                        cross_p95=_crossing(xs, p95, paper),
                    )
                )
    return out


def plot_robustness(curves: Sequence[Mapping[str, Any]]):
    """The curves of :func:`robustness_curves`: one panel per metric (rows) and scenario
    (columns), p50 solid and p95 dashed per controller, the paper's value dotted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    scenarios = list(dict.fromkeys(c["scenario"] for c in curves))
    metrics = list(dict.fromkeys(c["metric"] for c in curves))
    fig = Figure(figsize=(4.6 * len(scenarios), 3.2 * len(metrics)), layout="constrained")
    axes = fig.subplots(len(metrics), len(scenarios), squeeze=False)
    colors = {}
    for c in curves:
        ax = axes[metrics.index(c["metric"])][scenarios.index(c["scenario"])]
        color = colors.setdefault(c["controller"], f"C{len(colors)}")
        ax.plot(
            c["scales"], c["p50"], marker="o", ms=3, color=color, label=f"{c['controller']} p50"
        )
        ax.plot(c["scales"], c["p95"], ls="--", color=color, lw=1, label=f"{c['controller']} p95")
        if c.get("paper") is not None:
            ax.axhline(c["paper"], color="k", ls=":", lw=1.2)
            ax.annotate(
                "paper",
                (1.0, c["paper"]),
                xycoords=("axes fraction", "data"),
                ha="right",
                va="bottom",
                fontsize=7,
            )
        ax.set_title(f"{c['scenario']}: {c['label']}", fontsize=9)
        par = c.get("parameter", "disturbance.scale")
        ax.set_xlabel(AXIS_LABELS.get(par, par))
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0][-1].legend(fontsize=6, ncols=2)
    return fig


def plot_holdout(rows: Sequence[Mapping[str, Any]]):
    """Rows of :func:`reachpark.studies.holdout.read_holdout`: lateral and heading RMSE
    per controller, defaults and tuned side by side (bar: p50, tick: p95).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    studies = list(dict.fromkeys(r["study"] for r in rows))
    labels = [next(r["controller"] for r in rows if r["study"] == s) for s in studies]
    fig = Figure(figsize=(2 * max(4.0, len(studies) + 1.0), 3.2), layout="constrained")
    axes = fig.subplots(1, 2)
    metrics = (("rmse_lat", "m", "lateral RMSE [m]"), ("rmse_psi", "rad", "heading RMSE [rad]"))
    x = np.arange(len(studies))
    for ax, (key, unit, title) in zip(axes, metrics, strict=True):
        for j, variant in enumerate(("defaults", "tuned")):
            by = {r["study"]: r for r in rows if r["variant"] == variant}
            p50 = [as_float(by.get(s, {}).get(f"{key}_p50_{unit}")) for s in studies]
            p95 = [as_float(by.get(s, {}).get(f"{key}_p95_{unit}")) for s in studies]
            xs = x + (j - 0.5) * 0.38
            ax.bar(
                xs,
                [math.nan if v is None else v for v in p50],
                width=0.36,
                color=f"C{j}",
                label=f"{variant} p50",
            )
            ax.plot(
                xs,
                [math.nan if v is None else v for v in p95],
                "_",
                ms=14,
                mew=2,
                color="k",
                label="p95" if j else None,
            )
        ax.set_xticks(x, labels)
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=7)
    return fig


# ----------------------------------------------------------------------- tuning
def _optuna_study(obj: Any) -> Any:
    return getattr(obj, "optuna_study", None) or obj


def plot_optimization_history(obj: Any):
    """Objective per trial and the best so far (a TuningResult or an optuna Study)."""
    study = _optuna_study(obj)
    trials = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    fig, (ax,) = _figure(6.4, 3.8)
    if trials:
        n = [t.number for t in trials]
        v = [t.value for t in trials]
        ax.plot(n, v, "o", ms=4, alpha=0.7, label="trial")
        ax.step(n, np.minimum.accumulate(v), where="post", color="C3", label="best so far")
        base = [t for t in trials if t.user_attrs.get("baseline")]
        if base:
            ax.axhline(base[0].value, color="0.4", ls="--", lw=1, label="baseline")
        if min(v) > 0 and max(v) / min(v) > 30:
            ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.set_title("Optimisation history", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def plot_importances(obj: Any):
    """Parameter importances (fANOVA of optuna), as horizontal bars."""
    import optuna

    study = _optuna_study(obj)
    fig, (ax,) = _figure(6.4, 3.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            imp = optuna.importance.get_param_importances(study)
        except (RuntimeError, ValueError) as exc:
            imp = {}
            ax.text(
                0.5,
                0.5,
                f"importances unavailable: {exc}",
                ha="center",
                fontsize=7,
                transform=ax.transAxes,
                wrap=True,
            )
    names = list(imp)[::-1]
    ax.barh(range(len(names)), [imp[n] for n in names], color="C0")
    ax.set_yticks(range(len(names)), names, fontsize=7)
    ax.set_xlabel("importance")
    ax.set_title("Parameter importances", fontsize=9)
    return fig


def _optuna_mpl(kind: str, study: Any):
    """An optuna.visualization.matplotlib figure, or None when it does not work."""
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
        from optuna.visualization import matplotlib as ovm

        with warnings.catch_warnings(), matplotlib.rc_context():
            # rc_context: optuna switches pyplot's style sheet globally; undo that.
            warnings.simplefilter("ignore")
            fn = {
                "history": ovm.plot_optimization_history,
                "importances": ovm.plot_param_importances,
            }[kind]
            ax = fn(study)
        fig = ax.figure if hasattr(ax, "figure") else ax[0].figure
        fig.set_layout_engine("constrained")
        plt.close(fig)  # keep pyplot's registry clean; the object stays usable
        return fig
    except Exception as exc:
        logger.debug("optuna %s plot failed (%s); drawing our own", kind, exc)
        return None


def tuning_figures(obj: Any, *, use_optuna: bool = True) -> dict[str, Any]:
    """``tuning_history.png`` and ``tuning_importances.png`` figures."""
    study = _optuna_study(obj)
    complete = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    figs: dict[str, Any] = {}
    figs["tuning_history.png"] = (use_optuna and _optuna_mpl("history", study)) or (
        plot_optimization_history(study)
    )
    if len(complete) >= 2 and len(study.best_trial.params) >= 1:
        figs["tuning_importances.png"] = (use_optuna and _optuna_mpl("importances", study)) or (
            plot_importances(study)
        )
    return figs


def save_tuning_plots(obj: Any, directory: str | FsPath) -> list[FsPath]:
    """Write :func:`tuning_figures` as PNG files into ``directory``; returns the paths."""
    d = FsPath(directory)
    d.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in tuning_figures(obj).items():
        p = d / name
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths


def tuning_report_section(result: Any) -> tuple[str, str, dict[str, bytes]]:
    """A report section of a :class:`~reachpark.studies.tune.TuningResult`
    (same contract as :func:`sweep_report_section`)."""
    esc = _html.escape
    title = f"Tuning: {result.study_name}"
    rows = "".join(
        f"<tr><td>{esc(k)}</td><td>{esc(repr(v))}</td></tr>" for k, v in result.best_params.items()
    )
    body = (
        f"<p>{esc(result.message)}</p><table class='tuning'><thead><tr><th>parameter"
        f"</th><th>best value</th></tr></thead><tbody>{rows}</tbody></table>"
    )
    images = {name: _png(fig) for name, fig in tuning_figures(result).items()}
    body += "".join(f"<figure><img src='{esc(n)}' alt='{esc(n)}'></figure>" for n in images)
    return title, body, images


def _data_uri(png: bytes) -> str:  # helper for report builders that inline images
    return "data:image/png;base64," + base64.b64encode(png).decode()
