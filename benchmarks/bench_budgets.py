"""Benchmark: the node expansions the Hybrid A* queries use, against their budget.

Hybrid A* stops on counted work (``planner.hybrid_astar.max_expansions``, 20000 by
default, per query of every method), not on the wall clock, so that a plan does not
depend on machine load. This benchmark plans

1. the paper's six scenarios with the goal-set pipeline (the default), the paper's
   argmin-J rule (``cost_j``), :data:`reachpark.presets.PAPER_METHOD` and the direct
   method;
2. the built-in TPCAP cases (the reachable-set modes where the case is a reverse
   perpendicular one, the direct method on every case);
3. the random aisle starts of ``benchmarks/bench_planning.py`` (same seed and
   generator; ``--random`` per free lot, ``--per-width`` per aisle width),

and prints, per group, how many Hybrid A* queries ended how, the most expansions a
solved query used and every query that stopped on its budget. The budget has margin
when no solved query comes near it. ``--max-expansions`` plans with another budget
(e.g. a large one, to see what the failing queries would need). Run:
``python benchmarks/bench_budgets.py [--random 30] [--per-width 10] [--max-expansions N]``.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path as FsPath
from typing import Any

import numpy as np

import reachpark
from reachpark.planning.direct import DirectPlanner
from reachpark.planning.pipeline import Planner
from reachpark.presets import PAPER_METHOD
from reachpark.tpcap import builtin_cases, classify_scenario, load_tpcap

sys.path.insert(0, str(FsPath(__file__).parent))
from bench_planning import WIDTHS, random_starts

SCENARIOS = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")


def methods(scen: Any, perpendicular: bool = True, paper: bool = True) -> dict[str, Any]:
    """The planners of one scenario."""
    out: dict[str, Any] = {}
    if perpendicular:
        for mode in ("goal_set", "cost_j"):
            out[mode] = Planner(scen.with_overrides({"planner.selection.mode": mode}))
        if paper:
            out["paper_method"] = Planner(scen.with_overrides(dict(PAPER_METHOD)))
    out["direct"] = DirectPlanner(scen)
    return out


def queries(plan: Any) -> list[tuple[str, int]]:
    """``(status, expansions)`` of every Hybrid A* query of a plan."""
    return [(str(q["status"]), int(q["expansions"])) for q in plan.stats.get("hybrid_astar", [])]


def report(group: str, rows: list[tuple[str, str, list[tuple[str, int]]]], budget: int) -> None:
    """One group's summary: query outcomes, the largest solved query, budget stops."""
    qs = [q for _, _, qq in rows for q in qq]
    solved = [e for s, e in qs if s == "solved"]
    counts = collections.Counter(s for s, _ in qs)
    print(f"\n{group}: {len(rows)} plans, {len(qs)} Hybrid A* queries: {dict(counts)}")
    if solved:
        print(
            f"  solved queries: max {max(solved)} expansions, median "
            f"{int(np.median(solved))} (budget {budget})"
        )
    for label, status, qq in rows:
        stops = [(s, e) for s, e in qq if s in ("expansion_limit", "time_limit")]
        if stops or not status.startswith("planned"):
            print(f"  {label}: plan {status}; queries {qq}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--per-width", type=int, default=10)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--max-expansions", type=int, default=None)
    ap.add_argument("--skip", nargs="*", default=(), choices=("paper", "tpcap", "random"))
    args = ap.parse_args()
    ov = {}
    if args.max_expansions is not None:
        ov["planner.hybrid_astar.max_expansions"] = args.max_expansions
    budget = reachpark.load_scenario("7m-free", ov).planner.hybrid_astar.max_expansions

    def run(label: str, pl: Any, start: Any = None) -> tuple[str, str, list[tuple[str, int]]]:
        p = pl.plan(start)
        return label, f"{p.status} ({p.method}{', fallback' if p.fallback else ''})", queries(p)

    if "paper" not in args.skip:
        rows = []
        for name in SCENARIOS:
            for m, pl in methods(reachpark.load_scenario(name, ov)).items():
                rows.append(run(f"{name} {m}", pl))
        report("paper scenarios", rows, budget)
    if "tpcap" not in args.skip:
        rows = []
        for case in builtin_cases():
            scen = load_tpcap(case).with_overrides(ov)
            perp = classify_scenario(scen).perpendicular_reverse
            for m, pl in methods(scen, perp, paper=False).items():
                rows.append(run(f"{case} {m}", pl))
        report("TPCAP built-in cases", rows, budget)
    if "random" not in args.skip:
        rng = np.random.default_rng(args.seed)
        lots = [(n, reachpark.load_scenario(n, ov), args.random) for n in ("7m-free", "6m-free")]
        lots += [
            (
                f"aisle {w:.1f} m",
                reachpark.load_scenario("6m-bottom", {"lot.corridor_width": w, **ov}),
                args.per_width,
            )
            for w in WIDTHS
        ]
        rows = []
        for name, scen, n in lots:
            pls = methods(scen, paper=False)
            for i, s in enumerate(random_starts(pls["goal_set"], n, rng)):
                for m, pl in pls.items():
                    rows.append(run(f"{name} start {i} {m}", pl, s))
        report("random aisle starts", rows, budget)


if __name__ == "__main__":
    main()
