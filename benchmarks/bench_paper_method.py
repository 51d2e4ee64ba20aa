"""What each setting of the paper's method that the paper does not state does, and what
the body model and the curvature law each do to S_cfr.

Three tables, on the paper's six scenarios:

1. ``PAPER_METHOD`` with ``planner.hybrid_astar.goal_patience`` 0 and 2000 (the
   preset's value; the paper states no patience): gear shifts and length of the plan,
   the stage that planned it, beside the paper's gear shifts;
2. |S_cfr| for the 2 x 2 of body model (``planner.reachable.body``: the paper's
   ``circles2``, ``exact``) and curvature law (``planner.clothoid.law``: the paper's
   cubic ``paper``, the default ``quartic``), with the ratios that separate the two;
3. for the paper's two tracking cases, the paper's method the paper's way
   (:data:`reachpark.presets.PAPER_WAY`, seed 0) and the defaults: the RMSE as the
   report defines it (each sample against the segment being driven) and against the
   nearest point of the whole path
   (:func:`reachpark.simulation.metrics.nearest_point_rmse`).

Usage::

    python benchmarks/bench_paper_method.py [--seed 0] [--tables 1,2,3]
"""

from __future__ import annotations

import argparse

import reachpark
from reachpark.paper_reference import PAPER_GEAR_SHIFTS, PAPER_RESULTS
from reachpark.presets import PAPER_METHOD, PAPER_WAY
from reachpark.simulation.metrics import nearest_point_rmse

SCENARIOS = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")
PAPER_CASES = ("7m-bottom", "6m-bottom")


def _md(rows: list[list[str]]) -> str:
    head, *body = rows
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines)


def patience_table() -> str:
    """Gear shifts of PAPER_METHOD's plans with goal patience 0 and 2000."""
    rows = [["scenario", "patience", "stage", "gear shifts (paper)", "path [m]"]]
    for name in SCENARIOS:
        for patience in (0, 2000):
            ov = {**PAPER_METHOD, "planner.hybrid_astar.goal_patience": patience}
            plan = reachpark.plan(reachpark.load_scenario(name, ov))
            length = f"{plan.path.length:.2f}" if plan.path is not None else "-"
            stage = plan.method + (" (fallback)" if plan.fallback else "")
            rows.append(
                [
                    name,
                    str(patience),
                    stage if plan.success else str(plan.status),
                    f"{plan.gear_shifts} ({PAPER_GEAR_SHIFTS[name]})",
                    length,
                ]
            )
    return _md(rows)


def body_law_table() -> str:
    """|S_cfr| for body {circles2, exact} x law {paper, quartic}."""
    combos = [(b, lw) for b in ("circles2", "exact") for lw in ("paper", "quartic")]
    head = [f"{b} / {lw}" for b, lw in combos]
    rows = [["scenario", *head, "exact/circles2 (paper law)", "quartic/paper (exact body)"]]
    for name in SCENARIOS:
        n = {}
        for b, lw in combos:
            scen = reachpark.load_scenario(
                name, {"planner.reachable.body": b, "planner.clothoid.law": lw}
            )
            n[b, lw] = reachpark.compute_reachable_set(scen).n_collision_free
        body = n["exact", "paper"] / max(n["circles2", "paper"], 1)
        law = n["exact", "quartic"] / max(n["exact", "paper"], 1)
        rows.append([name, *(str(n[c]) for c in combos), f"{body:.2f}x", f"{law:.2f}x"])
    return _md(rows)


def rmse_table(seed: int) -> str:
    """Segment-matched and nearest-point RMSE of the paper's way and the defaults."""
    rows = [
        [
            "scenario",
            "method",
            "lat. RMSE segment [m]",
            "lat. RMSE nearest [m]",
            "hdg RMSE segment [rad]",
            "hdg RMSE nearest [rad]",
            "paper lat. / hdg",
        ]
    ]
    for name in PAPER_CASES:
        for label, ov in (("paper's way", dict(PAPER_WAY)), ("defaults", {})):
            scen = reachpark.load_scenario(name, ov)
            run = reachpark.simulate(scen, seed=seed)
            log = run.tracking.log if run.tracking is not None else None
            if log is None:
                rows.append([name, label, str(run.status), "-", "-", "-", "-"])
                continue
            lat_n, hdg_n = nearest_point_rmse(log["x"], log["y"], log["psi"], run.plan.path)
            p = PAPER_RESULTS[name]
            rows.append(
                [
                    name,
                    label,
                    f"{run.metrics['rmse_lat_m']:.4f}",
                    f"{lat_n:.4f}",
                    f"{run.metrics['rmse_psi_rad']:.4f}",
                    f"{hdg_n:.4f}",
                    f"{p['rmse_lat_m']} / {p['rmse_psi_rad']}",
                ]
            )
    return _md(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tables", default="1,2,3", help="which tables (comma separated)")
    args = ap.parse_args()
    which = {int(t) for t in args.tables.split(",") if t.strip()}
    if 1 in which:
        print("PAPER_METHOD, goal patience 0 and 2000 (plans)\n")
        print(patience_table(), end="\n\n")
    if 2 in which:
        print("|S_cfr| per body model and curvature law\n")
        print(body_law_table(), end="\n\n")
    if 3 in which:
        print(f"RMSE definitions, seed {args.seed}\n")
        print(rmse_table(args.seed))


if __name__ == "__main__":
    main()
