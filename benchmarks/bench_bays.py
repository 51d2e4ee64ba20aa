"""Benchmark: real bays in TPCAP format, planned by every method, verified with shapely.

A seeded generator draws reverse parking cases the way real lots are: bays 2.35-3.1 m
wide and 4.9-5.5 m deep, the curb 0.15-1.2 m behind the parked car's rear bumper
(measured at its nearest corner), rows tilted by up to 10 deg against the aisle
(``--angled`` share: angled bays, 60-80 deg), aisles 5-8.5 m, a wall or a parked row
across the aisle, neighbours set back, shifted and turned in their bays (one may be
missing), the whole case turned and moved at random (a skewed frame), the start in
the aisle 4-9 m from the bay on either side (angled bays: the side the bay opens to).

Methods on every case: ``reachable`` (the default pipeline with its fallbacks),
``paper`` (:data:`reachpark.presets.PAPER_METHOD`), ``direct`` (Hybrid A* straight to
the goal), ``ompl`` (``bench_planning.ompl_plan``; only where ``ompl`` imports). Every
successful path is checked again with shapely: the exact footprint every 2 cm of arc
length against the obstacles. Reported per method: the share planned by the
reachable-set stage itself, by each fallback, and failed; against the direct search
(cases both planned) the share with at most its gear shifts, the largest excess, the
median path-length ratio; and the time per new lot (the reachable set computed for the
lot, the vehicle's S_r kept from the first lot; median and p95 of the whole plan).
Run: ``python benchmarks/bench_bays.py [--cases 200] [--seed 2026] [--angled 0.2]
[--jobs 2] [--out rows.jsonl]``; with ``--out`` every finished case is appended as one JSON
line, and ``--report rows.jsonl`` prints the table of such a file (also of a run cut
short). A run given an ``--out`` file that already holds cases resumes: the cases stored
there are kept and not run again (each stored case must be the one this ``--seed`` and
``--angled`` draw at its index, else the run stops with an error), and the table covers
them all. With ``--jobs N`` the cases run in N processes (each keeps its own vehicle S_r);
the cases are drawn in the parent, so the rows are the same for any N.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from reachpark.planning.direct import DirectPlanner
from reachpark.planning.pipeline import Planner
from reachpark.presets import paper_method
from reachpark.tpcap import TPCAP_VEHICLE, format_tpcap, scenario_from_case
from reachpark.vehicle import footprint


@dataclass(frozen=True)
class Bay:
    """The drawn parameters of one case."""

    bay_width: float
    depth: float
    rear_gap: float
    angle_deg: float
    aisle: float
    far_row: bool
    side: int


def _rect(center, axis: float, length: float, width: float) -> np.ndarray:
    c, s = math.cos(axis), math.sin(axis)
    loc = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length / 2, width / 2]
    return np.column_stack(
        [center[0] + c * loc[:, 0] - s * loc[:, 1], center[1] + s * loc[:, 0] + c * loc[:, 1]]
    )


def _parked(mouth_x: float, bay: Bay, gap: float, length: float, width: float, turn: float):
    """A car in the bay whose mouth centre is ``(mouth_x, 0)``, its nearest rear
    corner ``gap`` above the curb ``y = -depth``, nose out; returns (rear axle pose,
    corners) for the ego vehicle's geometry when ``length``/``width`` are its own."""
    a = math.radians(bay.angle_deg) + turn
    u = np.array([math.cos(a), math.sin(a)])
    r = TPCAP_VEHICLE.rear_overhang * length / TPCAP_VEHICLE.length
    # rear corners relative to the rear axle: -r u +- (w/2) n
    n = np.array([-u[1], u[0]])
    low = min((-r * u + w * width / 2 * n)[1] for w in (-1, 1))
    y_axle = -bay.depth + gap - low
    along = (y_axle / math.tan(a)) if abs(math.tan(a)) > 1e-9 else 0.0
    axle = np.array([mouth_x + along, y_axle])
    centre = axle + (length / 2 - r) * u
    return np.array([*axle, a]), _rect(centre, a, length, width)


def bay_case(rng: np.random.Generator, angled: bool) -> tuple[str, Bay]:
    """One case: the TPCAP row and its parameters."""
    angle = rng.uniform(60.0, 80.0) if angled else 90.0 + rng.uniform(-10.0, 10.0)
    bay = Bay(
        bay_width=float(rng.uniform(2.35, 3.1)),
        depth=float(rng.uniform(4.9, 5.5)),
        rear_gap=float(rng.uniform(0.15, 1.2)),
        angle_deg=float(angle),
        aisle=float(rng.uniform(5.0, 8.5)),
        far_row=bool(rng.random() < 0.5),
        side=1 if angled else int(rng.choice([1, -1])),
    )
    veh = TPCAP_VEHICLE
    goal, goal_fp = _parked(0.0, bay, bay.rear_gap, veh.length, veh.width, 0.0)
    keep_out = Polygon(goal_fp).buffer(0.08)
    pitch = bay.bay_width / math.sin(math.radians(bay.angle_deg))
    obstacles: list[np.ndarray] = []
    skip = int(rng.choice([-1, 1])) if rng.random() < 0.15 else 0
    for k in (-3, -2, -1, 1, 2, 3):
        if k == skip:
            continue
        length, width = rng.uniform(4.4, 4.9), rng.uniform(1.8, 1.95)
        spare = bay.bay_width - width
        mx = k * pitch + rng.uniform(-spare / 3, spare / 3)
        gap = rng.uniform(0.1, 0.6)
        _, corners = _parked(mx, bay, gap, length, width, math.radians(rng.uniform(-3, 3)))
        if not Polygon(corners).intersects(keep_out):
            obstacles.append(corners)
    half = 14.0
    obstacles.append(_rect((0.0, -bay.depth - 0.15), 0.0, 2 * half, 0.3))  # curb
    far = bay.aisle
    if bay.far_row:
        for k in range(-5, 6):
            pl = rng.uniform(4.4, 4.9)
            c = (k * 2.6 + rng.uniform(-0.2, 0.2), far + rng.uniform(0.0, 0.3) + pl / 2)
            obstacles.append(_rect(c, math.pi / 2, pl, rng.uniform(1.8, 1.95)))
    else:
        obstacles.append(_rect((0.0, far + 0.15), 0.0, 2 * half, 0.3))
    sx = -bay.side * rng.uniform(4.0, 9.0)
    start = np.array([sx, far / 2 + rng.uniform(-0.3, 0.3), 0.0 if bay.side > 0 else math.pi])
    th, t = rng.uniform(-math.pi, math.pi), rng.uniform(-50.0, 50.0, size=2)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])

    def tf(p: np.ndarray) -> np.ndarray:
        return p @ rot.T + t

    start = np.array([*tf(start[:2]), start[2] + th])
    goal = np.array([*tf(goal[:2]), goal[2] + th])
    return format_tpcap(start, goal, [tf(o) for o in obstacles]), bay


def shapely_free(plan: Any) -> bool:
    """The exact footprint every 2 cm along the plan's path misses every obstacle."""
    p = plan.path
    s = np.asarray(p.s)
    q = np.linspace(s[0], s[-1], max(2, int((s[-1] - s[0]) / 0.02) + 1))
    poses = np.column_stack(
        [np.interp(q, s, p.x), np.interp(q, s, p.y), np.interp(q, s, np.unwrap(p.psi))]
    )
    polys = shapely.polygons(footprint(plan.scenario.vehicle, poses))
    blocked = shapely.union_all(list(plan.lot.restricted_areas))
    inside = shapely.within(polys, plan.lot.workspace)
    return bool(inside.all() and not shapely.intersects(polys, blocked).any())


def _label(plan: Any) -> str:
    if not plan.success:
        return "failed"
    return f"fallback:{plan.method}" if plan.fallback else "stage"


def run_case(text: str, cache: str, ompl: Any) -> dict[str, dict[str, Any]]:
    scen = scenario_from_case(text)
    out: dict[str, dict[str, Any]] = {}
    for name, make in (
        ("reachable", lambda s: Planner(s, cache_dir=cache)),
        ("paper", lambda s: Planner(paper_method(s), cache_dir=cache)),
        ("direct", DirectPlanner),
    ):
        t0 = time.perf_counter()
        pl = make(scen)
        plan = pl.plan()
        dt = time.perf_counter() - t0
        ok = plan.success and shapely_free(plan)
        out[name] = {
            "label": _label(plan) if ok or not plan.success else "unverified",
            "shifts": int(plan.gear_shifts) if ok else None,
            "length": float(plan.path.length) if ok else None,
            "seconds": dt,
            "rs_seconds": float(plan.timing_s.get("reachable_set", 0.0)),
            "global_s": float(plan.timing_s.get("global", 0.0)),
        }
        if name == "reachable" and ompl is not None:
            res = ompl(pl, 0)
            out["ompl"] = {
                "label": "stage" if res else "failed",
                "shifts": res["gear_shifts"] if res else None,
                "length": res["length"] if res else None,
                "seconds": res["time_s"] if res else float("nan"),
            }
    return out


def _p95(v: list[float]) -> float:
    return float(np.percentile(v, 95)) if v else float("nan")


def report(rows: list[tuple[Bay, dict[str, dict[str, Any]]]]) -> None:
    n = len(rows)
    methods = [m for m in ("reachable", "paper", "direct", "ompl") if m in rows[0][1]]
    print(f"{n} cases ({sum(b.angle_deg < 80 for b, _ in rows)} angled)")
    hdr = (
        f"{'method':10s} {'stage %':>8s} {'fallback %':>16s} {'failed %':>8s} "
        f"{'<=dir shifts %':>14s} {'max excess':>10s} {'len/dir':>8s} "
        f"{'t med s':>8s} {'t p95 s':>8s} {'S_cfr med s':>11s} {'HA* med ms':>10s}"
    )
    print(hdr)
    for m in methods:
        lab = Counter(r[m]["label"] for _, r in rows)
        fb = ", ".join(
            f"{k[9:]} {100 * v / n:.1f}" for k, v in sorted(lab.items()) if "fallback" in k
        )
        both = [
            r for _, r in rows if r[m]["shifts"] is not None and r["direct"]["shifts"] is not None
        ]
        le = [r[m]["shifts"] <= r["direct"]["shifts"] for r in both]
        ex = max((r[m]["shifts"] - r["direct"]["shifts"] for r in both), default=0)
        lr = [r[m]["length"] / r["direct"]["length"] for r in both if r["direct"]["length"]]
        t = [r[m]["seconds"] for _, r in rows]
        rs = [r[m].get("rs_seconds", 0.0) for _, r in rows if r[m].get("rs_seconds")]
        ga = [1e3 * r[m]["global_s"] for _, r in rows if r[m].get("global_s")]
        print(
            f"{m:10s} {100 * lab['stage'] / n:8.1f} {fb or '-':>16s} "
            f"{100 * (lab['failed'] + lab['unverified']) / n:8.1f} "
            f"{100 * np.mean(le) if le else float('nan'):14.1f} {ex:10d} "
            f"{statistics.median(lr) if lr else float('nan'):8.3f} "
            f"{statistics.median(t):8.3f} {_p95(t):8.3f} "
            f"{statistics.median(rs) if rs else float('nan'):11.3f} "
            f"{statistics.median(ga) if ga else float('nan'):10.1f}"
        )
    dplan = [r for _, r in rows if r["direct"]["shifts"] is not None]
    own = sum(r["reachable"]["label"] == "stage" for r in dplan)
    print(
        f"cases the direct search plans: {len(dplan)}; planned by the reachable-set stage "
        f"without fallback: {own} ({100 * own / max(1, len(dplan)):.1f} %)"
    )
    unverified = sum(r[m]["label"] == "unverified" for _, r in rows for m in methods)
    print(f"plans rejected by the shapely check: {unverified}")


def _ompl() -> Any:
    try:
        import ompl  # noqa: F401

        from bench_planning import ompl_plan
    except ImportError:
        return None
    return ompl_plan


def draw_cases(n: int, seed: int, angled: float) -> list[tuple[str, Bay]]:
    """The ``n`` cases of ``seed`` (the same for any number of processes)."""
    rng = np.random.default_rng(seed)
    return [bay_case(rng, bool(rng.random() < angled)) for _ in range(n)]


def _worker(item: tuple[int, str, dict[str, Any], str]) -> tuple[int, dict[str, Any], dict]:
    i, text, bay, cache = item
    return i, bay, run_case(text, cache, _ompl())


def _log(i: int, bay: Bay, r: dict[str, dict[str, Any]]) -> None:
    print(
        f"case {i}: bay {bay.bay_width:.2f} gap {bay.rear_gap:.2f} "
        f"angle {bay.angle_deg:.0f} aisle {bay.aisle:.1f}: "
        + ", ".join(f"{m} {v['label']} {v['shifts']}" for m, v in r.items()),
        file=sys.stderr,
        flush=True,
    )


def read_rows(path: str) -> list[tuple[Bay, dict[str, dict[str, Any]]]]:
    """The rows of a ``--out`` file, in case order."""
    with open(path, encoding="utf-8") as f:
        items = [json.loads(line) for line in f if line.strip()]
    items.sort(key=lambda d: d["case"])
    return [(Bay(**d["bay"]), d["methods"]) for d in items]


def stored_rows(
    path: str, cases: list[tuple[str, Bay]]
) -> list[tuple[int, Bay, dict[str, dict[str, Any]]]]:
    """The cases of ``cases`` already stored in the ``--out`` file ``path`` (none when
    it does not exist); a stored case that is not the one drawn at its index is an
    error (another ``--seed`` or ``--angled``), as is an index beyond ``cases``. A last
    line cut short (the run killed while writing it) is removed from the file."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = [line for line in f if line.strip()]
    except FileNotFoundError:
        return []
    items = []
    for k, line in enumerate(lines):
        try:
            items.append(json.loads(line))
        except json.JSONDecodeError:
            if k != len(lines) - 1:
                raise SystemExit(f"{path}: line {k + 1} is not JSON") from None
            # the run was killed while writing its last case: drop it, keep the rest
            tmp = f"{path}.tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                f.writelines(lines[:-1])
            os.replace(tmp, path)
    rows = {}
    for d in items:
        i = d["case"]
        if not 0 <= i < len(cases) or Bay(**d["bay"]) != cases[i][1]:
            raise SystemExit(
                f"{path}: case {i} is not the case drawn by this --seed/--angled/--cases; "
                "use another --out file"
            )
        rows[i] = (i, Bay(**d["bay"]), d["methods"])
    return [rows[i] for i in sorted(rows)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--angled", type=float, default=0.2, help="share of angled bays")
    ap.add_argument("--jobs", type=int, default=1, help="processes")
    ap.add_argument("--out", help="append every finished case to this JSON-lines file")
    ap.add_argument("--report", help="only print the table of a --out file")
    args = ap.parse_args()
    if args.report:
        report(read_rows(args.report))
        return
    cases = draw_cases(args.cases, args.seed, args.angled)
    rows = stored_rows(args.out, cases) if args.out else []
    done = {i for i, _, _ in rows}
    if done:
        print(f"resuming: {len(done)} of {len(cases)} cases already in {args.out}", file=sys.stderr)
    out = open(args.out, "a", encoding="utf-8") if args.out else None  # noqa: SIM115
    with tempfile.TemporaryDirectory() as cache, multiprocessing.Pool(max(1, args.jobs)) as pool:
        items = [
            (i, text, asdict(bay), cache) for i, (text, bay) in enumerate(cases) if i not in done
        ]
        for i, bay, r in pool.imap_unordered(_worker, items):
            rows.append((i, Bay(**bay), r))
            _log(i, rows[-1][1], r)
            if out is not None:
                out.write(json.dumps({"case": i, "bay": bay, "methods": r}) + "\n")
                out.flush()
    if out is not None:
        out.close()
    rows.sort(key=lambda t: t[0])
    report([(b, r) for _, b, r in rows])


if __name__ == "__main__":
    main()
