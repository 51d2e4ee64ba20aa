"""Steering dead time in the controllers: the predicted state and the closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from synthetic_paths import parking_path

from reachpark.control import ControllerConfig
from reachpark.simulation import DisturbanceConfig, track
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def _run(ctl: str, nominal: float, true: float) -> dict:
    path, ls = parking_path(1, VEH)
    cfg = ControllerConfig(type=ctl)
    # told the dead time (or told none) and not identifying it online: the
    # identification has its own tests below
    cfg = dataclasses.replace(
        cfg,
        mpc=dataclasses.replace(cfg.mpc, steer_dead_time=nominal, identify_dead_time=False),
        lqr=dataclasses.replace(cfg.lqr, steer_dead_time=nominal),
    )
    dist = DisturbanceConfig(steer_dead_time=true, name="late")
    r = track(path, vehicle=VEH, controller=cfg, disturbance=dist, local_start=ls)
    assert r.success, r.message
    return r.metrics


@pytest.mark.slow
@pytest.mark.parametrize("ctl", ["mpc", "lqr"])
def test_knowing_the_dead_time_reduces_the_tracking_error(ctl):
    # a 120 ms dead time (2.4 control steps; no other disturbance): the controller that
    # predicts over it tracks as if there were none, the one that does not keeps twice
    # the lateral error (measured with the MPC: 0.9 / 1.9 mm RMS, 1.9 / 4.8 mm max);
    # at 80 ms the smoothed references leave little for the feedback, and both track
    blind = _run(ctl, 0.0, 0.12)
    aware = _run(ctl, 0.12, 0.12)
    none = _run(ctl, 0.0, 0.0)
    assert aware["rmse_lat_m"] < 0.6 * blind["rmse_lat_m"]
    assert aware["max_lat_m"] < 0.5 * blind["max_lat_m"]
    assert aware["rmse_lat_m"] < 1.1 * none["rmse_lat_m"]
    assert aware["rmse_psi_rad"] < 1.1 * none["rmse_psi_rad"]
    # 150 ms: the controller that ignores it diverges (lateral error 1 m); the one that
    # knows it still tracks as if there were none
    path, ls = parking_path(1, VEH)
    cfg = ControllerConfig(type=ctl)
    cfg = dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, identify_dead_time=False))
    r = track(
        path,
        vehicle=VEH,
        controller=cfg,
        disturbance=DisturbanceConfig(steer_dead_time=0.15, name="late"),
        local_start=ls,
    )
    assert r.status == "diverged"
    late = _run(ctl, 0.15, 0.15)
    assert late["rmse_lat_m"] < 1.1 * none["rmse_lat_m"]
    assert late["rmse_psi_rad"] < 1.1 * none["rmse_psi_rad"]


def test_zero_dead_time_leaves_the_run_unchanged():
    a = _run("mpc", 0.0, 0.0)
    path, ls = parking_path(1, VEH)
    b = track(
        path,
        vehicle=VEH,
        controller=ControllerConfig(),
        disturbance=DisturbanceConfig(name="late"),
        local_start=ls,
    ).metrics
    assert a["rmse_lat_m"] == b["rmse_lat_m"] and a["rmse_psi_rad"] == b["rmse_psi_rad"]


# ------------------------------------------------------------ a dead time nobody measured
def _identify(true_d: float, seed: int = 0, initial: float = 0.0) -> list[float]:
    """Identifier fed by the plant's own actuator (dead steps, lag, rate limit) under a
    random command held for 50 ms; the estimates after every controller sample."""
    from reachpark.control.delay import DeadTimeIdentifier, DeadTimePredictor
    from reachpark.simulation import Plant, PlantConfig, realise

    d = realise(DisturbanceConfig(steer_dead_time=true_d), 0, 2000, 0.01)
    car = Plant(VEH, PlantConfig(), d, (0.0, 0.0, 0.0))
    pred = DeadTimePredictor(0.0, 0.05, VEH.wheelbase, VEH.steer_time_constant, 1.0, 0.15)
    ident = DeadTimeIdentifier(0.15, VEH.steer_time_constant, VEH.max_steer_rate, initial)
    rng = np.random.default_rng(seed)
    u, est = 0.0, []
    for k in range(400):
        if k % 5 == 0:
            t = k * 0.01
            est.append(ident.observe(t, car.steer, pred.command_at))
            u = float(rng.uniform(-0.3, 0.3))
            pred.record(t, u)
        car.step(u, 0.0, 1)
    return est


@pytest.mark.parametrize("true_d", [0.0, 0.03, 0.06, 0.1, 0.12])
def test_identifier_finds_the_dead_time(true_d):
    est = _identify(true_d)
    assert est[-1] == pytest.approx(true_d, abs=1e-9)
    assert est[20] == pytest.approx(true_d, abs=1e-9)  # within a second


def test_identifier_keeps_its_prior_without_excitation():
    from reachpark.control.delay import DeadTimeIdentifier

    ident = DeadTimeIdentifier(0.15, 0.1, 1.0, initial=0.05)
    for k in range(50):
        assert ident.observe(0.05 * k, 0.02, lambda t: 0.02) == 0.05


@pytest.mark.slow
def test_unknown_dead_time_costs_at_most_half_again_the_known_one():
    # the target: an unknown 0.1 s costs <= 1.5x the RMSE of the known-delay
    # case (controller told nothing; it identifies the delay from its steering)
    path, ls = parking_path(1, VEH)
    runs = {}
    for name, nominal, ident in (("unknown", 0.0, True), ("known", 0.1, False)):
        cfg = ControllerConfig()
        cfg = dataclasses.replace(
            cfg,
            mpc=dataclasses.replace(cfg.mpc, steer_dead_time=nominal, identify_dead_time=ident),
        )
        dist = DisturbanceConfig(**{**DisturbanceConfig.profile("paper").to_dict(),
                                    "steer_dead_time": 0.1})  # fmt: skip
        r = track(path, vehicle=VEH, controller=cfg, disturbance=dist, local_start=ls)
        assert r.success, r.message
        runs[name] = r.metrics
    u, k = runs["unknown"], runs["known"]
    assert u["rmse_lat_m"] <= 1.5 * k["rmse_lat_m"]
    assert u["rmse_psi_rad"] <= 1.5 * k["rmse_psi_rad"]
