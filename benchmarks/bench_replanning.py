"""Benchmark of replanning in the closed loop: how long a replan from the car's pose takes.

Run ``python benchmarks/bench_replanning.py [--poses 20] [--repeat 3]``. On 7m-bottom
(the reachable set precomputed by planning once: the set kept from the start), for
``--poses`` poses the :class:`reachpark.planning.replan.Replanner` is timed with

* poses of S_cfr, no object in the way of the clothoid from the pose ("clothoid": the
  lookup of the pose in S_cfr, then the local planner's rollout from the pose, verified
  with the exact footprint against the lot and the object);
* poses along the plan's forward part with the scenario ``7m-bottom-box``'s box at the
  cusp ("planned": Hybrid A* into the S_cfr kept from the start, each end pose's
  clothoid checked against the object, then the fallbacks).

The kept set's swept regions are computed before the timing (``Replanner.prepare``, as
a run with events does before it starts). Every replan meets an object it has not seen
before (the box moved by a millimetre per
replan), as in a run: nothing of the lot with the object is memoised. Each pose is timed
twice in the same run: the replanner as it plans (``kept set``) and, as the baseline,
the planner on the lot with the object computing that lot's set itself
(``keep_set=False``: ``set of the new lot``, what the replanner did before). Prints per
kind and path: how many replans ended how, and the median and p95 latency [ms] over the
poses (each the median of ``--repeat`` runs). The machine's load is printed beside
them: these are wall times.

``--sets``: only the reachable set of the lot with the box, from scratch, by the
incremental pass (``compute_reachable_set_for_lot(..., within=set of the lot)``: the
collision pass over the lot's S_cfr against the whole lot) and from the kept set
(:func:`reachpark.planning.reachable_update.set_with_areas`: the lot's S_cfr rolled out
against the box alone, "all of S_cfr"; with the swept regions, only the rollouts whose
region meets the box, "kept set"), median of ``--repeat`` each on a new lot, same run,
with a check that the sets are identical.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import reachpark
from reachpark.planning.reachable import compute_reachable_set_for_lot
from reachpark.planning.reachable_update import set_with_areas, swept_cells
from reachpark.planning.replan import Replanner, with_objects
from reachpark.scenario import load_scenario


def _forward_poses(plan, n: int) -> np.ndarray:
    """Poses along the plan's forward part, up to the cusp."""
    d = plan.path.direction
    cusp = int(np.nonzero(np.diff(d))[0][0]) if np.any(np.diff(d)) else len(d) // 2
    idx = np.linspace(cusp // 3, cusp, n).astype(int)
    return plan.path.poses[idx]


def _set_poses(rs, n: int, seed: int = 7) -> np.ndarray:
    """``n`` poses of S_cfr, drawn with a fixed seed."""
    ix, iy, ip = np.nonzero(rs.collision_free)
    pick = np.random.default_rng(seed).choice(len(ix), size=min(n, len(ix)), replace=False)
    return np.column_stack([rs.x[ix[pick]], rs.y[iy[pick]], rs.psi[ip[pick]]])


_SHIFT = [0]


def _fresh(objects):
    """The objects moved by another millimetre: a lot not seen before."""
    _SHIFT[0] += 1
    return [o + np.array([0.0, 1e-3 * _SHIFT[0]]) for o in objects]


def _time(replanner, pose, objects, repeat):
    ts, res = [], None
    for _ in range(repeat):
        objs = _fresh(objects)
        t0 = time.perf_counter()
        res = replanner(pose, objs)
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3, res


def sets(repeat: int) -> None:
    """S_cfr of 7m-bottom with the box: from scratch, incremental, from the kept set."""
    scen = load_scenario("7m-bottom")
    box = load_scenario("7m-bottom-box").parking_events()[0]
    obj = [np.asarray(box.outline(box.t))]
    veh, cl, cfg = scen.vehicle, scen.planner.clothoid, scen.planner.reachable
    before = compute_reachable_set_for_lot(scen.build_lot(), veh, cl, cfg)
    t0 = time.perf_counter()
    swept = swept_cells(before, veh, cl, cfg, scen.build_lot())
    print(f"swept regions of S_cfr (once per set) {(time.perf_counter() - t0) * 1e3:9.1f} ms")
    runs = {
        "from scratch": lambda lot: compute_reachable_set_for_lot(lot, veh, cl, cfg),
        "incremental": lambda lot: compute_reachable_set_for_lot(
            lot, veh, cl, cfg, within=before
        ),
        "all of S_cfr": lambda lot: set_with_areas(before, lot, veh, obj, cl, cfg),
        "kept set": lambda lot: set_with_areas(before, lot, veh, obj, cl, cfg, swept),
    }
    out = {}
    for label, run in runs.items():
        run(with_objects(scen, _fresh(obj)).build_lot())  # warm-up
        ts = []
        for _ in range(repeat):
            lot = with_objects(scen, obj).build_lot()  # a new lot: nothing memoised
            t0 = time.perf_counter()
            out[label] = run(lot)
            ts.append(time.perf_counter() - t0)
        print(
            f"{label:14s} {statistics.median(ts) * 1e3:9.1f} ms  "
            f"|S_cfr| = {out[label].n_collision_free}  "
            f"rolled out again {out[label].stats.get('rechecked', '-')}"
        )
    a = out["from scratch"].collision_free
    same = all(np.array_equal(a, o.collision_free) for o in out.values())
    print(
        f"load average {os.getloadavg()[0]:.1f}; |S_cfr| of the lot "
        f"{before.n_collision_free}; all identical {same}"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sets", action="store_true", help="only the set around the box")
    args = ap.parse_args(argv)
    if args.sets:
        sets(args.repeat)
        return 0
    scen = load_scenario("7m-bottom")
    plan = reachpark.plan(scen)  # computes (or loads) the reachable set once
    box = load_scenario("7m-bottom-box").parking_events()[0]
    obj = np.asarray(box.outline(box.t))
    far = obj + np.array([0.0, -9.0])  # the same box, outside the lot's way
    rs = reachpark.compute_reachable_set(scen)
    margin = scen.simulation.monitor.margin
    paths = (
        ("kept set", Replanner(scen, clearance=margin).prepare()),
        ("set of the new lot", Replanner(scen, clearance=margin, keep_set=False)),
    )
    cases = (
        ("S_cfr poses, object aside", _set_poses(rs, args.poses), [far]),
        ("forward path, box at the cusp", _forward_poses(plan, args.poses), [obj]),
    )
    print(f"load average {os.getloadavg()[0]:.1f}; median of {args.repeat} runs per pose")
    print(
        f"{'case':30s} {'path':19s} {'ended as':9s} {'n':>3s} {'median [ms]':>12s} "
        f"{'p95 [ms]':>9s}"
    )
    for label, poses, objects in cases:
        by = {}
        for p in poses:
            for name, rp in paths:
                ms, res = _time(rp, p, objects, args.repeat)
                by.setdefault((name, str(res.status)), []).append(ms)
        for (name, status), lat in sorted(by.items()):
            print(
                f"{label:30s} {name:19s} {status:9s} {len(lat):3d} {np.median(lat):12.1f} "
                f"{np.percentile(lat, 95):9.1f}"
            )
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
