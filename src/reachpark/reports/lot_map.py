"""Maps of lots and plans (the paper's Fig. 7): the lot's workspace, restricted areas and
slot, the planned path coloured by stage, the car's footprints along it and the start,
intermediate and goal poses.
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

from reachpark.reports import style
from reachpark.reports._data import LotView, PlanView, lot_view, plan_view
from reachpark.reports.figure import new_axes, save_figure, styled
from reachpark.reports.style import COLORS
from reachpark.vehicle import VehicleParams, footprint

__all__ = [
    "draw_footprints",
    "draw_lot",
    "draw_path_by_stage",
    "map_legend",
    "map_limits",
    "plot_plan",
    "pose_marker",
    "projection_image",
    "save_plan_figure",
]


def map_limits(ax: Any, lv: LotView, margin: float = 0.25) -> None:
    xmin, ymin, xmax, ymax = lv.bounds
    ax.set_xlim(xmin - margin, xmax + margin)
    ax.set_ylim(ymin - margin, ymax + margin)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def map_legend(ax: Any, handles: list[Any]) -> None:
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


def draw_footprints(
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


def pose_marker(ax: Any, pose: Any, color: str, label: str, marker: str = "o") -> Any:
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


def draw_path_by_stage(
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


def projection_image(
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


@styled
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
    fig, ax = new_axes(ax, style.FIGSIZE_MAP)
    handles = draw_lot(ax, pv.lot)
    rs = reachable_set if reachable_set is not None else pv.reachable_set
    if show_reachable and rs is not None:
        projection_image(ax, rs, rs.collision_free, COLORS["collision_free"], 0.55)
        handles.append(
            Patch(color=COLORS["collision_free"], alpha=0.55, label="$S_{cfr}$ (x, y) projection")
        )
    if pv.success and len(pv.x):
        handles += draw_path_by_stage(ax, pv)
        draw_footprints(
            ax, pv.vehicle, _footprint_poses(pv, footprint_every), color=COLORS["footprint"]
        )
        cusp_poses = pv.poses[pv.cusps] if len(pv.cusps) else np.zeros((0, 3))
        draw_footprints(ax, pv.vehicle, cusp_poses, color=COLORS["cusp"], lw=1.1, alpha=1.0)
        draw_footprints(ax, pv.vehicle, pv.poses[-1:], color=COLORS["goal"], lw=1.1)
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
            h = pose_marker(ax, pose, COLORS[key], lab, mk)
            if h is not None:
                handles.append(h)
    if not pv.success:
        draw_footprints(ax, pv.vehicle, pv.start[None], color=COLORS["start"], lw=1.1)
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
    map_limits(ax, pv.lot)
    if title is None:
        if pv.success:
            length = float(pv.s[-1] - pv.s[0]) if len(pv.s) else 0.0
            title = f"{pv.scenario}: {pv.gear_shifts} gear shift(s), path {length:.1f} m"
        else:
            title = f"{pv.scenario}: planning failed"
    ax.set_title(title)
    if legend:
        map_legend(ax, handles)
    return fig


def save_plan_figure(plan: Any, path: str | os.PathLike[str], **kwargs: Any) -> FsPath:
    """Plot a plan (:func:`plot_plan`) and save it."""
    return save_figure(plot_plan(plan, **kwargs), path)
