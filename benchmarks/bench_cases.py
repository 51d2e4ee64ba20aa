"""Benchmark: the reachable-set method (both selection modes) against direct Hybrid A*
on generated perpendicular lots, by bay and aisle width.

A seeded family of TPCAP-format reverse perpendicular cases
(:func:`reachpark.tpcap.perpendicular_case`: aisle 5.0-8.0 m and bay 2.3-3.0 m, both
stratified over the cases,
neighbours shifted, set back and turned, a pillar or not, a start 4-9 m along the aisle,
the whole case turned and moved at random; the benchmark's vehicle). For each case,
both methods plan from the case's start:

* ``goal_set`` / ``cost_j`` -- the reachable-set pipeline
  (:class:`reachpark.planning.pipeline.Planner`) ending anywhere in S_cfr, or at the
  paper's argmin of J; "cold" includes the reachable-set computation of the new lot,
  "warm" is a second query with the set in memory;
* ``direct`` -- Hybrid A* straight to the goal
  (:class:`reachpark.planning.direct.DirectPlanner`); "cold" includes its
  precomputation (distance field, heuristic grid), "warm" is a second query.

Printed side by side: success rate, median and p95 plan times, gear shifts, path length
and the final segment's steering smoothness (max |d kappa / d s|, curvature steps), then
the failure reasons. Run: ``python benchmarks/bench_cases.py [--cases N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import collections
import math
import statistics
import time
from typing import Any

import numpy as np

from reachpark.planning.direct import DirectPlanner, plan_metrics
from reachpark.planning.pipeline import Planner
from reachpark.tpcap import classify_scenario, perpendicular_case, scenario_from_case


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def _med(values: list[float]) -> float:
    return float(statistics.median(values)) if values else math.nan


def _run(make: Any, scen: Any) -> dict[str, Any]:
    t = time.perf_counter()
    planner = make(scen)
    p = planner.plan()
    cold = time.perf_counter() - t
    t = time.perf_counter()
    planner.plan()
    warm = time.perf_counter() - t
    m = plan_metrics(p)
    m.update(cold_s=cold, warm_s=warm, message=p.message)
    return m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=20, help="number of generated lots")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--verbose", action="store_true", help="one line per case")
    args = ap.parse_args()

    def mode(m: str) -> Any:
        return lambda scen: Planner(scen.with_overrides({"planner.selection.mode": m}))

    methods = {"goal_set": mode("goal_set"), "cost_j": mode("cost_j"), "direct": DirectPlanner}
    # JIT warm-up on one case (not counted).
    warm = scenario_from_case(perpendicular_case(0)["text"], name="warm-up")
    for make in methods.values():
        make(warm).plan()
    rows: dict[str, list[dict[str, Any]]] = {k: [] for k in methods}
    not_perp = 0
    ss = np.random.SeedSequence(args.seed)
    # Aisle and slot widths stratified over their ranges (each case draws within its
    # stratum; the slot strata are shuffled), everything else drawn by the generator.
    strata = np.random.default_rng(args.seed).permutation(args.cases)
    for i, child in enumerate(ss.spawn(args.cases)):
        rng = np.random.default_rng(child)
        aisle = 5.0 + 3.0 * (i + rng.random()) / args.cases
        slot = 2.3 + 0.7 * (strata[i] + rng.random()) / args.cases
        case = perpendicular_case(rng, aisle_width=aisle, slot_width=slot)
        scen = scenario_from_case(case["text"], name=f"case-{i}")
        if not classify_scenario(scen).perpendicular_reverse:
            not_perp += 1
            continue
        for name, make in methods.items():
            r = _run(make, scen)
            r.update(case["params"])
            rows[name].append(r)
            if args.verbose:
                cp = case["params"]
                print(
                    f"case {i:3d} aisle {cp['aisle_width']:.2f} slot {cp['slot_width']:.2f} "
                    f"pillar {int(cp['pillar'])} {name:9s} {r['status']:22s} "
                    f"shifts {r['gear_shifts']} cold {r['cold_s']:.2f} s warm "
                    f"{1e3 * r['warm_s']:.0f} ms"
                )
    n = len(rows["goal_set"])
    print(
        f"{n} generated reverse perpendicular lots (seed {args.seed}"
        + (f"; {not_perp} not classified perpendicular, skipped" if not_perp else "")
        + ")"
    )
    header = f"{'':34s}" + "".join(f"{k:>14s}" for k in methods)
    print(header)

    def line(label: str, fn: Any, fmt: str) -> None:
        vals = [fn(rows[k]) for k in methods]
        print(f"{label:34s}" + "".join(f"{format(v, fmt):>14s}" for v in vals))

    def ok(rs: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [r for r in rs if r["success"]]

    line("success rate [%]", lambda rs: 100.0 * len(ok(rs)) / max(1, len(rs)), ".1f")
    line("cold plan time median [s]", lambda rs: _med([r["cold_s"] for r in rs]), ".3f")
    line("cold plan time p95 [s]", lambda rs: _pct([r["cold_s"] for r in rs], 95), ".3f")
    line("warm plan time median [ms]", lambda rs: 1e3 * _med([r["warm_s"] for r in rs]), ".1f")
    line("warm plan time p95 [ms]", lambda rs: 1e3 * _pct([r["warm_s"] for r in rs], 95), ".1f")
    line("gear shifts median (success)", lambda rs: _med([r["gear_shifts"] for r in ok(rs)]), ".1f")
    line(
        "gear shifts mean (success)",
        lambda rs: float(np.mean([r["gear_shifts"] for r in ok(rs)])) if ok(rs) else math.nan,
        ".2f",
    )
    line("path length median [m]", lambda rs: _med([r["path_length_m"] for r in ok(rs)]), ".2f")
    line(
        "last segment max|dk/ds| med [1/m2]",
        lambda rs: _med([r["max_dkappa_ds"] for r in ok(rs)]),
        ".3f",
    )
    line(
        "last segment curvature steps med",
        lambda rs: _med([r["kappa_jumps"] for r in ok(rs)]),
        ".1f",
    )
    line(
        "plans with a step on last seg [%]",
        lambda rs: 100.0 * sum(r["kappa_jumps"] > 0 for r in ok(rs)) / max(1, len(ok(rs))),
        ".1f",
    )
    # Both succeeded: paired comparison.
    both = [
        (a, b)
        for a, b in zip(rows["goal_set"], rows["direct"], strict=True)
        if a["success"] and b["success"]
    ]
    if both:
        fewer = sum(a["gear_shifts"] < b["gear_shifts"] for a, b in both)
        more = sum(a["gear_shifts"] > b["gear_shifts"] for a, b in both)
        print(
            f"both solved {len(both)}: goal_set fewer gear shifts in {fewer}, more in {more}, "
            f"equal in {len(both) - fewer - more}"
        )
    for name in methods:
        fails = collections.Counter(r["status"] for r in rows[name] if not r["success"])
        if fails:
            print(f"{name} failures: " + ", ".join(f"{k} {v}" for k, v in fails.most_common()))
    # By aisle and by bay width: success, gear shifts, length, warm time.
    for key, bins in (
        ("aisle_width", [(5.0, 6.0), (6.0, 7.0), (7.0, 8.01)]),
        ("slot_width", [(2.3, 2.45), (2.45, 2.6), (2.6, 2.8), (2.8, 3.01)]),
    ):
        print(
            f"by {key.replace('_', ' ')} [m]: success, gear shifts mean / p95, "
            "length mean, warm median"
        )
        for name in methods:
            cells = []
            for a, b in bins:
                rs = [r for r in rows[name] if a <= r[key] < b]
                sh = [r["gear_shifts"] for r in ok(rs)]
                ln = [r["path_length_m"] for r in ok(rs)]
                cells.append(
                    f"{a:.2f}-{b:.2f}: {len(ok(rs))}/{len(rs)} "
                    f"{np.mean(sh) if sh else math.nan:.2f}/"
                    f"{np.percentile(sh, 95) if sh else math.nan:.1f} "
                    f"{np.mean(ln) if ln else math.nan:.1f} m "
                    f"{1e3 * _med([r['warm_s'] for r in rs]):.0f} ms"
                )
            print(f"  {name:9s} " + " | ".join(cells))


if __name__ == "__main__":
    main()
