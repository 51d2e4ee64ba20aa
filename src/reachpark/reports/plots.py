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

The figures live in :mod:`~reachpark.reports.lot_map` (lots and plans),
:mod:`~reachpark.reports.reachable_plots` (reachable sets) and
:mod:`~reachpark.reports.run_plots` (closed-loop runs), on the helpers of
:mod:`~reachpark.reports.figure`; this module gathers their public names.
"""

from __future__ import annotations

from reachpark.reports.figure import save_figure
from reachpark.reports.lot_map import draw_lot, plot_plan, save_plan_figure
from reachpark.reports.reachable_plots import plot_reachable_set, save_reachable_set_figure
from reachpark.reports.run_plots import (
    SIMULATION_KINDS,
    plot_comparison,
    plot_simulation,
    save_run_figures,
)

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
