"""Benchmark: the planning methods on the paper's lots, random aisle starts and aisle widths.

Methods, each on the same seeded start poses of one run:

* ``goal_set`` -- the reachable-set pipeline ending anywhere in S_cfr (the default);
* ``cost_j`` -- the same pipeline with the paper's argmin-J intermediate pose;
* ``direct`` -- Hybrid A* straight to the goal;
* ``ompl`` -- OMPL's RRTConnect over Reeds-Shepp curves (the planner's turning radius)
  with the exact footprint as validity checker, then ``simplifySolution``; best of
  ``--ompl-seeds`` seeds on the paper's six scenarios (skipped when ``ompl`` does not
  import).

Sections:

1. the six paper scenarios: warm plan time (median of ``--runs``, reachable set in
   memory), gear shifts, path length;
2. random aisle starts in the 7 m and 6 m free lots (``--random`` per lot; position
   uniform in the aisle 1 m from its sides, |y| <= 4.5 m, heading along the aisle
   +-20 deg): success rate, gear shifts (mean, p95), mean path length, plan time
   (median, p95), plans made by a fallback stage;
3. the 6m-bottom lot with its aisle narrowed or widened to 4.5-8 m, ``--per-width``
   random starts each: the same figures;
4. ``reachpark.plan(scen, reachable_set=rs)`` against a reused ``Planner.plan``
   (median ratio of repeated calls);
5. plan time on the six scenarios with the set precomputed, per selection mode and for
   the paper's method (:data:`reachpark.presets.PAPER_METHOD`): median over ``--runs``
   warm calls of the whole plan with smoothing, of the smoother alone (its share), and
   of the whole plan with ``planner.smoother.enabled = false`` (targets: at most 30 ms
   without smoothing, at most 50 ms for the smoother, medians).

Means of gear shifts and lengths are over each method's successes; ``paired`` compares
goal_set and direct on the starts both solved. Run:
``python benchmarks/bench_planning.py [--random 30] [--per-width 10] [--seed 2026]``;
``--timing-only`` runs section 5 alone.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from typing import Any

import numpy as np

import reachpark
from reachpark.planning.direct import DirectPlanner
from reachpark.planning.pipeline import Planner
from reachpark.presets import PAPER_METHOD

PAPER = {"7m-free": 1, "7m-top": 3, "7m-bottom": 1, "6m-free": 1, "6m-top": 5, "6m-bottom": 3}
WIDTHS = (4.5, 4.8, 5.0, 5.5, 6.0, 7.0, 8.0)


def planners(scen: Any, cache: str | None) -> dict[str, Any]:
    """The three methods on one scenario (reachable sets computed once)."""
    out: dict[str, Any] = {}
    for mode in ("goal_set", "cost_j"):
        out[mode] = Planner(scen.with_overrides({"planner.selection.mode": mode}), cache_dir=cache)
    out["direct"] = DirectPlanner(scen)
    for p in out.values():
        p.plan()  # JIT, reachable set, heuristics
    return out


def ompl_plan(pl: Planner, seed: int, time_s: float = 2.0) -> dict[str, Any] | None:
    """RRTConnect + simplification over Reeds-Shepp curves with the exact footprint;
    None when OMPL is not installed or finds nothing."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        return None
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed)
    lot, veh = pl.lot, pl.vehicle
    space = ob.ReedsSheppStateSpace(pl.hybrid_astar.turning_radius)
    b = ob.RealVectorBounds(2)
    xmin, ymin, xmax, ymax = lot.bounds
    b.setLow(0, xmin)
    b.setHigh(0, xmax)
    b.setLow(1, ymin)
    b.setHigh(1, ymax)
    space.setBounds(b)
    ss = og.SimpleSetup(space)

    def valid(state: Any) -> bool:
        p = np.array([state.getX(), state.getY(), state.getYaw()])
        return bool(lot.contains_pose(p) and lot.footprint_free(p[None], veh)[0])

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.05 / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    s0 = pl.scenario.start_pose
    start.setX(s0[0])
    start.setY(s0[1])
    start.setYaw(s0[2])
    goal.setX(0.0)
    goal.setY(0.0)
    goal.setYaw(0.0)
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(si))
    t = time.perf_counter()
    if not ss.haveExactSolutionPath() and not bool(ss.solve(time_s)):
        return None
    if not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution(time_s)
    wall = time.perf_counter() - t
    path = ss.getSolutionPath()
    length = float(path.length())
    path.interpolate(max(2, int(length / 0.02)))
    st = path.getStates()
    xy = np.array([[s.getX(), s.getY(), s.getYaw()] for s in st])
    d = np.diff(xy[:, :2], axis=0)
    sign = np.sign(d[:, 0] * np.cos(xy[:-1, 2]) + d[:, 1] * np.sin(xy[:-1, 2]))
    sign = sign[sign != 0]
    shifts = int(np.sum(sign[1:] != sign[:-1]))
    return {"gear_shifts": shifts, "length": length, "time_s": wall}


def random_starts(pl: Planner, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Collision-free starts in the aisle heading along it +-20 deg."""
    lot, veh = pl.lot, pl.vehicle
    width = pl.scenario.lot.corridor_width
    x0 = pl.scenario.lot.slot_length - veh.rear_overhang
    out: list[np.ndarray] = []
    while len(out) < n:
        d = 1.0 if rng.random() < 0.5 else -1.0
        p = np.array(
            [
                rng.uniform(x0 + 1.0, x0 + width - 1.0),
                rng.uniform(-4.5, 4.5),
                d * math.pi / 2 + math.radians(rng.uniform(-20.0, 20.0)),
            ]
        )
        if lot.contains_pose(p) and lot.footprint_free(p[None], veh)[0]:
            out.append(p)
    return out


def run(pls: dict[str, Any], starts: list[np.ndarray]) -> dict[str, list[dict[str, Any]]]:
    rows: dict[str, list[dict[str, Any]]] = {k: [] for k in pls}
    for s in starts:
        for name, pl in pls.items():
            t = time.perf_counter()
            p = pl.plan(s)
            rows[name].append(
                {
                    "ok": p.success,
                    "shifts": p.gear_shifts,
                    "length": p.path.length if p.path is not None else math.nan,
                    "t": time.perf_counter() - t,
                    "fallback": bool(getattr(p, "fallback", False)),
                    "status": str(p.status),
                }
            )
    return rows


def summary(label: str, rows: dict[str, list[dict[str, Any]]]) -> None:
    for name, rs in rows.items():
        ok = [r for r in rs if r["ok"]]
        sh = [r["shifts"] for r in ok]
        ts = [r["t"] for r in rs]
        print(
            f"{label:16s} {name:9s} success {100 * len(ok) / max(1, len(rs)):5.1f} %  "
            f"shifts mean {np.mean(sh) if sh else math.nan:4.2f} p95 "
            f"{np.percentile(sh, 95) if sh else math.nan:4.1f}  length "
            f"{np.mean([r['length'] for r in ok]) if ok else math.nan:5.2f} m  time median "
            f"{1e3 * np.median(ts):6.1f} p95 {1e3 * np.percentile(ts, 95):6.1f} ms  "
            f"fallback {sum(r['fallback'] for r in ok)}"
        )
    a, b = rows.get("goal_set"), rows.get("direct")
    if a and b:
        both = [(x, y) for x, y in zip(a, b, strict=True) if x["ok"] and y["ok"]]
        if both:
            print(
                f"{label:16s} paired    {len(both)} solved by both: goal_set shifts "
                f"{np.mean([x['shifts'] for x, _ in both]):.2f}, direct "
                f"{np.mean([y['shifts'] for _, y in both]):.2f}; fewer in "
                f"{sum(x['shifts'] < y['shifts'] for x, y in both)}, more in "
                f"{sum(x['shifts'] > y['shifts'] for x, y in both)}"
            )


def paper_section(runs: int, ompl_seeds: int, cache: str | None) -> None:
    print(
        f"{'scenario':10s} {'method':9s} {'warm ms':>8s} {'shifts':>6s} {'len m':>6s} "
        f"(paper shifts)"
    )
    for name, paper_shifts in PAPER.items():
        pls = planners(reachpark.load_scenario(name), cache)
        for method, pl in pls.items():
            warm = []
            for _ in range(runs):
                t = time.perf_counter()
                p = pl.plan()
                warm.append(time.perf_counter() - t)
            length = p.path.length if p.path is not None else math.nan
            print(
                f"{name:10s} {method:9s} {1e3 * statistics.median(warm):8.1f} "
                f"{p.gear_shifts:6d} {length:6.2f} ({paper_shifts})"
            )
        res = [ompl_plan(pls["goal_set"], seed) for seed in range(ompl_seeds)]
        res = [r for r in res if r is not None]
        if res:
            best = min(res, key=lambda r: (r["gear_shifts"], r["length"]))
            print(
                f"{name:10s} {'ompl':9s} {1e3 * np.median([r['time_s'] for r in res]):8.1f} "
                f"{best['gear_shifts']:6d} {best['length']:6.2f} (best of {len(res)} seeds; "
                f"shifts {sorted(r['gear_shifts'] for r in res)})"
            )


def speed_section(runs: int, cache: str | None) -> None:
    scen = reachpark.load_scenario("7m-bottom")
    pl = Planner(scen, cache_dir=cache)
    rs = pl.reachable_set
    pl.plan()
    reachpark.plan(scen, reachable_set=rs)
    ratios = []
    for _ in range(runs):
        t = time.perf_counter()
        pl.plan()
        a = time.perf_counter() - t
        t = time.perf_counter()
        reachpark.plan(scen, reachable_set=rs)
        ratios.append((time.perf_counter() - t) / a)
    print(
        f"reachpark.plan(scen, reachable_set=rs) / Planner.plan: median ratio "
        f"{statistics.median(ratios):.2f} over {runs} calls (7m-bottom)"
    )


def _timed(pl: Planner, runs: int) -> tuple[float, float, Any]:
    """Median wall time of ``pl.plan()`` and of its smoothing [s], and the last plan."""
    pl.plan()
    total, smooth = [], []
    for _ in range(runs):
        t = time.perf_counter()
        p = pl.plan()
        total.append(time.perf_counter() - t)
        smooth.append(p.timing_s.get("smoothing", 0.0))
    return statistics.median(total), statistics.median(smooth), p


def timing_section(runs: int, cache: str | None) -> None:
    """Section 5: plan time with and without smoothing, the smoother's share."""
    print(
        f"{'scenario':10s} {'method':9s} {'plan ms':>8s} {'smooth ms':>9s} {'share':>6s} "
        f"{'raw ms':>7s} {'shifts':>6s} {'raw shifts':>10s}"
    )
    configs = {
        "goal_set": {},
        "cost_j": {"planner.selection.mode": "cost_j"},
        "paper": dict(PAPER_METHOD),
    }
    raws, smooths = [], []
    for name in PAPER:
        scen0 = reachpark.load_scenario(name)
        for label, ov in configs.items():
            scen = scen0.with_overrides(ov)
            pl = Planner(scen, cache_dir=cache)
            tot, sm, p = _timed(pl, runs)
            off = scen.with_overrides({"planner.smoother.enabled": False})
            raw, _, q = _timed(Planner(off, reachable_set=pl.reachable_set), runs)
            if label != "paper":
                raws.append(raw)
                smooths.append(sm)
            print(
                f"{name:10s} {label:9s} {1e3 * tot:8.1f} {1e3 * sm:9.1f} "
                f"{sm / tot if tot else 0.0:6.2f} {1e3 * raw:7.1f} {p.gear_shifts:6d} "
                f"{q.gear_shifts:10d}"
            )
    print(
        f"goal_set + cost_j over the six: median plan time without smoothing "
        f"{1e3 * statistics.median(raws):.1f} ms (max {1e3 * max(raws):.1f}), median "
        f"smoother time {1e3 * statistics.median(smooths):.1f} ms "
        f"(max {1e3 * max(smooths):.1f})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--per-width", type=int, default=10)
    ap.add_argument("--ompl-seeds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--cache", default=None, help="reachable-set cache directory")
    ap.add_argument("--timing-only", action="store_true", help="section 5 alone")
    args = ap.parse_args()
    timing_section(args.runs, args.cache)
    if args.timing_only:
        return
    paper_section(args.runs, args.ompl_seeds, args.cache)
    rng = np.random.default_rng(args.seed)
    for name in ("7m-free", "6m-free"):
        pls = planners(reachpark.load_scenario(name), args.cache)
        summary(name, run(pls, random_starts(pls["goal_set"], args.random, rng)))
    for width in WIDTHS:
        scen = reachpark.load_scenario("6m-bottom", {"lot.corridor_width": width})
        pls = planners(scen, args.cache)
        summary(
            f"aisle {width:.1f} m", run(pls, random_starts(pls["goal_set"], args.per_width, rng))
        )
    speed_section(20, args.cache)


if __name__ == "__main__":
    main()
