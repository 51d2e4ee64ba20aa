"""Steering dead time in the controllers: the predicted state and the closed loop."""

from __future__ import annotations

import dataclasses

import pytest
from synthetic_paths import parking_path

from reachpark.control import ControllerConfig
from reachpark.simulation import DisturbanceConfig, track
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def _run(ctl: str, nominal: float, true: float) -> dict:
    path, ls = parking_path(1, VEH)
    cfg = ControllerConfig(type=ctl)
    cfg = dataclasses.replace(
        cfg,
        mpc=dataclasses.replace(cfg.mpc, steer_dead_time=nominal),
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
