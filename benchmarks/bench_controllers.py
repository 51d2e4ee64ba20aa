"""Benchmark of the lateral controllers' ``command()`` time.

Run ``python benchmarks/bench_controllers.py [--scenario 6m-bottom] [--requests 2000]``.
The scenario is planned once and its feedforward computed; every driving part then
yields requests at evenly spaced arc lengths, with the pose displaced by random
lateral (+-5 cm) and heading (+-0.05 rad) errors and a random wheel angle near the
feedforward, at the speed of the profile (the same requests for every controller).
Each built-in controller answers all of them; the table gives the median and p99 of
the call's wall time and CPU time (thread time) and the median's ratio to the MPC's,
measured in the same run. The row ``mpc (osqp)`` is the MPC on the sparse QP solved by
OSQP (``controller.mpc.solver = "osqp"``), ``mpc (osqp api)`` the same calling OSQP
through its public Python class instead of the compiled solver's methods (the same
bits; the baseline of that change).

``--closed-loop`` records the MPC steps of closed loops (``--loop-scenarios``, "paper"
and "mismatch", EKF, ``--seeds`` seeds, with the default solver) and replays every step
through each variant in turn (in a random order per step): ``daqp`` (the condensed
QP, DAQP warm-started from the shifted active set), ``daqp unshifted`` (from the last
active set as it was), ``osqp`` (the sparse QP, OSQP's compiled calls), ``osqp api`` and any
``--variant name=key:value,...`` of ``MPCConfig`` fields (on the default solver unless
it sets ``solver``). The table gives the CPU time per step (median, p99, max), its
ratio to OSQP's, the iterations, the fallbacks (steps not solved) and the largest
difference of the command from OSQP's. ``--only NAME ...`` replays only those
variants beside ``osqp`` (each variant's caches are then less often evicted by the
others').
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from typing import Any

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
from reachpark.control.mpc import LateralMPC
from reachpark.control.mpc_qp import QPCalls
from reachpark.simulation import DisturbanceConfig, track

HORIZON = 30  # preview steps built for every request (the controllers take what they need)


def _requests(
    scenario: str, n: int, seed: int = 0, cache: str | None = None
) -> tuple[list[LateralRequest], object]:
    scen = reachpark.load_scenario(scenario)
    plan = reachpark.plan(scen, cache_dir=cache)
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


def _record_loops(scenarios: list[str], seeds: int, cache: str | None) -> list[Any]:
    """The MPC steps of closed loops: per loop ``(vehicle, MPCConfig, events)`` with
    events ``("step", args, kwargs)`` or ``("reset",)``."""
    loops: list[Any] = []
    events: list[Any] = []
    step, reset = LateralMPC.step, LateralMPC.reset

    def rec_step(self: LateralMPC, *a: Any, **k: Any) -> Any:
        events.append(("step", [np.array(x) if isinstance(x, np.ndarray) else x for x in a], k))
        return step(self, *a, **k)

    def rec_reset(self: LateralMPC) -> None:
        events.append(("reset",))
        reset(self)

    LateralMPC.step, LateralMPC.reset = rec_step, rec_reset  # type: ignore[method-assign]
    try:
        for name in scenarios:
            scen = reachpark.load_scenario(name)
            plan = reachpark.plan(scen, cache_dir=cache)
            for prof in ("paper", "mismatch"):
                dist = DisturbanceConfig.profile(prof)
                cfg = dataclasses.replace(scen.controller, estimator="ekf", type="mpc")
                mcfg = dataclasses.replace(cfg.mpc, steer_dead_time=dist.steer_dead_time)
                cfg = dataclasses.replace(cfg, mpc=mcfg)
                for seed in range(seeds):
                    events = []
                    track(
                        plan.path,
                        vehicle=scen.vehicle,
                        controller=cfg,
                        plant=scen.plant,
                        disturbance=dist,
                        seed=seed,
                        local_start=plan.local_start,
                    )
                    loops.append((scen.vehicle, mcfg, events))
    finally:
        LateralMPC.step, LateralMPC.reset = step, reset  # type: ignore[method-assign]
    return loops


def _parse_variant(text: str) -> tuple[str, dict[str, Any]]:
    name, _, spec = text.partition("=")
    out: dict[str, Any] = {}
    for kv in filter(None, spec.split(",")):
        key, _, val = kv.partition(":")
        out[key] = _value(val)
    return name, out


def _value(text: str) -> Any:
    """A variant's value: a bool, an int, a float, or else the text itself."""
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def closed_loop(args: argparse.Namespace) -> None:
    """Replay the recorded MPC steps through every variant, in turn per step."""
    loops = _record_loops(args.loop_scenarios, args.seeds, args.cache)
    osqp = {"solver": "osqp"}
    variants: dict[str, tuple[dict[str, Any], bool]] = {
        "daqp": ({"solver": "daqp"}, True),
        "daqp unshifted": ({"solver": "daqp"}, False),
        "osqp": (osqp, True),
        "osqp api": (osqp, False),
    }
    for text in args.variant:
        name, ov = _parse_variant(text)
        variants[name] = (ov, True)
    if args.only:
        variants = {k: v for k, v in variants.items() if k in args.only or k == "osqp"}
    cpu: dict[str, list[float]] = {k: [] for k in variants}
    its: dict[str, list[int]] = {k: [] for k in variants}
    us: dict[str, list[float]] = {k: [] for k in variants}
    fb = dict.fromkeys(variants, 0)
    order = np.random.default_rng(0)
    for veh, mcfg, events in loops:
        mpcs = {}
        for k, (ov, fast) in variants.items():
            m = mpcs[k] = LateralMPC(veh, dataclasses.replace(mcfg, **ov))
            if m.dense is not None:
                m.dense.shift = fast
            else:
                m.qp = QPCalls(m.prob, fast=fast)
        names = list(mpcs)
        for ev in events:
            # each step through every variant in a random order (seeded): which variant
            # runs first, or after which other one (whose data left the caches), changes
            for j in order.permutation(len(names)):
                k = names[j]
                m = mpcs[k]
                if ev[0] == "reset":
                    m.reset()
                    continue
                c0 = time.thread_time()
                r = m.step(*ev[1], **ev[2])
                cpu[k].append(time.thread_time() - c0)
                its[k].append(r.iterations)
                us[k].append(r.u)
                fb[k] += not r.solved
    ref = np.asarray(us["osqp"])
    base = float(np.median(cpu["osqp"]))
    print(
        f"{len(ref)} MPC steps of {len(loops)} closed loops ({', '.join(args.loop_scenarios)}; "
        f"paper + mismatch, EKF, {args.seeds} seeds), replayed per variant in turn (load "
        f"average {os.getloadavg()[0]:.1f})"
    )
    print(
        f"{'variant':14s} {'cpu med ms':>10s} {'cpu p99':>8s} {'cpu max':>8s} {'x osqp':>7s} "
        f"{'it med':>6s} {'it p99':>6s} {'it max':>6s} {'fallback':>8s} {'max |du| rad':>12s}"
    )
    for k in variants:
        c = np.asarray(cpu[k]) * 1e3
        it = np.asarray(its[k])
        print(
            f"{k:14s} {np.median(c):10.4f} {np.percentile(c, 99):8.4f} {c.max():8.3f} "
            f"{np.median(c) / (1e3 * base):7.3f} {np.median(it):6.0f} "
            f"{np.percentile(it, 99):6.0f} {it.max():6d} {fb[k]:8d} "
            f"{np.abs(np.asarray(us[k]) - ref).max():12.2e}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--scenario", default="6m-bottom")
    ap.add_argument("--requests", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3, help="passes over the requests")
    ap.add_argument("--cache", default=None, help="reachable-set cache directory")
    ap.add_argument("--closed-loop", action="store_true", help="replay closed-loop MPC steps")
    ap.add_argument("--loop-scenarios", nargs="+", default=["7m-bottom", "6m-top"])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--variant", action="append", default=[], help="name=key:value,...")
    ap.add_argument(
        "--only", nargs="+", default=[], help="replay only these variants (and osqp, the base)"
    )
    args = ap.parse_args()
    if args.closed_loop:
        closed_loop(args)
        return
    reqs, scen = _requests(args.scenario, args.requests, cache=args.cache)
    print(f"{args.scenario}: {len(reqs)} requests x {args.repeat} passes per controller")
    rows = {}
    for name in [*controller_names(), "mpc (osqp)", "mpc (osqp api)"]:
        kind = name.split(" ")[0]
        cfg = ControllerConfig(**{**scen.controller.__dict__, "type": kind})
        if name != kind:
            cfg = dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, solver="osqp"))
        t0 = time.perf_counter()
        ctl = make_controller(kind, scen.vehicle, cfg)
        build = time.perf_counter() - t0
        if name == "mpc (osqp api)":
            ctl.mpc.qp = QPCalls(ctl.mpc.prob, fast=False)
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
