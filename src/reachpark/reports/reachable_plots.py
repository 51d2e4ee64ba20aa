"""Figures of reachable sets (the paper's Figs. 5 and 6): the set's projection on the
lot (2-D) and its voxels over the lot's floor (3-D).
"""

from __future__ import annotations

import os
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.errors import ConfigError
from reachpark.reports import style
from reachpark.reports._data import LotView, lot_view
from reachpark.reports.figure import new_axes, save_figure, styled
from reachpark.reports.lot_map import draw_lot, map_legend, map_limits, projection_image
from reachpark.reports.style import COLORS

__all__ = [
    "plot_reachable_set",
    "save_reachable_set_figure",
]


@styled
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

    fig, ax = new_axes(ax, style.FIGSIZE_MAP)
    handles = []
    if lot is not None:
        lv = lot_view(lot)
        if not areas:
            lv = LotView((), (), lv.workspace, lv.slot)
        handles = draw_lot(ax, lv)
    for key, mask, label in sets:
        projection_image(ax, rs, mask, COLORS[key], 0.9, shade=shade)
        handles.append(Patch(color=COLORS[key], label=label))
    if shade:
        handles.append(Patch(color="none", label="opacity: share of headings in the set"))
    (g,) = ax.plot(0, 0, "k*", ms=8, zorder=7, label="goal (0, 0, 0)")
    handles.append(g)
    if lot is not None:
        map_limits(ax, lot_view(lot))
    else:
        ax.set_xlim(rs.x[0] - 0.5, rs.x[-1] + 0.5)
        ax.set_ylim(rs.y[0] - 0.5, rs.y[-1] + 0.5)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    map_legend(ax, handles)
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

    fig, ax = new_axes(ax, (6.4, 5.6), projection="3d")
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
