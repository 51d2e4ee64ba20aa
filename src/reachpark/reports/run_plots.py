"""Figures of closed-loop runs (the paper's Figs. 8-10): the tracked path on the lot,
steering and steering rate against time, lateral and heading errors, and two or more
runs compared.
"""

from __future__ import annotations

import math
import os
import textwrap
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from numpy.typing import NDArray

from reachpark.errors import ConfigError
from reachpark.reports import style
from reachpark.reports._data import RunView, run_view
from reachpark.reports.figure import new_axes, save_figure, styled
from reachpark.reports.lot_map import (
    draw_footprints,
    draw_lot,
    draw_path_by_stage,
    map_legend,
    map_limits,
    plot_plan,
    pose_marker,
)
from reachpark.reports.safety_marks import draw_objects, draw_safety_marks, mark_safety_times
from reachpark.reports.style import COLORS

__all__ = [
    "SIMULATION_KINDS",
    "plot_comparison",
    "plot_simulation",
    "save_run_figures",
]


#: Kinds of :func:`plot_simulation`.
SIMULATION_KINDS = ("tracking", "steering", "errors")


def _side_legend(ax: Any) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)


def _mark_cusps(ax: Any, times: NDArray[np.float64], label: bool = False) -> None:
    for i, t in enumerate(times):
        ax.axvline(
            t,
            color=COLORS["cusp"],
            lw=0.9,
            ls=":",
            zorder=1,
            label="gear shift" if label and i == 0 else None,
        )


def _shade_local(ax: Any, rv: RunView, label: bool = False) -> None:
    st = rv.traj.get("stage")
    if st is None or not len(st):
        return
    t = rv.traj["t"]
    loc = np.flatnonzero(st > 0.5)
    if len(loc):
        ax.axvspan(
            t[loc[0]],
            t[loc[-1]],
            color=COLORS["local"],
            alpha=0.1,
            lw=0,
            label="clothoid stage" if label else None,
        )


def _no_data(fig: Any, rv: RunView) -> Any:
    ax = fig.add_subplot(1, 1, 1)
    ax.axis("off")
    ax.text(
        0.5,
        0.5,
        "\n".join(textwrap.wrap(f"{rv.name}: no closed-loop log ({rv.status}): {rv.message}", 60)),
        ha="center",
        va="center",
        transform=ax.transAxes,
    )
    return fig


def _tracking_map(rv: RunView, ax: Any = None, *, title: str | None = None):
    from matplotlib.lines import Line2D

    fig, ax = new_axes(ax, style.FIGSIZE_MAP)
    pv = rv.plan
    handles = draw_lot(ax, pv.lot)
    ref = draw_path_by_stage(ax, pv, lw=2.2, alpha=0.55, zorder=3)
    handles += [
        Line2D(
            [],
            [],
            color=h.get_color(),
            ls=h.get_linestyle(),
            lw=2.2,
            alpha=0.55,
            label="reference: " + h.get_label(),
        )
        for h in ref
    ]
    tr = rv.traj
    if rv.has_trajectory:
        (h,) = ax.plot(
            tr["x"],
            tr["y"],
            color=COLORS["actual"],
            lw=0.9,
            zorder=5,
            label="vehicle (rear-axle centre)",
        )
        handles.append(h)
        idx = np.flatnonzero(np.diff(tr["direction"]) != 0) + 1
        poses = np.column_stack([tr["x"], tr["y"], tr["psi"]])
        draw_footprints(ax, rv.vehicle, poses[idx], color=COLORS["cusp"], lw=1.0, alpha=1.0)
        draw_footprints(ax, rv.vehicle, poses[-1:], color=COLORS["actual"], lw=1.0)
        draw_footprints(ax, rv.vehicle, poses[:1], color=COLORS["start"], lw=1.0)
        if len(idx):
            (h,) = ax.plot(
                tr["x"][idx],
                tr["y"][idx],
                "x",
                color=COLORS["cusp"],
                ms=7,
                mew=1.6,
                zorder=8,
                label="gear shift",
            )
            handles.append(h)
    handles += draw_objects(ax, rv) + draw_safety_marks(ax, rv)
    h = pose_marker(ax, pv.goal, COLORS["goal"], "goal", "*")
    if h is not None:
        handles.append(h)
    map_limits(ax, pv.lot)
    ax.set_title(title or _run_title(rv, "tracking result"))
    map_legend(ax, handles)
    return fig


def _run_title(rv: RunView, what: str) -> str:
    g = rv.metrics.get("gear_shifts")
    extra = f", {g} gear shift(s)" if g is not None else ""
    lab = f" ({rv.label})" if rv.label else ""
    return f"{rv.name}{lab}: {what}{extra}"


def _steer_rate(t: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
    if len(t) < 2:
        return np.zeros_like(d)
    return np.gradient(d, t)


def _steering(rv: RunView, *, title: str | None = None):
    fig = style.new_figure(style.FIGSIZE_TIME)
    if not rv.has_trajectory:
        return _no_data(fig, rv)
    axs = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [2.0, 1.2, 1.2]})
    tr = rv.traj
    t = tr["t"]
    ratio = rv.vehicle.steering_ratio
    ct = rv.cusp_times
    ax = axs[0]
    _shade_local(ax, rv, label=True)
    ref = rv.steer_reference()
    ax.plot(
        t,
        np.degrees(ref) * ratio,
        color=COLORS["local"],
        lw=1.6,
        ls="--",
        label="reference (plan, atan(kappa l))",
    )
    if "steer_cmd" in tr:
        ax.plot(
            t,
            np.degrees(tr["steer_cmd"]) * ratio,
            color=COLORS["command"],
            lw=0.8,
            alpha=0.8,
            label="command",
        )
    ax.plot(t, np.degrees(tr["steer"]) * ratio, color=COLORS["actual"], lw=1.2, label="actual")
    lim = math.degrees(rv.vehicle.max_steer) * ratio
    for s in (-1, 1):
        ax.axhline(
            s * lim,
            color=COLORS["limit"],
            lw=0.8,
            ls="-.",
            label="steering limit" if s > 0 else None,
        )
    _mark_cusps(ax, ct, label=True)
    mark_safety_times(ax, rv, label=True)
    ax.set_ylabel("steering-wheel angle [deg]")
    _side_legend(ax)
    fig.suptitle(title or _run_title(rv, f"steering wheel (steering ratio {ratio:g})"))
    ax = axs[1]
    _shade_local(ax, rv)
    rate = np.degrees(_steer_rate(t, tr["steer"])) * ratio
    ax.plot(t, rate, color=COLORS["actual"], lw=0.9, label="actual")
    rlim = math.degrees(rv.vehicle.max_steer_rate) * ratio
    for s in (-1, 1):
        ax.axhline(
            s * rlim, color=COLORS["limit"], lw=0.9, ls="-.", label="rate limit" if s > 0 else None
        )
    _mark_cusps(ax, ct)
    mark_safety_times(ax, rv)
    ax.set_ylabel("steering-wheel rate\n[deg/s]")
    _side_legend(ax)
    ax = axs[2]
    _shade_local(ax, rv)
    ax.plot(t, tr["v"], color=COLORS["actual"], lw=1.0, label="actual")
    if "v_des" in tr:
        ax.plot(t, tr["v_des"], color=COLORS["command"], lw=0.8, ls="--", label="demand")
    _mark_cusps(ax, ct)
    mark_safety_times(ax, rv)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel("speed [m/s]")
    ax.set_xlabel("time [s]")
    _side_legend(ax)
    fig.align_ylabels(axs)
    fig.tight_layout(h_pad=0.4)
    return fig


def _errors(rv: RunView, *, title: str | None = None):
    fig = style.new_figure((8.4, 4.4))
    if not rv.has_trajectory:
        return _no_data(fig, rv)
    axs = fig.subplots(2, 1, sharex=True)
    tr = rv.traj
    t = tr["t"]
    m = rv.metrics
    for ax, key, unit, mk in (
        (axs[0], "e_lat", "m", "lat_m"),
        (axs[1], "e_psi", "rad", "psi_rad"),
    ):
        _shade_local(ax, rv, label=ax is axs[0])
        r, mx = m.get(f"rmse_{mk}"), m.get(f"max_{mk}")
        lab = "error"
        if isinstance(r, float) and isinstance(mx, float):
            lab = f"error\nRMSE {r:.3g} {unit}\nmax {mx:.3g} {unit}"
        ax.plot(t, tr[key], color=COLORS["actual"], lw=1.0, label=lab)
        ax.axhline(0.0, color="k", lw=0.5)
        _mark_cusps(ax, rv.cusp_times, label=ax is axs[0])
        mark_safety_times(ax, rv, label=ax is axs[0])
        ax.set_ylabel(("lateral" if key == "e_lat" else "heading") + f" error [{unit}]")
        _side_legend(ax)
    fig.suptitle(title or _run_title(rv, "tracking errors"))
    axs[1].set_xlabel("time [s]")
    fig.align_ylabels(axs)
    fig.tight_layout(h_pad=0.4)
    return fig


@styled
def plot_simulation(run: Any, kind: str = "tracking", ax: Any = None, *, title: str | None = None):
    """Figures of a closed-loop run (the paper's Figs. 9-10).

    Parameters
    ----------
    run : SimulationResult or RunRecord
        A live result or a run directory read by :func:`reachpark.io.read_run_dir`.
    kind : {"tracking", "steering", "errors"}
        ``"tracking"``: the driven trajectory over the reference, split by stage, with
        the footprint at every gear shift (Figs. 9a/10a). ``"steering"``: the
        steering-wheel angle (front-wheel angle times ``vehicle.steering_ratio``) with
        the plan's reference and the command, the steering-wheel rate with its limit,
        and the speed, gear shifts marked (Figs. 9b/10b). ``"errors"``: lateral and
        heading errors over time.
    ax : matplotlib axes, optional
        Only for ``kind="tracking"``.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if kind not in SIMULATION_KINDS:
        raise ConfigError(f"kind = {kind!r}: expected one of {', '.join(SIMULATION_KINDS)}")
    rv = run_view(run)
    if kind == "tracking":
        return _tracking_map(rv, ax, title=title)
    if ax is not None:
        raise ConfigError(f"ax: kind={kind!r} draws several axes; pass ax=None")
    return _steering(rv, title=title) if kind == "steering" else _errors(rv, title=title)


@styled
def plot_comparison(
    runs: Sequence[Any], labels: Sequence[str] | None = None, *, title: str | None = None
):
    """Two or more runs of the same plan side by side: trajectories near the slot,
    steering-wheel angle and lateral error over time.

    Used for the standstill-steering comparison (wheels aligned at standstill at each
    cusp vs not, the paper's behaviour).

    Parameters
    ----------
    runs : sequence of SimulationResult or RunRecord
    labels : sequence of str, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    rvs = [run_view(r) for r in runs]
    labels = list(labels) if labels is not None else [rv.label or rv.name for rv in rvs]
    colors = [COLORS["actual"], COLORS["compare"], COLORS["global"], COLORS["local"]]
    fig = style.new_figure((10.0, 5.2))
    gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.35])
    ax_map = fig.add_subplot(gs[:, 0])
    ax_st = fig.add_subplot(gs[0, 1])
    ax_el = fig.add_subplot(gs[1, 1], sharex=ax_st)
    pv = rvs[0].plan
    draw_lot(ax_map, pv.lot, labels=False)
    draw_path_by_stage(ax_map, pv, lw=2.2, alpha=0.45, zorder=3)
    for i, (rv, lab) in enumerate(zip(rvs, labels, strict=True)):
        c = colors[i % len(colors)]
        if not rv.has_trajectory:
            continue
        tr = rv.traj
        m = rv.metrics
        ax_map.plot(tr["x"], tr["y"], color=c, lw=1.0, zorder=5, label=lab)
        ax_st.plot(
            tr["t"], np.degrees(tr["steer"]) * rv.vehicle.steering_ratio, color=c, lw=1.0, label=lab
        )
        r = m.get("rmse_lat_m")
        mx = m.get("max_lat_m")
        extra = (
            f" (RMSE {r:.3g} m, max {mx:.3g} m)"
            if isinstance(r, float) and isinstance(mx, float)
            else ""
        )
        ax_el.plot(tr["t"], tr["e_lat"], color=c, lw=1.0, label=lab + extra)
        for t in rv.cusp_times:
            ax_st.axvline(t, color=c, lw=0.7, ls=":")
            ax_el.axvline(t, color=c, lw=0.7, ls=":")
    xmin, ymin, xmax, ymax = pv.lot.bounds
    if len(pv.x):
        ax_map.set_xlim(xmin - 0.2, xmax + 0.2)
        ax_map.set_ylim(
            max(ymin, float(pv.y.min()) - 3.0) - 0.2, min(ymax, float(pv.y.max()) + 3.0) + 0.2
        )
    else:
        map_limits(ax_map, pv.lot)
    ax_map.set_aspect("equal", adjustable="box")
    ax_map.set_xlabel("x [m]")
    ax_map.set_ylabel("y [m]")
    ax_map.legend(loc="upper left", fontsize=6.5)
    ax_map.set_title("trajectories (reference shaded)")
    ax_st.set_ylabel("steering-wheel\nangle [deg]")
    ax_st.legend(loc="best", fontsize=6.5)
    ax_el.set_ylabel("lateral error [m]")
    ax_el.set_xlabel("time [s]")
    ax_el.axhline(0.0, color="k", lw=0.5)
    ax_el.legend(loc="best", fontsize=6.5)
    fig.suptitle(title or f"{rvs[0].name}: " + " vs ".join(labels), fontsize=10)
    fig.tight_layout()
    return fig


def save_run_figures(
    run: Any,
    out_dir: str | os.PathLike[str],
    *,
    kinds: Sequence[str] = ("plan", *SIMULATION_KINDS),
    prefix: str = "",
    dpi: float | None = None,
) -> list[FsPath]:
    """Save the figures of a run: ``plan.png``, ``tracking.png``, ``steering.png``,
    ``errors.png`` (with ``prefix`` before each name).

    Parameters
    ----------
    run : SimulationResult or RunRecord
    out_dir : path
    kinds : sequence of str
        ``"plan"`` and any of :data:`SIMULATION_KINDS`; the simulation kinds are skipped
        when the run has no closed-loop log.
    prefix : str
    dpi : float, optional

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    rv = run_view(run)
    out = FsPath(out_dir)
    written = []
    for kind in kinds:
        if kind == "plan":
            fig = plot_plan(rv.plan)
        elif kind in SIMULATION_KINDS:
            if not rv.has_trajectory:
                continue
            fig = plot_simulation(rv, kind=kind)
        else:
            raise ConfigError(f"kinds: {kind!r}: expected 'plan' or one of {SIMULATION_KINDS}")
        written.append(save_figure(fig, out / f"{prefix}{kind}.png", dpi=dpi))
    return written
