"""The final stop from the wheel odometry: creep, then brake on the stop point."""

from __future__ import annotations

import dataclasses

import pytest
from synthetic_paths import straight_path

from reachpark.control import ControllerConfig
from reachpark.simulation import DisturbanceConfig, track
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


@pytest.mark.parametrize("res", [0.02, 0.04])
def test_ticks_stop_on_the_plans_end_within_a_fraction_of_a_tick(res):
    """Ticks alone, reversing 3 m onto the goal: the car creeps at 4 ticks per second
    and stops on the plan's end within a quarter of a tick (the distance to go counts
    down with the ticks; the speed between ticks from the observer)."""
    dist = dataclasses.replace(DisturbanceConfig.profile("none"), odometry_resolution=res)
    r = track(straight_path(3.0, -1, start=(3.0, 0.0, 0.0)), vehicle=VEH, disturbance=dist)
    assert r.status == "parked", r.message
    assert abs(r.metrics["final_long_m"]) <= 0.25 * res
    # it crept: the speed demand's floor is 4 ticks per second
    creep = ControllerConfig().longitudinal.creep_tick_rate * res
    demand = r.log["v_des"]
    assert sum(abs(abs(v) - creep) < 1e-12 for v in demand) >= 10
