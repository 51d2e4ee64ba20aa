"""The plant's real-car effects are sweep axes: wheel-tick size and steering dead time."""

from __future__ import annotations

import pytest
from study_helpers import write_study

from reachpark.studies import load_study, run_sweep


@pytest.mark.slow
def test_sweep_drives_the_tick_size_and_dead_time_into_the_plant(tmp_path):
    body = """
    name = "ticks-delay-small"
    scenarios = ["7m-free"]
    seeds = [0]
    metrics = ["rmse_lat_m", "final_long_m"]
    [parameters]
    "disturbance.odometry_resolution" = [0.0, 0.04]
    "disturbance.steer_dead_time" = [0.0, 0.12]
    """
    res = run_sweep(load_study(write_study(tmp_path, body)), progress=False)
    assert res.success and len(res.rows) == 4
    by = {
        (r["disturbance.odometry_resolution"], r["disturbance.steer_dead_time"]): r
        for r in res.rows
    }
    assert set(by) == {(0.0, 0.0), (0.0, 0.12), (0.04, 0.0), (0.04, 0.12)}
    assert all(r["status"] == "completed" for r in res.rows)
    # each effect changes the run it is set in
    base = by[(0.0, 0.0)]
    for key in ((0.04, 0.0), (0.0, 0.12)):
        assert by[key]["rmse_lat_m"] != base["rmse_lat_m"], key
