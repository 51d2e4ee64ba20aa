"""Core commands: ``scenarios``, ``reachable-set``, ``rollout``, ``plan``, ``simulate``.

``plan`` and ``simulate`` also take a TPCAP-format case (``--tpcap CASE.csv``), the
direct Hybrid A* baseline (``--method direct`` / ``--direct``) and the frame of their
outputs (``--frame world|parking``; default the frame the scenario is given in).
"""

from __future__ import annotations

import argparse
import json
import math
import time
import tomllib
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import reachpark
from reachpark.cli._common import (
    CliError,
    default_cache_dir,
    figure_path,
    out_file,
    parse_floats,
    parse_pose_deg,
    progress_bar,
)
from reachpark.config import flatten
from reachpark.errors import ConfigError, ScenarioError
from reachpark.io import atomic_path, write_json, write_plan_json
from reachpark.limits import preflight, read_input_text
from reachpark.planning.clothoid import rollout
from reachpark.planning.reachable import check_reachable
from reachpark.planning.registry import METHODS, make_planner
from reachpark.plugins import load_plugins, resolve_plugin
from reachpark.reports import plots
from reachpark.reports.labels import guarded_plan, method_label
from reachpark.scenario import builtin_scenarios, check_geometry, load_scenario, with_plugins
from reachpark.tpcap import classify_scenario, load_tpcap

if TYPE_CHECKING:
    from reachpark.scenario import Scenario

__all__ = [
    "args_frame",
    "args_method",
    "args_scenario",
    "check_goal",
    "cmd_plan",
    "cmd_reachable",
    "cmd_rollout",
    "cmd_scenarios",
    "planner_for",
]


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

    if not ov:
        return scen
    try:
        scen = scen.with_overrides(ov)
        check_geometry(scen)
    except ConfigError as exc:
        raise ScenarioError(f"{label}: {exc}") from None
    return scen


def args_scenario(args: argparse.Namespace, overrides: dict[str, Any] | None = None):
    """The scenario of a command (its plugins loaded), past the preflight of its
    steps, grids and horizon."""

    scen = _load(args, overrides)
    plugins = (
        *(getattr(args, "plugins", ()) or ()),
        *_config_plugins(getattr(args, "config", None)),
    )
    scen = with_plugins(scen, plugins)
    preflight(scen, force=bool(getattr(args, "force", False)))
    return scen


def _load(args: argparse.Namespace, overrides: dict[str, Any] | None):

    ov = dict(overrides or {})
    tpcap = getattr(args, "tpcap", None)
    cfg = getattr(args, "config", None)
    cfg_ov = _read_config(cfg) if cfg else {}
    if tpcap:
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


def check_goal(scen: Scenario) -> None:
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


def args_method(args: argparse.Namespace, scen: Scenario) -> str:
    """The planning method (a key of the registry); a TPCAP case whose goal is no reverse
    perpendicular slot needs a method that plans any goal."""

    method = getattr(args, "method", None)
    if getattr(args, "direct", False):
        if method not in (None, "direct"):
            raise CliError(f"--direct and --method {method}: expected one method")
        method = "direct"
    method = method or "reachable"
    if getattr(args, "tpcap", None) and METHODS[method].perpendicular_only:
        cls = classify_scenario(scen)
        if not cls.perpendicular_reverse:
            raise CliError(
                f"{scen.source}: the goal looks like {cls.message}; the {method} method "
                "plans reverse perpendicular slots only: plan it with --direct (Hybrid A* "
                "straight to the goal)"
            )
    return method


def args_frame(args: argparse.Namespace, scen: Scenario) -> str:
    return getattr(args, "frame", None) or scen.frame


def cmd_scenarios(args: argparse.Namespace) -> int:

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

    cfg = scen.planner.reachable
    if res is not None:
        try:
            cfg = dataclasses.replace(
                cfg, resolution_x=res[0], resolution_y=res[1], resolution_psi_deg=res[2]
            )
        except ConfigError as exc:
            raise CliError(f"--resolution {args.resolution}: {exc}") from None
    check_reachable(scen.build_lot(), scen.vehicle, cfg, force=args.force)


def cmd_reachable(args: argparse.Namespace) -> int:

    args.out = out_file(args.out, "--out", (".npz",))
    args.plot = figure_path(args.plot)
    scen = args_scenario(args)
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
        with atomic_path(args.out) as tmp:
            rs.save(str(tmp))
    if args.plot:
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


def cmd_rollout(args: argparse.Namespace) -> int:

    args.out = out_file(args.out, "--out", (".json",))
    scen = args_scenario(args)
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


def planner_for(scen: Scenario, args: argparse.Namespace, method: str = "reachable"):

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


def cmd_plan(args: argparse.Namespace) -> int:

    args.out = out_file(args.out, "--out", (".json",))
    args.plot = figure_path(args.plot)
    ov = {"planner.selection.psi_pref_deg": args.psi_pref} if args.psi_pref is not None else None
    scen = args_scenario(args, ov)
    check_goal(scen)
    method = args_method(args, scen)
    frame = args_frame(args, scen)
    start = _start(args, scen, frame)
    pl = planner_for(scen, args, method)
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
