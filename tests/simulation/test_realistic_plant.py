"""The true car is not the model: actuator errors, sensors, profiles, the stepper."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from synthetic_paths import parking_path, straight_path

from reachpark.control import ControllerConfig
from reachpark.control.lateral import LateralCommand
from reachpark.errors import ConfigError
from reachpark.simulation import (
    DisturbanceConfig,
    Plant,
    PlantConfig,
    Sensors,
    TrackingLoop,
    TrackingStatus,
    realise,
    track,
)
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
TS = 0.01


def _car(dist: DisturbanceConfig, vehicle: VehicleParams = VEH, steer: float = 0.0) -> Plant:
    return Plant(vehicle, PlantConfig(), realise(dist, 0, 5000, TS), (0.0, 0.0, 0.0), steer)


def test_steering_dead_time_delays_the_command_by_whole_steps():
    ref, late = _car(DisturbanceConfig()), _car(DisturbanceConfig(steer_dead_time=0.06))
    a, b = [], []
    for _ in range(60):
        ref.step(0.1, 0.0, 1)
        late.step(0.1, 0.0, 1)
        a.append(ref.steer)
        b.append(late.steer)
    assert b[:6] == [0.0] * 6
    assert b[6:] == a[:-6]


def test_backlash_is_a_dead_band_on_reversal():
    play = math.radians(0.5)
    car = _car(DisturbanceConfig(backlash=play))
    for _ in range(100):
        car.step(0.1, 0.0, 1)
    assert car.wheel == pytest.approx(car.steer - play / 2)
    top = car.steer
    for _ in range(3):  # reverse by less than the play: the wheels do not move
        car.step(top - 0.5 * play, 0.0, 1)
    assert car.wheel == pytest.approx(top - play / 2)


def test_steering_gain_wheelbase_and_offset_in_the_yaw_rate():
    d = DisturbanceConfig(wheelbase_error=0.03, steer_gain_error=-0.05, steer_gain_speed=0.02)
    car = _car(d, steer=0.2)
    car.v = 0.5
    car.step(0.2, 0.0, 1)
    gain = 1.0 - 0.05 + 0.02 * 0.5
    expected = TS * 0.5 * math.tan(gain * 0.2) / (VEH.wheelbase * 1.03)
    assert car.psi == pytest.approx(expected, rel=1e-12)


def test_plant_vehicle_is_the_true_car():
    slow = dataclasses.replace(VEH, max_steer_rate=0.2, steer_time_constant=0.05)
    car = _car(DisturbanceConfig(), vehicle=slow)
    for _ in range(50):
        car.step(0.5, 0.0, 1)
    assert car.steer == pytest.approx(0.2 * 0.5, rel=1e-9)
    with pytest.raises(ConfigError, match=r"PlantConfig\.vehicle"):
        PlantConfig(vehicle={"wheelbase": 2.7})


def test_wheel_ticks_quantise_the_odometry_but_not_the_distance():
    d = realise(DisturbanceConfig(odometry_resolution=0.02, odometry_window=0.1), 0, 600, TS)
    car = Plant(VEH, PlantConfig(), d, (0.0, 0.0, 0.0))
    sen = Sensors(d, TS)
    dist = 0.0
    speeds = []
    for _ in range(500):
        v, _, ds = sen.odometry(car)
        dist += ds
        speeds.append(v)
        assert abs(dist - car.odo) < 0.02  # within the tick the edges say
        car.step(0.0, 0.0, 1)
        car.v = 0.37
    # the M/T speed of a constant speed is exact once two edges have passed
    assert np.allclose(speeds[20:], 0.37, rtol=1e-9)
    assert sen.standstill_dwell == 0.5


def test_pose_fixes_rate_latency_noise_and_bias():
    cfg = DisturbanceConfig(
        pose_rate=20.0,
        pose_latency=0.05,
        pose_std_xy=0.02,
        pose_bias_xy=0.05,
        pose_bias_time=5.0,
    )
    d = realise(cfg, 1, 20000, TS)
    assert (d.pose_every, d.pose_latency_steps) == (5, 5)
    err = d.noise
    # bias: slowly varying (lag-1 correlation near exp(-ts / T)), stationary std 5 cm
    white = realise(dataclasses.replace(cfg, pose_bias_xy=0.0), 1, 20000, TS).noise
    bias = err - white
    assert np.std(white[:, 0]) == pytest.approx(0.02, rel=0.05)
    assert 0.02 < np.std(bias[:, 0]) < 0.1
    assert np.corrcoef(bias[:-1, 0], bias[1:, 0])[0, 1] > 0.99
    # the Gaussian stream is independent of the original draws
    base = realise(DisturbanceConfig.profile("paper"), 1, 2000, TS)
    more = realise(
        dataclasses.replace(DisturbanceConfig.profile("paper"), **_sensor()), 1, 2000, TS
    )
    assert np.array_equal(base.lateral, more.lateral) and base.steer_offset == more.steer_offset


def _sensor():
    return {"pose_std_xy": 0.02, "pose_rate": 20.0}


def test_profiles_and_scale():
    harsh, mis = DisturbanceConfig.profile("harsh"), DisturbanceConfig.profile("mismatch")
    assert harsh.steer_offset == pytest.approx(math.radians(1.5)) and harsh.hold_time == 0.2
    assert (harsh.pose_rate, harsh.pose_latency, harsh.pose_std_xy) == (20.0, 0.05, 0.02)
    assert mis.wheelbase_error == 0.03 and mis.steer_gain_error == -0.05
    assert mis.steer_dead_time == 0.06 and mis.backlash == pytest.approx(math.radians(0.5))
    assert not harsh.is_zero and DisturbanceConfig.profile("none").is_zero
    # scale multiplies the random bounds, exactly, and not the plant errors
    a = realise(DisturbanceConfig.profile("mismatch"), 4, 1000, TS)
    b = realise(DisturbanceConfig.profile("mismatch", scale=3.0), 4, 1000, TS)
    assert b.steer_offset == pytest.approx(3.0 * a.steer_offset, rel=1e-12)
    assert np.allclose(b.heading, 3.0 * a.heading, rtol=1e-12)
    assert np.allclose(b.noise, 3.0 * a.noise, rtol=1e-12)
    assert (b.dead_steps, b.backlash, b.wheelbase_scale) == (a.dead_steps, a.backlash, 1.03)
    with pytest.raises(ConfigError, match="'harsh', 'mismatch'"):
        DisturbanceConfig.profile("storm")
    with pytest.raises(ConfigError, match="scale"):
        DisturbanceConfig.profile("harsh", scale=10.0)  # speed scale error 100 %
    with pytest.raises(ConfigError, match="steer_dead_time"):
        DisturbanceConfig(steer_dead_time=-0.1)


def test_scenario_keys_reach_the_run():
    import reachpark

    sc = reachpark.load_scenario("7m-bottom").with_overrides(
        {
            "disturbance.profile": "mismatch",
            "disturbance.scale": 2.0,
            "controller.estimator": "ekf",
            "plant.ekf.pose_std_xy": 0.03,
            "plant.vehicle": {"wheelbase": 2.7, "max_steer_rate": 0.4},
        }
    )
    assert sc.disturbance.name == "mismatch" and sc.disturbance.scale == 2.0
    assert sc.controller.estimator == "ekf" and sc.plant.ekf.pose_std_xy == 0.03
    assert sc.plant.vehicle.wheelbase == 2.7
    d = sc.to_dict()
    assert d["plant"]["vehicle"]["max_steer_rate"] == 0.4 and d["disturbance"]["scale"] == 2.0
    with pytest.raises(ConfigError, match="estimator"):
        ControllerConfig(estimator="ukf")


def test_stepper_equals_track_and_guards_its_use():
    path, ls = parking_path(1, VEH)
    dist = DisturbanceConfig.profile("mismatch")
    cfg = ControllerConfig(estimator="ekf")
    r = track(path, vehicle=VEH, controller=cfg, disturbance=dist, seed=2, local_start=ls)
    loop = TrackingLoop(path, vehicle=VEH, controller=cfg, disturbance=dist, seed=2, local_start=ls)
    with pytest.raises(RuntimeError, match="not ended"):
        loop.result()
    n = 0
    while loop.running:
        loop.step()
        n += 1
    with pytest.raises(RuntimeError, match="ended"):
        loop.step()
    r2 = loop.result()
    assert n == len(r.log["t"]) and np.array_equal(r.log["x"], r2.log["x"])
    assert r.status == TrackingStatus.PARKED and json.dumps(r.status) == '"parked"'
    assert r.stats["estimator"] == "ekf" and r.stats["estimator_fixes"] > 0
    # the estimator is what the controller acted on: far better than the raw fixes
    raw_cfg = ControllerConfig(estimator="none")
    raw = track(path, vehicle=VEH, controller=raw_cfg, disturbance=dist, seed=2, local_start=ls)
    # the default, "auto", picks the EKF for these sparse, late fixes
    auto = track(path, vehicle=VEH, disturbance=dist, seed=2, local_start=ls)
    assert auto.stats["estimator"] == "ekf" and np.array_equal(auto.log["x"], r.log["x"])
    assert r.metrics["pose_error_rms_xy_m"] < 0.5 * raw.metrics["pose_error_rms_xy_m"]


def test_plugged_controller_and_estimator():
    class Straight:
        dt, horizon = 0.05, 3

        def __init__(self):
            self.requests = []

        def reset(self):
            pass

        def command(self, req):
            self.requests.append(req)
            return LateralCommand(steer=0.0, source="straight", solved=False, solve_ms=0.1)

    class Truth:
        """An oracle estimator: the loop hands it the fixes; it reads the car."""

        def __init__(self):
            self.car = None

        def update(self, k, odometry, fix):
            return (loop.car.x, loop.car.y, loop.car.psi)

    path = straight_path(2.0, -1)
    ctl = Straight()
    loop = TrackingLoop(
        path,
        vehicle=VEH,
        disturbance=DisturbanceConfig.profile("harsh"),
        lateral=ctl,
        estimator=Truth(),
    )
    r = loop.run().result()
    assert r.stats["mpc_sources"]["straight"] == len(ctl.requests) > 0
    assert r.metrics["mpc_failures"] == len(ctl.requests)
    assert r.metrics["pose_error_rms_xy_m"] == 0.0
    p = ctl.requests[0].preview
    assert p.s.shape == (4,) and p.v.shape == (3,) and np.all(p.v <= 0)


@pytest.mark.slow
def test_curvature_reserve_example_keeps_a_mismatched_car_off_the_obstacles():
    """examples/curvature_reserve.toml plans within 0.85 of the steering limit, and the
    "mismatch" car (5 % less steering gain, 3 % longer wheelbase, 60 ms dead time) parks
    without collision on seeds where it collides with a plan without any reserve (every
    stage at 0.9 of the steering limit, the clothoid stage's default before its own
    reserve)."""
    import tomllib
    from pathlib import Path

    import reachpark
    from reachpark.config import flatten

    frag = Path(__file__).resolve().parents[2] / "examples" / "curvature_reserve.toml"
    over = flatten(tomllib.loads(frag.read_text(encoding="utf-8")))
    base = reachpark.load_scenario("7m-bottom").with_overrides(
        {
            "controller.estimator": "ekf",
            "controller.mpc.steer_dead_time": 0.06,
            "planner.clothoid.steer_fraction": 0.9,
        }
    )
    reserve = base.with_overrides(over)
    plan = reachpark.plan(reserve)
    assert plan.success and plan.gear_shifts == 1
    veh = reserve.vehicle
    assert np.abs(plan.path.kappa).max() <= math.tan(0.95 * veh.max_steer) / veh.wheelbase
    default_plan = reachpark.plan(base)
    # the plan without a reserve tracked blindly (no lot watch): it collides on 2 and 3
    blind = base.with_overrides({"simulation.monitor.watch_lot": False})
    collided = 0
    for seed in (1, 2, 3):
        d = reachpark.simulate(blind, seed=seed, disturbance="mismatch", plan=default_plan)
        r = reachpark.simulate(reserve, seed=seed, disturbance="mismatch", plan=plan)
        collided += not d.metrics["collision_free"]
        assert r.success and r.metrics["collision_free"], (seed, r.message)
        assert r.metrics["max_lat_m"] < 0.1
    assert collided == 2  # the default plan leaves the feedback too little there


@pytest.mark.slow
def test_collision_before_a_blocked_stop_is_a_collision():
    """7m-bottom, "mismatch", seed 3, planned without the final stage's curvature
    reserve (the clothoid stage at 0.9 of the steering limit), with the lot watch: the
    watch stops the car when its predicted clearance falls below the margin, but the
    car has touched the slot wall by then, and no plan leads on from there. The run is
    a collision, not "blocked" (a collision overrides every ending but a failed
    controller's)."""
    import reachpark

    base = reachpark.load_scenario("7m-bottom").with_overrides(
        {
            "controller.estimator": "ekf",
            "controller.mpc.steer_dead_time": 0.06,
            "planner.clothoid.steer_fraction": 0.9,
        }
    )
    r = reachpark.simulate(base, seed=3, disturbance="mismatch")
    assert not r.metrics["collision_free"]
    assert r.metrics["stops_for_lot"] >= 1
    assert r.status == "collision" and not r.success
    assert "not collision-free" in r.message and "blocked" in r.message
