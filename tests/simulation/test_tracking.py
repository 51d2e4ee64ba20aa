"""Closed-loop tracking on closed-form and synthetic parking paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic_paths import arc_path, parking_path, straight_path

from reachpark.control import ControllerConfig, FeedforwardConfig, MPCConfig
from reachpark.errors import ConfigError
from reachpark.simulation import LOG_COLUMNS, DisturbanceConfig, PlantConfig, track
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
NONE = DisturbanceConfig.profile("none")


def test_straight_reverse_without_disturbance_tracks_exactly():
    r = track(straight_path(5.0, -1, start=(5.0, 0.0, 0.0)), vehicle=VEH, disturbance=NONE)
    assert r.success and r.status == "parked"
    assert r.metrics["max_lat_m"] < 1e-6 and r.metrics["max_psi_rad"] < 1e-6
    assert r.metrics["gear_shifts"] == 0
    # the stopping law ends on the plan's end, to a plant step's travel at creep speed
    assert abs(r.metrics["final_long_m"]) <= (
        PlantConfig().ts * ControllerConfig().longitudinal.creep_speed
    )


@pytest.mark.parametrize("direction", [1, -1])
def test_arc_without_disturbance_tracks_closely(direction):
    path = arc_path(radius=6.0, angle=1.0, direction=direction)
    # the arc does not end at x = 0: its final (nu x) stage is its last sample only
    # (the law would stop the car at once, 6 m from the arc's end)
    r = track(
        path,
        vehicle=VEH,
        disturbance=NONE,
        initial_steer=math.atan(VEH.wheelbase / 6.0),
        local_start=len(path) - 1,
    )
    assert r.status == "parked", r.message
    assert r.metrics["duration_s"] > 5.0  # it drove the arc
    # the MPC weighs heading above lateral error (MPCConfig.q_psi), so the small
    # feedforward mismatch on the arc shows as lateral rather than heading error
    assert r.metrics["rmse_lat_m"] < 1.5e-3 and r.metrics["rmse_psi_rad"] < 1e-3
    assert r.metrics["max_lat_m"] < 3e-3


@pytest.mark.parametrize("direction", [1, -1])
def test_converges_from_initial_offset_forward_and_reverse(direction):
    x0 = 0.0 if direction > 0 else 8.0  # reverse: the final maneuver towards x = 0
    path = straight_path(8.0, direction, start=(x0, 0.0, 0.0))
    r = track(path, vehicle=VEH, disturbance=NONE, initial_pose=(x0, 0.15, -0.05 * direction))
    assert r.status == "parked"
    e = np.abs(r.log["e_lat"])
    assert e[0] == pytest.approx(0.15, abs=1e-9)
    assert np.all(e <= 0.15 + 0.02)  # no overshoot worth the name, no divergence
    # 15 cm removed to a few mm within 8 m (the heading-weighted MPC, and its lateral
    # weight falling with the speed at the end, converge deliberately gently)
    assert e[-1] < 0.006 and abs(r.log["e_psi"][-1]) < 0.005


def test_same_seed_is_bit_for_bit_and_seed_matters():
    path, ls = parking_path(1)
    kw = dict(
        vehicle=VEH,
        local_start=ls,
        disturbance=DisturbanceConfig.profile("noisy"),
        plant=PlantConfig(max_duration=15.0),
    )
    a, b = track(path, seed=5, **kw), track(path, seed=5, **kw)
    for k in LOG_COLUMNS:
        assert np.array_equal(a.log[k], b.log[k]), k
    c = track(path, seed=6, **kw)
    assert not np.array_equal(a.log["y"], c.log["y"])


def test_solver_failures_are_counted_and_the_run_goes_on():
    # OSQP stopped after 2 ADMM iterations fails on most steps
    cfg = ControllerConfig(mpc=MPCConfig(solver="osqp", max_iter=2, check_termination=1))
    r = track(
        straight_path(4.0, -1),
        vehicle=VEH,
        controller=cfg,
        disturbance=DisturbanceConfig.profile("paper"),
    )
    assert r.status == "parked"
    assert r.metrics["mpc_failures"] > 0
    assert r.stats["mpc_sources"]["mpc"] < r.stats["mpc_steps"]
    assert r.metrics["max_lat_m"] < 0.1


def test_steering_rate_never_above_limit_in_closed_loop():
    path, ls = parking_path(1)
    r = track(
        path,
        vehicle=VEH,
        local_start=ls,
        disturbance=DisturbanceConfig.profile("noisy"),
        plant=PlantConfig(max_duration=25.0),
    )
    assert r.metrics["max_steer_rate_rad_s"] <= VEH.max_steer_rate + 1e-9
    assert np.all(np.abs(r.log["steer"]) <= VEH.max_steer + 1e-12)


def test_standstill_steering_switch_changes_behaviour_at_the_cusp():
    path, ls = parking_path(1)
    # the synthetic path's steering jumps inside its segments: stop and steer there
    ff = FeedforwardConfig(standstill_jump=0.349)
    on = track(
        path,
        vehicle=VEH,
        local_start=ls,
        disturbance=NONE,
        controller=ControllerConfig(feedforward=ff),
    )
    off = track(
        path,
        vehicle=VEH,
        local_start=ls,
        disturbance=NONE,
        controller=ControllerConfig(standstill_steering=False, feedforward=ff),
    )
    assert on.status == off.status == "parked"
    assert on.metrics["gear_shifts"] == off.metrics["gear_shifts"] == 1
    # with the switch on the wheels turn at standstill (phase 2), else never
    ph_on, ph_off = on.log["phase"], off.log["phase"]
    assert np.any(ph_on == 2) and not np.any(ph_off == 2)
    st = on.log["steer"][ph_on == 2]
    assert np.ptp(st) > 0.1 and np.all(on.log["v"][ph_on == 2] == 0.0)
    # re-aligning the wheels at the cusp pays off in tracking accuracy
    assert on.metrics["max_psi_rad"] < off.metrics["max_psi_rad"]


def test_timeout_is_a_status_not_a_hang():
    path, ls = parking_path(1)
    r = track(path, vehicle=VEH, local_start=ls, plant=PlantConfig(max_duration=3.0))
    assert not r.success and r.status == "timeout"
    assert r.log["t"][-1] == pytest.approx(3.0)


def test_log_table_and_csv_rows_column_order():
    r = track(straight_path(2.0, -1), vehicle=VEH, disturbance=NONE)
    assert (
        tuple(r.log_table())
        == LOG_COLUMNS
        == (
            "t",
            "x",
            "y",
            "psi",
            "v",
            "steer",
            "steer_cmd",
            "direction",
            "x_ref",
            "y_ref",
            "psi_ref",
            "e_lat",
            "e_psi",
        )
    )
    rows = r.to_csv_rows()
    assert tuple(rows[0]) == LOG_COLUMNS
    assert len(rows) == len(r.log["t"]) + 1 and len(rows[1]) == len(LOG_COLUMNS)
    assert {"stage", "segment"} <= set(r.log)


def test_collision_check_and_invalid_arguments():
    path = straight_path(2.0, -1)
    r = track(
        path, vehicle=VEH, disturbance=NONE, collision_check=lambda p: np.asarray(p)[:, 0] > 4.5
    )
    assert r.status == "collision" and r.metrics["collision_free"] is False
    r = track(path, vehicle=VEH, disturbance=NONE, collision_check=lambda p: np.ones(len(p), bool))
    assert r.success and r.metrics["collision_free"] is True
    with pytest.raises(ConfigError, match=r"MPCConfig\.dt"):
        track(path, vehicle=VEH, controller=ControllerConfig(mpc=MPCConfig(dt=0.033)))
    with pytest.raises(ConfigError, match="local_start"):
        track(path, vehicle=VEH, local_start=10_000)


@pytest.mark.slow
# unsmoothed paths with curvature jumps driven through: with the feedforward's rate
# margin 0.5 (for smoothed plans) the 1-cusp path measured 0.0099 m / 0.0055 rad
# (0.0082 m / 0.0048 rad with 0.7)
@pytest.mark.parametrize(("n_cusps", "lat", "psi"), [(1, 0.011, 0.006), (3, 0.03, 0.007)])
def test_synthetic_parking_paths_with_paper_disturbances(n_cusps, lat, psi):
    path, ls = parking_path(n_cusps)
    r = track(path, vehicle=VEH, local_start=ls, seed=0)
    m = r.metrics
    assert r.status == "parked"
    assert m["gear_shifts"] == n_cusps
    assert m["rmse_lat_m"] <= lat and m["rmse_psi_rad"] <= psi
    assert m["max_lat_m"] < 0.10
    assert abs(m["final_long_m"]) < 0.05 and abs(m["final_lat_m"]) < 0.05
    assert abs(m["final_psi_rad"]) < 0.01
    assert m["max_steer_rate_rad_s"] <= VEH.max_steer_rate + 1e-9


def test_trajectory_file_columns_are_the_loop_log_columns():
    # io spells the columns out to stay light; they must be the loop's log columns
    from reachpark.io import TRAJECTORY_COLUMNS
    from reachpark.simulation.tracking import LOG_COLUMNS

    assert TRAJECTORY_COLUMNS == LOG_COLUMNS
