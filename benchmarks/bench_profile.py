"""Where the time goes: cProfile summaries of a plan, a closed loop and a reproduce.

Run ``python benchmarks/bench_profile.py [--what plan loop floor reproduce] [--runs 5]
[--top 12]``. Each part is profiled with :mod:`cProfile` after one warm-up call (JIT,
reachable set, caches), and summarised twice:

* by component: the profile's own time (``tottime``) of every function summed over
  the module it is defined in (``reachpark.planning.smoother``, ``osqp``,
  ``casadi``, ``numpy``, ...), with its share of the total;
* the ``--top`` functions by cumulative time.

Parts:

``plan``
    ``reachpark.plan(scenario, reachable_set=rs)`` on 7m-bottom and 6m-top, the set
    computed before (``--runs`` calls each).
``loop``
    One closed loop on 7m-bottom, plan given: feedforward, MPC with the nominal 60 ms
    steering dead time, EKF, the "mismatch" plant, the lot watched as
    :func:`reachpark.simulate` watches it (``--runs`` seeds).
``floor``
    The same closed loop unprofiled (``--runs`` seeds) beside its floor: the CPU time
    of the MPC's QP calls alone (the solver's data update, warm start and solve, timed
    inside the loop) plus the plant alone (a fresh plant of the same seed driven by
    the run's logged commands), and the loop's time over the floor; then the MPC's
    steps split into the QP's data update (OSQP: its update with the refactorisation;
    DAQP: none, the step's compiled call builds the condensed QP and counts as Python
    around), its solve (DAQP: its update and solve) and the Python around them, and the
    lot watch's time per plant step. Once per solver of ``--solvers`` (default ``daqp
    osqp``: the MPC's two backends in the same run, seed by seed in turn).
``reproduce``
    ``reachpark.reproduce`` of the six scenarios with one job, without the comparison
    studies, into a temporary directory (slow: about a minute; off by default).

The profiler's clock is the process CPU time (a loaded machine preempts the process;
CPU time is what the code costs). Profiling inflates the time of many small Python
calls, so the shares, not the absolute times, are the result; the median wall and CPU
times of the unprofiled calls are printed first.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import itertools
import math
import os
import pstats
import statistics
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import reachpark
from reachpark.control.mpc import MPCController
from reachpark.reports.reproduce import reproduce
from reachpark.simulation import DisturbanceConfig, track
from reachpark.simulation.disturbance import realise
from reachpark.simulation.plant import Plant
from reachpark.simulation.run import watch_for
from reachpark.simulation.watch import Watch


def _component(filename: str) -> str:
    """The dotted module (or package) a profiled function belongs to."""
    if filename.startswith("~") or filename.startswith("<"):
        return "builtins"
    parts = filename.replace("\\", "/").split("/")
    for anchor in ("site-packages", "src"):
        if anchor in parts:
            rest = parts[parts.index(anchor) + 1 :]
            if rest and rest[0] == "reachpark":
                mod = ".".join(rest)
                return mod.removesuffix(".py").removesuffix(".__init__")
            if rest:
                return rest[0].removesuffix(".py")
    if "python3" in filename or "lib/python" in filename:
        return "stdlib"
    return parts[-1].removesuffix(".py")


def summarise(prof: cProfile.Profile, top: int) -> None:
    """Print the time by component and the top functions by cumulative time."""
    st = pstats.Stats(prof)
    by: dict[str, float] = defaultdict(float)
    total = 0.0
    for (fname, _line, _func), (_cc, _nc, tt, _ct, callers) in st.stats.items():  # type: ignore[attr-defined]
        total += tt
        comp = _component(fname)
        if comp != "builtins" or not callers:
            by[comp] += tt
            continue
        # a C function's own time goes to the modules that call it, by their share
        calls = sum(c[1] for c in callers.values()) or 1.0
        for (cfile, _l, _f), c in callers.items():
            by[_component(cfile)] += tt * c[1] / calls
    print(f"  by component (own time, C calls charged to their callers; {total:.3f} s):")
    for comp, tt in sorted(by.items(), key=lambda kv: -kv[1])[:top]:
        print(f"    {comp:44s} {tt:8.3f} s {100 * tt / total:5.1f} %")
    print(f"  top {top} functions by cumulative time:")
    rows = sorted(st.stats.items(), key=lambda kv: -kv[1][3])  # type: ignore[attr-defined]
    shown = 0
    for (fname, line, func), (_cc, nc, _tt, ct, _callers) in rows:
        comp = _component(fname)
        if comp in ("builtins", "stdlib") and func.startswith("<"):
            continue
        print(f"    {ct:8.3f} s {nc:8d} calls  {comp}:{func}:{line}")
        shown += 1
        if shown >= top:
            break


def profile(label: str, fn: Callable[[], Any], runs: int, top: int) -> None:
    """Time ``fn`` unprofiled ``runs`` times (median, CPU and wall), then profile it."""
    fn()  # warm-up
    wall, cpu = [], []
    for _ in range(runs):
        c, w = time.process_time(), time.perf_counter()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    print(
        f"{label}: median wall {1e3 * statistics.median(wall):.1f} ms, CPU "
        f"{1e3 * statistics.median(cpu):.1f} ms over {runs} calls (load average "
        f"{os.getloadavg()[0]:.1f})"
    )
    prof = cProfile.Profile(time.process_time)
    prof.enable()
    for _ in range(runs):
        fn()
    prof.disable()
    summarise(prof, top)


def plan_part(runs: int, top: int) -> None:
    for name in ("7m-bottom", "6m-top"):
        scen = reachpark.load_scenario(name)
        # the set cache of $REACHPARK_CACHE_DIR when it is set (None: computed here)
        rs = reachpark.Planner(scen, cache_dir=os.environ.get("REACHPARK_CACHE_DIR")).reachable_set
        profile(f"plan {name}", lambda s=scen, r=rs: reachpark.plan(s, reachable_set=r), runs, top)


def _loop_case() -> tuple[Any, Any, Any, Any]:
    """7m-bottom's scenario and plan, the "mismatch" profile and the controller
    (feedforward, MPC told the 60 ms dead time, EKF); the run's watch comes from
    :func:`_watch`."""
    scen = reachpark.load_scenario("7m-bottom")
    pl = reachpark.plan(scen)
    dist = DisturbanceConfig.profile("mismatch")
    cfg = dataclasses.replace(scen.controller, estimator="ekf")
    cfg = dataclasses.replace(
        cfg, mpc=dataclasses.replace(cfg.mpc, steer_dead_time=dist.steer_dead_time)
    )
    return scen, pl, dist, cfg


def _watch(scen: Any) -> Watch | None:
    """A fresh watch of the scenario's lot (what ``reachpark.simulate`` runs with)."""
    return watch_for(scen)


def loop_part(runs: int, top: int) -> None:
    scen, pl, dist, cfg = _loop_case()
    seeds = iter(range(10**6))

    def one() -> Any:
        return track(
            pl.path,
            vehicle=scen.vehicle,
            controller=cfg,
            plant=scen.plant,
            disturbance=dist,
            seed=next(seeds),
            local_start=pl.local_start,
            watch=_watch(scen),
        )

    profile("closed loop 7m-bottom (mismatch, EKF, lot watched)", one, runs, top)


class _TimedQP:
    """The MPC's QP calls with their CPU time summed (a proxy of ``LateralMPC.qp``),
    in all and per call (``update``: the data update, with OSQP's refactorisation;
    ``warm_start``; ``solve``)."""

    def __init__(self, qp: Any) -> None:
        self.qp, self.cpu = qp, 0.0
        self.by: dict[str, float] = defaultdict(float)

    def _timed(self, name: str, *args: Any) -> Any:
        c = time.thread_time()
        out = getattr(self.qp, name)(*args)
        dt = time.thread_time() - c
        self.cpu += dt
        self.by[name] += dt
        return out

    def update(self, *args: Any) -> None:
        self._timed("update", *args)

    def warm_start(self, *args: Any) -> None:
        self._timed("warm_start", *args)

    def solve(self, *args: Any) -> Any:
        return self._timed("solve", *args)


class _Timed:
    """A method of an object wrapped to sum its calls' CPU time (``cpu``, ``calls``)."""

    def __init__(self, obj: Any, name: str) -> None:
        self.fn, self.cpu, self.calls = getattr(obj, name), 0.0, 0
        setattr(obj, name, self)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        c = time.thread_time()
        out = self.fn(*args, **kwargs)
        self.cpu += time.thread_time() - c
        self.calls += 1
        return out


def _plant_alone(scen: Any, dist: Any, seed: int, log: dict[str, Any], n_max: int) -> float:
    """CPU time of a fresh plant of ``seed`` driven by a run's logged commands."""
    pcfg = scen.plant
    real = realise(dist, seed, n_max + 1, pcfg.ts)
    car = Plant(
        pcfg.vehicle or scen.vehicle,
        pcfg,
        real,
        tuple(log["x"][:1].tolist() + log["y"][:1].tolist() + log["psi"][:1].tolist()),
        0.0,
    )
    cmds = list(
        zip(
            log["steer_cmd"].tolist(),
            log["accel_cmd"].tolist(),
            [int(g) for g in log["direction"]],
            strict=True,
        )
    )
    c = time.thread_time()
    for st, a, g in cmds:
        car.step(st, a, g)
    return time.thread_time() - c


def floor_part(runs: int, solvers: list[str]) -> None:
    scen, pl, dist, cfg0 = _loop_case()
    n_max = math.ceil(scen.plant.max_duration / scen.plant.ts)
    rows: dict[str, list[tuple[float, ...]]] = {s: [] for s in solvers}
    for seed, solver in itertools.product(range(runs + 1), solvers):
        cfg = dataclasses.replace(cfg0, mpc=dataclasses.replace(cfg0.mpc, solver=solver))
        lateral = MPCController(scen.vehicle, cfg)
        timed = _TimedQP(lateral.mpc.qp)
        lateral.mpc.qp = timed  # type: ignore[assignment]
        step = _Timed(lateral.mpc, "step")
        watch = _watch(scen)
        must_stop = _Timed(watch, "must_stop") if watch is not None else None
        c = time.thread_time()
        res = track(
            pl.path,
            vehicle=scen.vehicle,
            controller=cfg,
            plant=scen.plant,
            disturbance=dist,
            seed=seed,
            local_start=pl.local_start,
            lateral=lateral,
            watch=watch,
        )
        loop = time.thread_time() - c
        plant = _plant_alone(scen, dist, seed, res.log, n_max)
        if seed > 0:  # the first run warms up
            n_plant = len(res.log["t"])
            watch_s = must_stop.cpu if must_stop is not None else math.nan
            rows[solver].append(
                (
                    loop,
                    timed.cpu,
                    plant,
                    1e3 * timed.by["update"] / step.calls,
                    1e3 * timed.by["solve"] / step.calls,
                    1e3 * (step.cpu - timed.cpu) / step.calls,
                    1e6 * watch_s / n_plant,
                    1e6 * (loop - step.cpu - plant) / n_plant,
                )
            )
    for solver, rs in rows.items():
        med = [statistics.median(r[i] for r in rs) for i in range(len(rs[0]))]
        loop, qp, plant, upd, sol, py, watch_us, rest_us = med
        print(
            f"closed loop 7m-bottom (mismatch, EKF, lot watched), MPC on {solver}, CPU "
            f"medians over {runs} seeds: loop {1e3 * loop:.0f} ms; floor "
            f"{1e3 * (qp + plant):.0f} ms = QPs {1e3 * qp:.0f} ms + plant {1e3 * plant:.0f} ms; "
            f"loop / floor {loop / (qp + plant):.2f} (load average {os.getloadavg()[0]:.1f})"
        )
        print(
            f"  per MPC step (means): QP update {upd:.3f} ms, solve {sol:.3f} ms, Python "
            f"around them {py:.3f} ms; per plant step: the lot watch {watch_us:.1f} us, "
            f"everything but the MPC and the plant {rest_us:.1f} us"
        )


def reproduce_part(top: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        cache = os.path.join(tmp, "cache")
        prof = cProfile.Profile(time.process_time)
        w = time.perf_counter()
        prof.enable()
        reproduce(os.path.join(tmp, "out"), jobs=1, cache_dir=cache, studies=False)
        prof.disable()
        print(f"reproduce (six scenarios, no studies, cold cache): {time.perf_counter() - w:.1f} s")
        summarise(prof, top)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--what",
        nargs="+",
        default=["plan", "loop"],
        choices=["plan", "loop", "floor", "reproduce"],
    )
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument(
        "--solvers",
        nargs="+",
        default=["daqp", "osqp"],
        choices=["daqp", "osqp"],
        help="the MPC's QP solvers of --what floor",
    )
    ap.add_argument("--top", type=int, default=12)
    args = ap.parse_args(argv)
    if "plan" in args.what:
        plan_part(args.runs, args.top)
    if "loop" in args.what:
        loop_part(args.runs, args.top)
    if "floor" in args.what:
        floor_part(args.runs, args.solvers)
    if "reproduce" in args.what:
        reproduce_part(args.top)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
