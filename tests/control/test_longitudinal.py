"""Speed profiles, the paper's final speed law and the speed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.control import (
    FeedforwardConfig,
    LongitudinalConfig,
    SpeedController,
    final_speed_law,
    speed_profile,
)
from reachpark.control.longitudinal import StopApproach, braking_distance
from reachpark.simulation.disturbance import DisturbanceConfig, realise
from reachpark.simulation.plant import Plant, PlantConfig
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def test_profile_limits_and_standstill_at_ends():
    ff = FeedforwardConfig()
    s = np.linspace(0.0, 10.0, 401)
    prof = speed_profile(s, np.zeros_like(s), VEH, ff)
    assert prof.v[0] == 0.0 and prof.v[-1] == 0.0
    assert np.all(prof.v <= ff.speed_margin * VEH.max_speed + 1e-12)
    # acceleration bound: v dv/ds <= a
    a = np.diff(prof.v**2) / (2 * np.diff(s))
    assert np.all(np.abs(a) <= ff.accel_margin * VEH.max_accel + 1e-9)
    assert prof.t[-1] > 10.0  # slower than the speed limit on average
    assert np.all(np.diff(prof.t) > 0)


def test_profile_slows_at_a_steering_jump():
    ff = FeedforwardConfig()
    s = np.linspace(0.0, 10.0, 401)
    d = np.where(s < 5.0, 0.0, 0.5)
    prof = speed_profile(s, d, VEH, ff)
    i = np.argmin(np.abs(s - 5.0))
    budget = 4 * VEH.wheelbase * ff.rate_margin * VEH.max_steer_rate * ff.jump_heading_error
    assert prof.v[i] <= budget / 0.5**2 + 1e-9
    assert prof.v[i] < 0.5 * prof.v.max()


def test_final_law_nu_x_with_limit():
    assert final_speed_law(0.5, 1.0, 1.0) == -0.5
    assert final_speed_law(5.0, 1.0, 1.0) == -1.0
    assert final_speed_law(-0.1, 1.0, 1.0) == 0.0


def test_profile_final_stage_follows_nu_x():
    ff = FeedforwardConfig()
    s = np.linspace(0.0, 6.0, 301)
    x = 6.0 - s
    prof = speed_profile(s, np.zeros_like(s), VEH, ff, x=x, nu=0.5, local_from=0.0)
    assert np.all(prof.v_cap <= 0.5 * np.maximum(x, 0) + 1e-12)


def test_speed_loop_tracks_through_powertrain_lag():
    ts = 0.01
    lon = LongitudinalConfig()
    car = Plant(VEH, PlantConfig(ts=ts), realise(DisturbanceConfig(), 0, 2000, ts), (0, 0, 0))
    pid = SpeedController(lon, VEH, ts)
    for _ in range(800):
        car.step(0.0, pid.command(0.5, car.v), 1)
    assert math.isclose(car.v, 0.5, abs_tol=0.01)
    # reverse
    for _ in range(300):
        car.step(0.0, pid.command(0.0, car.v), 1)
    assert car.v == 0.0
    pid.reset()
    for _ in range(800):
        car.step(0.0, pid.command(-0.3, car.v), -1)
    assert math.isclose(car.v, -0.3, abs_tol=0.01)


def test_acceleration_feedforward_and_feedback_follow_a_ramp():
    """A demand ramping at 0.45 m/s^2 from standstill with its acceleration fed forward:
    after the powertrain lag the car follows it closely, and better than without the
    acceleration feedback."""
    ts, acc = 0.01, 0.45

    def worst_error(lon):
        car = Plant(VEH, PlantConfig(ts=ts), realise(DisturbanceConfig(), 0, 500, ts), (0, 0, 0))
        pid = SpeedController(lon, VEH, ts)
        err = []
        for k in range(150):
            car.step(0.0, pid.command(acc * k * ts, car.v, acc, acc), 1)
            err.append(abs(acc * (k + 1) * ts - car.v))
        return max(err[100:])

    with_ka = worst_error(LongitudinalConfig())
    assert with_ka < 0.01
    assert with_ka < worst_error(LongitudinalConfig(ka=0.0, kp=1.5))


def test_standstill_demand_brakes_to_exactly_zero():
    ts = 0.01
    car = Plant(VEH, PlantConfig(ts=ts), realise(DisturbanceConfig(), 0, 500, ts), (0, 0, 0))
    pid = SpeedController(LongitudinalConfig(), VEH, ts)
    for _ in range(300):
        car.step(0.0, pid.command(0.4, car.v), 1)
    assert pid.command(0.0, car.v) == -VEH.max_accel
    for _ in range(200):
        car.step(0.0, pid.command(0.0, car.v), 1)
    assert car.v == 0.0 and pid.command(0.0, car.v) == 0.0


# ---------------------------------------------------------------- the final stop
def _brake_closed_form(v: float, a_brake: float, tau: float) -> float:
    """Continuous braking distance through a first-order lag from a steady speed:
    ``a(t) = -A (1 - exp(-t / tau))``; the stop time by bisection, then the distance."""

    def speed(t):
        return v - a_brake * (t - tau * (1.0 - math.exp(-t / tau)))

    lo, hi = 0.0, v / a_brake + 2.0 * tau
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if speed(mid) > 0.0 else (lo, mid)
    t = lo
    return v * t - a_brake * (t * t / 2.0 - tau * t + tau * tau * (1.0 - math.exp(-t / tau)))


@pytest.mark.parametrize("v", [0.05, 0.16, 0.8])
def test_braking_distance_against_the_closed_form(v):
    # no lag: v^2 / (2 a) plus the discretisation's 1.5 v ts (as in the plant, the
    # acceleration acts on the speed one step after the demand: two steps at full v)
    assert braking_distance(v, 0.0, 1.0, 0.0, 1e-4) == pytest.approx(
        v * v / 2.0 + 1.5e-4 * v, abs=1e-9
    )
    # the lag: the continuous stop through the first-order lag, to the step's travel
    assert braking_distance(v, 0.0, 1.0, 0.3, 1e-4) == pytest.approx(
        _brake_closed_form(v, 1.0, 0.3), abs=1e-4 * v
    )


@pytest.mark.parametrize(("v", "a", "gear"), [(0.08, 0.0, -1), (0.3, -0.2, 1), (0.12, 0.3, -1)])
def test_braking_distance_is_what_the_plant_rolls(v, a, gear):
    """The plant braking with the full demand from speed v and acceleration a (in its
    gear) rolls the predicted distance, to rounding."""
    ts = 0.01
    car = Plant(
        VEH, PlantConfig(ts=ts), realise(DisturbanceConfig.profile("none"), 0, 500, ts), (0, 0, 0)
    )
    car.v, car.a = gear * v, gear * a
    odo0 = car.odo
    for _ in range(300):
        car.step(0.0, -gear * VEH.max_accel, gear)
    assert car.v == 0.0
    assert abs(car.odo - odo0) == pytest.approx(
        braking_distance(v, a, VEH.max_accel, VEH.powertrain_tau, ts), abs=1e-12
    )


@settings(max_examples=60, deadline=None)
@given(
    v=st.floats(0.0, 1.5),
    dv=st.floats(1e-3, 0.5),
    a=st.floats(-1.0, 1.0),
    tau=st.floats(0.0, 0.6),
)
def test_braking_distance_grows_with_speed_and_acceleration(v, dv, a, tau):
    d = braking_distance(v, a, 1.0, tau, 0.01)
    assert d >= 0.0
    assert braking_distance(v + dv, a, 1.0, tau, 0.01) >= d
    assert braking_distance(v, min(a + 0.1, 1.0), 1.0, tau, 0.01) >= d - 1e-15
    # never less than without the lag from a car not speeding up
    if a <= 0.0:
        assert d <= braking_distance(v, 0.0, 1.0, tau, 0.01) + 1e-15


def test_speed_loop_models_the_powertrain_acceleration():
    """SpeedController.accel is the plant's acceleration before each command acts."""
    ts = 0.01
    car = Plant(
        VEH, PlantConfig(ts=ts), realise(DisturbanceConfig.profile("none"), 0, 900, ts), (0, 0, 0)
    )
    pid = SpeedController(LongitudinalConfig(), VEH, ts)
    worst = 0.0
    for k in range(600):
        a_cmd = pid.command(0.4 if k < 300 else 0.1, car.v)
        worst = max(worst, abs(pid.accel - car.a))
        car.step(0.0, a_cmd, 1)
    assert car.v > 0.05 and worst < 1e-12
    pid.reset()
    assert pid.accel == 0.0


def test_stop_approach_waits_for_its_window_then_creeps():
    lon = LongitudinalConfig()
    stop = StopApproach(lon, VEH, 0.01)
    assert stop.creep == lon.creep_speed  # exact odometry
    assert StopApproach(lon, VEH, 0.01, 0.04).creep == pytest.approx(4.0 * 0.04)
    stop.advance(0.01)
    assert stop.locate(lon.approach_distance + 0.1) == math.inf
    assert not stop.active and not stop.must_brake(0.5, 0.0)
    assert stop.demand(0.01) == 0.01
    stop.advance(0.01)
    d = stop.locate(0.3)
    assert stop.active and d == pytest.approx(0.3)
    assert stop.demand(0.01) == lon.creep_speed and stop.demand(0.4) == 0.4
    # the wheel distance counts the distance to go down; a reading moves the stop
    # point only by its share of the mean
    stop.advance(0.1)
    assert stop.d_go == pytest.approx(0.2)
    assert stop.locate(0.5) == pytest.approx((0.32 + 0.62) / 2 - 0.12)
    stop.advance(1.0)
    stop.locate(0.0)
    assert stop.d_go <= 0.0 and stop.must_brake(0.0, 0.0)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    v=st.floats(0.05, 0.3),
    noise=st.floats(0.0, 0.02),
)
def test_stop_approach_brakes_on_the_stop_point_through_noisy_estimates(seed, v, noise):
    """A car at steady speed v driving at a stop point 0.4 m ahead, the pose estimate's
    distance to go with zero-mean noise: braking where must_brake says, it stops
    within the noise's share of the mean plus one step's travel of the point."""
    ts = 0.01
    rng = np.random.default_rng(seed)
    stop = StopApproach(LongitudinalConfig(), VEH, ts)
    d_true = 0.4
    n = 0
    while not stop.must_brake(v, 0.0):
        e = noise * float(rng.uniform(-1.0, 1.0))
        stop.advance(ts * v if n else 0.0)
        stop.locate(d_true + e)
        if stop.must_brake(v, 0.0):
            break
        d_true -= ts * v
        n += 1
    rolled = braking_distance(v, 0.0, VEH.max_accel, VEH.powertrain_tau, ts)
    # the mean of n uniform errors: well within 4 standard deviations
    bound = 4.0 * noise / math.sqrt(3.0 * max(n, 1)) + ts * v + 1e-9
    assert abs(d_true - rolled) <= bound
