"""LQR, Stanley and pure pursuit in a small closed loop (kinematic bicycle with the
steering actuator's lag and limits) on references with closed-form errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from closed_loop import Arc, run_loop

from reachpark.control import ControllerConfig, make_controller
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
BASELINES = ("lqr", "stanley", "pure_pursuit")


def _controller(name, **params):
    cfg = ControllerConfig(type=name)
    if params:
        sub = dataclasses.replace(getattr(cfg, name), **params)
        cfg = dataclasses.replace(cfg, **{name: sub})
    return make_controller(name, VEH, cfg)


def _overshoot(ctl_ratio):
    """Step overshoot of a second-order system of damping ``ctl_ratio``."""
    z = ctl_ratio
    return math.exp(-math.pi * z / math.sqrt(1.0 - z * z))


@pytest.fixture(scope="module")
def controllers():
    return {name: _controller(name) for name in BASELINES}


@pytest.mark.parametrize("name", BASELINES)
@pytest.mark.parametrize("direction", [1, -1])
def test_zero_error_stays_zero_on_a_straight(controllers, name, direction):
    log = run_loop(controllers[name], VEH, Arc(direction=direction, psi0=0.7), steer0=0.0)
    assert np.max(np.abs(log.e_lat)) < 1e-9
    assert np.max(np.abs(log.e_psi)) < 1e-12
    assert np.max(np.abs(log.cmd)) < 1e-9


@pytest.mark.parametrize("name", BASELINES)
@pytest.mark.parametrize("direction", [1, -1])
def test_compensates_a_known_steering_offset(controllers, name, direction):
    # the wheels are 0.5 deg off; told the estimate, every controller steers it out
    o = math.radians(0.5)
    log = run_loop(
        controllers[name],
        VEH,
        Arc(direction=direction),
        steer0=-o,
        steer_offset=o,
        offset_estimate=o,
    )
    assert np.max(np.abs(log.e_lat)) < 1e-9
    np.testing.assert_allclose(log.cmd, -o, atol=1e-12)


# distance [m] within which a 0.1 m lateral offset first falls below 1 cm at 0.2-1 m/s,
# and the largest overshoot (fraction of the offset), measured with the defaults:
# LQR 5.8 m (11.3 m at 0.2 m/s, where the lateral weight fades), monotonic; Stanley
# forward 6.9-8.1 m, monotonic; Stanley reverse 5.8-11.1 m, overshoot 15 % at 0.2 m/s,
# 9 % at 0.5 m/s, none at 1 m/s; pure pursuit 1.9-2.9 m, overshoot 4.5 % (the geometric
# laws match their linearised damping: see the test below)
DECAY = {
    ("lqr", 1): (11.5, 0.0),
    ("lqr", -1): (11.5, 0.0),
    ("stanley", 1): (8.5, 0.0),
    ("stanley", -1): (11.5, 0.16),
    ("pure_pursuit", 1): (3.0, 0.05),
    ("pure_pursuit", -1): (3.0, 0.05),
}


@pytest.mark.parametrize("name", BASELINES)
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("speed", [0.2, 0.5, 1.0])
def test_lateral_offset_decays_on_a_straight(controllers, name, direction, speed):
    arc = Arc(direction=direction, speed=speed, length=16.0)
    log = run_loop(controllers[name], VEH, arc, e_lat0=0.1, distance=14.0)
    within, overshoot = DECAY[name, direction]
    i = int(np.argmax(np.abs(log.e_lat) < 0.01))
    assert i > 0 and log.s[i] <= within
    assert -np.min(log.e_lat) <= overshoot * 0.1 + 1e-4
    if overshoot == 0.0:  # monotonic: the error never grows
        assert np.all(np.diff(log.e_lat) <= 1e-9)
    assert abs(log.e_lat[-1]) < 0.01


@pytest.mark.parametrize(
    ("name", "direction", "speed", "damping"),
    [
        # pure pursuit: e'' + 2 e' / L + 2 e / L^2 = 0 per distance, damping 1/sqrt(2)
        ("pure_pursuit", 1, 0.3, 1 / math.sqrt(2)),
        ("pure_pursuit", -1, 0.3, 1 / math.sqrt(2)),
        # reverse Stanley: e'' + e' / l + k e / (l (v_soft + v)) = 0
        ("stanley", -1, 0.5, math.sqrt((0.5 + 0.5) / (0.25 * VEH.wheelbase)) / 2),
        ("stanley", -1, 0.2, math.sqrt((0.5 + 0.2) / (0.25 * VEH.wheelbase)) / 2),
    ],
)
def test_overshoot_matches_the_linearised_damping(controllers, name, direction, speed, damping):
    arc = Arc(direction=direction, speed=speed, length=24.0)
    log = run_loop(controllers[name], VEH, arc, e_lat0=0.01, distance=22.0)
    measured = -np.min(log.e_lat) / 0.01
    # the actuator lag adds a little overshoot at these speeds
    assert _overshoot(damping) - 0.005 <= measured <= _overshoot(damping) + 0.015


@pytest.mark.parametrize("name", BASELINES)
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("kappa", [0.15, -0.2])
def test_steady_state_steering_on_an_arc_is_atan_kappa_l(controllers, name, direction, kappa):
    arc = Arc(direction=direction, kappa=kappa, length=15.0, psi0=-0.4)
    steady = math.atan(kappa * VEH.wheelbase)
    # started on the arc with its steering: stays there, exactly for the LQR (which
    # acts on the closed-form errors); the geometric laws act on the 5 cm polyline,
    # whose chord error ds^2 / (8 R) <= 6.6e-5 m reaches the steering through the
    # pure pursuit gain 2 l / L^2 (5.3 rad/m at L = 1 m): up to 3.5e-4 rad
    log = run_loop(controllers[name], VEH, arc, distance=13.0)
    tol = 1e-9 if name == "lqr" else 3.5e-4
    np.testing.assert_allclose(log.steer, steady, rtol=0, atol=tol)
    assert np.max(np.abs(log.e_lat)) < (1e-9 if name == "lqr" else 1e-4)
    # started 5 cm off: converges to it (measured after 13 m: LQR, forward Stanley and
    # pure pursuit within 0.5 mrad and 0.5 mm; reverse Stanley, the slowest, within
    # 3 mrad and 8 mm)
    log = run_loop(controllers[name], VEH, arc, e_lat0=0.05, distance=13.0)
    slow = name == "stanley" and direction < 0
    assert abs(log.steer[-1] - steady) < (4e-3 if slow else 1e-3)
    assert abs(log.e_lat[-1]) < (0.01 if slow else 1e-3)


@pytest.mark.parametrize("name", BASELINES)
def test_limits_hold_in_the_loop(controllers, name):
    # 0.5 m off with 0.3 rad of heading error: every law saturates for a while
    log = run_loop(controllers[name], VEH, Arc(direction=-1), e_lat0=0.5, e_psi0=0.3, steer0=0.0)
    du = VEH.steer_time_constant * VEH.max_steer_rate
    assert np.max(np.abs(log.cmd)) <= VEH.max_steer + 1e-12
    every = round(0.05 / 0.01)
    cmd, steer = log.cmd[::every], log.steer[::every]
    assert np.max(np.abs(cmd - steer)) <= du + 1e-12
    assert np.max(np.abs(cmd - steer)) > 0.5 * du  # the limits were reached
