"""Disturbance profiles (bounds, seeding) and the plant's actuators."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reachpark.errors import ConfigError
from reachpark.simulation import DisturbanceConfig, Plant, PlantConfig, realise
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def test_named_profiles_and_bounds():
    mild = DisturbanceConfig.profile("mild")
    assert mild.steer_offset == pytest.approx(math.radians(0.5))
    assert mild.speed_scale == 0.03
    assert mild.lateral_rate == 0.02 and mild.heading_rate == 0.01
    assert mild.hold_time == 0.1 and mild.meas_xy == 0.0
    noisy = DisturbanceConfig.profile("noisy")
    assert noisy.meas_xy == 0.01 and noisy.meas_psi == pytest.approx(math.radians(0.2))
    assert DisturbanceConfig.profile("none").is_zero
    with pytest.raises(ConfigError, match="'mild', 'noisy', 'none'"):
        DisturbanceConfig.profile("storm")
    with pytest.raises(ConfigError, match="lateral_rate"):
        DisturbanceConfig(lateral_rate=-1.0)


def test_paper_is_a_deprecated_alias_of_mild(caplog):
    from reachpark.scenario import load_scenario

    with caplog.at_level("WARNING", logger="reachpark.simulation.config"):
        old = DisturbanceConfig.profile("paper")
    assert old == DisturbanceConfig.profile("mild") and old.name == "mild"
    assert "deprecated" in caplog.text and "'mild'" in caplog.text
    scen = load_scenario("7m-free", {"disturbance.profile": "paper"})
    assert scen.disturbance.name == "mild"  # outputs say the new name
    assert scen.to_dict()["disturbance"]["name"] == "mild"
    assert load_scenario("7m-free").disturbance.name == "mild"


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_realisation_within_bounds_and_held(seed):
    cfg = DisturbanceConfig.profile("noisy")
    r = realise(cfg, seed, 5000, 0.01)
    assert abs(r.steer_offset) <= cfg.steer_offset
    assert abs(r.speed_scale) <= cfg.speed_scale
    assert np.all(np.abs(r.lateral) <= cfg.lateral_rate)
    assert np.all(np.abs(r.heading) <= cfg.heading_rate)
    assert r.hold_steps == 10
    assert r.noise is not None
    assert np.all(np.abs(r.noise[:, :2]) <= cfg.meas_xy)
    assert np.all(np.abs(r.noise[:, 2]) <= cfg.meas_psi)
    # really random within the bounds (not all at one value)
    assert np.std(r.lateral) > 0.3 * cfg.lateral_rate / math.sqrt(3)


def test_same_seed_same_draw():
    cfg = DisturbanceConfig.profile("noisy")
    a, b = realise(cfg, 3, 1000, 0.01), realise(cfg, 3, 1000, 0.01)
    assert a.steer_offset == b.steer_offset
    assert np.array_equal(a.lateral, b.lateral) and np.array_equal(a.noise, b.noise)
    c = realise(cfg, 4, 1000, 0.01)
    assert not np.array_equal(a.lateral, c.lateral)


def _plant(dist: DisturbanceConfig | None = None, **pose) -> Plant:
    d = realise(dist or DisturbanceConfig(), 0, 10000, 0.01)
    return Plant(VEH, PlantConfig(), d, (0.0, 0.0, 0.0), **pose)


def test_steering_rate_and_angle_limits():
    car = _plant()
    steer = []
    for k in range(400):
        car.step(2.0 if k < 200 else -2.0, 0.0, 1)  # adversarial steps beyond the limit
        steer.append(car.steer)
    rate = np.abs(np.diff(steer)) / 0.01
    assert rate.max() <= VEH.max_steer_rate + 1e-9
    assert max(abs(s) for s in steer) <= VEH.max_steer + 1e-12
    assert steer[199] == pytest.approx(VEH.max_steer)


def test_steering_first_order_lag():
    car = _plant()
    for _ in range(100):
        car.step(0.01, 0.0, 1)  # small step: rate limit inactive
    assert car.steer == pytest.approx(0.01 * (1 - (1 - 0.01 / 0.1) ** 100), rel=1e-9)


def test_powertrain_is_remark1_and_gear_holds():
    car = _plant()
    tau, ts = VEH.powertrain_tau, 0.01
    a = 0.0
    for _ in range(50):
        car.step(0.0, 0.5, 1)
        a = (1 - ts / tau) * a + ts / tau * 0.5
    assert car.a == pytest.approx(a, rel=1e-12)
    car2 = _plant()
    for _ in range(50):
        car2.step(0.0, 5.0, 1)  # the demand is limited to max_accel
    assert car2.a <= VEH.max_accel + 1e-12
    # braking in forward gear stops the car, it does not roll backwards
    for _ in range(500):
        car.step(0.0, -1.0, 1)
    assert car.v == 0.0 and car.a == 0.0


def test_kinematics_eq2_without_disturbance():
    car = _plant()
    car.v = 1.0
    car.steer = 0.2
    x, y, psi = car.x, car.y, car.psi
    car.step(0.2, 0.0, 1)
    assert car.x == pytest.approx(x + 0.01 * math.cos(psi))
    assert car.y == pytest.approx(y + 0.01 * math.sin(psi))
    assert car.psi == pytest.approx(psi + 0.01 / VEH.wheelbase * math.tan(0.2))


def test_process_disturbance_only_while_moving():
    car = _plant(DisturbanceConfig.profile("paper"))
    for _ in range(300):
        car.step(0.0, 0.0, 1)
    assert (car.x, car.y, car.psi) == (0.0, 0.0, 0.0)
