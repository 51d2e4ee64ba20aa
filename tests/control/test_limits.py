"""Every controller keeps its command within the steering and rate limits, whatever
it is asked (hypothesis), and the limit helpers' closed forms."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from closed_loop import Arc, request_at
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.control import ControllerConfig, Preview, controller_names, make_controller
from reachpark.control.limits import SteeringLimits, lag_lead
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
NAMES = ("mpc", "lqr", "stanley", "pure_pursuit")


@functools.cache
def _controller(name: str, steer_margin: float, rate_margin: float):
    cfg = ControllerConfig(type=name)
    sub = dataclasses.replace(
        getattr(cfg, name), steer_margin=steer_margin, rate_margin=rate_margin
    )
    return make_controller(name, VEH, dataclasses.replace(cfg, **{name: sub}))


@functools.cache
def _reference(direction: int, kappa: float):
    arc = Arc(direction=direction, kappa=kappa, length=12.0)
    return arc, arc.reference(VEH)


def test_every_builtin_is_covered():
    assert set(NAMES) <= set(controller_names())


@settings(max_examples=300, deadline=None)
@given(
    name=st.sampled_from(NAMES),
    margins=st.sampled_from([(1.0, 1.0), (0.8, 0.6), (0.5, 1.0)]),
    direction=st.sampled_from([1, -1]),
    kappa=st.sampled_from([0.0, 0.2, -0.26]),
    s=st.floats(0.0, 12.0),
    e_lat=st.floats(-1.0, 1.0),
    e_psi=st.floats(-1.0, 1.0),
    v=st.floats(0.0, 1.2),
    steer=st.floats(-VEH.max_steer, VEH.max_steer),
    offset=st.floats(-0.05, 0.05),
    delta_ff=st.floats(-1.5, 1.5),
)
def test_command_within_the_limits(
    name, margins, direction, kappa, s, e_lat, e_psi, v, steer, offset, delta_ff
):
    ctl = _controller(name, *margins)
    arc, ref = _reference(direction, kappa)
    x, y, psi = (float(c) for c in arc.pose(s))
    pose = (x - e_lat * math.sin(psi), y + e_lat * math.cos(psi), psi + e_psi)
    req = request_at(arc, ref, ctl, pose, steer, v=direction * v, offset=offset)
    # an adversarial feedforward, beyond the steering limit
    n = ctl.horizon
    req = dataclasses.replace(
        req,
        preview=Preview(
            s=req.preview.s,
            v=req.preview.v,
            kappa=req.preview.kappa,
            delta_ff=np.full(n + 1, delta_ff),
            e_lat_ff=np.zeros(n + 1),
            e_psi_ff=np.zeros(n + 1),
        ),
    )
    ctl.reset()
    u = ctl.command(req).steer
    lim = SteeringLimits.from_vehicle(VEH, ctl.dt, *margins)
    assert math.isfinite(u)
    assert abs(u - steer) <= lim.max_step + 1e-12
    # the angle limit, except where the wheel stands beyond a smaller margin: it then
    # steers back as fast as the rate allows
    assert abs(u) <= max(lim.max_steer, abs(steer) - lim.max_step) + 1e-12
    assert abs(u) <= VEH.max_steer + 1e-12


@given(u=st.floats(-2.0, 2.0), delta=st.floats(-0.7, 0.7), margin=st.floats(0.1, 1.0))
def test_clip_is_the_projection_on_the_feasible_interval(u, delta, margin):
    lim = SteeringLimits.from_vehicle(VEH, 0.05, margin, margin)
    c = lim.clip(u, delta)
    lo = max(-lim.max_steer, delta - lim.max_step)
    hi = min(lim.max_steer, delta + lim.max_step)
    if lo <= hi:  # feasible: the closest feasible command
        assert lo <= c <= hi
        assert c == min(max(u, lo), hi)
    else:  # the wheel beyond the margin: one rate step back towards it
        assert c == (delta - lim.max_step if delta > 0 else delta + lim.max_step)


def test_rate_step_without_actuator_lag():
    veh = dataclasses.replace(VEH, steer_time_constant=0.0)
    assert SteeringLimits.from_vehicle(veh, 0.05).max_step == 0.05 * veh.max_steer_rate


def test_lag_lead_inverts_the_lag_on_a_ramp():
    # a first-order lag driven by the ramp's value lead seconds ahead, held over dt,
    # stays on the ramp (closed form: the discrete response to u = r (t + lead))
    dt, T, r = 0.05, 0.1, 0.3
    a = math.exp(-dt / T)
    lead = lag_lead(dt, T)
    delta = 0.0
    for k in range(40):
        delta = a * delta + (1.0 - a) * r * (k * dt + lead)
        assert math.isclose(delta, r * (k + 1) * dt, abs_tol=1e-12)
