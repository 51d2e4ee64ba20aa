"""Benchmark: S_r + S_cfr at the paper's default resolution (about 591k grid poses).

Median of 5 warm runs of the numba kernel for ``7m-free`` and ``7m-bottom`` with the
exact footprint (the default body, swept steps) and with the paper's two circles; in
the same run the plain numpy-vectorised implementation of Algorithm 1 (two circles, all
poses stepped together, same curvature law and step) for the ratio; peak memory; and
the wall time of two successive ``reachpark reachable-set`` commands (the second must
not JIT-compile again). Target: the exact body at most 0.5 s on 7m-bottom. On a shared
machine compare the ratios to the numpy reference (``np/ex``, ``np/c2``), measured in
the same run, rather than the seconds.

New lots (``--lots``): on public-format lots (the built-in TPCAP cases) S_r comes from the
vehicle's set (computed once, :func:`~reachpark.planning.reachable.compute_vehicle_reachable_set`)
and only the collision pass runs; median of ``--runs`` against the same lot computing its
own S_r in the same run (the previous per-lot cost), with a check that both sets agree
bit for bit. Target: at most 0.5 s per public-format lot with the exact body (idle).
With ``--tubes`` also the collision pass with the swept tubes of the vehicle's S_r
(:func:`~reachpark.planning.reachable.compute_vehicle_tubes`, built once: time and
size printed), median of ``--runs`` in the same run, checked bit for bit.
Run: ``python benchmarks/bench_reachable.py [--numpy-runs N] [--lots 4] [--tubes]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace

import reachpark
from reachpark.planning.reachable import (
    compute_reachable_set_for_lot,
    compute_vehicle_reachable_set,
    compute_vehicle_tubes,
)
from reachpark.tpcap import builtin_cases, classify_scenario, load_tpcap


def timed(fn, n):
    out = []
    res = None
    for _ in range(n):
        t = time.perf_counter()
        res = fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out), res


def new_lots(n_lots: int, runs: int, with_tubes: bool = False) -> None:
    """S_cfr of public-format lots: collision pass on the vehicle's S_r against the
    lot's own S_r + S_cfr (and, ``with_tubes``, the pass with the vehicle's tubes)."""
    cases = builtin_cases()
    names = [n for n in cases if classify_scenario(load_tpcap(n)).perpendicular_reverse]
    vs = None
    tubes = None
    print(
        f"{'lot':28s} {'grid':>8s} {'|S_cfr|':>8s} {'own s':>8s} {'new lot s':>9s} "
        f"{'ratio':>6s} same" + ("  tubes s  ratio same" if with_tubes else "")
    )
    for name in names[:n_lots]:
        s = load_tpcap(name)
        lot, v, c, r = s.build_lot(), s.vehicle, s.planner.clothoid, s.planner.reachable
        if vs is None:
            t = time.perf_counter()
            vs = compute_vehicle_reachable_set(v, c, r)
            print(f"vehicle S_r {vs.shape}: {time.perf_counter() - t:.2f} s (once per vehicle)")
            if with_tubes:
                t = time.perf_counter()
                tubes = compute_vehicle_tubes(vs, v, c, r)
                print(
                    f"vehicle tubes: {time.perf_counter() - t:.2f} s (once per vehicle), "
                    f"{tubes.nbytes / 2**20:.1f} MiB, {len(tubes.hull)} bins"
                )
        compute_reachable_set_for_lot(lot, v, c, r, vehicle_set=vs)  # warm-up
        args = (lot, v, c, r)
        t_own, own = timed(lambda a=args: compute_reachable_set_for_lot(*a), runs)
        t_new, new = timed(
            lambda a=args, w=vs: compute_reachable_set_for_lot(*a, vehicle_set=w), runs
        )
        same = bool(
            (own.reachable == new.reachable).all()
            and (own.collision_free == new.collision_free).all()
        )
        row = (
            f"{name:28s} {new.grid_points:8d} {new.n_collision_free:8d} {t_own:8.3f} "
            f"{t_new:9.3f} {t_own / t_new:6.2f} {same}"
        )
        if tubes is not None:
            t_tb, tb = timed(
                lambda a=args, w=vs, tt=tubes: compute_reachable_set_for_lot(
                    *a, vehicle_set=w, tubes=tt
                ),
                runs,
            )
            same_tb = bool((tb.collision_free == new.collision_free).all())
            row += f" {t_tb:8.3f} {t_new / t_tb:6.2f} {same_tb}"
        print(row)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--numpy-runs", type=int, default=1)
    ap.add_argument("--lots", type=int, default=4, help="public-format lots (0: none)")
    ap.add_argument("--lots-only", action="store_true", help="only the new-lot section")
    ap.add_argument("--tubes", action="store_true", help="new lots with the vehicle's tubes too")
    args = ap.parse_args()
    if args.lots:
        new_lots(args.lots, args.runs, args.tubes)
    if args.lots_only:
        return
    rows = []
    for name in ("7m-free", "7m-bottom"):
        s = reachpark.load_scenario(name)
        lot, v = s.build_lot(), s.vehicle
        c = s.planner.clothoid
        times = {}
        sets = {}
        for body in ("exact", "circles2"):
            r = replace(s.planner.reachable, body=body)
            compute_reachable_set_for_lot(lot, v, c, r)  # warm-up (JIT, distance field)
            times[body], sets[body] = timed(
                lambda lot=lot, v=v, c=c, r=r: compute_reachable_set_for_lot(lot, v, c, r),
                args.runs,
            )
        r2 = replace(s.planner.reachable, body="circles2")
        t_np, rs_np = timed(
            lambda lot=lot, v=v, c=c, r=r2: compute_reachable_set_for_lot(
                lot, v, c, r, backend="numpy"
            ),
            args.numpy_runs,
        )
        rs = sets["circles2"]
        same = bool(
            (rs.collision_free == rs_np.collision_free).all()
            and (rs.reachable == rs_np.reachable).all()
        )
        rows.append((name, rs.grid_points, rs.n_reachable, sets, times, t_np, same))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"{'scenario':10s} {'grid':>8s} {'|S_r|':>8s} {'|S_cfr| ex':>10s} {'exact s':>8s} "
        f"{'|S_cfr| c2':>10s} {'circ2 s':>8s} {'numpy s':>8s} {'np/c2':>6s} {'np/ex':>6s} same"
    )
    for name, n, nr, sets, times, tp, same in rows:
        te, tc = times["exact"], times["circles2"]
        print(
            f"{name:10s} {n:8d} {nr:8d} {sets['exact'].n_collision_free:10d} {te:8.3f} "
            f"{sets['circles2'].n_collision_free:10d} {tc:8.3f} {tp:8.2f} {tp / tc:6.1f} "
            f"{tp / te:6.1f} {same}"
        )
    print(f"peak memory (this process, numpy baseline included): {peak_mb:.0f} MiB")
    # whole-command wall times: first call may compile, second must hit the JIT cache
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba"))
        for label in ("first call (cold JIT cache)", "second call"):
            t = time.perf_counter()
            out = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "reachpark.cli.main",
                    "reachable-set",
                    "7m-bottom",
                    "--json",
                ],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            print(
                f"reachpark reachable-set 7m-bottom, {label}: "
                f"{time.perf_counter() - t:.2f} s wall "
                f"(kernel {json.loads(out)['seconds']:.3f} s)"
            )


if __name__ == "__main__":
    main()
