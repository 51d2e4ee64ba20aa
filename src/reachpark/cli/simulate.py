"""``reachpark simulate``: plan and track on the disturbed plant, print the metrics and
write the run directory (with ``--out``) in the frame of the scenario or ``--frame``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from reachpark.cli.core import args_frame, args_method, args_scenario, check_goal, planner_for
from reachpark.frames import simulation_in_frame
from reachpark.io import check_run_dir_target, save_simulation
from reachpark.metric_table import METRIC, names
from reachpark.reports.labels import guarded_plan, method_label
from reachpark.reports.plots import save_run_figures
from reachpark.simulation.run import simulate

if TYPE_CHECKING:
    pass

__all__ = ["METRIC_ROWS", "cmd_simulate", "print_metrics"]

#: ``(metric, label, unit)`` of the table ``reachpark simulate`` prints.
METRIC_ROWS: tuple[tuple[str, str, str], ...] = tuple(
    (n, METRIC[n].label, METRIC[n].unit) for n in names("cli")
)


def print_metrics(metrics: dict[str, Any], file: Any = None) -> None:
    """Print the metrics as a short table."""
    f = file or sys.stdout
    for key, label, unit in METRIC_ROWS:
        v = metrics.get(key)
        if isinstance(v, float):
            txt = f"{v:.4f}"
        else:
            txt = str(v)
        print(f"  {label:20s} {txt:>10s} {unit}", file=f)


def cmd_simulate(args: argparse.Namespace) -> int:

    if args.out:
        check_run_dir_target(FsPath(args.out))
    ov: dict[str, Any] = {}
    if args.disturbance:
        ov["disturbance.profile"] = args.disturbance
    if args.controller:
        ov["controller.type"] = args.controller
    if args.estimator:
        ov["controller.estimator"] = args.estimator
    scen = args_scenario(args, ov)
    check_goal(scen)
    method = args_method(args, scen)
    frame = args_frame(args, scen)
    pl = planner_for(scen, args, method)
    res = simulate(
        scen,
        seed=args.seed,
        standstill_steering=False if args.no_standstill_steering else None,
        planner=pl,
    )
    if args.out:
        draw = None if args.no_figures else save_run_figures
        save_simulation(simulation_in_frame(res, frame), args.out, figures=draw)
    guarded = guarded_plan(res.plan.fallback_reasons, res.plan.message)
    planned = method_label(res.plan.method, res.plan.fallback, guarded) if res.plan.success else "-"
    print(
        f"{scen.name} (seed {res.scenario.seed}, disturbance {res.scenario.disturbance.name}, "
        f"controller {res.scenario.controller.type}, estimator "
        f"{res.scenario.controller.estimator}, planned by {planned}): "
        f"{res.status}: {res.message}"
    )
    print_metrics(res.metrics)
    if args.out:
        print(f"wrote {args.out}/")
    return 0 if res.success else 1
