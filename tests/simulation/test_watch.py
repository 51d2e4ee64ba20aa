"""Objects that appear, the safety monitor, and replanning (the loop's watch)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import reachpark
from reachpark.errors import ConfigError
from reachpark.io import read_run_dir, save_simulation
from reachpark.lot import footprint_distance
from reachpark.planning.pipeline import Planner
from reachpark.planning.replan import Replan, ReplanStatus, with_objects
from reachpark.reports._data import run_view
from reachpark.reports.safety_marks import safety_times
from reachpark.scenario import event_scenarios, load_scenario, scenario_from_mapping
from reachpark.simulation.config import MonitorConfig, ObjectEvent, PerceptionConfig
from reachpark.simulation.monitor import SafetyMonitor
from reachpark.simulation.perception import Perception, objects_at
from reachpark.simulation.watch import Action, Watch
from reachpark.vehicle import VehicleParams
from suite_profile import variants

V = VehicleParams()


def box(cx, cy, h=0.25):
    return ((cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h))


# ---------------------------------------------------------------- configuration
def test_events_from_a_scenario_file_and_their_errors():
    s = scenario_from_mapping(
        {"events": [{"t": 3.0, "until": 9.0, "polygon": [[8, 1], [8.5, 1], [8.5, 1.5]]}]}
    )
    (e,) = s.events
    assert (e.t, e.until, e.velocity) == (3.0, 9.0, (0.0, 0.0))
    with pytest.raises(ConfigError, match=r"events\[0\]\.polygon"):
        scenario_from_mapping({"events": [{"t": 1.0, "polygon": [[0, 0], [1, 1]]}]})
    with pytest.raises(ConfigError, match=r"events\[0\]\.until = 1\.0"):
        scenario_from_mapping({"events": [{"t": 2.0, "until": 1.0, "polygon": box(0, 0)}]})
    with pytest.raises(ConfigError, match=r"events\[0\]\.polgon: unknown parameter"):
        scenario_from_mapping({"events": [{"polgon": box(0, 0)}]})
    with pytest.raises(ConfigError, match=r"events = 3"):
        scenario_from_mapping({"events": 3})
    with pytest.raises(ConfigError, match="positive area"):
        ObjectEvent(polygon=((0, 0), (1, 0), (2, 0)))
    with pytest.raises(ConfigError, match="velocity"):
        ObjectEvent(polygon=box(0, 0), velocity=(1.0, math.nan))


def test_monitor_and_perception_configs_are_dotted_parameters():
    s = load_scenario("7m-bottom").with_overrides(
        {"simulation.monitor.margin": 0.5, "simulation.perception.range_m": 6.0}
    )
    assert s.simulation.monitor.margin == 0.5 and s.simulation.perception.range_m == 6.0
    with pytest.raises(ConfigError, match=r"simulation\.perception\.fov_deg = 400"):
        load_scenario("7m-bottom").with_overrides({"simulation.perception.fov_deg": 400})
    with pytest.raises(ConfigError, match=r"simulation\.monitor\.check_every"):
        load_scenario("7m-bottom").with_overrides({"simulation.monitor.check_every": 0})


def test_event_scenarios_ship_with_the_package():
    names = event_scenarios()
    assert names == ["7m-bottom-blocked", "7m-bottom-box", "7m-bottom-pedestrian"]
    assert not set(names) & set(reachpark.builtin_scenarios())
    for n in names:
        assert load_scenario(n).events


def test_moving_object_outline():
    e = ObjectEvent(t=1.0, until=3.0, polygon=box(0, 0), velocity=(0.5, -1.0))
    assert objects_at([e], 0.5) == [] and objects_at([e], 3.0) == []
    (o,) = objects_at([e], 2.0)
    np.testing.assert_allclose(o, np.asarray(box(0.5, -1.0)))


# ---------------------------------------------------------------- perception
def test_perception_range_fov_and_latency():
    e = ObjectEvent(t=1.0, until=5.0, polygon=box(6.0, 0.0))
    p = Perception([e], PerceptionConfig(range_m=10.0, fov_deg=60.0, latency_s=0.2))
    car = (0.0, 0.0, 0.0)
    assert p.known(1.1, car) == []  # appeared, not reported yet
    assert len(p.known(1.25, car)) == 1
    assert len(p.known(5.1, car)) == 1  # it left at 5 s: the news is 0.2 s late
    assert p.known(5.25, car) == []
    # across the field of view (looking along +y), out of range
    side = Perception([e], PerceptionConfig(range_m=10.0, fov_deg=60.0, latency_s=0.0))
    assert side.known(2.0, (0.0, 0.0, math.pi / 2)) == []
    behind = Perception([e], PerceptionConfig(range_m=10.0, fov_deg=60.0, latency_s=0.0))
    assert len(behind.known(2.0, (0.0, 0.0, math.pi))) == 1  # the rear sensors see it
    far = Perception([e], PerceptionConfig(range_m=3.0, latency_s=0.0))
    assert far.known(2.0, car) == []


# ---------------------------------------------------------------- monitor
@settings(max_examples=60, deadline=None)
@given(
    gap=st.floats(0.0, 5.0),
    y=st.floats(-0.9, 0.9),
    half=st.floats(0.05, 1.0),
)
def test_footprint_clearance_closed_form(gap, y, half):
    """A car at the origin heading +x and a box straight ahead: the clearance is the
    gap between the front bumper and the box's near face."""
    front = V.length - V.rear_overhang
    cx = front + gap + half
    d = footprint_distance(V, np.zeros((1, 3)), [np.asarray(box(cx, y, half))])
    assert d[0] == pytest.approx(gap, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    x=st.floats(-5, 5),
    y=st.floats(-5, 5),
    psi=st.floats(-math.pi, math.pi),
    ox=st.floats(-6, 6),
    oy=st.floats(-6, 6),
)
def test_footprint_clearance_against_shapely_polygons(x, y, psi, ox, oy):
    c, s = math.cos(psi), math.sin(psi)
    xr, xf, hw = -V.rear_overhang, V.length - V.rear_overhang, V.width / 2
    local = ((xr, -hw), (xf, -hw), (xf, hw), (xr, hw))
    car = shapely.Polygon([(x + c * a - s * b, y + s * a + c * b) for a, b in local])
    obj = np.asarray(box(ox, oy, 0.4))
    d = footprint_distance(V, np.array([[x, y, psi]]), [obj])[0]
    assert d == pytest.approx(car.distance(shapely.Polygon(obj)), abs=1e-9)


def test_monitor_horizon_and_predicted_arc():
    m = SafetyMonitor(V, MonitorConfig(decel=0.5, reaction_s=0.2, lookahead=1.0))
    assert m.horizon(-1.0) == pytest.approx(1.0 / (2 * 0.5) + 0.2 + 1.0)
    steer = 0.3
    arc = m.predicted((1.0, 2.0, 0.5), steer, -1, 2.0)
    r = V.wheelbase / math.tan(steer)
    # every pose lies on the circle of radius r about the turning centre
    cx, cy = 1.0 - r * math.sin(0.5), 2.0 + r * math.cos(0.5)
    np.testing.assert_allclose(np.hypot(arc[:, 0] - cx, arc[:, 1] - cy), abs(r), atol=1e-9)
    chord = np.hypot(*(arc[-1, :2] - arc[0, :2]))
    np.testing.assert_allclose(chord, 2 * abs(r * math.sin(1 / r)), atol=1e-9)
    assert arc[-1, 2] == pytest.approx(0.5 - 2.0 / r)


# ---------------------------------------------------------------- decisions
class FakeReplanner:
    def __init__(self, ok):
        self.ok, self.calls = ok, []

    def __call__(self, pose, objects):
        self.calls.append(pose)
        status = ReplanStatus.CLOTHOID if self.ok else ReplanStatus.FAILED
        return Replan(self.ok, status, "fake", method="clothoid", seconds=0.001)


def _watch(event, ok=True, **mon):
    cfg = MonitorConfig(wait_s=1.0, block_timeout_s=4.0, **mon)
    return Watch([event], V, PerceptionConfig(latency_s=0.0), cfg, FakeReplanner(ok))


def test_watch_stops_for_an_object_ahead_and_not_for_one_aside():
    ahead = np.array([[s, 0.0, 0.0] for s in np.linspace(0, 1.5, 16)])
    front = V.length - V.rear_overhang
    w = _watch(ObjectEvent(t=0.0, polygon=box(front + 1.0, 0.0)))
    assert w.must_stop(0.5, (0.0, 0.0, 0.0), 1.0, 0.0, 1, ahead)
    assert w.stops and w.stops[0]["clearance_m"] < 0.3
    w2 = _watch(ObjectEvent(t=0.0, polygon=box(front + 1.0, 3.0)))
    assert not w2.must_stop(0.5, (0.0, 0.0, 0.0), 1.0, 0.0, 1, ahead)
    assert w.brake(0.4) == -1.0 and w.brake(-0.4) == 1.0 and w.brake(0.0) == 0.0


def test_watch_resumes_when_the_object_leaves():
    front = V.length - V.rear_overhang
    w = _watch(ObjectEvent(t=0.0, until=2.0, polygon=box(front + 0.5, 0.0)), ok=False)
    ahead = np.array([[s, 0.0, 0.0] for s in np.linspace(0, 3.0, 31)])
    assert w.at_standstill(0.5, (0.0, 0.0, 0.0), 0.0, 1, ahead)[0] == Action.WAIT
    assert w.at_standstill(2.5, (0.0, 0.0, 0.0), 0.0, 1, ahead)[0] == Action.RESUME


def test_watch_replans_after_waiting_and_blocks_after_the_timeout():
    front = V.length - V.rear_overhang
    ev = ObjectEvent(t=0.0, polygon=box(front + 0.5, 0.0))
    ahead = np.array([[s, 0.0, 0.0] for s in np.linspace(0, 3.0, 31)])
    w = _watch(ev, ok=True)
    assert w.at_standstill(0.0, (0.0, 0.0, 0.0), 0.0, 1, ahead)[0] == Action.WAIT
    assert w.at_standstill(0.9, (0.0, 0.0, 0.0), 0.0, 1, ahead)[0] == Action.WAIT
    act, res = w.at_standstill(1.0, (0.0, 0.0, 0.0), 0.0, 1, ahead)
    assert act == Action.REPLANNED and res.success and w.replans[0]["status"] == "clothoid"
    bad = _watch(ev, ok=False)
    acts = [bad.at_standstill(t, (0.0, 0.0, 0.0), 0.0, 1, ahead)[0] for t in np.arange(0, 4.5, 0.5)]
    assert acts[-1] == Action.BLOCKED and Action.REPLANNED not in acts
    assert len(bad.replanner.calls) == 4  # at 1, 2, 3 and 4 s: one try per wait_s
    off = Watch([ev], V, PerceptionConfig(latency_s=0.0), MonitorConfig(replan=False), None)
    assert off.replanner is None


# ---------------------------------------------------------------- the lot
def _wall_watch(ok=True, **mon):
    """A watch of a lot with a wall along y = w / 2 + 0.1 (10 cm left of a car on the
    x axis) and no events."""
    y0 = V.width / 2 + 0.1
    wall = shapely.box(-5.0, y0, 20.0, y0 + 1.0)
    cfg = MonitorConfig(**mon)
    return Watch([], V, PerceptionConfig(latency_s=0.0), cfg, FakeReplanner(ok), lot=wall)


AHEAD = np.array([[s, 0.0, 0.0] for s in np.linspace(0.0, 1.5, 16)])


def test_displaced_reference_keeps_the_lateral_error_along_a_curve():
    s = np.linspace(0.0, 1.0, 11)
    r = 5.0  # a left turn of radius 5 m from the origin
    ahead = np.column_stack([r * np.sin(s / r), r * (1 - np.cos(s / r)), s / r])
    car = (0.0, 0.07, 0.0)  # 7 cm left of the reference
    d = SafetyMonitor.displaced(car, ahead)
    # every displaced pose is 7 cm inside the circle (closer to its centre (0, 5))
    assert np.allclose(np.hypot(d[:, 0], d[:, 1] - r), r - 0.07, atol=1e-12)
    assert np.array_equal(d[:, 2], ahead[:, 2])


def test_the_lot_watch_stops_a_car_drifting_towards_a_wall_and_replans():
    w = _wall_watch()
    # on the reference, 10 cm from the wall: no stop (above lot_margin = 3 cm)
    assert not w.must_stop(0.5, (0.0, 0.0, 0.0), 0.5, 0.0, 1, AHEAD)
    assert w.monitor.min_lot_clearance == pytest.approx(0.1, abs=1e-9)
    # 8 cm left of it: 2 cm ahead is below the margin, but not closer than now
    assert not w.must_stop(0.6, (0.0, 0.08, 0.0), 0.5, 0.0, 1, AHEAD)
    # 8 cm left of a reference that comes 2 cm closer to the wall: a stop for the lot
    bend = AHEAD.copy()
    bend[:, 1] = np.linspace(0.0, 0.02, len(bend))
    assert w.must_stop(0.7, (0.0, 0.08, 0.0), 0.5, 0.0, 1, bend)
    assert w.stops[-1]["reason"] == "lot" and w.stops[-1]["clearance_m"] < 0.03
    assert w.reason == "the lot"
    # a reference that itself passes 2 cm from the wall, the car 5 mm off it towards
    # the wall: 1.5 cm is below the margin but not 1.5 cm below the plan's clearance
    close = AHEAD.copy()
    close[:, 1] = np.linspace(0.0, 0.08, len(close))
    assert not w.must_stop(0.8, (0.0, 0.005, 0.0), 0.5, 0.0, 1, close)
    # at standstill: a replan from the estimated pose at once, no waiting
    act, res = w.at_standstill(0.71, (0.0, 0.08, 0.0), 0.0, 1, bend)
    assert act == Action.REPLANNED and res.success
    assert w.replanner.calls == [(0.0, 0.08, 0.0)]
    m = w.metrics(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
    assert (m["stops_for_lot"], m["stops_for_objects"], m["replans"]) == (1, 0, 1)
    assert m["min_predicted_lot_clearance_m"] < 0.03


def test_the_lot_watch_blocks_without_a_plan_and_can_be_switched_off():
    bend = AHEAD.copy()
    bend[:, 1] = np.linspace(0.0, 0.02, len(bend))
    w = _wall_watch(ok=False)
    assert w.must_stop(0.7, (0.0, 0.08, 0.0), 0.5, 0.0, 1, bend)
    assert w.at_standstill(0.8, (0.0, 0.08, 0.0), 0.0, 1, bend)[0] == Action.BLOCKED
    off = _wall_watch(watch_lot=False)
    assert off.monitor.lot is None
    assert not off.must_stop(0.7, (0.0, 0.08, 0.0), 0.5, 0.0, 1, bend)
    assert math.isnan(off.metrics(np.zeros(1), *np.zeros((3, 1)))["min_predicted_lot_clearance_m"])
    with pytest.raises(ConfigError, match=r"MonitorConfig\.lot_margin"):
        MonitorConfig(lot_margin=-0.01)
    with pytest.raises(ConfigError, match=r"MonitorConfig\.watch_lot"):
        MonitorConfig(watch_lot="yes")


# ---------------------------------------------------------------- the final correction
class FakeCorrector(FakeReplanner):
    def correction(self, pose, length):
        self.calls.append((pose, length))
        status = ReplanStatus.CORRECTION if self.ok else ReplanStatus.FAILED
        return Replan(self.ok, status, "fake", method="correction", seconds=0.002)


def test_the_final_correction_only_beyond_its_bounds_and_at_most_max_corrections():
    cfg = MonitorConfig(correct_position=0.03, correct_heading_deg=0.6, max_corrections=2)
    w = Watch([], V, PerceptionConfig(latency_s=0.0), cfg, FakeCorrector(True))
    goal = (0.0, 0.0, 0.0)
    # within both bounds (2.9 cm, 0.59 deg): the run ends, nothing is asked
    assert w.at_goal(10.0, (0.02, -0.021, math.radians(0.59)), goal) is None
    assert w.replanner.calls == [] and w.corrections == []
    # 3.1 cm off, or 0.61 deg: a correction each, of the configured length
    assert w.at_goal(11.0, (0.0, 0.031, 0.0), goal).success
    assert w.at_goal(12.0, (0.0, 0.0, -math.radians(0.61)), goal).success
    assert [c[1] for c in w.replanner.calls] == [cfg.correction_length] * 2
    assert [c["status"] for c in w.corrections] == ["correction", "correction"]
    # the third is refused: max_corrections = 2
    assert w.at_goal(13.0, (0.0, 0.2, 0.0), goal) is None and len(w.corrections) == 2
    m = w.metrics(np.zeros(1), *np.zeros((3, 1)))
    assert m["final_corrections"] == 2 and m["replans"] == 0
    # the goal's own heading counts, modulo 2 pi
    w2 = Watch([], V, PerceptionConfig(latency_s=0.0), cfg, FakeCorrector(False))
    assert w2.at_goal(1.0, (1.0, 2.0, 2 * math.pi + 0.5), (1.0, 2.0, 0.5)) is None
    assert w2.corrections == []
    # a failed correction is recorded, not counted as driven, and gives None
    assert w2.at_goal(2.0, (1.0, 2.1, 0.5), (1.0, 2.0, 0.5)) is None
    assert w2.corrections[0]["status"] == "failed"
    assert w2.metrics(np.zeros(1), *np.zeros((3, 1)))["final_corrections"] == 0
    # a replanner without corrections, or max_corrections = 0: never
    w3 = Watch([], V, PerceptionConfig(), cfg, FakeReplanner(True))
    assert w3.at_goal(1.0, (0.0, 0.5, 0.0), goal) is None
    off = MonitorConfig(max_corrections=0)
    w4 = Watch([], V, PerceptionConfig(), off, FakeCorrector(True))
    assert w4.at_goal(1.0, (0.0, 0.5, 0.0), goal) is None and w4.replanner.calls == []


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("correct_position", 0.0, "> 0"),
        ("correct_heading_deg", -1.0, "> 0"),
        ("correction_length", math.nan, "finite"),
        ("max_corrections", 1.5, "integer"),
    ],
)
def test_final_correction_parameters_are_validated(field, value, expected):
    with pytest.raises(ConfigError, match=rf"MonitorConfig\.{field} = .*{expected}"):
        MonitorConfig(**{field: value})


def test_the_correction_drives_forward_then_the_clothoid_into_the_goal():
    from reachpark.planning.replan import Replanner

    scen = load_scenario("7m-bottom")
    rp = Replanner(scen, lot_clearance=0.03)
    pose = (0.01, -0.04, math.radians(1.5))
    r = rp.correction(pose, 2.5)
    assert r.success and r.status == ReplanStatus.CORRECTION and r.method == "correction"
    p = r.path
    assert p.n_direction_changes == 1 and p.direction[0] == 1 and p.direction[-1] == -1
    assert np.allclose(p.start, pose, atol=1e-12)
    fwd = p[: r.local_start]
    # straight along the heading, 2.5 m
    assert fwd.length == pytest.approx(2.5, abs=1e-9)
    assert np.allclose(fwd.psi, pose[2]) and np.all(fwd.kappa == 0.0)
    assert np.allclose(fwd.end[:2], [pose[0] + 2.5 * math.cos(pose[2]),
                                     pose[1] + 2.5 * math.sin(pose[2])])  # fmt: skip
    # the reverse is the local planner's rollout from there, ending at the goal
    cl = scen.planner.clothoid
    assert abs(p.end[1]) <= cl.eps_y and abs(p.end[2]) <= cl.eps_psi and p.end[0] <= cl.x_stop
    lot = scen.build_lot()
    assert lot.footprint_free(p.resample(0.05).poses, scen.vehicle).all()
    # deep in the slot's back wall's direction the forward drive is long enough; a pose
    # far outside the lot has no free correction
    bad = rp.correction((40.0, 40.0, 0.0), 2.5)
    assert not bad.success and bad.status == ReplanStatus.FAILED and bad.path is None


def test_with_objects_adds_restricted_areas_in_both_frames():
    s = load_scenario("7m-bottom")
    obj = np.asarray(box(8.0, 0.0))
    lot = with_objects(s, [obj]).build_lot()
    pose = np.array([[8.0 - 1.0, 0.0, 0.0]])
    assert s.build_lot().footprint_free(pose, V)[0] and not lot.footprint_free(pose, V)[0]


# ---------------------------------------------------------------- closed loop
def _touched(run, scen):
    """Samples where the car's exact footprint meets an object while it exists."""
    log = run.tracking.log
    hits = 0
    for i in range(len(log["t"])):
        objs = objects_at(scen.parking_events(), float(log["t"][i]))
        if objs:
            p = np.array([[log["x"][i], log["y"][i], log["psi"][i]]])
            hits += int(footprint_distance(scen.vehicle, p, objs)[0] <= 0.0)
    return hits


@pytest.mark.slow
# The pedestrian (a moving object: the car waits, then replans) takes several times
# the box's closed loop: the box in the default run, both in the thorough one.
@pytest.mark.thorough
@pytest.mark.parametrize(
    "name", variants(["7m-bottom-pedestrian", "7m-bottom-box"], ["7m-bottom-box"])
)
def test_the_car_parks_around_objects_and_never_touches_them(name, planners, tmp_path):
    scen = load_scenario(name)
    plan = planners["7m-bottom"].plan()
    run = reachpark.simulate(scen, plan=plan, seed=0)
    assert run.success, run.message
    m = run.metrics
    assert math.hypot(m["final_long_m"], m["final_lat_m"]) <= 0.05
    assert abs(m["final_psi_rad"]) <= math.radians(1.0)
    assert _touched(run, scen) == 0 and m["object_contacts"] == 0
    if name == "7m-bottom-box":
        assert m["stops_for_objects"] >= 1 and m["replans_succeeded"] >= 1
        # the stops and replans are kept in metrics.json and marked in the figures
        log = run.tracking.safety_log
        assert len(log["stops"]) == m["stops_for_objects"]
        assert len(log["replans"]) == m["replans"]
        save_simulation(run, tmp_path / "run")
        rv = run_view(read_run_dir(tmp_path / "run"))
        assert safety_times(rv) == {k: [e["t"] for e in log[k]] for k in ("stops", "replans")}


@pytest.mark.slow
def test_an_object_in_the_slot_ends_blocked_at_standstill(planners):
    scen = load_scenario("7m-bottom-blocked")
    run = reachpark.simulate(scen, plan=planners["7m-bottom"].plan(), seed=0)
    assert not run.success and run.status == "blocked"
    assert run.tracking.log["v"][-1] == 0.0
    assert run.metrics["object_contacts"] == 0 and run.metrics["stops_for_objects"] >= 1


@pytest.mark.slow
def test_the_lot_watch_keeps_a_mismatched_car_off_the_slot_wall(rs_cache):
    """The "mismatch" car (steering gain -5 %, wheelbase +3 %) cannot turn as tight as
    a last reverse planned without the curvature reserve (the clothoid stage at 0.9 of
    the steering limit) at full lock: tracked blindly it drifts into the slot's wall
    (seed 1004); with the default watch it stops for the lot, replans from its
    estimated pose and parks."""
    scen = load_scenario("7m-bottom").with_overrides(
        {
            "controller.estimator": "ekf",
            "controller.mpc.steer_dead_time": 0.06,
            "planner.clothoid.steer_fraction": 0.9,
        }
    )
    plan = Planner(scen, cache_dir=rs_cache).plan()
    blind = reachpark.simulate(
        scen.with_overrides({"simulation.monitor.watch_lot": False}),
        plan=plan, seed=1004, disturbance="mismatch",
    )
    assert blind.status == "collision"
    run = reachpark.simulate(scen, plan=plan, seed=1004, disturbance="mismatch")
    assert run.success, run.message
    m = run.metrics
    assert m["stops_for_lot"] >= 1 and m["replans_succeeded"] >= 1
    assert m["min_predicted_lot_clearance_m"] < scen.simulation.monitor.lot_margin
    assert math.hypot(m["final_long_m"], m["final_lat_m"]) <= 0.05
    stops = run.tracking.safety_log["stops"]
    assert [s["reason"] for s in stops] == ["lot"] * m["stops_for_lot"]


@pytest.mark.slow
def test_a_mismatched_car_off_the_goal_corrects_and_parks_precisely(rs_cache):
    """7m-bottom "mismatch" seed 1014, on the plan without the curvature reserve (the
    clothoid stage at 0.9 of the steering limit), ends its final reverse 2.3 cm /
    1.64 deg from the goal without the final correction; with it (the default) the car
    drives forward, reverses again and parks within 5 cm / 1 deg."""
    scen = load_scenario("7m-bottom").with_overrides(
        {
            "controller.estimator": "ekf",
            "controller.mpc.steer_dead_time": 0.06,
            "planner.clothoid.steer_fraction": 0.9,
        }
    )
    plan = Planner(scen, cache_dir=rs_cache).plan()
    off = reachpark.simulate(
        scen.with_overrides({"simulation.monitor.max_corrections": 0}),
        plan=plan, seed=1014, disturbance="mismatch",
    )
    assert off.metrics["final_corrections"] == 0
    assert abs(off.metrics["final_psi_rad"]) > math.radians(1.0)
    run = reachpark.simulate(scen, plan=plan, seed=1014, disturbance="mismatch")
    m = run.metrics
    assert run.success and m["final_corrections"] >= 1
    assert math.hypot(m["final_long_m"], m["final_lat_m"]) <= 0.05
    assert abs(m["final_psi_rad"]) <= math.radians(1.0)
    assert run.tracking.log["direction"][-1] == -1


def test_no_events_no_watch_unless_the_lot_is_watched():
    from reachpark.simulation.run import watch_for as make_watch

    s = load_scenario("7m-bottom")
    unwatched = s.with_overrides({"simulation.monitor.watch_lot": False})
    assert make_watch(unwatched, None) is None
    w = make_watch(s, None)  # the default: the lot is watched
    assert w is not None and w.monitor.lot is not None and not w.events
    s2 = dataclasses.replace(unwatched, events=(ObjectEvent(polygon=box(8, 0)),))
    assert make_watch(s2.with_overrides({"simulation.monitor.enabled": False}), None) is None
    w2 = make_watch(s2, None)
    assert w2 is not None and w2.monitor.lot is None


def test_studies_vary_when_and_where_an_object_appears(tmp_path):
    from reachpark.studies.study import load_study, parameter_names

    s = load_scenario("7m-bottom-box")
    assert {"events.0.t", "events.0.dx", "events.0.dy"} <= set(parameter_names(s))
    s2 = s.with_overrides({"events.0.t": 2.5, "events.0.dx": -0.5})
    (e,) = s2.events
    assert e.t == 2.5 and e.outline(2.5)[0][0] == pytest.approx(s.events[0].polygon[0][0] - 0.5)
    with pytest.raises(ConfigError, match=r"events\.3\.t: no such event"):
        s.with_overrides({"events.3.t": 1.0})
    with pytest.raises(ConfigError, match=r"events\.0\.until = 0\.5"):
        s.with_overrides({"events.0.until": 0.5})
    f = tmp_path / "study.toml"
    f.write_text(
        'scenarios = ["7m-bottom-box"]\nseeds = [0]\n[parameters]\n"events.0.t" = [1.0, 4.0]\n'
    )
    study = load_study(f)
    assert len(list(study.runs())) == 2
