"""The subcommands' arguments: every subcommand's parser, with the choices of its
options from the registries, and its handler by name.

Describing the arguments imports nothing numeric; a handler's module (its imports at
module level: numba kernels, CasADi, OSQP, matplotlib) is imported when the
subcommand runs (:func:`reachpark.cli._common.handler`), so ``reachpark --help`` and
``reachpark scenarios`` stay light.
"""

from __future__ import annotations

import argparse
from typing import Any

from reachpark.cli._common import handler
from reachpark.control.registry import CONTROLLERS, ESTIMATORS
from reachpark.planning.config import BODY_MODELS
from reachpark.planning.registry import METHODS
from reachpark.simulation.config import DEPRECATED_PROFILES, DISTURBANCE_PROFILES

__all__ = ["register", "register_core", "register_report", "register_study"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add every subcommand."""
    register_core(sub)
    register_report(sub)
    register_study(sub)


# --------------------------------------------------------------------------- core
def _scenario_arguments(q: argparse.ArgumentParser, tpcap: bool | str = False) -> None:
    """SCENARIO and --config; with ``tpcap`` also --tpcap, and unless it is ``"only"``
    the planning method, the output frame and the direct query's time limit."""
    q.add_argument(
        "scenario",
        metavar="SCENARIO",
        nargs="?" if tpcap else None,
        help="built-in scenario name or scenario TOML file"
        + (" (optional with --tpcap)" if tpcap else ""),
    )
    q.add_argument(
        "--config",
        metavar="FILE.toml",
        help="override any parameter (same dotted names as the scenario)",
    )
    if not tpcap:
        return
    q.add_argument(
        "--tpcap",
        metavar="CASE.csv",
        help="a TPCAP-format case (one CSV row) or the name of a built-in case, "
        "instead of SCENARIO",
    )
    if tpcap == "only":
        return
    q.add_argument(
        "--method",
        choices=sorted(METHODS),
        help="planning method: "
        + "; ".join(f"{k}: {m.description}" for k, m in sorted(METHODS.items()))
        + " (default reachable)",
    )
    q.add_argument("--direct", action="store_true", help="same as --method direct")
    q.add_argument(
        "--frame",
        choices=("world", "parking"),
        help="frame of the outputs (and of --start); default the frame the scenario is given in",
    )
    q.add_argument(
        "--max-expansions",
        type=int,
        metavar="N",
        help="node-expansion budget of the direct Hybrid A* query (default "
        "planner.hybrid_astar.max_expansions)",
    )
    q.add_argument(
        "--time-limit",
        type=float,
        metavar="S",
        help="optional wall-clock guard of the direct Hybrid A* query [s] (off by default; "
        "a plan it stops depends on machine load)",
    )


def register_core(sub: argparse._SubParsersAction) -> None:
    """Add the core subcommands (the choices of their options from the registries)."""
    p = sub.add_parser("scenarios", help="list the built-in scenarios")
    p.add_argument("--json", action="store_true", help="print each one's full geometry")
    p.set_defaults(func=handler("reachpark.cli.core", "cmd_scenarios"))

    p = sub.add_parser("reachable-set", help="compute S_r and S_cfr of a scenario's lot")
    _scenario_arguments(p, tpcap="only")
    p.add_argument("--resolution", metavar="DX,DY,DPSI_DEG")
    p.add_argument("--body", choices=BODY_MODELS.names(), help=f"body model ({BODY_MODELS.param})")
    p.add_argument("--out", metavar="FILE.npz")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--force", action="store_true", help="run a grid larger than the memory limit")
    p.set_defaults(func=handler("reachpark.cli.core", "cmd_reachable"))

    p = sub.add_parser("rollout", help="run the clothoid local planner from one pose")
    _scenario_arguments(p)
    p.add_argument("pose", metavar="X,Y,PSI_DEG")
    p.add_argument("--out", metavar="path.json")
    p.add_argument(
        "--time-stepped",
        action="store_true",
        help="the paper's eq. (2) at Ts with v = -nu x instead of arc steps",
    )
    p.set_defaults(func=handler("reachpark.cli.core", "cmd_rollout"))

    p = sub.add_parser("plan", help="plan from the start pose to the goal")
    _scenario_arguments(p, tpcap=True)
    p.add_argument("--start", metavar="X,Y,PSI_DEG")
    p.add_argument("--psi-pref", type=float, metavar="DEG")
    p.add_argument("--out", metavar="plan.json")
    p.add_argument("--plot", metavar="plan.png")
    p.add_argument("--no-cache", action="store_true", help="do not use the reachable-set cache")
    p.set_defaults(func=handler("reachpark.cli.core", "cmd_plan"))

    p = sub.add_parser("simulate", help="plan and track on the disturbed plant")
    _scenario_arguments(p, tpcap=True)
    p.add_argument("--seed", type=int)
    p.add_argument(
        "--disturbance",
        choices=[*DISTURBANCE_PROFILES.names(), *DEPRECATED_PROFILES],
        help="named profile (bounds of this project's choice; 'paper' is a deprecated alias "
        "of 'mild')",
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLERS.names(),
        help="lateral controller (controller.type, default the scenario's; a controller of "
        "one's own once registered by an installed package or --plugin)",
    )
    p.add_argument(
        "--estimator",
        choices=ESTIMATORS.names(),
        help="state estimator (controller.estimator; default the scenario's, none)",
    )
    p.add_argument(
        "--no-standstill-steering",
        action="store_true",
        help="do not steer at standstill at cusps (the paper's behaviour)",
    )
    p.add_argument("--out", metavar="DIR")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-cache", action="store_true", help="do not use the reachable-set cache")
    p.set_defaults(func=handler("reachpark.cli.simulate", "cmd_simulate"))


# ------------------------------------------------------------------------- report
def register_report(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` and ``report`` subcommands."""
    p = sub.add_parser(
        "reproduce",
        help="run everything the paper shows and write the report",
        description="Reachable sets, plans and closed-loop tracking of the six built-in "
        "scenarios (and the paper's two tracking cases without standstill steering), "
        "then index.html, summary.md and metrics.csv in --out.",
    )
    p.add_argument(
        "--out", default="reports", metavar="DIR", help="report directory (default: reports)"
    )
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default 0)")
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="worker processes over the scenarios (default 1)",
    )
    p.add_argument(
        "--no-cache", action="store_true", help="compute every reachable set (do not use the cache)"
    )
    p.add_argument(
        "--no-studies",
        action="store_true",
        help="leave out the comparison sections (paper's method, estimator, controllers)",
    )
    p.add_argument(
        "--no-events",
        action="store_true",
        help="leave out the scenarios with objects that appear (beyond the paper)",
    )
    p.add_argument(
        "--no-effects",
        action="store_true",
        help="leave out the table 'which real-car effect costs what' (beyond the paper)",
    )
    p.add_argument(
        "--sweep",
        metavar="FILE",
        help="results of 'reachpark sweep examples/robustness.toml --out FILE': add its "
        "robustness curves (nothing is run for them; default: no robustness section)",
    )
    _holdout_arg(p)
    _force_arg(p)
    p.set_defaults(func=handler("reachpark.cli.report", "cmd_reproduce"))

    p = sub.add_parser(
        "report",
        help="build a report from run directories of 'reachpark simulate --out'",
        description="A report of run directories; with --sweep FILE also the robustness "
        "curves of a sweep results file, with --holdout FILE the tuned controllers on "
        "held-out seeds. With --sweep or --holdout and no RUN_DIR, the sections are added "
        "to the report already in --out (e.g. the one 'reachpark reproduce' wrote).",
    )
    p.add_argument("run_dirs", nargs="*", metavar="RUN_DIR")
    p.add_argument(
        "--sweep",
        metavar="FILE",
        help="sweep results file (.csv or .parquet) of examples/robustness.toml: add the "
        "robustness curves (RMSE p50/p95 against disturbance.scale per controller)",
    )
    p.add_argument(
        "--out", default="report", metavar="DIR", help="report directory (default: report)"
    )
    _holdout_arg(p)
    p.add_argument("--title", default="reachpark report", help="title of the report")
    _force_arg(p)
    p.set_defaults(func=handler("reachpark.cli.report", "cmd_report"))


def _holdout_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--holdout",
        metavar="FILE",
        help="comparison file of 'reachpark holdout STUDY ... --out FILE': add the "
        "section 'Tuned controllers on held-out seeds' (nothing is run for it)",
    )


def _force_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--force",
        action="store_true",
        help="write into a non-empty --out that holds no report (its files of the same "
        "names are replaced; nothing else is removed)",
    )


# -------------------------------------------------------------------------- study
def register_study(subparsers: Any) -> None:
    """Add the ``sweep``, ``tune`` and ``holdout`` subcommands."""
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep of a study file",
        description="Run every parameter point x seed of a study file as an independent "
        "simulation, on local processes or a Dask cluster. With --out, rows are written as "
        "they finish and a re-run skips the runs already recorded.",
    )
    p.add_argument("study", metavar="STUDY.toml", help="study file")
    p.add_argument("--out", metavar="FILE", help="results file (.csv or .parquet); resumable")
    _executor_args(p)
    p.add_argument("--plot", metavar="DIR", help="write the sweep's PNG figures to DIR")
    p.add_argument("--force", action="store_true", help="run a study of more runs than the limit")
    p.add_argument(
        "--retry-errors",
        action="store_true",
        help="re-run recorded runs that raised instead of skipping them",
    )
    p.set_defaults(func=handler("reachpark.cli.study", "cmd_sweep"))

    t = subparsers.add_parser(
        "tune",
        help="tune parameters of a study file with Optuna",
        description="Optuna tuning of the study's [tune] section over its scenarios and "
        "seeds. The study is stored (default: SQLite next to the study file), so running "
        "again continues it; an RDB URL lets several processes share one study.",
    )
    t.add_argument("study", metavar="STUDY.toml", help="study file with a [tune] section")
    t.add_argument(
        "--trials",
        type=int,
        metavar="N",
        help="trials to run now (0: none, export the stored best trial; required unless "
        "--show-best)",
    )
    t.add_argument(
        "--show-best",
        action="store_true",
        help="run nothing: print (or with --out write) the stored best trial's complete "
        "configuration, same as --trials 0",
    )
    t.add_argument(
        "--storage", metavar="URL", help="Optuna storage URL (default sqlite:///<study>.optuna.db)"
    )
    t.add_argument(
        "--study-name", metavar="NAME", help="Optuna study name (default: the study file's name)"
    )
    t.add_argument(
        "--out",
        metavar="FILE.toml",
        help="write the best trial's complete configuration (the study's plugins and fixed "
        "overrides, then the best parameters) for 'reachpark simulate SCENARIO --config "
        "FILE' (default: print it)",
    )
    t.add_argument("--timeout", type=float, metavar="S", help="stop starting trials after S s")
    t.add_argument(
        "--force-new",
        action="store_true",
        help="replace a stored study of that name that was created from another study "
        "definition (default: refuse it)",
    )
    _executor_args(t)
    t.add_argument("--plot", metavar="DIR", help="write the tuning figures to DIR")
    t.set_defaults(func=handler("reachpark.cli.study", "cmd_tune"))
    _register_holdout(subparsers)


def _register_holdout(subparsers: Any) -> None:
    h = subparsers.add_parser(
        "holdout",
        help="compare tuned parameters with the defaults on held-out seeds",
        description="For each tuning study: run the scenarios' own values and the best "
        "trial's (from the study's Optuna storage, or --best FILE) on the study's held-out "
        "seeds ([tune] holdout_seeds, never used by the tuner), and write the comparison "
        "(one row per study and parameter set) for 'reachpark report --holdout'.",
    )
    h.add_argument("studies", nargs="+", metavar="STUDY.toml", help="tuning study files")
    h.add_argument(
        "--out", required=True, metavar="FILE.csv", help="comparison file (written atomically)"
    )
    h.add_argument(
        "--runs",
        metavar="DIR",
        help="results of the runs, one resumable file per study (default: FILE_runs/ beside --out)",
    )
    h.add_argument(
        "--best",
        action="append",
        metavar="FILE.toml",
        help="tuned values from 'reachpark tune --out' instead of the stored study; once "
        "per study, in the same order",
    )
    h.add_argument(
        "--seeds", metavar="START:STOP", help="held-out seeds (default: each study's own)"
    )
    h.add_argument(
        "--storage",
        metavar="URL",
        help="Optuna storage URL of every study (default sqlite:///<study>.optuna.db)",
    )
    _executor_args(h)
    h.set_defaults(func=handler("reachpark.cli.study", "cmd_holdout"))


def _executor_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: the CPU count; 0 = in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run on a Dask distributed cluster (its workers need reachpark)",
    )
    p.add_argument(
        "--cache-dir",
        metavar="DIR",
        help="reachable-set cache (default $REACHPARK_CACHE_DIR or the user cache)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
