"""Benchmark of the tracking stack: MPC step time, feedforward solve, closed-loop wall time.

Run ``python benchmarks/bench_tracking.py [--repeat 5] [--synthetic] [--solvers daqp
osqp]``. For every scenario (the six built-in scenarios, planned once with
``reachpark.plan``; or, with ``--synthetic`` or when the planner is not available, the
synthetic test paths) and every MPC solver of ``--solvers`` (``controller.mpc.solver``;
default: the default solver alone) the closed loop is run ``--repeat`` times (seed 0,
"paper" disturbances) and the table shows the median over the repeats of: MPC step
time (median and p99 per run), feedforward solve time, wall time of the whole run, the
simulated duration and the RMSEs; with two solvers, a last table gives the largest
difference of the RMSEs and final errors between them over the scenarios.

For scale, the same MPC problem is also solved through cvxpy (if importable), with
the parameters updated per step, on the states logged by one run.

``--realistic`` instead times the loop on 7m-bottom (planned once, feedforward
included) with the original setting ("paper", no estimator) against the realistic one
("mismatch": true car not the model, 20 Hz delayed fixes, EKF on, the MPC told the
nominal 60 ms steering dead time): the median wall time
of one in-process run and the throughput of ``--workers`` processes over seeds, both in
the same invocation so that the ratio is meaningful on a loaded machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
from pathlib import Path as FsPath

import numpy as np

from reachpark.control import ControllerConfig, LateralMPC, MPCConfig
from reachpark.control.config import MPC_SOLVERS
from reachpark.simulation import DisturbanceConfig, track
from reachpark.vehicle import VehicleParams


def _synthetic_cases() -> list[tuple[str, object, int | None, VehicleParams, object]]:
    sys.path.insert(0, str(FsPath(__file__).resolve().parent.parent / "tests" / "simulation"))
    from synthetic_paths import parking_path  # type: ignore[import-not-found]

    veh = VehicleParams()
    out = []
    for n in (1, 3):
        path, ls = parking_path(n, veh)
        out.append((f"synthetic-{n}cusp", path, ls, veh, None))
    return out


def _planned_cases() -> list[tuple[str, object, int | None, VehicleParams, object]]:
    import reachpark

    out = []
    for name in reachpark.builtin_scenarios():
        sc = reachpark.load_scenario(name)
        pl = reachpark.plan(sc)
        if not pl.success or pl.path is None:
            print(f"{name}: planning failed ({pl.status}); skipped")
            continue
        lot, veh = pl.lot, sc.vehicle

        def check(p, lot=lot, veh=veh):
            return lot.footprint_free(p, veh)

        out.append((name, pl.path, pl.local_start, veh, check))
    return out


def _cvxpy_mpc_ms(vehicle: VehicleParams, cfg: MPCConfig, steps: int = 200) -> float | None:
    """Median solve time [ms] of the same LTV-MPC built with cvxpy (OSQP backend)."""
    try:
        import cvxpy as cp
    except ImportError:
        return None
    n_h, dt, l = cfg.horizon, cfg.dt, vehicle.wheelbase
    T = vehicle.steer_time_constant
    a = float(np.exp(-dt / T)) if T > 0 else 0.0
    dmax = cfg.steer_margin * vehicle.max_steer
    du = T * cfg.rate_margin * vehicle.max_steer_rate if T > 0 else vehicle.max_steer_rate * dt
    x = cp.Variable((3, n_h + 1))
    u = cp.Variable(n_h)
    x0 = cp.Parameter(3)
    vdt = cp.Parameter(n_h)
    vdtb = cp.Parameter(n_h)
    c1 = cp.Parameter(n_h)
    dff = cp.Parameter(n_h + 1)
    cons = [x[:, 0] == x0]
    cost = 0
    for k in range(n_h):
        cons += [
            x[0, k + 1] == x[0, k] + vdt[k] * x[1, k],
            x[1, k + 1] == x[1, k] + vdtb[k] * x[2, k] + c1[k],
            x[2, k + 1] == a * x[2, k] + (1 - a) * u[k],
            cp.abs(u[k] - x[2, k]) <= du,
            cp.abs(u[k]) <= dmax,
            cp.abs(x[2, k + 1]) <= dmax,
        ]
        cost += cfg.r_steer * cp.square(u[k] - dff[k]) + cfg.r_rate * cp.square(u[k] - x[2, k])
        if k > 0:
            cost += (
                cfg.q_lat * cp.square(x[0, k])
                + cfg.q_psi * cp.square(x[1, k])
                + cfg.q_steer * cp.square(x[2, k] - dff[k])
            )
    cost += 10 * (cfg.q_lat * cp.square(x[0, n_h]) + cfg.q_psi * cp.square(x[1, n_h]))
    prob = cp.Problem(cp.Minimize(cost), cons)
    rng = np.random.default_rng(0)
    times = []
    for _ in range(steps):
        v = 0.8
        x0.value = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.01, 0.01), 0.2])
        vdt.value = np.full(n_h, v * dt)
        d = np.full(n_h + 1, 0.2)
        dff.value = d
        b = 1.0 / (l * np.cos(d[:n_h]) ** 2)
        vdtb.value = v * dt * b
        c1.value = v * dt * (np.tan(d[:n_h]) / l - b * d[:n_h] - np.tan(0.2) / l)
        t0 = time.perf_counter()
        prob.solve(solver=cp.OSQP, warm_start=True)
        times.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(times))


_PLAN: dict[str, object] = {}
#: The metrics of a run compared between the solvers.
_COMPARED = (
    "rmse_lat_m",
    "rmse_psi_rad",
    "max_lat_m",
    "final_long_m",
    "final_lat_m",
    "final_psi_rad",
)


def _one_run(job: tuple[str, str, int]) -> float:
    """Wall time [s] of one closed loop (profile, estimator, seed) on 7m-bottom."""
    import dataclasses

    import reachpark

    if not _PLAN:
        sc = reachpark.load_scenario("7m-bottom")
        _PLAN.update(sc=sc, plan=reachpark.plan(sc))
    sc, pl = _PLAN["sc"], _PLAN["plan"]
    prof, est, seed = job
    dist = DisturbanceConfig.profile(prof)
    cfg = dataclasses.replace(sc.controller, estimator=est)
    # the controller knows the profile's nominal steering dead time
    cfg = dataclasses.replace(
        cfg, mpc=dataclasses.replace(cfg.mpc, steer_dead_time=dist.steer_dead_time)
    )
    t0 = time.perf_counter()
    track(
        pl.path,
        vehicle=sc.vehicle,
        controller=cfg,
        plant=sc.plant,
        disturbance=dist,
        seed=seed,
        local_start=pl.local_start,
    )
    return time.perf_counter() - t0


def realistic(repeat: int, workers: int, n_sweep: int) -> None:
    """Original against realistic loop: in-process wall time and sweep throughput."""
    from concurrent.futures import ProcessPoolExecutor

    settings = (("paper", "none"), ("mismatch", "ekf"))
    _one_run(("paper", "none", 0))  # plan and warm up
    print(f"7m-bottom, median of {repeat} in-process runs; sweep of {n_sweep} seeds")
    print(f"{'setting':<16} {'run s':>7} {'ratio':>6} {'runs/s':>7} ({workers} workers)")
    base = None
    for prof, est in settings:
        walls = [_one_run((prof, est, s)) for s in range(repeat)]
        med = statistics.median(walls)
        jobs = [(prof, est, s) for s in range(n_sweep)]
        t0 = time.perf_counter()
        with ProcessPoolExecutor(workers) as ex:
            list(ex.map(_one_run, jobs))
        rate = n_sweep / (time.perf_counter() - t0)
        base = base or med
        print(f"{prof + '/' + est:<16} {med:7.3f} {med / base:6.2f} {rate:7.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--synthetic", action="store_true", help="use the synthetic test paths")
    ap.add_argument("--realistic", action="store_true", help="original vs realistic loop")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sweep", type=int, default=12, help="seeds of the throughput sweep")
    ap.add_argument("--solvers", nargs="+", default=[MPCConfig().solver], choices=list(MPC_SOLVERS))
    args = ap.parse_args(argv)
    if args.realistic:
        realistic(args.repeat, args.workers, args.sweep)
        return 0
    cases = []
    if not args.synthetic:
        try:
            cases = _planned_cases()
        except ImportError as exc:
            print(f"planner not available ({exc}); using synthetic paths")
    if not cases:
        cases = _synthetic_cases()
    cfg = ControllerConfig()
    dist = DisturbanceConfig.profile("paper")
    header = (
        f"{'scenario':<18} {'solver':<6} {'mpc med ms':>10} {'mpc p99 ms':>10} {'cpu p99 ms':>10} "
        f"{'ff solve s':>10} "
        f"{'wall s':>8} {'sim s':>7} {'rmse lat':>9} {'rmse psi':>9} {'fails':>5} status"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"closed loop, seed 0, 'paper' disturbances, median of {args.repeat} runs "
        f"(load average {load:.1f} on {os.cpu_count()} CPUs: wall p99 includes preemption; "
        "cpu = thread CPU time)"
    )
    print(header)
    print("-" * len(header))
    last_vehicle = VehicleParams()
    finals: dict[str, list[tuple[float, ...]]] = {sv: [] for sv in args.solvers}
    for name, path, ls, veh, check in cases:
        for solver in args.solvers:
            scfg = dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, solver=solver))
            runs = [
                track(
                    path,
                    vehicle=veh,
                    controller=scfg,
                    disturbance=dist,
                    seed=0,
                    local_start=ls,
                    collision_check=check,
                )
                for _ in range(args.repeat)
            ]
            med = statistics.median
            m = runs[-1].metrics
            print(
                f"{name:<18} {solver:<6} "
                f"{med(r.metrics['mpc_solve_ms_median'] for r in runs):>10.3f} "
                f"{med(r.metrics['mpc_solve_ms_p99'] for r in runs):>10.3f} "
                f"{med(r.stats['mpc_cpu_ms_p99'] for r in runs):>10.3f} "
                f"{med(r.stats['feedforward_solve_s'] for r in runs):>10.3f} "
                f"{med(r.metrics['wall_s'] for r in runs):>8.3f} {m['duration_s']:>7.1f} "
                f"{m['rmse_lat_m']:>9.4f} {m['rmse_psi_rad']:>9.4f} {m['mpc_failures']:>5d} "
                f"{runs[-1].status}"
            )
            finals[solver].append(tuple(float(m[k]) for k in _COMPARED))
        last_vehicle = veh
    if len(args.solvers) == 2:
        a, b = (np.asarray(finals[sv]) for sv in args.solvers)
        print(f"\nlargest |{args.solvers[0]} - {args.solvers[1]}| over the scenarios:")
        for k, d in zip(_COMPARED, np.abs(a - b).max(axis=0), strict=True):
            print(f"  {k:<22} {d:.3g}")
    # the MPC alone, for scale against cvxpy
    solver = args.solvers[0]
    mpc = LateralMPC(last_vehicle, dataclasses.replace(cfg.mpc, solver=solver))
    n = mpc.N
    rng = np.random.default_rng(0)
    for _ in range(300):
        st = (rng.uniform(-0.02, 0.02), rng.uniform(-0.01, 0.01), 0.2)
        mpc.step(
            st,
            np.full(n, 0.8),
            np.full(n + 1, np.tan(0.2) / last_vehicle.wheelbase),
            np.full(n + 1, 0.2),
            np.zeros(n + 1),
            np.zeros(n + 1),
        )
    ours = float(np.median(mpc.solve_ms[20:]))
    ours99 = float(np.percentile(mpc.solve_ms[20:], 99))
    cpu99 = float(np.percentile(mpc.solve_cpu_ms[20:], 99))
    cv = _cvxpy_mpc_ms(last_vehicle, cfg.mpc)
    print()
    print(
        f"MPC step alone (N = {n}, random states): reachpark/{solver} {ours:.3f} ms median, "
        f"{ours99:.3f} ms p99 (CPU {cpu99:.3f} ms p99); "
        + (f"cvxpy/OSQP {cv:.3f} ms median" if cv is not None else "cvxpy not installed, skipped")
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
