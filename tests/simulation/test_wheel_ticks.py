"""Wheel speed and distance from encoder ticks (M/T method, standstill, the cell)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic_paths import parking_path

from reachpark.control import ControllerConfig
from reachpark.simulation import DisturbanceConfig, track
from reachpark.simulation.wheel_ticks import TickOdometry, WheelObserver
from reachpark.vehicle import VehicleParams

TS = 0.01
VEH = VehicleParams()


def _drive(res, speeds, window=0.05, timeout=0.5):
    """Feed the odometer a wheel travel integrated from per-step speeds."""
    odo = TickOdometry(res, window=window, timeout=timeout, ts=TS)
    s, out = 0.0, []
    for v in speeds:
        out.append((s, *odo.update(s)))
        s += TS * v
    return np.array(out)  # true distance, speed, distance estimate


@pytest.mark.parametrize("res", [0.02, 0.04])
@pytest.mark.parametrize("v", [0.1, 0.3, 1.0, -0.1, -1.0])  # periods below the timeout
def test_constant_speed_is_measured_exactly_after_two_edges(res, v):
    a = _drive(res, [v] * 3000)
    t_two = 2 * res / abs(v) + 2 * TS  # the second edge has passed
    k = math.ceil(t_two / TS)
    assert np.allclose(a[k:, 1], v, rtol=1e-6)
    assert np.all(a[: math.floor(res / abs(v) / TS), 1] == 0.0)  # no edge yet: 0


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from([0.02, 0.04]),
    st.lists(st.floats(-1.2, 1.2), min_size=5, max_size=40),
)
def test_distance_estimate_stays_in_the_cell_of_the_edges(res, knots):
    # a smooth random speed profile (with reversals): the estimate is never more than
    # one tick from the truth, and exactly in the cell the tick count says
    v = np.interp(np.arange(2000), np.linspace(0, 1999, len(knots)), knots)
    a = _drive(res, v)
    err = a[:, 2] - a[:, 0]
    assert np.max(np.abs(err)) < res + 1e-12


def test_slowing_wheel_reads_at_most_one_tick_over_the_time_since_the_edge():
    # 0.2 m/s, then the wheel stops: the reading falls as res / (time since the edge),
    # and is 0 after the timeout
    res = 0.02
    a = _drive(res, [0.2] * 95 + [0.0] * 105, timeout=0.5)  # stops at 0.19 m
    t_edge = 0.9  # the last edge, at 0.18 m, at t = 0.9 s
    for k in (110, 120, 135):
        since = k * TS - t_edge
        assert a[k, 1] == pytest.approx(min(0.2, res / since), rel=1e-6)
    assert np.all(a[145:, 1] == 0.0)


@pytest.mark.parametrize("res", [0.02, 0.04])
def test_a_wheel_at_rest_reads_the_middle_of_its_cell(res):
    """Creeping at 8 cm/s, braked to a stop at every phase of a tick cell: once the
    wheel stands (the timeout), the distance is the middle of the cell the edges say,
    so within half a tick of the truth either way and not biased (it read the cell's
    lower edge, up to a tick short, before)."""
    errs = []
    for stop in np.linspace(0.5, 0.5 + 2 * res, 41):
        odo = TickOdometry(res, window=0.05, timeout=0.5, ts=TS)
        s, v, est = 0.0, 0.08, 0.0
        for _ in range(1500):
            _, est = odo.update(s)
            if s >= stop:
                v = max(v - 0.6 * TS, 0.0)
            s += TS * v
        assert v == 0.0
        cell = math.floor(s / res) * res
        assert est == pytest.approx(cell + 0.5 * res, abs=1e-12)
        errs.append(est - s)
    assert max(abs(e) for e in errs) <= 0.5 * res + 1e-12
    assert abs(float(np.mean(errs))) < 0.1 * res
    # reversing from rest: the cell's middle, then the exact edge again
    _, back = odo.update(cell - 0.25 * res)
    assert back == pytest.approx(cell, abs=1e-12)


def test_odometry_config_names_are_validated():
    from reachpark.errors import ConfigError

    with pytest.raises(ConfigError, match="odometry_timeout"):
        DisturbanceConfig(odometry_timeout=0.0)


@pytest.mark.parametrize("res", [0.02, 0.04])
def test_ticks_alone_park_on_the_goal(res):
    # the target: final error <= 3 cm / 0.6 deg with ticks of 2 and 4 cm (here
    # on the synthetic parking path, the paper's scenarios in the benchmark)
    path, ls = parking_path(1, VEH)
    base = DisturbanceConfig.profile("paper")
    dist = DisturbanceConfig(**{**base.to_dict(), "odometry_resolution": res})
    r = track(path, vehicle=VEH, disturbance=dist, local_start=ls)
    ref = track(path, vehicle=VEH, disturbance=base, local_start=ls)
    assert r.status == "parked", r.message
    m = r.metrics
    assert math.hypot(m["final_long_m"], m["final_lat_m"]) <= 0.03
    assert abs(m["final_psi_rad"]) <= math.radians(0.6)
    assert m["rmse_lat_m"] <= 1.5 * ref.metrics["rmse_lat_m"] + 0.002


@pytest.mark.parametrize("res", [0.02, 0.04])
def test_the_observer_on_every_part_stops_the_car_on_its_cusp(res):
    """With ticks, the speed loop of the parts before the last reads the wheel observer
    (controller.longitudinal.observer_everywhere): the car tracks its speed demand
    better and stops closer to the cusp than when it reads the tick timing (a period
    late by half a tick interval, stale until the next tick)."""
    path, ls = parking_path(1, VEH)
    base = DisturbanceConfig.profile("paper")
    dist = DisturbanceConfig(**{**base.to_dict(), "odometry_resolution": res})
    d = np.asarray(path.direction)
    cusp = int(np.argmax(d != d[0])) - 1
    out = {}
    for flag in (False, True):
        lon = dataclasses.replace(ControllerConfig().longitudinal, observer_everywhere=flag)
        ctrl = dataclasses.replace(ControllerConfig(), longitudinal=lon)
        r = track(path, vehicle=VEH, disturbance=dist, local_start=ls, controller=ctrl)
        assert r.status == "parked", r.message
        L = r.log
        v, seg, vd = (np.asarray(L[k]) for k in ("v", "segment", "v_des"))
        first = seg == seg[0]
        k = next(i for i in range(1, len(v)) if first[i] and v[i] == 0.0 and v[i - 1] != 0.0)
        along = math.cos(path.psi[cusp]) * (L["x"][k] - path.x[cusp])
        along += math.sin(path.psi[cusp]) * (L["y"][k] - path.y[cusp])
        drive = first & (vd != 0.0)
        out[flag] = (abs(along), float(np.sqrt(np.mean((v[drive] - vd[drive]) ** 2))))
    assert out[True][0] < out[False][0] and out[True][0] <= 0.5 * res + 0.005
    assert out[True][1] < out[False][1]


def _observe(res, accels, model_error=0.0, v0=0.0):
    """A wheel accelerating with ``accels`` (plus ``model_error`` the model does not
    know, e.g. a slope) in the plant's order; the observer fed the model's accels."""
    odo = TickOdometry(res, window=0.05, timeout=0.5, ts=TS)
    odo.update(0.0)  # the reading at t = 0
    obs = WheelObserver(TS)
    obs.reset(0.0, v0, odo.edge_count)
    s, v, out = 0.0, v0, []
    for k, a in enumerate(accels):
        s += TS * v
        v += TS * (a + model_error)
        v_mt, _ = odo.update(s)
        obs.update(a, odo, TS * (k + 1))
        out.append((s, v, obs.s, obs.v, v_mt))
    return np.array(out)


@pytest.mark.parametrize("res", [0.02, 0.04])
def test_observer_follows_a_braking_wheel_the_tick_timing_lags(res):
    """From 0.3 m/s braking at 0.4 m/s^2 to a creep of 0.08 m/s: with the model right
    the observer's speed is the wheel's, while the speed from the tick timing lags by
    about half a tick interval; its distance stays within the tick cell."""
    acc = [0.0] * 100 + [-0.4] * 55 + [0.0] * 200
    out = _observe(res, acc, v0=0.3)
    s, v, s_hat, v_hat, v_mt = out.T
    assert np.max(np.abs(v_hat - v)) < 1e-9
    assert np.max(np.abs(v_mt - v)) > 0.01  # the timing alone is late while braking
    assert np.max(np.abs(s_hat - s)) < 1e-9


@settings(max_examples=30, deadline=None)
@given(
    res=st.sampled_from([0.02, 0.04]),
    bias=st.floats(-0.1, 0.1),
    v0=st.floats(0.08, 0.5),
)
def test_observer_error_stays_bounded_against_an_unknown_acceleration(res, bias, v0):
    """An acceleration the model does not know (a slope of up to 1 %): integrated
    alone, the model would drift by |bias| t; corrected at every tick, the observer
    keeps its distance within two ticks (the steady error of the correction is ``bias
    T^2 / gain`` with the tick interval T: a tick at the slowest, steepest case here)
    and its speed near the wheel's."""
    acc = [-bias] * 800  # the commands hold the speed; the unknown part moves it
    out = _observe(res, acc, model_error=bias, v0=v0)
    s, v, s_hat, v_hat, _ = out.T
    assert np.all(np.abs(v - v0) < 1e-9)  # the true wheel holds v0
    assert np.max(np.abs(s_hat - s)) < 2.0 * res
    # the model alone would be off by |bias| * 8 s at the end; the observer's speed
    # swings within each tick interval T by about |bias| T (1 + 1 / gain)
    assert abs(v_hat[-1] - v[-1]) < 0.25 * abs(bias) * 8.0 + 1e-9
