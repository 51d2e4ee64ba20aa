"""Figures of reachable sets, plans and closed-loop runs (the paper's Figs. 5-10).

Matplotlib with the Agg backend, at the edge of the package: the numerics never import
this module. Every function returns a :class:`matplotlib.figure.Figure` (figures are
created without pyplot, so nothing is registered globally and nothing leaks); pass
``ax`` to draw into an existing axes instead. Units are on every axis, maps have equal
aspect, and the colours are those of :mod:`reachpark.reports.style`.

Inputs are live objects or run-directory records:

* :func:`plot_reachable_set` -- a :class:`~reachpark.ReachableSet`;
* :func:`plot_plan` -- a :class:`~reachpark.Plan` or a ``plan.json`` dict;
* :func:`plot_simulation` -- a :class:`~reachpark.SimulationResult` or a
  :class:`reachpark.io.RunRecord`.
"""

from __future__ import annotations

import functools
import logging
import math
import os
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path as FsPath
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from reachpark.errors import ConfigError
from reachpark.reports import style
from reachpark.reports._data import LotView, PlanView, RunView, lot_view, plan_view, run_view
from reachpark.reports.safety_marks import draw_objects, draw_safety_marks, mark_safety_times
from reachpark.reports.style import COLORS
from reachpark.vehicle import VehicleParams, footprint

__all__ = [
    "SIMULATION_KINDS",
    "draw_lot",
    "plot_comparison",
    "plot_plan",
    "plot_reachable_set",
    "plot_simulation",
    "save_figure",
    "save_plan_figure",
    "save_reachable_set_figure",
    "save_run_figures",
]

logger = logging.getLogger(__name__)

#: Kinds of :func:`plot_simulation`.
SIMULATION_KINDS = ("tracking", "steering", "errors")

F = TypeVar("F", bound=Callable[..., Any])


def _styled(fn: F) -> F:
    """Run a plotting function inside the shared rc context."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with style.use():
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def _axes(ax: Any, figsize: tuple[float, float], projection: str | None = None):
    if ax is not None:
        return ax.figure, ax
    fig = style.new_figure(figsize)
    return fig, fig.add_subplot(1, 1, 1, projection=projection)


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: float | None = None) -> FsPath:
    """Save a figure (parent directories created) and release its memory.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path
        Output file; the format follows the suffix (``.png``, ``.svg``, ``.pdf``).
    dpi : float, optional
        Default :data:`reachpark.reports.style.DPI`.

    Returns
    -------
    pathlib.Path
    """
    p = FsPath(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with style.use():
        fig.savefig(p, dpi=dpi or style.DPI)
    fig.clear()
    return p


# ----------------------------------------------------------------------- the lot
def _map_limits(ax: Any, lv: LotView, margin: float = 0.25) -> None:
    xmin, ymin, xmax, ymax = lv.bounds
    ax.set_xlim(xmin - margin, xmax + margin)
    ax.set_ylim(ymin - margin, ymax + margin)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _map_legend(ax: Any, handles: list[Any]) -> None:
    """The legend of a map, below the axes (never over the lot)."""
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        ncol=3,
        fontsize=7,
        frameon=False,
    )


def draw_lot(ax: Any, lot: Any, *, labels: bool = True, legend: bool = True) -> list[Any]:
    """Draw a lot's restricted areas (labelled by ``zone_names``) and the target slot.

    Parameters
    ----------
    ax : matplotlib axes (2-D)
    lot : Lot or LotView
    labels : bool
        Write obstacle-zone names into the zones.
    legend : bool
        Label the artists for the legend (one entry per kind of area).

    Returns
    -------
    list
        Legend handles of the drawn kinds.
    """
    from matplotlib.patches import Patch, Polygon

    lv = lot_view(lot)
    xmin, ymin, xmax, ymax = lv.bounds
    seen: dict[str, Any] = {}
    for poly, name in zip(lv.areas, lv.names, strict=True):
        kw = style.zone_style(name)
        ax.add_patch(Polygon(poly, closed=True, linewidth=0.6, zorder=1, **kw))
        kind = (
            "parked vehicles"
            if name == "parked"
            else ("wall / curb" if name in ("wall", "curb") else "restricted area")
        )
        if kind not in seen:
            seen[kind] = Patch(label=kind, linewidth=0.6, **kw)
        if labels and name not in ("parked", "wall", "curb"):
            cx = float(np.clip(poly[:, 0].mean(), xmin, xmax))
            cy = float(np.clip(poly[:, 1].mean(), ymin, ymax))
            ax.text(
                cx,
                cy,
                f"obstacle zone\n'{name}'",
                ha="center",
                va="center",
                fontsize=7,
                color="white",
                zorder=6,
                bbox={"boxstyle": "round,pad=0.2", "fc": COLORS["obstacle_zone"], "alpha": 0.8},
            )
    if lv.slot is not None:
        ax.add_patch(
            Polygon(
                lv.slot,
                closed=True,
                fill=False,
                edgecolor=COLORS["slot"],
                linewidth=1.0,
                linestyle=":",
                zorder=2,
            )
        )
        seen["target slot"] = Patch(
            fill=False, edgecolor=COLORS["slot"], linestyle=":", label="target slot"
        )
    return list(seen.values()) if legend else []


def _draw_footprints(
    ax: Any,
    vehicle: VehicleParams,
    poses: NDArray[np.float64],
    *,
    color: str,
    lw: float = 0.6,
    alpha: float = 0.8,
    zorder: float = 3,
) -> None:
    from matplotlib.collections import PolyCollection

    if len(poses) == 0:
        return
    corners = footprint(vehicle, poses)
    ax.add_collection(
        PolyCollection(
            list(corners),
            closed=True,
            facecolors="none",
            edgecolors=color,
            linewidths=lw,
            alpha=alpha,
            zorder=zorder,
        )
    )
    # nose marks: a short line at the front of each footprint
    front = 0.5 * (corners[:, 1] + corners[:, 2])
    ax.plot(front[:, 0], front[:, 1], ".", color=color, ms=2.0, alpha=alpha, zorder=zorder)


def _pose_marker(ax: Any, pose: Any, color: str, label: str, marker: str = "o") -> Any:
    p = np.asarray(pose, float)
    if not np.all(np.isfinite(p)):
        return None
    (h,) = ax.plot(p[0], p[1], marker, color=color, ms=6, zorder=7, label=label, mec="white")
    ax.annotate(
        "",
        xy=(p[0] + 0.9 * math.cos(p[2]), p[1] + 0.9 * math.sin(p[2])),
        xytext=(p[0], p[1]),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 1.2},
        zorder=7,
    )
    return h


def _runs(mask_keys: Sequence[Any]) -> list[tuple[int, int]]:
    """Index ranges ``[a, b)`` of constant key."""
    out = []
    n = len(mask_keys)
    a = 0
    for i in range(1, n + 1):
        if i == n or mask_keys[i] != mask_keys[a]:
            out.append((a, i))
            a = i
    return out


def _draw_path_by_stage(
    ax: Any, pv: PlanView, *, lw: float = 1.6, alpha: float = 1.0, zorder: float = 4
) -> list[Any]:
    """Draw the plan coloured by stage, dashed in reverse; return legend handles."""
    from matplotlib.lines import Line2D

    if len(pv.x) == 0:
        return []
    stage = pv.stage if len(pv.stage) == len(pv.x) else np.array(["global"] * len(pv.x))
    keys = list(zip(stage.tolist(), pv.direction.tolist(), strict=True))
    handles: dict[tuple[str, int], Any] = {}
    for a, b in _runs(keys):
        st, d = keys[a]
        b2 = min(b + 1, len(pv.x)) if b < len(pv.x) and pv.direction[b] == d else b
        ax.plot(
            pv.x[a:b2],
            pv.y[a:b2],
            color=COLORS.get(st, COLORS["global"]),
            linestyle=style.direction_linestyle(d),
            lw=lw,
            alpha=alpha,
            zorder=zorder,
        )
        if (st, d) not in handles:
            name = "Hybrid A*" if st == "global" else "clothoid"
            handles[(st, d)] = Line2D(
                [],
                [],
                color=COLORS.get(st, COLORS["global"]),
                linestyle=style.direction_linestyle(d),
                lw=lw,
                label=f"{name} ({'forward' if d > 0 else 'reverse'})",
            )
    order = [("global", 1), ("global", -1), ("local", 1), ("local", -1)]
    return [handles[k] for k in order if k in handles]


def _footprint_poses(pv: PlanView, every: float) -> NDArray[np.float64]:
    if len(pv.x) == 0:
        return np.zeros((0, 3))
    idx = [0]
    last = pv.s[0]
    for i in range(1, len(pv.s)):
        if pv.s[i] - last >= every:
            idx.append(i)
            last = pv.s[i]
    return pv.poses[np.unique(idx)]


def _projection_image(
    ax: Any,
    rs: Any,
    mask: NDArray[np.bool_],
    color: str,
    alpha: float,
    *,
    shade: bool = False,
) -> None:
    """Draw the ``(x, y)`` projection of a 3-D mask as an image (a column counts if any
    heading is set); with ``shade`` the opacity grows with the share of headings."""
    from matplotlib.colors import to_rgba

    dx = float(rs.x[1] - rs.x[0]) if len(rs.x) > 1 else 0.1
    dy = float(rs.y[1] - rs.y[0]) if len(rs.y) > 1 else 0.1
    count = mask.sum(axis=2).T
    img = np.zeros((len(rs.y), len(rs.x), 4))
    img[count > 0] = to_rgba(color, alpha)
    if shade and count.max() > 0:
        frac = count / count.max()
        img[..., 3] = np.where(count > 0, alpha * (0.25 + 0.75 * frac), 0.0)
    ax.imshow(
        img,
        origin="lower",
        extent=(rs.x[0] - dx / 2, rs.x[-1] + dx / 2, rs.y[0] - dy / 2, rs.y[-1] + dy / 2),
        interpolation="nearest",
        zorder=2.5,
        aspect="auto",
    )


# ------------------------------------------------------------------ reachable set
@_styled
def plot_reachable_set(
    rs: Any,
    lot: Any = None,
    kind: str = "2d",
    ax: Any = None,
    *,
    which: str = "both",
    max_points: int = 15000,
    title: str | None = None,
    seed: int = 0,
    areas: bool = True,
    shade: bool = True,
):
    """The reachable set like the paper's Figs. 5-6.

    S_r red, S_cfr green, restricted areas purple, the slot outline dotted.

    Parameters
    ----------
    rs : ReachableSet
    lot : Lot, optional
        Draws the restricted areas and the slot (2-D) or the slot outline (3-D).
    kind : {"2d", "3d"}
        2-D: the ``(x, y)`` projection (a grid column counts if any heading of it is in
        the set). 3-D: a scatter in ``(x, y, psi [deg])``, randomly subsampled to
        ``max_points`` per set.
    ax : matplotlib axes, optional
        Must be a 3-D axes for ``kind="3d"``.
    which : {"both", "reachable", "collision_free"}
        The sets to draw.
    max_points : int
        Largest number of scatter points per set (3-D).
    title : str, optional
    seed : int
        Seed of the subsampling.
    areas : bool
        Draw the lot's restricted areas (2-D); False draws only the slot outline (the
        paper's Fig. 5, S_r without restricted areas).
    shade : bool
        2-D: the opacity of a column grows with its share of headings in the set (a
        column is drawn if any heading is in the set).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if kind not in ("2d", "3d"):
        raise ConfigError(f"kind = {kind!r}: expected '2d' or '3d'")
    if which not in ("both", "reachable", "collision_free"):
        raise ConfigError(f"which = {which!r}: expected 'both', 'reachable' or 'collision_free'")
    sets = []
    if which in ("both", "reachable"):
        sets.append(("reachable", rs.reachable, f"$S_r$ ({rs.n_reachable:,} poses)"))
    if which in ("both", "collision_free"):
        sets.append(
            ("collision_free", rs.collision_free, f"$S_{{cfr}}$ ({rs.n_collision_free:,} poses)")
        )
    if kind == "2d":
        return _reachable_set_2d(rs, lot, ax, sets, title=title, areas=areas, shade=shade)
    return _reachable_set_3d(
        rs, lot, ax, sets, title=title, areas=areas, max_points=max_points, seed=seed
    )


def _reachable_set_2d(
    rs: Any, lot: Any, ax: Any, sets: list[Any], *, title: str | None, areas: bool, shade: bool
):
    """The ``(x, y)`` projection of :func:`plot_reachable_set`."""
    from matplotlib.patches import Patch

    fig, ax = _axes(ax, style.FIGSIZE_MAP)
    handles = []
    if lot is not None:
        lv = lot_view(lot)
        if not areas:
            lv = LotView((), (), lv.workspace, lv.slot)
        handles = draw_lot(ax, lv)
    for key, mask, label in sets:
        _projection_image(ax, rs, mask, COLORS[key], 0.9, shade=shade)
        handles.append(Patch(color=COLORS[key], label=label))
    if shade:
        handles.append(Patch(color="none", label="opacity: share of headings in the set"))
    (g,) = ax.plot(0, 0, "k*", ms=8, zorder=7, label="goal (0, 0, 0)")
    handles.append(g)
    if lot is not None:
        _map_limits(ax, lot_view(lot))
    else:
        ax.set_xlim(rs.x[0] - 0.5, rs.x[-1] + 0.5)
        ax.set_ylim(rs.y[0] - 0.5, rs.y[-1] + 0.5)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    _map_legend(ax, handles)
    ax.set_title(title or f"Reachable set, (x, y) projection ({rs.body} body model)")
    return fig


def _reachable_set_3d(
    rs: Any,
    lot: Any,
    ax: Any,
    sets: list[Any],
    *,
    title: str | None,
    areas: bool,
    max_points: int,
    seed: int,
):
    """The ``(x, y, psi)`` scatter of :func:`plot_reachable_set`."""
    from matplotlib.lines import Line2D

    fig, ax = _axes(ax, (6.4, 5.6), projection="3d")
    if not hasattr(ax, "zaxis"):
        raise ConfigError("ax: kind='3d' needs a 3-D axes (projection='3d')")
    rng = np.random.default_rng(seed)
    handles = []
    for key, mask, label in sets:
        i, j, k = np.nonzero(mask)
        if len(i) > max_points:
            sel = rng.choice(len(i), size=max_points, replace=False)
            i, j, k = i[sel], j[sel], k[sel]
        ax.scatter(
            rs.x[i],
            rs.y[j],
            np.degrees(rs.psi[k]),
            s=1.0,
            c=COLORS[key],
            alpha=0.35 if key == "reachable" else 0.6,
            depthshade=False,
            linewidths=0,
            rasterized=True,
        )
        shown = "" if mask.sum() <= max_points else f", {len(i):,} shown"
        handles.append(Line2D([], [], ls="", marker="o", color=COLORS[key], label=label + shown))
    z0 = float(np.degrees(rs.psi[0])) if len(rs.psi) else -90.0
    z1 = float(np.degrees(rs.psi[-1])) if len(rs.psi) else 90.0
    if lot is not None:
        _lot_floor_3d(ax, lot_view(lot), z0, handles, areas=areas)
    ax.set_zlim(z0, z1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("psi [deg]")
    ax.view_init(elev=22, azim=-60)
    ax.legend(handles=handles, loc="upper left", fontsize=7)
    ax.set_title(title or f"Reachable set in (x, y, psi) ({rs.body} body model)")
    return fig


def _lot_floor_3d(ax: Any, lv: LotView, z0: float, handles: list[Any], *, areas: bool) -> None:
    """Restricted areas and the slot outline on the floor (psi = z0) of a 3-D axes."""
    from matplotlib.lines import Line2D

    xmin, ymin, xmax, ymax = lv.bounds
    if areas:
        drawn = False
        for poly, name in zip(lv.areas, lv.names, strict=True):
            if name in ("wall", "curb"):
                continue
            px = np.clip(np.append(poly[:, 0], poly[0, 0]), xmin, xmax)
            py = np.clip(np.append(poly[:, 1], poly[0, 1]), ymin, ymax)
            ax.plot(px, py, z0, color=COLORS["restricted"], lw=1.0)
            drawn = True
        if drawn:
            handles.append(
                Line2D([], [], color=COLORS["restricted"], label="restricted areas (floor)")
            )
    if lv.slot is not None:
        sl = np.vstack([lv.slot, lv.slot[:1]])
        ax.plot(sl[:, 0], sl[:, 1], z0, color=COLORS["slot"], lw=0.8, ls=":")
        handles.append(Line2D([], [], color=COLORS["slot"], ls=":", label="target slot"))
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)


def save_reachable_set_figure(
    rs: Any, lot: Any, path: str | os.PathLike[str], *, kind: str = "2d", **kwargs: Any
) -> FsPath:
    """Plot a reachable set (:func:`plot_reachable_set`) and save it."""
    return save_figure(plot_reachable_set(rs, lot=lot, kind=kind, **kwargs), path)


# --------------------------------------------------------------------------- plan
@_styled
def plot_plan(
    plan: Any,
    ax: Any = None,
    *,
    reachable_set: Any = None,
    show_reachable: bool = True,
    footprint_every: float = 2.0,
    title: str | None = None,
    legend: bool = True,
):
    """A plan like the paper's Fig. 7.

    Lot, restricted areas and obstacle zones, S_cfr (green, 2-D projection), start,
    intermediate and goal poses, the path coloured by stage (Hybrid A* blue, clothoid
    orange) and direction (forward solid, reverse dashed), the vehicle footprint every
    ``footprint_every`` metres and at every cusp; the gear shifts in the title. A failed
    plan shows the lot, the start pose and the planner's message.

    Parameters
    ----------
    plan : Plan or dict
        A plan or a ``plan.json`` document.
    ax : matplotlib axes, optional
    reachable_set : ReachableSet, optional
        Default: the plan's own (absent when read from a file).
    show_reachable : bool
        Draw S_cfr.
    footprint_every : float
        Spacing of the footprints along the path [m].
    title : str, optional
    legend : bool

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Patch

    pv = plan_view(plan)
    fig, ax = _axes(ax, style.FIGSIZE_MAP)
    handles = draw_lot(ax, pv.lot)
    rs = reachable_set if reachable_set is not None else pv.reachable_set
    if show_reachable and rs is not None:
        _projection_image(ax, rs, rs.collision_free, COLORS["collision_free"], 0.55)
        handles.append(
            Patch(color=COLORS["collision_free"], alpha=0.55, label="$S_{cfr}$ (x, y) projection")
        )
    if pv.success and len(pv.x):
        handles += _draw_path_by_stage(ax, pv)
        _draw_footprints(
            ax, pv.vehicle, _footprint_poses(pv, footprint_every), color=COLORS["footprint"]
        )
        cusp_poses = pv.poses[pv.cusps] if len(pv.cusps) else np.zeros((0, 3))
        _draw_footprints(ax, pv.vehicle, cusp_poses, color=COLORS["cusp"], lw=1.1, alpha=1.0)
        _draw_footprints(ax, pv.vehicle, pv.poses[-1:], color=COLORS["goal"], lw=1.1)
        if len(cusp_poses):
            (h,) = ax.plot(
                cusp_poses[:, 0],
                cusp_poses[:, 1],
                "x",
                color=COLORS["cusp"],
                ms=7,
                mew=1.6,
                zorder=8,
                label="cusp (gear shift)",
            )
            handles.append(h)
    for pose, key, lab, mk in (
        (pv.start, "start", "start", "o"),
        (pv.intermediate, "intermediate", "intermediate pose", "D"),
        (pv.goal, "goal", "goal", "*"),
    ):
        if pose is not None:
            h = _pose_marker(ax, pose, COLORS[key], lab, mk)
            if h is not None:
                handles.append(h)
    if not pv.success:
        _draw_footprints(ax, pv.vehicle, pv.start[None], color=COLORS["start"], lw=1.1)
        ax.text(
            0.5,
            0.5,
            "\n".join(textwrap.wrap(f"planning failed ({pv.status}): {pv.message}", 48)),
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=8,
            color="#b00000",
            zorder=10,
            bbox={"boxstyle": "round", "fc": "white", "ec": "#b00000", "alpha": 0.9},
        )
    _map_limits(ax, pv.lot)
    if title is None:
        if pv.success:
            length = float(pv.s[-1] - pv.s[0]) if len(pv.s) else 0.0
            title = f"{pv.scenario}: {pv.gear_shifts} gear shift(s), path {length:.1f} m"
        else:
            title = f"{pv.scenario}: planning failed"
    ax.set_title(title)
    if legend:
        _map_legend(ax, handles)
    return fig


def save_plan_figure(plan: Any, path: str | os.PathLike[str], **kwargs: Any) -> FsPath:
    """Plot a plan (:func:`plot_plan`) and save it."""
    return save_figure(plot_plan(plan, **kwargs), path)


# --------------------------------------------------------------------- simulation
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

    fig, ax = _axes(ax, style.FIGSIZE_MAP)
    pv = rv.plan
    handles = draw_lot(ax, pv.lot)
    ref = _draw_path_by_stage(ax, pv, lw=2.2, alpha=0.55, zorder=3)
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
        _draw_footprints(ax, rv.vehicle, poses[idx], color=COLORS["cusp"], lw=1.0, alpha=1.0)
        _draw_footprints(ax, rv.vehicle, poses[-1:], color=COLORS["actual"], lw=1.0)
        _draw_footprints(ax, rv.vehicle, poses[:1], color=COLORS["start"], lw=1.0)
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
    h = _pose_marker(ax, pv.goal, COLORS["goal"], "goal", "*")
    if h is not None:
        handles.append(h)
    _map_limits(ax, pv.lot)
    ax.set_title(title or _run_title(rv, "tracking result"))
    _map_legend(ax, handles)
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


@_styled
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


@_styled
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
    _draw_path_by_stage(ax_map, pv, lw=2.2, alpha=0.45, zorder=3)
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
        _map_limits(ax_map, pv.lot)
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
