"""Tracking against a realistic car: the targets of the robust-tracking work, measured.

Run ``python benchmarks/bench_robust_tracking.py [--seeds 50] [--cases 7m-bottom,6m-bottom]
[--profiles harsh,mismatch] [--estimators ekf] [--out DIR]``.

Every scenario is planned once; then, for every profile, estimator and seed, the
closed loop runs, its ``trajectory.csv`` is written (``reachpark.io``) and the errors
are recomputed from that file alone, independently of the loop's own metrics: the part
driven at each row is the count of gear changes in the ``direction`` column, the
lateral and heading errors come from shapely's projection of the rear axle on that
part's polyline (heading interpolated along the plan's arc length; the parts a run
drives beyond the plan's, after a replan or a final correction, are left out), the final
error is the last row. The table gives, per case, the 95th percentile over the seeds of
the lateral / heading RMSE, the largest lateral error and the final errors, the number of
collisions (exact footprint) and the largest disagreement between the recomputed and
the loop's RMSEs. ``--out`` keeps the CSV files and a ``summary.json``. With a
localisation bias in the profile, a second line gives the p95 of what the bias alone
explains (:func:`bias_share`): its RMS across the plan and its size at the end, and the
lateral RMSE and final error with that part taken out. A line "final stop" gives the
p95 of the true speed when the brakes came on for the final stop, of the speed demand
just before, of the distance rolled after it, and of where the car stopped along the
goal's heading (the final error's longitudinal part, signed: past the goal positive)
(:func:`final_stop`).

Every loop has the watch of a default run: the safety monitor on the lot stops the car
when the reference ahead, displaced by its lateral error, comes closer to the lot than
``simulation.monitor.lot_margin``, and it replans from its estimated pose; a car that
ends beyond ``simulation.monitor.correct_position`` / ``correct_heading_deg`` of the goal
drives a final correction; a line "monitor" counts those stops, replans and corrections
and the runs parked within 5 cm / 1 deg of the goal. ``--no-watch`` tracks the plan
blindly (as before the monitor watched the lot).

``--set KEY=VALUE`` overrides a scenario parameter before planning (repeatable), e.g.
the planner's curvature reserve against a car that is not the model; ``--zero
lateral_rate,heading_rate`` switches disturbance fields of the profile off (an
ablation: which disturbance sets the error); ``--dist KEY=VALUE`` sets one (repeatable),
e.g. ``--profiles mild --dist odometry_resolution=0.04`` (wheel ticks of 4 cm alone) or
``--dist steer_dead_time=0.1 --no-dead-time`` (a dead time the controller is not told;
it identifies it).

``--effects``: which real-car effect costs what. On the "mild" profile, each effect of
the "production" profile alone (wheel ticks, the unknown EPS dead time, the
localisation's rate, latency, noise and bias, the true car's calibration errors), then
all of them together ("production"), the controller told nothing (default estimator
``"auto"``, dead time identified online): the rows of
:func:`reachpark.studies.effects.effect_rows` (the loop's own metrics; ``--out`` is
not used). The sweep axes of these effects are ordinary dotted
parameters (``disturbance.odometry_resolution``, ``disturbance.steer_dead_time``, ...),
so a study file can vary them.

Floors: ``--estimators truth`` runs the controller on the TRUE pose, steering offset,
speed scale and curvature gain error (no sensor, no estimator: what an ideal estimator
would give), and ``--floor`` prints the Pareto front of (lateral, heading) RMS for the
profile's lateral-rate disturbance alone, with a controller that sets the heading error
at will and knows the disturbance (full-information LQR of ``e_lat' = v e_psi + w``,
``w`` an AR(1) of the profile's std and hold time): no controller of the kinematic car
does better at that speed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import tempfile
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path as FsPath

import numpy as np
import shapely

import reachpark
from reachpark.io import write_trajectory_csv
from reachpark.simulation import DisturbanceConfig, TrackingLoop
from reachpark.simulation.disturbance import realise
from reachpark.simulation.run import watch_for
from reachpark.studies.effects import effect_rows

TARGETS = {  # (p95 lateral RMSE, p95 heading RMSE) of "harsh" with the estimator
    "7m-bottom": (0.02, 0.006),
    "6m-bottom": (0.04, 0.01),
}


def errors_from_csv(csv: FsPath, path) -> dict[str, float]:
    """RMSEs, max lateral error and final error recomputed from ``trajectory.csv``."""
    data = np.genfromtxt(csv, delimiter=",", names=True)
    x, y, psi, d = data["x"], data["y"], data["psi"], data["direction"]
    part = np.concatenate([[0], np.cumsum(np.diff(d) != 0)])
    # rows of parts the plan does not have (after a replan or a final correction: a
    # path of their own) stay NaN and are left out
    e_lat = np.full(len(x), np.nan)
    e_psi = np.full(len(x), np.nan)
    for j, sl in enumerate(path.segment_slices()):
        m = part == j
        if not m.any():
            continue
        px, py, pp = path.x[sl], path.y[sl], path.psi[sl]
        line = shapely.LineString(np.column_stack([px, py]))
        pts = shapely.points(x[m], y[m])
        s = shapely.line_locate_point(line, pts)
        near = shapely.get_coordinates(shapely.line_interpolate_point(line, s))
        # the polyline's own arc length (shapely) against the plan's s: same up to rounding
        seg_len = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))])
        heading = np.interp(s, seg_len, np.unwrap(pp))
        dx, dy = x[m] - near[:, 0], y[m] - near[:, 1]
        e_lat[m] = -dx * np.sin(heading) + dy * np.cos(heading)
        e_psi[m] = np.remainder(psi[m] - heading + math.pi, 2 * math.pi) - math.pi
    return {
        "rmse_lat_m": float(np.sqrt(np.nanmean(e_lat**2))),
        "rmse_psi_rad": float(np.sqrt(np.nanmean(e_psi**2))),
        "max_lat_m": float(np.nanmax(np.abs(e_lat))),
        "final_pos_m": float(math.hypot(x[-1], y[-1])),
        "final_psi_rad": float(abs(math.remainder(psi[-1], 2 * math.pi))),
    }


class TrueState:
    """An "estimator" returning the car's true pose, offset, speed scale and curvature
    gain error (its steering gain over its wheelbase scale, less 1)."""

    def __init__(self) -> None:
        self.car = None
        self.offset = self.scale = self.gain = 0.0

    def update(self, k, odometry, fix):
        return (self.car.x, self.car.y, self.car.psi)


RHOS = tuple(np.logspace(-4, 2, 13))  # heading-error weights of the Pareto front


def pareto_floor(dist: DisturbanceConfig, speed: float, rhos=RHOS):
    """(lateral RMS, heading RMS) pairs of the full-information optimum at ``speed``."""
    import scipy.linalg as sl

    dt, sig = 0.01, dist.lateral_rate * dist.scale / math.sqrt(3.0)
    phi = 1.0 - dt / dist.hold_time
    A = np.array([[1.0, dt], [0.0, phi]])
    B = np.array([[dt * speed], [0.0]])
    W = np.diag([0.0, (1.0 - phi**2) * sig**2])
    out = []
    for rho in rhos:
        R = np.array([[rho]])
        P = sl.solve_discrete_are(A, B, np.diag([1.0, 1e-12]), R)
        K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        S = sl.solve_discrete_lyapunov(A - B @ K, W)
        out.append((math.sqrt(S[0, 0]), math.sqrt((K @ S @ K.T)[0, 0])))
    return out


def controller_for(sc, dist, estimator: str, dead_time: bool):
    """The scenario's controller with the estimator; with ``dead_time`` the MPC and
    LQR know the profile's nominal steering dead time."""
    cfg = dataclasses.replace(
        sc.controller, estimator="none" if estimator == "truth" else estimator
    )
    if dead_time and dist.steer_dead_time > 0:
        d = dist.steer_dead_time
        cfg = dataclasses.replace(
            cfg,
            mpc=dataclasses.replace(cfg.mpc, steer_dead_time=d),
            lqr=dataclasses.replace(cfg.lqr, steer_dead_time=d),
        )
    return cfg


def run_seed(name, plan, sc, cfg, dist, seed, out: FsPath, truth: bool = False, watch=True):
    """One closed loop; its errors recomputed from its trajectory.csv. With ``watch``
    the loop has the watch of a default run (:func:`reachpark.simulation.run.watch_for`:
    the safety monitor on the lot, replanning from the estimated pose)."""
    lot, veh = plan.lot, sc.vehicle
    t0 = time.perf_counter()
    loop = TrackingLoop(
        plan.path,
        vehicle=veh,
        controller=cfg,
        plant=sc.plant,
        disturbance=dist,
        seed=seed,
        local_start=plan.local_start,
        estimator=TrueState() if truth else None,
        watch=watch_for(sc) if watch else None,
    )
    if truth:
        loop.estimator.car = loop.car
        loop.estimator.offset = loop.dist.steer_offset
        loop.estimator.scale = loop.dist.speed_scale
        loop.estimator.gain = loop.dist.steer_gain / loop.dist.wheelbase_scale - 1.0
    r = loop.run().result(lambda p, lot=lot, veh=veh: lot.footprint_free(p, veh))
    wall = time.perf_counter() - t0
    csv = out / f"{name}_{dist.name}_{'truth' if truth else cfg.estimator}_{seed}.csv"
    write_trajectory_csv(r, csv)
    e = errors_from_csv(csv, plan.path)
    m = r.metrics
    e["status"] = str(r.status)
    e["dev"] = max(
        abs(e["rmse_lat_m"] - m["rmse_lat_m"]), abs(e["rmse_psi_rad"] - m["rmse_psi_rad"])
    )
    e["steer_rate_rms"] = m["steer_rate_rms_rad_s"]
    e["wall_s"] = wall
    e["seed"] = seed
    e["lot_stops"] = int(m.get("stops_for_lot", 0))
    e["replans"] = int(m.get("replans", 0))
    e["corrections"] = int(m.get("final_corrections", 0))
    e["parked_5cm_1deg"] = (
        e["status"] == "parked"
        and e["final_pos_m"] <= 0.05
        and e["final_psi_rad"] <= math.radians(1.0)
    )
    e.update(bias_share(loop, r, dist, seed))
    e.update(final_stop(r, loop.goal))
    return e


def final_stop(r, goal) -> dict[str, float]:
    """The final stop: the true speed and the speed demand when the brakes came on
    (first STOP step of the last part), the distance the car rolled after it, and where
    it stopped: ``stop_past_m`` the final error along the goal's heading, positive past
    the goal in the last part's direction of travel."""
    log = r.log
    seg, phase = log["segment"].astype(int), log["phase"].astype(int)
    gx, gy, gp = goal
    d = float(np.sign(log["direction"][-1])) or 1.0
    past = d * (math.cos(gp) * (log["x"][-1] - gx) + math.sin(gp) * (log["y"][-1] - gy))
    stop = np.flatnonzero((seg == seg[-1]) & (phase == 1))
    if not stop.size:
        keys = ("stop_v", "stop_v_des", "stop_roll_m")
        return {**dict.fromkeys(keys, math.nan), "stop_past_m": float(past)}
    i = int(stop[0])
    return {
        "stop_v": float(abs(log["v"][i])),
        "stop_v_des": float(abs(log["v_des"][i - 1])) if i > 0 else math.nan,
        "stop_roll_m": float(math.hypot(log["x"][-1] - log["x"][i], log["y"][-1] - log["y"][i])),
        "stop_past_m": float(past),
    }


def bias_share(loop, r, dist, seed) -> dict[str, float]:
    """What the localisation's bias alone explains of a run's errors.

    The bias is realised again without the fixes' white noise (the same draws: the
    noise is drawn first whatever its size). A controller that tracks the biased fixes
    perfectly puts the car at the plan less the bias: ``bias_lat_rms`` is the RMS of the
    bias's component across the plan along the run, ``bias_end_m`` its size at the
    end; ``resid_*`` are the run's errors with that part added back (what is left for
    the controller and the other effects to answer for); ``est_end_m`` is how far the
    car's own final estimate stands from the goal.
    """
    quiet = dataclasses.replace(dist, pose_std_xy=0.0, pose_std_psi=0.0)
    b = realise(quiet, seed, math.ceil(loop.pcfg.max_duration / loop.ts) + 1, loop.ts).noise
    if b is None:
        keys = ("bias_lat_rms", "bias_end_m", "resid_lat_rms", "resid_end_m", "est_end_m")
        return dict.fromkeys(keys, 0.0)
    log = r.log
    n = len(log["t"])
    psi = log["psi_ref"]
    b_lat = -b[:n, 0] * np.sin(psi) + b[:n, 1] * np.cos(psi)
    gx, gy = loop.goal[0], loop.goal[1]
    ex, ey = log["x"][-1] - gx, log["y"][-1] - gy
    return {
        "bias_lat_rms": float(np.sqrt(np.mean(b_lat**2))),
        "bias_end_m": float(math.hypot(b[n - 1, 0], b[n - 1, 1])),
        "resid_lat_rms": float(np.sqrt(np.mean((log["e_lat"] + b_lat) ** 2))),
        "resid_end_m": float(math.hypot(ex + b[n - 1, 0], ey + b[n - 1, 1])),
        "est_end_m": float(math.hypot(log["x_est"][-1] - gx, log["y_est"][-1] - gy)),
    }


def run_case(
    name,
    plan,
    sc,
    profile,
    estimator,
    seeds,
    out: FsPath,
    scale=1.0,
    dead_time=True,
    pool=None,
    zero=(),
    extra=None,
    watch=True,
):
    dist = DisturbanceConfig.profile(profile, scale=scale)
    if zero:
        dist = dataclasses.replace(dist, **dict.fromkeys(zero, 0.0))
    if extra:
        dist = dataclasses.replace(dist, **extra)
    cfg = controller_for(sc, dist, estimator, dead_time)
    args = [
        (name, plan, sc, cfg, dist, seed, out, estimator == "truth", watch) for seed in seeds
    ]
    if pool is None:
        return [run_seed(*a) for a in args]
    return list(pool.map(run_seed, *zip(*args, strict=True)))


def print_effects(rows) -> None:
    hdr = (
        f"{'case':<10} {'effect':<48} {'p50 lat':>8} {'p95 lat':>8} {'p95 psi':>8} {'max lat':>8} "
        f"{'p95 fpos':>8} {'p95 fdeg':>8} {'coll':>4} {'fail':>4}  statuses"
    )
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(
            f"{r['case']:<10} {r['effect']:<48} {r['p50_rmse_lat_m']:8.4f} "
            f"{r['p95_rmse_lat_m']:8.4f} "
            f"{r['p95_rmse_psi_rad']:8.4f} {r['max_lat_m']:8.4f} {r['p95_final_pos_m']:8.4f} "
            f"{r['p95_final_psi_deg']:8.3f} {r['collisions']:4d} {r['not_parked']:4d}  "
            f"{r['statuses']}"
        )


def summarise(rows) -> dict[str, float]:
    def p95(k):
        return float(np.percentile([r[k] for r in rows], 95))

    return {
        "n": len(rows),
        "p95_rmse_lat_m": p95("rmse_lat_m"),
        "p95_rmse_psi_rad": p95("rmse_psi_rad"),
        "max_lat_m": float(max(r["max_lat_m"] for r in rows)),
        "p95_final_pos_m": p95("final_pos_m"),
        "p95_final_psi_deg": math.degrees(p95("final_psi_rad")),
        "max_final_pos_m": float(max(r["final_pos_m"] for r in rows)),
        "max_final_psi_deg": math.degrees(max(r["final_psi_rad"] for r in rows)),
        "collisions": sum(r["status"] == "collision" for r in rows),
        "not_parked": sum(r["status"] not in ("parked", "collision") for r in rows),
        "median_steer_rate_rms": float(np.median([r["steer_rate_rms"] for r in rows])),
        "median_wall_s": float(np.median([r["wall_s"] for r in rows])),
        "max_csv_vs_loop": float(max(r["dev"] for r in rows)),
        "p95_bias_lat_rms": p95("bias_lat_rms"),
        "p95_resid_lat_rms": p95("resid_lat_rms"),
        "p95_bias_end_m": p95("bias_end_m"),
        "p95_resid_end_m": p95("resid_end_m"),
        "p95_est_end_m": p95("est_end_m"),
        "p95_stop_v": p95("stop_v"),
        "p95_stop_v_des": p95("stop_v_des"),
        "p95_stop_roll_m": p95("stop_roll_m"),
        "p95_stop_along_m": float(np.percentile([abs(r["stop_past_m"]) for r in rows], 95)),
        "p95_stop_past_m": p95("stop_past_m"),
        "p05_stop_past_m": float(np.percentile([r["stop_past_m"] for r in rows], 5)),
        "lot_stops": sum(r["lot_stops"] for r in rows),
        "replans": sum(r["replans"] for r in rows),
        "corrections": sum(r["corrections"] for r in rows),
        "parked_5cm_1deg": sum(r["parked_5cm_1deg"] for r in rows),
        "not_parked_seeds": [f"{r['seed']} {r['status']}" for r in rows if r["status"] != "parked"],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--cases", default="7m-bottom,6m-bottom")
    ap.add_argument("--profiles", default="harsh,mismatch")
    ap.add_argument("--estimators", default="ekf")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--out", default=None, help="keep the CSV files and summary.json here")
    ap.add_argument("--floor", action="store_true", help="print the Pareto floor and exit")
    ap.add_argument("--effects", action="store_true", help="print which real-car effect costs what")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes over the seeds")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="scenario override (TOML value), e.g. planner.clothoid.steer_fraction=0.85",
    )
    ap.add_argument(
        "--zero",
        default="",
        metavar="FIELDS",
        help="switch these disturbance fields off (comma-separated), e.g. lateral_rate",
    )
    ap.add_argument(
        "--dist",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set a disturbance field of the profile, e.g. odometry_resolution=0.02",
    )
    ap.add_argument(
        "--no-dead-time",
        action="store_true",
        help="do not tell the controller the profile's steering dead time",
    )
    ap.add_argument(
        "--no-watch",
        action="store_true",
        help="no safety monitor on the lot (and no replanning): the plan tracked blindly",
    )
    args = ap.parse_args(argv)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    known = {f.name for f in dataclasses.fields(DisturbanceConfig)}
    for f in (f for f in args.zero.split(",") if f):
        if f not in known:
            ap.error(f"--zero {f!r}: not a disturbance field ({', '.join(sorted(known))})")
    extra = {}
    for item in args.dist:
        key, sep, value = item.partition("=")
        if not sep or key.strip() not in known:
            ap.error(f"--dist {item!r}: expected FIELD=VALUE with a disturbance field")
        extra[key.strip()] = float(value)
    overrides = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            ap.error(f"--set {item!r}: expected KEY=VALUE")
        overrides[key.strip()] = tomllib.loads(f"v = {value}")["v"]
    if args.effects:
        cases = tuple(args.cases.split(","))
        pool = ProcessPoolExecutor(args.jobs) if args.jobs > 1 else None
        try:
            print_effects(effect_rows(cases, seeds, executor=pool))
        finally:
            if pool is not None:
                pool.shutdown()
        return 0
    if args.floor:
        for prof in args.profiles.split(","):
            dist = DisturbanceConfig.profile(prof, scale=args.scale)
            for v in (1.0, 0.7, 0.5, 0.3):
                front = " ".join(f"({a:.4f}, {b:.4f})" for a, b in pareto_floor(dist, v))
                print(f"{prof} v = {v} m/s: (lat RMS m, psi RMS rad) {front}")
        return 0
    tmp = None
    if args.out:
        out = FsPath(args.out)
        out.mkdir(parents=True, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory()
        out = FsPath(tmp.name)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"seeds {seeds.start}..{seeds.stop - 1}, scale {args.scale}, load {load:.1f}")
    hdr = (
        f"{'case':<10} {'profile':<9} {'est':<4} {'p95 lat':>8} {'p95 psi':>8} {'max lat':>8} "
        f"{'p95 fpos':>8} {'p95 fdeg':>8} {'max fpos':>8} {'max fdeg':>8} {'coll':>4} "
        f"{'fail':>4} {'rate rms':>8} {'wall s':>6} {'csv dev':>8} target"
    )
    print(hdr)
    print("-" * len(hdr))
    summary = {}
    pool = ProcessPoolExecutor(args.jobs) if args.jobs > 1 else None
    for name in args.cases.split(","):
        sc = reachpark.load_scenario(name).with_overrides(overrides)
        plan = reachpark.plan(sc)
        for prof in args.profiles.split(","):
            for est in args.estimators.split(","):
                rows = run_case(
                    name,
                    plan,
                    sc,
                    prof,
                    est,
                    seeds,
                    out,
                    args.scale,
                    not args.no_dead_time,
                    pool,
                    tuple(f for f in args.zero.split(",") if f),
                    extra,
                    not args.no_watch,
                )
                s = summarise(rows)
                summary[f"{name}/{prof}/{est}"] = s
                lat, psi = TARGETS.get(name, (math.nan, math.nan))
                f = 1.5 if prof == "mismatch" else 1.0
                target = f"<= {f * lat:.3f} m / {f * psi:.4f} rad" if prof != "mild" else ""
                if prof == "production":
                    target = "<= 0.030 m / 0.0120 rad, max 0.10 m, final 0.05 m / 1 deg"
                print(
                    f"{name:<10} {prof:<9} {est:<4} {s['p95_rmse_lat_m']:8.4f} "
                    f"{s['p95_rmse_psi_rad']:8.4f} {s['max_lat_m']:8.4f} "
                    f"{s['p95_final_pos_m']:8.4f} {s['p95_final_psi_deg']:8.3f} "
                    f"{s['max_final_pos_m']:8.4f} {s['max_final_psi_deg']:8.3f} "
                    f"{s['collisions']:4d} {s['not_parked']:4d} {s['median_steer_rate_rms']:8.4f} "
                    f"{s['median_wall_s']:6.2f} {s['max_csv_vs_loop']:8.1e} {target}",
                    flush=True,
                )
                print(
                    f"{'':<10} final stop, p95: speed when braking began "
                    f"{s['p95_stop_v']:.4f} m/s (demand just before {s['p95_stop_v_des']:.4f}),"
                    f" rolled {s['p95_stop_roll_m']:.4f} m after it; stopped "
                    f"{s['p95_stop_along_m']:.4f} m from the goal along its heading (p5 .. "
                    f"p95 past it {s['p05_stop_past_m']:.4f} .. {s['p95_stop_past_m']:.4f})",
                    flush=True,
                )
                bad = ", ".join(s["not_parked_seeds"])
                print(
                    f"{'':<10} monitor: {s['lot_stops']} stops for the lot, {s['replans']} "
                    f"replans, {s['corrections']} final corrections; "
                    f"{s['parked_5cm_1deg']} of {s['n']} parked within 5 cm / 1 deg"
                    + (f"; not parked: {bad}" if bad else ""),
                    flush=True,
                )
                if s["p95_bias_end_m"] > 0.0:
                    print(
                        f"{'':<10} localisation bias, p95: across the plan "
                        f"{s['p95_bias_lat_rms']:.4f} m RMS (lateral RMSE without it "
                        f"{s['p95_resid_lat_rms']:.4f}), at the end {s['p95_bias_end_m']:.4f} "
                        f"m (final error without it {s['p95_resid_end_m']:.4f}); the final "
                        f"estimate {s['p95_est_end_m']:.4f} m from the goal",
                        flush=True,
                    )
    if pool is not None:
        pool.shutdown()
    if args.out:
        (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
