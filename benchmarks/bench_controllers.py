"""Benchmark of the lateral controllers' ``command()`` time.

Run ``python benchmarks/bench_controllers.py [--scenario 6m-bottom] [--requests 2000]``.
The scenario is planned once and its feedforward computed; every driving part then
yields requests at evenly spaced arc lengths, with the pose displaced by random
lateral (+-5 cm) and heading (+-0.05 rad) errors and a random wheel angle near the
feedforward, at the speed of the profile (the same requests for every controller).
Each built-in controller answers all of them; the table gives the median and p99 of
the call's wall time and CPU time (thread time) and the median's ratio to the MPC's,
measured in the same run. The row ``mpc (osqp api)`` is the same MPC calling OSQP
through its public Python class instead of the compiled solver's methods (the same
bits; the baseline of that change).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import reachpark
from reachpark.control import (
    ControllerConfig,
    LateralRequest,
    Preview,
    compute_feedforward,
    controller_names,
    make_controller,
)
from reachpark.control.mpc import _QP

HORIZON = 30  # preview steps built for every request (the controllers take what they need)


def _requests(scenario: str, n: int, seed: int = 0) -> tuple[list[LateralRequest], object]:
    scen = reachpark.load_scenario(scenario)
    plan = reachpark.plan(scen)
    if not plan.success or plan.path is None:
        raise SystemExit(f"{scenario}: planning failed ({plan.status})")
    ff = compute_feedforward(plan.path, scen.vehicle, scen.controller, local_start=plan.local_start)
    rng = np.random.default_rng(seed)
    dt = scen.controller.mpc.dt
    per = max(1, n // len(ff.segments))
    out = []
    for ref in ff.segments:
        for s in np.linspace(0.0, ref.length, per, endpoint=False):
            v = max(float(np.interp(s, ref.s, ref.v)), 0.05)
            sk = s + v * dt * np.arange(HORIZON + 1)
            e_lat, e_psi = rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)
            x, y, psi = (float(np.interp(s, ref.s, a)) for a in (ref.x, ref.y, ref.psi))
            pose = (x - e_lat * math.sin(psi), y + e_lat * math.cos(psi), psi + e_psi)
            d_ff = np.interp(sk, ref.s, ref.delta)
            prev = Preview(
                s=sk,
                v=np.full(HORIZON, ref.direction * v),
                kappa=np.interp(sk, ref.s, ref.kappa),
                delta_ff=d_ff,
                e_lat_ff=np.interp(sk, ref.s, ref.e_lat),
                e_psi_ff=np.interp(sk, ref.s, ref.e_psi),
            )
            steer = float(d_ff[0]) + rng.uniform(-0.05, 0.05)
            out.append(
                LateralRequest(
                    t=0.0,
                    pose=pose,
                    v=ref.direction * v,
                    steer=steer,
                    direction=ref.direction,
                    s=float(s),
                    e_lat=e_lat,
                    e_psi=e_psi,
                    reference=ref,
                    preview=prev,
                )
            )
    return out, scen


def _preview_cut(req: LateralRequest, n: int) -> LateralRequest:
    p = req.preview
    cut = Preview(
        s=p.s[: n + 1],
        v=p.v[:n],
        kappa=p.kappa[: n + 1],
        delta_ff=p.delta_ff[: n + 1],
        e_lat_ff=p.e_lat_ff[: n + 1],
        e_psi_ff=p.e_psi_ff[: n + 1],
    )
    return LateralRequest(**{**req.__dict__, "preview": cut})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--scenario", default="6m-bottom")
    ap.add_argument("--requests", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3, help="passes over the requests")
    args = ap.parse_args()
    reqs, scen = _requests(args.scenario, args.requests)
    print(f"{args.scenario}: {len(reqs)} requests x {args.repeat} passes per controller")
    rows = {}
    for name in [*controller_names(), "mpc (osqp api)"]:
        kind = name.split(" ")[0]
        cfg = ControllerConfig(**{**scen.controller.__dict__, "type": kind})
        t0 = time.perf_counter()
        ctl = make_controller(kind, scen.vehicle, cfg)
        build = time.perf_counter() - t0
        if name != kind:
            ctl.mpc.qp = _QP(ctl.mpc.prob, fast=False)
        mine = [_preview_cut(r, ctl.horizon) for r in reqs]
        wall, cpu = [], []
        for _ in range(args.repeat):
            ctl.reset()
            for r in mine:
                c0, w0 = time.thread_time(), time.perf_counter()
                ctl.command(r)
                wall.append(time.perf_counter() - w0)
                cpu.append(time.thread_time() - c0)
        rows[name] = (np.asarray(wall) * 1e3, np.asarray(cpu) * 1e3, build)
    base = float(np.median(rows["mpc"][0])) if "mpc" in rows else math.nan
    print(
        f"{'controller':14s} {'median ms':>10s} {'p99 ms':>8s} {'cpu med':>8s} "
        f"{'cpu p99':>8s} {'x mpc':>7s} {'build s':>8s}"
    )
    for name, (w, c, build) in rows.items():
        print(
            f"{name:14s} {np.median(w):10.4f} {np.percentile(w, 99):8.4f} "
            f"{np.median(c):8.4f} {np.percentile(c, 99):8.4f} "
            f"{np.median(w) / base:7.3f} {build:8.3f}"
        )


if __name__ == "__main__":
    main()
