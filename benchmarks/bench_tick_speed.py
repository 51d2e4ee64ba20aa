"""The speed loop with wheel ticks: the wheel observer against the tick timing on the
parts before the last (``controller.longitudinal.observer_everywhere`` on and off).

    python benchmarks/bench_tick_speed.py [--ticks 0.02,0.04] [--seeds 3]
        [--cases 7m-bottom,6m-bottom]

Per case, tick size and setting, means over the seeds on "mild" with the ticks: the
lateral and heading RMSE, the RMS speed error on the first part (logged speed against
its demand while the demand is not zero), how far from the first cusp the car stood
along the path's heading, the final position error and the statuses.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from reachpark.planning.pipeline import plan
from reachpark.scenario import load_scenario
from reachpark.simulation.config import DisturbanceConfig
from reachpark.simulation.run import simulate


def first_part(result, cusp: tuple[float, float, float]) -> tuple[float, float]:
    """RMS speed error on the first part and the distance of its stop from the cusp."""
    log = result.tracking.log
    v, seg, vd = (np.asarray(log[k]) for k in ("v", "segment", "v_des"))
    first = seg == seg[0]
    drive = first & (vd != 0.0)
    rms = float(np.sqrt(np.mean((v[drive] - vd[drive]) ** 2)))
    k = next(i for i in range(1, len(v)) if first[i] and v[i] == 0.0 and v[i - 1] != 0.0)
    cx, cy, cpsi = cusp
    along = math.cos(cpsi) * (log["x"][k] - cx) + math.sin(cpsi) * (log["y"][k] - cy)
    return rms, abs(along)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", default="0.02,0.04", help="tick sizes [m], comma-separated")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--cases", default="7m-bottom,6m-bottom")
    args = ap.parse_args()
    mild = DisturbanceConfig.profile("mild")
    for case in args.cases.split(","):
        scen = load_scenario(case)
        planned = plan(scen)
        p = planned.path
        d = np.asarray(p.direction)
        i = int(np.argmax(d != d[0])) - 1
        cusp = (float(p.x[i]), float(p.y[i]), float(p.psi[i]))
        for res in (float(x) for x in args.ticks.split(",")):
            dist = dataclasses.replace(mild, odometry_resolution=res)
            for flag in (False, True):
                sc = scen.with_overrides({"controller.longitudinal.observer_everywhere": flag})
                rows, status = [], []
                for seed in range(args.seeds):
                    r = simulate(sc, seed=seed, disturbance=dist, plan=planned)
                    m = r.metrics
                    final = math.hypot(m["final_long_m"], m["final_lat_m"])
                    rows.append((m["rmse_lat_m"], m["rmse_psi_rad"], *first_part(r, cusp), final))
                    status.append(str(r.tracking.status))
                a = np.mean(np.array(rows), axis=0)
                print(
                    f"{case} ticks {res:g} m observer_everywhere={flag!s:5}: lateral RMSE "
                    f"{a[0]:.5f} m, heading {a[1]:.5f} rad, first-part speed error "
                    f"{a[2]:.4f} m/s RMS, stop {1000 * a[3]:.1f} mm from the cusp, final "
                    f"{a[4]:.4f} m; {', '.join(status)}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
