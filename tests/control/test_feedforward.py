"""Spatial OCP feedforward (CasADi/IPOPT) and its curvature fallback."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from synthetic_paths import arc_path, parking_path, straight_path

from reachpark.control import ControllerConfig, FeedforwardConfig, compute_feedforward
from reachpark.path import Path
from reachpark.simulation.metrics import max_ref_steer_rate
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def test_arc_feedforward_is_the_arc_steering():
    path = arc_path(radius=6.0, angle=1.2, direction=1)
    ff = compute_feedforward(path, VEH)
    assert ff.success and ff.status == "optimal" and not ff.fallback_used
    seg = ff.segments[0]
    assert seg.ipopt_status == "Solve_Succeeded"
    mid = (seg.s > 1.0) & (seg.s < seg.length - 1.0)
    assert np.allclose(seg.delta[mid], np.arctan(VEH.wheelbase / 6.0), atol=2e-3)
    assert np.max(np.abs(seg.e_lat)) < 2e-3
    assert seg.v[0] == 0.0 and seg.v[-1] == 0.0


def test_limits_respected_on_a_hybrid_astar_like_path():
    path, ls = parking_path(3)
    cfg = ControllerConfig()
    ff = compute_feedforward(path, VEH, cfg, local_start=ls)
    assert ff.success and not ff.fallback_used
    ffc = cfg.feedforward
    # parts: 4 driving segments, split further at the large steering jumps
    assert {s.index for s in ff.segments} == {0, 1, 2, 3}
    assert ff.segments[-1].local_from is not None
    for seg in ff.segments:
        assert np.all(np.abs(seg.delta) <= VEH.max_steer + 1e-6)
        assert np.all(np.abs(seg.steer_rate) <= ffc.rate_margin * VEH.max_steer_rate + 1e-4)
        assert np.all(seg.v <= ffc.speed_margin * VEH.max_speed + 1e-9)
        assert seg.v[0] == 0.0 and seg.v[-1] == 0.0
    tl = ff.timeline(align_rate=VEH.max_steer_rate)
    assert np.all(np.diff(tl["t"]) >= -1e-12)
    assert set(tl) >= {"t", "x", "y", "psi", "v", "delta", "steer_rate"}


def test_structure_reused_warm():
    path = straight_path(4.0, -1)
    compute_feedforward(path, VEH)
    ff2 = compute_feedforward(path, VEH)
    assert ff2.stats["build_time_s"] == 0.0


def test_curvature_method_and_ipopt_failure_fall_back():
    path = arc_path(radius=5.0, angle=1.0, direction=-1)
    cfg = ControllerConfig(feedforward=FeedforwardConfig(method="curvature"))
    ff = compute_feedforward(path, VEH, cfg)
    assert ff.success and ff.fallback_used and ff.status == "fallback"
    assert "curvature" in ff.message
    # IPOPT stopped after one iteration: the fallback is used and the result says so
    bad = dataclasses.replace(cfg, feedforward=FeedforwardConfig(max_iter=1))
    ff = compute_feedforward(path, VEH, bad)
    assert ff.success and ff.fallback_used
    assert "fallback" in ff.message
    seg = ff.segments[0]
    assert seg.fallback_used and seg.ipopt_status != "Solve_Succeeded"
    # the fallback is the rate-limited atan(kappa l)
    assert np.allclose(seg.delta[len(seg.delta) // 2], np.arctan(VEH.wheelbase / 5.0), atol=1e-6)


def test_no_standstill_steering_keeps_steering_continuous_across_cusps():
    path, ls = parking_path(1)
    cfg = ControllerConfig(standstill_steering=False)
    ff = compute_feedforward(path, VEH, cfg, local_start=ls)
    segs = ff.segments
    assert len(segs) == 2  # not split at steering jumps without standstill steering
    assert abs(segs[1].delta[0] - segs[0].delta[-1]) < 1e-6
    assert abs(segs[0].delta[0]) < 1e-6  # starts with the wheels straight


def test_one_part_per_driving_segment_by_default_and_split_on_request():
    path, ls = parking_path(3)
    ff = compute_feedforward(path, VEH, ControllerConfig(), local_start=ls)
    assert [s.index for s in ff.segments] == list(range(len(path.segment_slices())))
    assert all(s.part == 0 for s in ff.segments)
    split = ControllerConfig(feedforward=FeedforwardConfig(standstill_jump=np.radians(20.0)))
    ff2 = compute_feedforward(path, VEH, split, local_start=ls)
    assert len(ff2.segments) >= len(ff.segments)


def test_final_maneuver_ends_with_the_plans_final_steering():
    path = arc_path(radius=8.0, angle=0.6, direction=-1)
    ff = compute_feedforward(path, VEH, local_start=0)
    seg = ff.segments[-1]
    plan_end = float(np.arctan(seg.kappa[-1] * VEH.wheelbase))
    assert abs(seg.delta[-1] - plan_end) <= np.radians(0.5) + 1e-6


PAPER_SCENARIOS = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")


@pytest.mark.slow
@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_plan_steering_rate_within_the_limit_at_the_feedforward_speed(planners, name):
    """The plan's own steering ``atan(kappa l)``, driven at the feedforward's speed
    profile, asks for no more than the vehicle's steering rate anywhere but at the
    cusps (the first and last interval of each driving segment, driven from and to
    standstill, where the car may steer at standstill). The plan's steering is read on
    its own support points (:func:`reference_steering`: smoothed nodes, the middles of
    the clothoid's constant-curvature steps), not resampled on the feedforward's grid,
    where linear interpolation of the headings would turn it into a staircase."""
    planner = planners[name]
    plan = planner.plan()
    assert plan.success, plan.message
    veh = planner.vehicle
    ff = compute_feedforward(
        plan.path, veh, planner.scenario.controller, local_start=plan.local_start
    )
    assert ff.status == "optimal"
    segs = plan.path.segments()
    assert len(ff.segments) == len(segs)  # one part per driving segment
    for seg, part in zip(segs, ff.segments, strict=True):
        rate = max_ref_steer_rate(seg, veh.wheelbase, part.s - part.s[0], part.t)
        assert rate <= veh.max_steer_rate, (part.index, rate)
        # and the feedforward itself keeps its margin
        margin = planner.scenario.controller.feedforward.rate_margin
        assert np.abs(part.steer_rate).max() <= margin * veh.max_steer_rate + 1e-6


def test_jumps_of_a_raw_path_are_driven_at_the_heading_budget_not_crawled():
    """The plan-rate cap of the speed profile applies where the plan's steering is
    continuous; at a jump between two arcs (a raw Hybrid A* path) no speed makes the
    plan drivable, and the heading-error budget sets the speed as before the cap."""
    path, ls = parking_path(1)
    ff = compute_feedforward(path, VEH, ControllerConfig(), local_start=ls)
    fwd = ff.segments[0]  # straight, arc, straight: two jumps of atan(0.8 kappa_max l)
    jump = math.atan(0.8 * VEH.max_curvature * VEH.wheelbase)
    budget = 4 * VEH.wheelbase * 0.5 * VEH.max_steer_rate * 0.01 / jump**2
    inner = (fwd.s > 0.5) & (fwd.s < fwd.s[-1] - 0.5)
    assert fwd.v[inner].min() >= 0.5 * budget > 2 * FeedforwardConfig().min_speed
    # a steep but continuous change of the same size (over 0.15 m) is capped by the
    # plan's rate, below what the window and the heading budget alone allow (0.2 m/s)
    kk = 0.8 * VEH.max_curvature
    s = np.linspace(0.0, 4.0, 201)
    k = np.interp(s, [0.0, 1.9, 2.05, 4.0], [0.0, 0.0, kk, kk])
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))])
    x = np.concatenate([[0.0], np.cumsum(np.cos(psi[:-1]) * np.diff(s))])
    y = np.concatenate([[0.0], np.cumsum(np.sin(psi[:-1]) * np.diff(s))])
    ramp = Path(s, x, y, psi, k, np.ones(len(s), dtype=np.int8))
    seg = compute_feedforward(ramp, VEH, ControllerConfig()).segments[0]
    slope = jump / 0.15  # mean slope of the plan's steering over the ramp [rad/m]
    cap = FeedforwardConfig().plan_rate_margin * VEH.max_steer_rate / slope
    mid = (seg.s > 1.92) & (seg.s < 2.03)
    assert seg.v[mid].max() <= 1.05 * cap < 0.15
