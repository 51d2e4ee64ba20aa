"""Success means parked: the goal tolerance, and a distinct status for every other end."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from synthetic_paths import straight_path

from reachpark.control.lateral import LateralCommand
from reachpark.errors import ConfigError, ReachparkError
from reachpark.scenario import load_scenario
from reachpark.simulation import DisturbanceConfig, GoalTolerance, PlantConfig, track
from reachpark.simulation.outcome import TrackingStatus, judge_stop
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
NONE = DisturbanceConfig.profile("none")
TOL = GoalTolerance()


def _path():
    return straight_path(3.0, -1, start=(3.0, 0.0, 0.0))


# ---------------------------------------------------------------- the judgement
def test_defaults_are_ten_centimetres_and_two_degrees():
    assert TOL.position == 0.10 and TOL.heading_deg == 2.0
    assert TOL.heading == pytest.approx(math.pi / 90.0, rel=1e-15)


@pytest.mark.parametrize(
    ("pose", "speed", "status"),
    [
        ((0.0, 0.0, 0.0), 0.0, "parked"),
        ((0.099, 0.0, 0.0), 0.0, "parked"),
        ((0.08, 0.06, 0.0), 0.0, "parked"),  # 0.1 m exactly: on the boundary
        ((0.08, 0.061, 0.0), 0.0, "off_goal"),
        ((0.0, 0.0, math.radians(1.99)), 0.0, "parked"),
        ((0.0, 0.0, math.radians(-2.01)), 0.0, "off_goal"),
        ((0.0, 0.0, 2 * math.pi), 0.0, "parked"),  # heading wraps
        ((0.0, 0.0, 0.0), 0.02, "not_at_rest"),
        ((0.0, 0.0, 0.0), -0.01, "parked"),
    ],
)
def test_judge_stop_closed_form(pose, speed, status):
    st_, msg = judge_stop(pose, (0.0, 0.0, 0.0), speed, TOL)
    assert st_ == status
    if status == "off_goal":
        assert "tolerance 0.100 m / 2.00 deg" in msg


def test_judge_stop_measures_in_the_goal_frame():
    # goal heading 90 deg: a pose 5 cm ahead along +y is 5 cm longitudinal
    _, msg = judge_stop((1.0, 2.05, math.pi / 2), (1.0, 2.0, math.pi / 2), 0.0, TOL)
    assert "(long 0.050, lat -0.000)" in msg or "(long 0.050, lat 0.000)" in msg


@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-0.2, 0.2), st.floats(0.01, 1.0))
def test_parked_iff_within_both_tolerances(dx, dy, dpsi, pos_tol):
    tol = GoalTolerance(position=pos_tol, heading_deg=1.0)
    st_, _ = judge_stop((dx, dy, dpsi), (0.0, 0.0, 0.0), 0.0, tol)
    inside = math.hypot(dx, dy) <= pos_tol and abs(dpsi) <= math.radians(1.0)
    assert (st_ == TrackingStatus.PARKED) == inside
    assert st_ in (TrackingStatus.PARKED, TrackingStatus.OFF_GOAL)


@pytest.mark.parametrize("name", ["position", "heading_deg", "speed"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "0.1"])
def test_tolerance_validation_names_the_dotted_parameter(name, bad):
    with pytest.raises(ConfigError) as ei:
        load_scenario("7m-bottom", {f"simulation.goal_tolerance.{name}": bad})
    assert f"simulation.goal_tolerance.{name}" in str(ei.value)
    assert isinstance(ei.value, ReachparkError) and isinstance(ei.value, ValueError)


def test_scenario_carries_the_tolerance():
    s = load_scenario("7m-bottom", {"simulation.goal_tolerance.position": 0.05})
    assert s.simulation.goal_tolerance.position == 0.05
    assert s.to_dict()["simulation"]["goal_tolerance"]["heading_deg"] == 2.0


def test_track_refuses_a_wrong_tolerance_type():
    with pytest.raises(ConfigError, match="goal_tolerance"):
        track(_path(), vehicle=VEH, disturbance=NONE, goal_tolerance=0.1)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="goal ="):
        track(_path(), vehicle=VEH, disturbance=NONE, goal=(0.0, math.nan, 0.0))


# ---------------------------------------------------------------- runs that end badly
def test_run_parked_on_its_goal():
    r = track(_path(), vehicle=VEH, disturbance=NONE)
    assert r.success and r.status == TrackingStatus.PARKED
    assert "parked" in r.message and r.log["v"][-1] == 0.0


def test_run_off_goal_is_a_failure_with_the_numbers():
    # the plan ends at (0, 0, 0); the goal the car is judged against is 0.3 m beside it
    r = track(_path(), vehicle=VEH, disturbance=NONE, goal=(0.0, 0.3, 0.0))
    assert not r.success and r.status == TrackingStatus.OFF_GOAL
    assert "lat -0.30" in r.message and "tolerance 0.100 m" in r.message
    assert r.metrics["final_lat_m"] == pytest.approx(-0.3, abs=0.01)


def test_run_off_goal_by_a_tight_tolerance():
    tight = GoalTolerance(position=1e-9)
    r = track(_path(), vehicle=VEH, disturbance=DisturbanceConfig.profile("paper"),
              goal_tolerance=tight)  # fmt: skip
    assert r.status == TrackingStatus.OFF_GOAL and not r.success


def test_run_in_collision():
    def blocked_at_the_end(poses):
        free = np.ones(len(poses), dtype=bool)
        free[poses[:, 0] < 0.5] = False
        return free

    r = track(_path(), vehicle=VEH, disturbance=NONE, collision_check=blocked_at_the_end)
    assert not r.success and r.status == TrackingStatus.COLLISION
    assert r.metrics["collision_free"] is False
    assert "not collision-free" in r.message


def test_collision_beats_off_goal():
    r = track(
        _path(),
        vehicle=VEH,
        disturbance=NONE,
        goal=(0.0, 0.3, 0.0),
        collision_check=lambda p: np.zeros(len(p), dtype=bool),
    )
    assert r.status == TrackingStatus.COLLISION and "off" not in str(r.status)


def test_run_by_timeout():
    r = track(_path(), vehicle=VEH, disturbance=NONE, plant=PlantConfig(max_duration=2.0))
    assert not r.success and r.status == TrackingStatus.TIMEOUT
    assert "2.0 s" in r.message
    assert r.log["t"][-1] == pytest.approx(2.0, abs=0.011)


class _Steer:
    """A lateral law that returns ``value`` from its ``after``-th command on."""

    dt, horizon = 0.05, 0

    def __init__(self, value: float, after: int) -> None:
        self.value, self.after, self.calls = value, after, 0

    def reset(self):
        pass

    def command(self, req):
        self.calls += 1
        steer = self.value if self.calls > self.after else float(req.preview.delta_ff[0])
        return LateralCommand(steer=steer, source="test")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("after", [0, 10])
def test_non_finite_steering_ends_as_controller_failed(value, after):
    law = _Steer(value, after)
    r = track(_path(), vehicle=VEH, disturbance=NONE, lateral=law)
    assert not r.success and r.status == TrackingStatus.CONTROLLER_FAILED
    assert str(r.status) == "controller_failed"
    assert f"_Steer returned steering {value!r} at t = " in r.message
    # the run stops at that command: no later step, and the log holds finite values
    assert law.calls == after + 1
    t_fail = float(r.message.split("at t = ")[1].split(" s")[0])
    assert r.log["t"][-1] == pytest.approx(t_fail, abs=0.006)
    assert np.isfinite(r.log["steer_cmd"]).all() and np.isfinite(r.log["x"]).all()


@pytest.mark.slow
def test_simulate_reports_off_goal(tmp_path):
    import reachpark

    scen = load_scenario("7m-free", {"simulation.goal_tolerance.position": 1e-6})
    r = reachpark.simulate(scen, cache_dir=tmp_path)
    assert not r.success and r.status == "off_goal"
    assert r.tracking is not None and not r.tracking.success
