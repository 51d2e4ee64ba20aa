"""Core commands: ``scenarios``, ``reachable-set``, ``rollout``, ``plan``, ``simulate``.

``plan`` and ``simulate`` also take a TPCAP-format case (``--tpcap CASE.csv``), the
direct Hybrid A* baseline (``--method direct`` / ``--direct``) and the frame of their
outputs (``--frame world|parking``; default the frame the scenario is given in).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from reachpark.cli._common import (
    CliError,
    default_cache_dir,
    figure_path,
    out_file,
    parse_floats,
    parse_pose_deg,
    progress_bar,
)
from reachpark.errors import ConfigError, ScenarioError
from reachpark.limits import preflight, read_input_text
from reachpark.metric_table import METRIC, names
from reachpark.plugins import load_plugins, resolve_plugin
from reachpark.reports.labels import guarded_plan, method_label

if TYPE_CHECKING:
    from reachpark.scenario import Scenario

__all__ = ["register"]


def _read_config(cfg: str) -> dict[str, Any]:
    """The dotted overrides of a ``--config`` file."""
    try:
        data = tomllib.loads(read_input_text(cfg))
    except OSError as exc:
        raise CliError(f"--config {cfg}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise CliError(f"--config {cfg}: not a UTF-8 text file (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise CliError(f"--config {cfg}: invalid TOML ({exc})") from None
    from reachpark.config import flatten

    plugins = data.pop("plugins", [])
    if plugins:  # loaded here, before the names they register are used
        try:
            load_plugins(plugins, FsPath(cfg).parent)
        except ConfigError as exc:
            raise CliError(f"--config {cfg}: {exc}") from None
    return flatten(data)


def _config_plugins(cfg: str | None) -> tuple[str, ...]:
    """The plugins a ``--config`` file names (normalised; loaded by ``_read_config``)."""
    if not cfg:
        return ()
    try:
        specs = tomllib.loads(FsPath(cfg).read_text(encoding="utf-8")).get("plugins", [])
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return ()  # reported by _read_config
    specs = [specs] if isinstance(specs, str) else specs
    return tuple(resolve_plugin(p, FsPath(cfg).parent) for p in specs)


def _with_config(scen: Scenario, ov: dict[str, Any], label: str) -> Scenario:
    """``scen`` with overrides; an error names ``label`` (the file they come from)."""
    from reachpark.scenario import check_geometry

    if not ov:
        return scen
    try:
        scen = scen.with_overrides(ov)
        check_geometry(scen)
    except ConfigError as exc:
        raise ScenarioError(f"{label}: {exc}") from None
    return scen


def _scenario(args: argparse.Namespace, overrides: dict[str, Any] | None = None):
    """The scenario of a command (its plugins loaded), past the preflight of its
    steps, grids and horizon."""
    from reachpark.scenario import with_plugins

    scen = _load(args, overrides)
    plugins = (
        *(getattr(args, "plugins", ()) or ()),
        *_config_plugins(getattr(args, "config", None)),
    )
    scen = with_plugins(scen, plugins)
    preflight(scen, force=bool(getattr(args, "force", False)))
    return scen


def _load(args: argparse.Namespace, overrides: dict[str, Any] | None):
    from reachpark.scenario import load_scenario

    ov = dict(overrides or {})
    tpcap = getattr(args, "tpcap", None)
    cfg = getattr(args, "config", None)
    cfg_ov = _read_config(cfg) if cfg else {}
    if tpcap:
        from reachpark.tpcap import load_tpcap

        if args.scenario:
            raise CliError(
                f"SCENARIO {args.scenario!r} and --tpcap {tpcap}: expected one of them, not both"
            )
        scen = load_tpcap(tpcap)
        scen = _with_config(
            scen, {k: v for k, v in cfg_ov.items() if k not in ov}, f"--config {cfg}"
        )
        return _with_config(scen, ov, scen.source)
    if not args.scenario:
        raise CliError(
            "SCENARIO: required (a built-in scenario name or a scenario TOML file) "
            "unless --tpcap CASE.csv is given"
        )
    scen = load_scenario(args.scenario, ov or None)
    return _with_config(scen, {k: v for k, v in cfg_ov.items() if k not in ov}, f"--config {cfg}")


def _check_goal(scen: Scenario) -> None:
    """A goal the parked vehicle cannot occupy is bad input (exit 2), not a failed plan."""
    import numpy as np

    lot = scen.build_lot()
    if not bool(lot.footprint_free(np.zeros((1, 3)), scen.vehicle)[0]):
        g = scen.world_transform.poses_to_world(np.zeros(3)) if scen.frame == "world" else (0, 0, 0)
        raise CliError(
            f"{scen.source or scen.name}: the goal pose ({g[0]:.3f}, {g[1]:.3f}, "
            f"{math.degrees(g[2]):.1f} deg, {scen.frame} frame): the parked vehicle's footprint "
            "collides with an obstacle or restricted area; nothing can park there"
        )


def _method(args: argparse.Namespace, scen: Scenario) -> str:
    """The planning method (a key of the registry); a TPCAP case whose goal is no reverse
    perpendicular slot needs a method that plans any goal."""
    from reachpark.planning.registry import METHODS

    method = getattr(args, "method", None)
    if getattr(args, "direct", False):
        if method not in (None, "direct"):
            raise CliError(f"--direct and --method {method}: expected one method")
        method = "direct"
    method = method or "reachable"
    if getattr(args, "tpcap", None) and METHODS[method].perpendicular_only:
        from reachpark.tpcap import classify_scenario

        cls = classify_scenario(scen)
        if not cls.perpendicular_reverse:
            raise CliError(
                f"{scen.source}: the goal looks like {cls.message}; the {method} method "
                "plans reverse perpendicular slots only: plan it with --direct (Hybrid A* "
                "straight to the goal)"
            )
    return method


def _frame(args: argparse.Namespace, scen: Scenario) -> str:
    return getattr(args, "frame", None) or scen.frame


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from reachpark.scenario import builtin_scenarios, load_scenario

    names = builtin_scenarios()
    if args.json:
        out = []
        for n in names:
            s = load_scenario(n)
            lot = s.build_lot()
            out.append(
                {
                    "name": n,
                    "description": s.description,
                    **lot.to_dict(),
                    "vehicle": s.vehicle.to_dict(),
                    "start": [float(v) for v in s.start_pose],
                    "psi_pref": s.planner.selection.psi_pref,
                    "lot": s.to_dict()["lot"],
                }
            )
        print(json.dumps(out, indent=1))
        return 0
    for n in names:
        s = load_scenario(n)
        print(f"{n:10s} {s.description}")
    return 0


def _reachable_preflight(scen: Scenario, res: tuple[float, float, float] | None, args: Any) -> None:
    """Refuse a grid that does not fit in memory before computing it (``--force``)."""
    import dataclasses

    from reachpark.planning.reachable import check_reachable

    cfg = scen.planner.reachable
    if res is not None:
        try:
            cfg = dataclasses.replace(
                cfg, resolution_x=res[0], resolution_y=res[1], resolution_psi_deg=res[2]
            )
        except ConfigError as exc:
            raise CliError(f"--resolution {args.resolution}: {exc}") from None
    check_reachable(scen.build_lot(), scen.vehicle, cfg, force=args.force)


def _cmd_reachable(args: argparse.Namespace) -> int:
    import reachpark

    args.out = out_file(args.out, "--out", (".npz",))
    args.plot = figure_path(args.plot)
    scen = _scenario(args)
    res = None
    if args.resolution:
        dx, dy, dpsi = parse_floats(args.resolution, 3, "--resolution (DX,DY,DPSI_DEG)")
        if min(dx, dy, dpsi) <= 0:
            raise CliError(f"--resolution = {args.resolution!r}: expected positive steps")
        res = (dx, dy, dpsi)
    _reachable_preflight(scen, res, args)
    t0 = time.perf_counter()
    try:
        rs = reachpark.compute_reachable_set(
            scen,
            resolution=res,
            body=args.body,
            progress=progress_bar(f"reachable set {scen.name}", not (args.json or args.quiet)),
        )
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    wall = time.perf_counter() - t0
    if args.out:
        from reachpark.io import atomic_path

        with atomic_path(args.out) as tmp:
            rs.save(str(tmp))
    if args.plot:
        from reachpark.reports import plots

        plots.save_reachable_set_figure(rs, scen.build_lot(), args.plot)
    summary = rs.summary()
    summary["scenario"] = scen.name
    summary["wall_s"] = wall
    if args.json:
        print(json.dumps(summary))
    else:
        nx, ny, npsi = rs.shape
        print(f"scenario        {scen.name} ({scen.description})")
        print(
            f"grid            {nx} x {ny} x {npsi} = {rs.grid_points} poses "
            f"(x {rs.x[0]:.3f}..{rs.x[-1]:.3f} m, y {rs.y[0]:.2f}..{rs.y[-1]:.2f} m, "
            f"psi {math.degrees(rs.psi[0]):.0f}..{math.degrees(rs.psi[-1]):.0f} deg)"
        )
        print(f"body model      {rs.body}")
        print(f"|S_r|           {rs.n_reachable} ({100 * rs.n_reachable / rs.grid_points:.1f} %)")
        print(
            f"|S_cfr|         {rs.n_collision_free} "
            f"({100 * rs.n_collision_free / rs.grid_points:.1f} %)"
        )
        print(f"time            {rs.stats['seconds']:.3f} s kernel, {wall:.3f} s total")
        for what in (args.out, args.plot):
            if what:
                print(f"wrote           {what}")
    return 0


def _cmd_rollout(args: argparse.Namespace) -> int:
    from reachpark.io import write_json
    from reachpark.planning.clothoid import rollout

    args.out = out_file(args.out, "--out", (".json",))
    scen = _scenario(args)
    pose = parse_pose_deg(args.pose, "POSE")
    r = rollout(
        pose, scen.vehicle, scen.planner.clothoid, mode="time" if args.time_stepped else "geometric"
    )
    doc = {
        "success": bool(r.success),
        "status": r.status,
        "message": r.message,
        "final_pose": [float(v) for v in r.final_pose],
        "path": r.path.to_dict(),
    }
    if args.out:
        write_json(doc, args.out)
    f = r.final_pose
    print(
        f"{r.status}: {r.message}; final pose ({f[0]:.4f}, {f[1]:.4f}, {f[2]:.5f} rad), "
        f"length {r.path.length:.2f} m"
    )
    return 0 if r.success else 1


def _planner(scen: Scenario, args: argparse.Namespace, method: str = "reachable"):
    from reachpark.planning.registry import make_planner

    return make_planner(
        scen,
        method,
        cache_dir=None if args.no_cache else default_cache_dir(),
        progress=progress_bar(f"reachable set {scen.name}", not args.quiet),
        max_expansions=getattr(args, "max_expansions", None),
        wall_time_limit_s=getattr(args, "time_limit", None),
    )


def _start(args: argparse.Namespace, scen: Scenario | None = None, frame: str = "parking"):
    """``--start`` (given in ``frame``) as a parking-frame pose, or None."""
    if not args.start:
        return None
    p = parse_pose_deg(args.start, "--start")
    if scen is not None and frame == "world":
        import numpy as np

        return tuple(float(v) for v in scen.world_transform.poses_to_parking(np.asarray(p)))
    return p


def _cmd_plan(args: argparse.Namespace) -> int:
    from reachpark.io import write_plan_json

    args.out = out_file(args.out, "--out", (".json",))
    args.plot = figure_path(args.plot)
    ov = {"planner.selection.psi_pref_deg": args.psi_pref} if args.psi_pref is not None else None
    scen = _scenario(args, ov)
    _check_goal(scen)
    method = _method(args, scen)
    frame = _frame(args, scen)
    start = _start(args, scen, frame)
    pl = _planner(scen, args, method)
    if start is not None:
        import numpy as np

        p = np.asarray(start)
        if not (pl.lot.contains_pose(p) and pl.lot.footprint_free(p[None], scen.vehicle)[0]):
            raise CliError(
                f"--start {args.start}: the vehicle collides with a restricted "
                "area or lies outside the lot at this pose"
            )
    plan = pl.plan(start)
    out = plan.in_frame(frame)
    if args.out:
        write_plan_json(out, args.out)
    if args.plot:
        from reachpark.reports import plots

        plots.save_plan_figure(out, args.plot)
    label = method_label(
        plan.method, plan.fallback, guarded_plan(plan.fallback_reasons, plan.message)
    )
    print(f"{scen.name} [planned by {label}]: {plan.message}")
    if plan.fallback:
        failed = ", ".join(f"{r['method']} ({r['status']})" for r in plan.fallback_reasons)
        print(f"fallback: planned by {plan.method} after {failed}")
    t = plan.timing_s
    parts = [
        f"reachable set {t['reachable_set']:.3f} s ({plan.stats.get('reachable_set_source')})"
        if t.get("reachable_set")
        else "",
        *(
            f"{label} {t[key] * 1e3:.1f} ms"
            for key, label in (
                ("selection", "selection"),
                ("global", "global (Hybrid A*)"),
                ("local", "local"),
                ("verification", "verification"),
            )
            if t.get(key)
        ),
        f"total {t['total']:.3f} s",
    ]
    print("timing: " + ", ".join(p for p in parts if p))
    for what in (args.out, args.plot):
        if what:
            print(f"wrote {what}")
    return 0 if plan.success else 1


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


def _cmd_simulate(args: argparse.Namespace) -> int:
    from reachpark.io import check_run_dir_target, save_simulation
    from reachpark.simulation.run import simulate

    if args.out:
        check_run_dir_target(FsPath(args.out))
    ov: dict[str, Any] = {}
    if args.disturbance:
        ov["disturbance.profile"] = args.disturbance
    if args.controller:
        ov["controller.type"] = args.controller
    if args.estimator:
        ov["controller.estimator"] = args.estimator
    scen = _scenario(args, ov)
    _check_goal(scen)
    method = _method(args, scen)
    frame = _frame(args, scen)
    pl = _planner(scen, args, method)
    res = simulate(
        scen,
        seed=args.seed,
        standstill_steering=False if args.no_standstill_steering else None,
        planner=pl,
    )
    if args.out:
        from reachpark.frames import simulation_in_frame
        from reachpark.reports.plots import save_run_figures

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
    from reachpark.planning.registry import METHODS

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


def register(sub: argparse._SubParsersAction) -> None:
    """Add the core subcommands (the choices of their options from the registries)."""
    from reachpark.control.registry import CONTROLLERS, ESTIMATORS
    from reachpark.planning.config import BODY_MODELS
    from reachpark.simulation.config import DEPRECATED_PROFILES, DISTURBANCE_PROFILES

    p = sub.add_parser("scenarios", help="list the built-in scenarios")
    p.add_argument("--json", action="store_true", help="print each one's full geometry")
    p.set_defaults(func=_cmd_scenarios)

    p = sub.add_parser("reachable-set", help="compute S_r and S_cfr of a scenario's lot")
    _scenario_arguments(p, tpcap="only")
    p.add_argument("--resolution", metavar="DX,DY,DPSI_DEG")
    p.add_argument("--body", choices=BODY_MODELS.names(), help=f"body model ({BODY_MODELS.param})")
    p.add_argument("--out", metavar="FILE.npz")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--force", action="store_true", help="run a grid larger than the memory limit")
    p.set_defaults(func=_cmd_reachable)

    p = sub.add_parser("rollout", help="run the clothoid local planner from one pose")
    _scenario_arguments(p)
    p.add_argument("pose", metavar="X,Y,PSI_DEG")
    p.add_argument("--out", metavar="path.json")
    p.add_argument(
        "--time-stepped",
        action="store_true",
        help="the paper's eq. (2) at Ts with v = -nu x instead of arc steps",
    )
    p.set_defaults(func=_cmd_rollout)

    p = sub.add_parser("plan", help="plan from the start pose to the goal")
    _scenario_arguments(p, tpcap=True)
    p.add_argument("--start", metavar="X,Y,PSI_DEG")
    p.add_argument("--psi-pref", type=float, metavar="DEG")
    p.add_argument("--out", metavar="plan.json")
    p.add_argument("--plot", metavar="plan.png")
    p.add_argument("--no-cache", action="store_true", help="do not use the reachable-set cache")
    p.set_defaults(func=_cmd_plan)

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
    p.set_defaults(func=_cmd_simulate)
