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
Profile (``--profile N``): for 7m-bottom and the first ``N`` generated real bays of
``benchmarks/bench_bays.py`` (seed 2026), the per-lot collision pass on the vehicle's
S_r rollout by rollout (:func:`~reachpark.planning.reach_profile.profile_collision_pass`,
checked against the pass's S_cfr): rollouts checked, the share that collide and the share
of those whose start pose collides, the quartiles of the first hit's place along the
rollout (0 start, 1 goal), the steps the pass advances, the checks it runs and the exact
tests among them; the pass's median time and, in the same run, the same rollouts against
an empty lot (the cost of stepping them without a single obstacle: the floor of any pass
that rolls every rollout out again); and the share of the free rollouts (a sample of
``CELL_SAMPLE``) whose swept 0.5 m cells (:func:`~reachpark.planning.reachable_update.
swept_cells`) miss every cell an obstacle touches: what a coarse per-vehicle cell cover
would decide without rolling out.
Unseen lots as a process (``--process N``): ``reachpark plan --tpcap CASE`` on generated
real bays (seed 2026), each case a lot the set cache has not seen, in one cache
directory whose vehicle S_r an untimed first case has stored (cold set cache per lot,
vehicle set warm, numba's cache warm); the wall time of each process and the plan's
own split (reachable set, Hybrid A*), median over the cases. Target 1.5 s (idle).
Run: ``python benchmarks/bench_reachable.py [--numpy-runs N] [--lots 4] [--tubes]
[--profile 3] [--process 5]``.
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
from dataclasses import replace as dc_replace

import numba
import numpy as np
import shapely
from shapely.geometry import Polygon, box

import reachpark
from reachpark.lot import Lot
from reachpark.planning._reach_kernel import free_grid_lanes
from reachpark.planning.collision import collision_model
from reachpark.planning.reach_profile import profile_collision_pass
from reachpark.planning.reachable import (
    compute_reachable_set_for_lot,
    compute_vehicle_reachable_set,
    compute_vehicle_tubes,
    grid_axes,
    reachable_slice,
    rollout_law,
)
from reachpark.planning.reachable_update import swept_cells
from reachpark.tpcap import builtin_cases, classify_scenario, load_tpcap, scenario_from_case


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


def _empty_like(lot: Lot) -> Lot:
    """A lot with the bounds of ``lot`` grown by 40 m and one tiny area far outside."""
    x0, y0, x1, y1 = lot.bounds
    speck = Polygon([(x0 - 30, y0 - 30), (x0 - 29.9, y0 - 30), (x0 - 29.9, y0 - 29.9)])
    return Lot((speck,), box(x0 - 40, y0 - 40, x1 + 40, y1 + 40))


#: Free rollouts sampled for the cell-cover share of ``--profile``.
CELL_SAMPLE = 20000


def _cell_decided(rs, scen) -> float:
    """Share of a sample of the free rollouts of ``rs`` whose swept 0.5 m cells miss
    every cell that an obstacle (or the outside of the workspace) touches."""
    lot, v, c, r = scen.build_lot(), scen.vehicle, scen.planner.clothoid, scen.planner.reachable
    idx = np.argwhere(rs.collision_free)
    pick = idx[np.random.default_rng(0).permutation(len(idx))[:CELL_SAMPLE]]
    sample = np.zeros_like(rs.collision_free)
    sample[pick[:, 0], pick[:, 1], pick[:, 2]] = True
    sw = swept_cells(dc_replace(rs, collision_free=sample), v, c, r, lot=lot)
    (nx, ny), (x0, y0), h = sw.shape, sw.origin, sw.cell
    i, j = np.divmod(np.arange(nx * ny), ny)
    cells = shapely.box(x0 + h * i, y0 + h * j, x0 + h * (i + 1), y0 + h * (j + 1))
    outside = box(*np.add(lot.bounds, (-50, -50, 50, 50))).difference(lot.workspace)
    occ = shapely.intersects(shapely.union_all([*lot.restricted_areas, outside]), cells)
    want = np.zeros(sw.bits.shape[1], dtype=np.uint64)
    np.bitwise_or.at(
        want,
        np.flatnonzero(occ) // 64,
        np.uint64(1) << (np.flatnonzero(occ) % 64).astype(np.uint64),
    )
    return float(1.0 - (sw.bits & want).any(axis=1).mean()) if len(pick) else float("nan")


def _profile_lot(name: str, scen, vs, runs: int) -> None:
    lot, v, c, r = scen.build_lot(), scen.vehicle, scen.planner.clothoid, scen.planner.reachable
    use = vs if reachable_slice(vs, *grid_axes(lot, v, r)) is not None else None
    t_pass, rs = timed(lambda: compute_reachable_set_for_lot(lot, v, c, r, vehicle_set=use), runs)
    idx = np.argwhere(rs.reachable)
    poses = np.column_stack([rs.x[idx[:, 0]], rs.y[idx[:, 1]], rs.psi[idx[:, 2]]])
    law = rollout_law(v, c)
    cm = collision_model(lot, v, r.body, r.safety_margin, r.df_resolution)
    prof = profile_collision_pass(poses, law, r.rollout_allowance, cm)
    same = bool(np.array_equal(prof.free, rs.collision_free[rs.reachable]))
    empty = collision_model(_empty_like(lot), v, r.body, r.safety_margin, r.df_resolution)
    ys, ps = rs.y, rs.psi
    mirror = bool(np.allclose(ys, -ys[::-1], atol=1e-9) and np.allclose(ps, -ps[::-1]))
    out = np.zeros(rs.shape, dtype=bool)

    def floor():
        n_share = 4 * numba.get_num_threads()
        args = (rs.x, ys, ps, law, r.rollout_allowance, empty.arrays, rs.reachable, out)
        free_grid_lanes(*args, mirror, n_share)

    floor()  # warm-up
    t_floor, _ = timed(floor, runs)
    cell = _cell_decided(rs, scen)
    s = prof.summary()
    q = "/".join(f"{v:.2f}" for v in s["first_hit_q"])
    print(
        f"{name:12s} {s['rollouts']:8d} {s['colliding'] / max(s['rollouts'], 1):6.1%} "
        f"{s['hit_at_start']:7.1%} {q:>14s} {s['stepped'] / 1e6:7.1f} "
        f"{s['stepped_free'] / 1e6:7.1f} {s['checks'] / 1e6:7.1f} {s['exact'] / 1e6:7.1f} "
        f"{t_pass:7.2f} {t_floor:7.2f} {cell:6.1%} {rs.stats['reachable_from']:8s} {same}"
    )


def profile(n_bays: int, runs: int) -> None:
    """The collision pass of 7m-bottom and ``n_bays`` generated bays, rollout by rollout."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import bench_bays

    lots = [("7m-bottom", reachpark.load_scenario("7m-bottom"))]
    for i, (text, _) in enumerate(bench_bays.draw_cases(n_bays, 2026, 0.2)):
        lots.append((f"bay {i}", scenario_from_case(text)))
    s = lots[-1][1]
    vs = compute_vehicle_reachable_set(s.vehicle, s.planner.clothoid, s.planner.reachable)
    print(f"load (uptime): {os.getloadavg()[0]:.1f}; M = millions; seconds: median of {runs}")
    print(
        f"{'lot':12s} {'rollouts':>8s} {'collide':>6s} {'atstart':>7s} {'1st hit q':>14s} "
        f"{'stepM':>7s} {'freeM':>7s} {'checkM':>7s} {'exactM':>7s} {'pass s':>7s} "
        f"{'empty s':>7s} {'cells':>6s} {'S_r':8s} same"
    )
    for name, scen in lots:
        _profile_lot(name, scen, vs, runs)


def _plan_process(case: str, cache: str, out: str) -> tuple[float, dict]:
    """Wall time of ``reachpark plan --tpcap case`` with the set cache ``cache``, and
    the plan's ``timing_s``."""
    env = dict(os.environ, REACHPARK_CACHE_DIR=cache)
    cmd = [sys.executable, "-m", "reachpark.cli.main", "plan", "--tpcap", case, "--out", out]
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t
    with open(out, encoding="utf-8") as f:
        return wall, json.load(f)["timing_s"]


def processes(n_cases: int) -> None:
    """``reachpark plan --tpcap`` on ``n_cases`` unseen generated bays, one process each."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import bench_bays

    cases = [text for text, _ in bench_bays.draw_cases(n_cases + 1, 2026, 0.2)]
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for i, text in enumerate(cases):
            files.append(os.path.join(tmp, f"bay{i}.csv"))
            with open(files[-1], "w", encoding="utf-8") as f:
                f.write(text)
        cache, out = os.path.join(tmp, "cache"), os.path.join(tmp, "plan.json")
        wall, _ = _plan_process(files[0], cache, out)
        print(f"first case (vehicle S_r computed and stored, not counted): {wall:.2f} s")
        print(f"load (uptime) before: {os.getloadavg()[0]:.1f}")
        print(f"{'case':6s} {'wall s':>7s} {'S_cfr s':>7s} {'HA* ms':>7s} {'total s':>7s}")
        rows = []
        for i, path in enumerate(files[1:], start=1):
            wall, tm = _plan_process(path, cache, out)
            r = (wall, tm["reachable_set"], tm["global"], tm["total"])
            rows.append(r)
            print(f"bay {i:<2d} {r[0]:7.2f} {r[1]:7.2f} {1e3 * r[2]:7.0f} {r[3]:7.2f}")
        med = [statistics.median(c) for c in zip(*rows, strict=True)]
        print(f"median {med[0]:7.2f} {med[1]:7.2f} {1e3 * med[2]:7.0f} {med[3]:7.2f}")
        print(f"load (uptime) after: {os.getloadavg()[0]:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--numpy-runs", type=int, default=1)
    ap.add_argument("--lots", type=int, default=4, help="public-format lots (0: none)")
    ap.add_argument("--lots-only", action="store_true", help="only the new-lot section")
    ap.add_argument("--tubes", action="store_true", help="new lots with the vehicle's tubes too")
    ap.add_argument("--profile", type=int, default=0, help="profile 7m-bottom and N bays")
    ap.add_argument("--process", type=int, default=0, help="plan --tpcap on N unseen bays")
    args = ap.parse_args()
    if args.process:
        processes(args.process)
        return
    if args.profile:
        profile(args.profile, args.runs)
        return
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
            r = dc_replace(s.planner.reachable, body=body)
            compute_reachable_set_for_lot(lot, v, c, r)  # warm-up (JIT, distance field)
            times[body], sets[body] = timed(
                lambda lot=lot, v=v, c=c, r=r: compute_reachable_set_for_lot(lot, v, c, r),
                args.runs,
            )
        r2 = dc_replace(s.planner.reachable, body="circles2")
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
