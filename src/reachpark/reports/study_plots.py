"""Figures of the comparison runs of ``reachpark reproduce`` (matplotlib, no pyplot):
S_cfr of both body models side by side, and the controllers' errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from reachpark.paper_reference import PAPER_RESULTS
from reachpark.reports import style
from reachpark.reports.plots import plot_reachable_set
from reachpark.studies.comparison import CONTROLLER_PROFILES, CONTROLLERS, rows_where

__all__ = ["plot_body_models", "plot_controllers"]


def plot_body_models(sets: Sequence[tuple[Any, str]], lot: Any, scenario: str):
    """S_cfr of each ``(reachable_set, label)`` pair, side by side, over the lot.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style.use():
        fig = style.new_figure((6.2 * len(sets), 4.6), layout="constrained")
        axes = fig.subplots(1, len(sets), squeeze=False)[0]
        for ax, (rs, label) in zip(axes, sets, strict=True):
            plot_reachable_set(
                rs, lot=lot, kind="2d", ax=ax, which="collision_free", title=f"{scenario}: {label}"
            )
    return fig


def _mean(rows: Sequence[Mapping[str, Any]], key: str) -> float:
    v = [float(r[key]) for r in rows if isinstance(r.get(key), int | float)]
    v = [x for x in v if math.isfinite(x)]
    return sum(v) / len(v) if v else math.nan


def plot_controllers(rows: Sequence[Mapping[str, Any]]):
    """Mean lateral and heading RMSE per controller (bars, one per profile), one column
    per scenario, the paper's RMSE as a dotted line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import numpy as np

    ctrl = rows_where(rows, study="controllers")
    cases = [s for s in dict.fromkeys(r["scenario"] for r in ctrl) if s in PAPER_RESULTS]
    metrics = (("rmse_lat_m", "lateral RMSE [m]"), ("rmse_psi_rad", "heading RMSE [rad]"))
    with style.use():
        fig = style.new_figure((4.8 * max(len(cases), 1), 6.0), layout="constrained")
        axes = fig.subplots(2, max(len(cases), 1), squeeze=False)
        x = np.arange(len(CONTROLLERS))
        width = 0.8 / len(CONTROLLER_PROFILES)
        for j, scen in enumerate(cases):
            for i, (key, label) in enumerate(metrics):
                ax = axes[i][j]
                for k, prof in enumerate(CONTROLLER_PROFILES):
                    vals = [
                        _mean(rows_where(ctrl, scenario=scen, profile=prof, controller=c), key)
                        for c in CONTROLLERS
                    ]
                    ax.bar(
                        x + (k - 0.5 * (len(CONTROLLER_PROFILES) - 1)) * width,
                        vals,
                        width,
                        label=f'"{prof}" profile',
                    )
                ax.axhline(PAPER_RESULTS[scen][key], color="k", ls=":", lw=1.2, label="paper")
                ax.set_xticks(x, CONTROLLERS)
                ax.set_ylabel(label)
                ax.set_title(f"{scen}: {label.split(' [')[0]}")
                ax.grid(alpha=0.3, axis="y")
        axes[0][0].legend(fontsize=7)
    return fig
