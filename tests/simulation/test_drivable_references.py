"""Drivable references on every paper scenario and every built-in perpendicular case:
the car stops only at cusps, parks with straight wheels, and the plan's own steering,
driven at the feedforward's speed profile, stays within the steering-rate limit (slow:
plans and tracks 13 cases, a closed loop each; the default profile runs four of them, a
paper case at either corridor width, a tight bay and the forward-in slot, the thorough
one all 13, ``tests/suite_profile.py``)."""

from __future__ import annotations

import math

import pytest

import reachpark
from reachpark.tpcap import load_tpcap
from suite_profile import variants

PAPER = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")
#: the tight-bay cases (2.4-2.6 m bays) and the forward-in slot (direct Hybrid A*)
CASES = (
    "perp-bay240-aisle55-left",
    "perp-bay240-aisle70-right",
    "perp-bay250-aisle60-right",
    "perp-bay250-aisle65-left",
    "perp-bay260-aisle55-right",
    "perp-bay260-aisle70-left",
    "perp-forward",
)
DEFAULT = ("7m-bottom", "6m-top", "perp-bay250-aisle60-right", "perp-forward")


@pytest.mark.slow
@pytest.mark.thorough
@pytest.mark.parametrize("name", variants(PAPER + CASES, DEFAULT))
def test_stops_only_at_cusps_straight_wheels_and_a_drivable_plan(name, rs_cache):
    scen = reachpark.load_scenario(name) if name in PAPER else load_tpcap(name)
    # the run's set cache: the paper cases' sets are the warm-up's (tests/warm_up.py)
    run = reachpark.simulate(scen, seed=0, cache_dir=rs_cache)
    m = run.metrics
    assert run.success, run.message
    assert m["collision_free"] is True
    assert m["stops_not_at_cusps"] == 0
    assert abs(m["final_steer_rad"]) <= math.radians(2.0)
    assert 0.0 < m["max_ref_steer_rate_rad_s"] <= scen.vehicle.max_steer_rate
    assert m["max_steer_rate_rad_s"] <= scen.vehicle.max_steer_rate + 1e-9
    assert run.plan.stats["smoother"]["status"] in ("smoothed", "partial")
