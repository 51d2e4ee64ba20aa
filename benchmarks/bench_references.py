"""Before/after table of the drivable references (smoothed global stage, quartic
clothoid law, stops only at cusps) on the paper's six scenarios.

"before": the raw Hybrid A* stage (``planner.smoother.enabled = false``), the paper's
curvature law (``planner.clothoid.law = "paper"``), the tracker's stop-and-steer at
steering jumps (``controller.feedforward.standstill_jump = 0.349``) and the
feedforward's former rate margin (0.7); "after": the defaults. Each with and without
standstill steering at the cusps; seed 0, "paper" disturbance profile. The last line
gives the smoother's median time per plan (all "after" plans, and warm: each
scenario's second).

Usage::

    python benchmarks/bench_references.py [--seed 0] [--out table.md]
"""

from __future__ import annotations

import argparse
import math
import statistics

import reachpark

SCENARIOS = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")
BEFORE = {
    "planner.smoother.enabled": False,
    "planner.clothoid.law": "paper",
    "controller.feedforward.standstill_jump": math.radians(20.0),
    "controller.feedforward.rate_margin": 0.7,
}
COLS = (
    ("gear_shifts", "gear shifts", "{:d}"),
    ("path_length_m", "path [m]", "{:.2f}"),
    ("time_to_park_s", "time to park [s]", "{:.1f}"),
    ("stops_not_at_cusps", "stops not at cusps", "{:d}"),
    ("max_ref_steer_jump_rad", "max ref. steer jump [deg]", "{:.1f}"),
    ("max_ref_steer_rate_rad_s", "plan steer rate [rad/s]", "{:.2f}"),
    ("final_steer_rad", "final steer [deg]", "{:+.1f}"),
    ("rmse_lat_m", "lat. RMSE [m]", "{:.4f}"),
    ("rmse_psi_rad", "heading RMSE [rad]", "{:.4f}"),
    ("plan_time_smoothing_s", "smoothing [ms]", "{:.0f}"),
)
DEG = {"max_ref_steer_jump_rad", "final_steer_rad"}


def run(name: str, overrides: dict, standstill: bool, seed: int) -> dict:
    scen = reachpark.load_scenario(name)
    if overrides:
        scen = scen.with_overrides(overrides)
    res = reachpark.simulate(scen, seed=seed, standstill_steering=standstill)
    return res.metrics


def fmt(key: str, fmt_: str, m: dict) -> str:
    v = m.get(key)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if key in DEG:
        v = math.degrees(v)
    if key == "plan_time_smoothing_s":
        v *= 1e3
    return fmt_.format(int(v) if "d" in fmt_ else v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="also write the Markdown table here")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    args = ap.parse_args()
    head = "| scenario | standstill steering | version | " + " | ".join(c[1] for c in COLS)
    lines = [head + " |", "|" + "---|" * (3 + len(COLS))]
    smooth_s: list[float] = []
    warm_s: list[float] = []
    for name in args.scenarios.split(","):
        for standstill in (True, False):
            for label, ov in (("before", BEFORE), ("after", {})):
                m = run(name, ov, standstill, args.seed)
                if label == "after":
                    smooth_s.append(m["plan_time_smoothing_s"])
                    if not standstill:
                        warm_s.append(m["plan_time_smoothing_s"])
                cells = [fmt(k, f, m) for k, _, f in COLS]
                row = f"| {name} | {'on' if standstill else 'off'} | {label} | "
                lines.append(row + " | ".join(cells) + " |")
                print(lines[-1], flush=True)
    lines.append(
        f"\nsmoother: median {1e3 * statistics.median(smooth_s):.0f} ms per plan "
        f"(warm: {1e3 * statistics.median(warm_s):.0f} ms)"
    )
    print(lines[-1])
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
