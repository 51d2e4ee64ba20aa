"""Curvature laws of the local planner compared on a grid of intermediate poses.

Options for straight wheels at the goal: the paper's cubic with its short virtual
towing distance (0.02 m), the cubic with longer towing distances, and the quartic law
(zero curvature at the goal). Per option: the share of grid poses whose rollout ends
within eps_y / eps_psi, and over those the final steering angle and heading residual.

Usage::

    python benchmarks/bench_clothoid_laws.py
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from reachpark.planning.clothoid import ClothoidConfig, rollout
from reachpark.vehicle import VehicleParams

OPTIONS = {
    "paper, d = 0.02 m": ClothoidConfig(law="paper"),
    "paper, d = 0.2 m": ClothoidConfig(law="paper", towing_distance=0.2),
    "paper, d = 0.7 m": ClothoidConfig(law="paper", towing_distance=0.7),
    "quartic, d = 0.02 m": ClothoidConfig(law="quartic"),
    "quartic, d = 0.1 m": ClothoidConfig(law="quartic", towing_distance=0.1),
}


def main() -> None:
    veh = VehicleParams()
    xs = np.linspace(6.8, 9.5, 6)
    ys = np.linspace(-4.0, 4.0, 17)
    ps = np.radians(np.linspace(-80.0, 80.0, 17))
    poses = list(itertools.product(xs, ys, ps))
    print(f"{len(poses)} intermediate poses, x {xs[0]}..{xs[-1]} m, |y| <= 4 m, |psi| <= 80 deg")
    print("| law | reached | final steer p50 / max [deg] | heading residual max [deg] |")
    print("|---|---|---|---|")
    for name, cfg in OPTIONS.items():
        steer, res, ok = [], [], 0
        for p in poses:
            r = rollout(p, veh, cfg, step=0.05)
            if not r.success:
                continue
            ok += 1
            steer.append(abs(math.degrees(math.atan(r.path.kappa[-1] * veh.wheelbase))))
            res.append(abs(math.degrees(r.final_pose[2])))
        st = np.array(steer) if steer else np.array([np.nan])
        print(
            f"| {name} | {100 * ok / len(poses):.1f} % | {np.median(st):.1f} / {st.max():.1f} "
            f"| {max(res) if res else float('nan'):.2f} |"
        )


if __name__ == "__main__":
    main()
