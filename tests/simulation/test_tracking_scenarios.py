"""Tracking the planner's plans of the paper's scenarios (slow: plans first)."""

from __future__ import annotations

import math

import pytest

reachpark = pytest.importorskip("reachpark")

from reachpark.simulation import track  # noqa: E402

# (scenario, lateral RMSE target, orientation RMSE target): the paper's numbers to beat
TARGETS = {"7m-bottom": (0.01, 0.003), "6m-bottom": (0.03, 0.005)}

NAMES = list(TARGETS)


@pytest.fixture(scope="module")
def plans(rs_cache):
    out = {}
    for name in TARGETS:
        sc = reachpark.load_scenario(name)
        pl = reachpark.plan(sc, cache_dir=rs_cache)  # the warm-up's set (tests/warm_up.py)
        assert pl.success, pl.message
        out[name] = (sc, pl)
    return out


@pytest.fixture(scope="module")
def runs(plans):
    """Each plan tracked once for the module (seed 0): name -> tracking result."""
    done = {}

    def run(name):
        if name not in done:
            sc, pl = plans[name]
            lot, veh = pl.lot, sc.vehicle
            done[name] = track(
                pl.path,
                vehicle=veh,
                local_start=pl.local_start,
                seed=0,
                collision_check=lambda p: lot.footprint_free(p, veh),
            )
        return done[name]

    return run


#: The tests of :func:`plans` and :func:`runs` on one pytest-xdist worker: each plan is
#: made and tracked once, not once on every worker that gets one of these tests.
on_shared_runs = pytest.mark.xdist_group("tracking_scenarios")


@pytest.mark.slow
@on_shared_runs
@pytest.mark.parametrize("name", NAMES)
def test_paper_targets_except_orientation(plans, runs, name):
    r = runs(name)
    m = r.metrics
    lat, _ = TARGETS[name]
    assert r.status == "parked", r.message
    assert m["collision_free"] is True
    assert m["rmse_lat_m"] <= lat
    assert m["max_lat_m"] < 0.10
    assert abs(m["final_long_m"]) <= 0.05 and abs(m["final_lat_m"]) <= 0.05
    assert abs(m["final_psi_rad"]) <= 0.01
    assert m["max_steer_rate_rad_s"] <= plans[name][0].vehicle.max_steer_rate + 1e-9
    assert m["mpc_failures"] == 0
    # parked with the wheels straight (straightened at standstill)
    assert abs(m["final_steer_rad"]) <= math.radians(2.0)


@pytest.mark.slow
@on_shared_runs
@pytest.mark.parametrize("name", NAMES)
def test_paper_orientation_target(runs, name):
    r = runs(name)
    assert r.metrics["rmse_psi_rad"] <= TARGETS[name][1]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["7m-bottom", "6m-bottom"])
def test_smoothed_plans_stop_only_at_cusps(name, rs_cache):
    run = reachpark.simulate(reachpark.load_scenario(name), seed=0, cache_dir=rs_cache)
    m = run.metrics
    assert run.success
    assert m["stops_not_at_cusps"] == 0
    # without the smoother (and with the former stop-and-steer at steering jumps) the
    # tracker stops inside 7m-bottom's reverse segment (twice on the paper's own plan,
    # once on the goal-set plan)
    raw = reachpark.load_scenario(name).with_overrides(
        {"planner.smoother.enabled": False, "controller.feedforward.standstill_jump": 0.349}
    )
    m_raw = reachpark.simulate(raw, seed=0, cache_dir=rs_cache).metrics
    assert m_raw["stops_not_at_cusps"] >= (1 if name == "7m-bottom" else 0)
