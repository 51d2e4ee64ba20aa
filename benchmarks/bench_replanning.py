"""Benchmark of replanning in the closed loop: how long a replan from the car's pose takes.

Run ``python benchmarks/bench_replanning.py [--poses 20] [--repeat 3]``. On 7m-bottom
(the reachable set precomputed by planning once), for ``--poses`` poses along the
plan's forward part (the poses a car stopped for an object would stand at) the
:class:`reachpark.planning.replan.Replanner` is timed with

* no object in the way of the clothoid from the pose ("clothoid": the local planner's
  rollout from the pose, verified with the exact footprint against the lot and the
  object; poses whose rollout does not reach the goal fall through to the planner);
* the scenario ``7m-bottom-box``'s box at the cusp ("planner": Hybrid A* into the S_cfr
  of the lot with the object, then the fallbacks).

Prints per kind: how many replans ended how, and the median and p95 latency [ms] over
the poses (each the median of ``--repeat`` runs). The machine's load is printed beside
them: these are wall times.

``--sets``: only the reachable set of the lot with the box, from scratch against the
incremental pass (``compute_reachable_set_for_lot(..., within=set of the lot)``: the
collision pass over the lot's S_cfr only), median of ``--repeat`` each, same run, with a
check that both sets are identical.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import reachpark
from reachpark.planning.reachable import compute_reachable_set_for_lot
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


def _time(replanner, pose, objects, repeat):
    ts, res = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = replanner(pose, objects)
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3, res


def sets(repeat: int) -> None:
    """S_cfr of 7m-bottom with the box: from scratch and incremental."""
    scen = load_scenario("7m-bottom")
    box = load_scenario("7m-bottom-box").parking_events()[0]
    veh, cl, cfg = scen.vehicle, scen.planner.clothoid, scen.planner.reachable
    before = compute_reachable_set_for_lot(scen.build_lot(), veh, cl, cfg)
    lot = with_objects(scen, [np.asarray(box.outline(box.t))]).build_lot()
    out = {}
    for label, within in (("from scratch", None), ("incremental", before)):
        compute_reachable_set_for_lot(lot, veh, cl, cfg, within=within)  # warm-up
        ts = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            out[label] = compute_reachable_set_for_lot(lot, veh, cl, cfg, within=within)
            ts.append(time.perf_counter() - t0)
        print(
            f"{label:14s} {statistics.median(ts) * 1e3:9.1f} ms  "
            f"|S_cfr| = {out[label].n_collision_free}"
        )
    a, b = out["from scratch"], out["incremental"]
    same = np.array_equal(a.collision_free, b.collision_free)
    print(
        f"load average {os.getloadavg()[0]:.1f}; |S_cfr| of the lot "
        f"{before.n_collision_free}; same {same}"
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
    rp = Replanner(scen, clearance=scen.simulation.monitor.margin)
    cases = (
        ("S_cfr poses, object aside", _set_poses(rs, args.poses), [far]),
        ("forward path, box at the cusp", _forward_poses(plan, args.poses), [obj]),
    )
    print(f"load average {os.getloadavg()[0]:.1f}; median of {args.repeat} runs per pose")
    print(f"{'case':32s} {'ended as':12s} {'n':>3s} {'median [ms]':>12s} {'p95 [ms]':>10s}")
    for label, poses, objects in cases:
        by = {}
        for p in poses:
            ms, res = _time(rp, p, objects, args.repeat)
            by.setdefault(str(res.status), []).append(ms)
        for status, lat in sorted(by.items()):
            print(
                f"{label:32s} {status:12s} {len(lat):3d} {np.median(lat):12.1f} "
                f"{np.percentile(lat, 95):10.1f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
