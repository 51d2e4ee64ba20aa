import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

import reachpark
from reachpark.errors import ConfigError, ScenarioError
from reachpark.frames import plan_in_frame, scenario_in_world, simulation_in_frame
from reachpark.geometry import wrap_angle
from reachpark.path import Path
from reachpark.planning.pipeline import Planner
from reachpark.planning.reachable import grid_axes
from reachpark.vehicle import VehicleParams
from reachpark.world import FrameTransform, classify_slot, goal_from_slot_corners

coord = st.floats(-200.0, 200.0, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(coord, coord, angle, st.lists(st.tuples(coord, coord, angle), min_size=1, max_size=20))
def test_pose_and_point_round_trips(tx, ty, th, poses):
    tf = FrameTransform(tx, ty, th)
    p = np.asarray(poses, dtype=float)
    w = tf.poses_to_world(p)
    back = tf.poses_to_parking(w)
    assert np.abs(back[:, :2] - p[:, :2]).max() < 1e-12 * max(1.0, np.abs(p[:, :2]).max())
    assert np.abs(wrap_angle(back[:, 2] - p[:, 2])).max() < 1e-12
    # the other way round, and the translation/rotation itself
    again = tf.poses_to_world(tf.poses_to_parking(w))
    assert np.abs(again[:, :2] - w[:, :2]).max() < 1e-12 * max(1.0, np.abs(w[:, :2]).max())
    assert np.allclose(tf.points_to_world([0.0, 0.0]), [tx, ty], atol=1e-12)
    assert np.allclose(tf.goal[:2], [tx, ty]) and abs(wrap_angle(tf.goal[2] - th)) < 1e-12


def test_path_polygon_and_identity_round_trips():
    tf = FrameTransform(12.5, -3.0, 2.1)
    path = Path.from_poses([[0, 0, 0], [1, 0.1, 0.2], [2, 0.4, 0.4]], -1)
    w = tf.path_to_world(path)
    b = tf.path_to_parking(w)
    assert np.abs(b.poses - path.poses).max() < 1e-12
    assert np.array_equal(w.s, path.s) and np.array_equal(w.kappa, path.kappa)
    assert np.array_equal(w.direction, path.direction)
    poly = Polygon([(0, 0), (2, 0), (2, 1), (0, 1)], [[(0.5, 0.2), (1, 0.2), (1, 0.6)]])
    back = tf.polygon_to_parking(tf.polygon_to_world(poly))
    assert back.equals_exact(poly, 1e-12) and len(back.interiors) == 1
    assert FrameTransform.identity().is_identity and not tf.is_identity


def test_goal_from_slot_corners_rule():
    veh = VehicleParams()
    # slot along +y, back edge at y = 0 (first two corners), mouth at y = 5.5
    g = goal_from_slot_corners([[0, 0], [2.9, 0], [2.9, 5.5], [0, 5.5]], veh, margin=0.2)
    assert np.allclose(g, [1.45, veh.rear_overhang + 0.2, math.pi / 2])
    # a short slot centres the car
    g = goal_from_slot_corners([[0, 0], [0, -2.5], [4.6, -2.5], [4.6, 0]], veh, margin=0.5)
    assert np.allclose(g[:2], [(4.6 - veh.length) / 2 + veh.rear_overhang, -1.25])
    assert abs(g[2]) < 1e-12
    with pytest.raises(ConfigError, match="slot width"):
        goal_from_slot_corners([[0, 0], [1.5, 0], [1.5, 5.5], [0, 5.5]], veh)
    with pytest.raises(ConfigError, match="slot length"):
        goal_from_slot_corners([[0, 0], [2.9, 0], [2.9, 4.0], [0, 4.0]], veh)


WORLD_TOML = """
name = "world-demo"
[lot]
type = "world"
slot_corners = [[10.0, 20.0], [12.9, 20.0], [12.9, 25.5], [10.0, 25.5]]
goal_margin = 0.0
boundary = [[-2.0, 14.0], [25.0, 14.0], [25.0, 33.5], [-2.0, 33.5]]
[[lot.obstacles]]
name = "parked"
polygon = [[13.3, 20.0], [15.2, 20.0], [15.2, 24.3], [13.3, 24.3]]
[[lot.obstacles]]
name = "parked"
polygon = [[7.7, 20.0], [9.6, 20.0], [9.6, 24.3], [7.7, 24.3]]
[[lot.obstacles]]
name = "pillar"
polygon = [[17.0, 30.0], [17.6, 30.0], [17.6, 30.6], [17.0, 30.6]]
[start]
x = 4.0
y = 28.5
psi_deg = 0.0
"""


def test_world_scenario_from_toml(tmp_path):
    f = tmp_path / "w.toml"
    f.write_text(WORLD_TOML)
    s = reachpark.load_scenario(f)
    assert s.frame == "world"
    tf = s.world_transform
    assert np.allclose(tf.goal, [11.45, 20.0 + s.vehicle.rear_overhang, math.pi / 2])
    # the start in the parking frame: 28.5 - goal y out of the slot, 7.45 m to the side
    sp = s.start_pose
    assert np.allclose(sp[:2], [28.5 - tf.goal[1], 7.45]) and abs(sp[2] + math.pi / 2) < 1e-12
    lot = s.build_lot()
    assert lot.params is None and lot.grid_region is not None
    assert abs(lot.slot.bounds[2] - (5.5 - s.vehicle.rear_overhang)) < 1e-9
    xs, _, _ = grid_axes(lot, s.vehicle, s.planner.reachable)
    # down to the heading-dependent approach bound, on the lattice of the resolution
    mouth = 5.5 - s.vehicle.rear_overhang
    low = mouth + min(s.vehicle.rear_overhang, s.vehicle.width / 2)
    res = s.planner.reachable.resolution_x
    assert xs[0] == pytest.approx(math.floor(low / res + 1e-9) * res)
    assert np.allclose(xs / res, np.round(xs / res), atol=1e-9)
    assert classify_slot(lot, s.vehicle).perpendicular_reverse
    # a copy via to_dict (what plan.json / metrics.json carry) rebuilds the same lot
    from reachpark.scenario import scenario_from_mapping

    s2 = scenario_from_mapping({k: v for k, v in s.to_dict().items() if k != "source"})
    assert s2.lot == s.lot and np.allclose(s2.start_pose, sp)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t.replace('type = "world"', 'type = "map"'), "lot.type = 'map'"),
        (
            lambda t: t.replace(
                "slot_corners = [[10.0, 20.0], [12.9, 20.0], [12.9, 25.5], [10.0, 25.5]]", ""
            ),
            "lot.goal: missing",
        ),
        (
            lambda t: t.replace("[17.6, 30.0], [17.6, 30.6]", "[17.6, 30.6], [17.6, 30.0]"),
            r"lot.obstacles\[2\].*simple polygon",
        ),
        (lambda t: t.replace("x = 4.0", "x = 11.0\n").replace("y = 28.5", "y = 22.0"), "collides"),
        (lambda t: t.replace("goal_margin = 0.0", "goal_margn = 0.0"), "goal_margin"),
    ],
)
def test_world_scenario_errors_name_key_and_value(tmp_path, edit, match):
    f = tmp_path / "w.toml"
    f.write_text(edit(WORLD_TOML))
    with pytest.raises(ScenarioError, match=match) as exc:
        reachpark.load_scenario(f)
    assert str(f) in str(exc.value)


@pytest.fixture(scope="module")
def rotated(planners):
    base = planners["7m-bottom"]
    # the paper's grid, given: a derived grid reaches closer to the mouth
    xs, ys, _ = grid_axes(base.lot, base.vehicle, base.scenario.planner.reachable)
    world = scenario_in_world(base.scenario, 25.0, -10.0, 130.0).with_overrides(
        {
            "planner.reachable.x_range": [float(xs[0]), float(xs[-1])],
            "planner.reachable.y_range": [float(ys[0]), float(ys[-1])],
        }
    )
    return base, Planner(world)


def test_rotated_paper_scenario_gives_the_same_plan(rotated):
    base, wpl = rotated
    assert wpl.scenario.frame == "world"
    # same grid (the paper's bounds, given) and the same sets
    gw = grid_axes(wpl.lot, wpl.vehicle, wpl.scenario.planner.reachable)
    gb = grid_axes(base.lot, base.vehicle, base.scenario.planner.reachable)
    for a, b in zip(gw, gb, strict=True):
        assert len(a) == len(b) and np.abs(a - b).max() < 1e-9
    assert wpl.reachable_set.n_collision_free == base.reachable_set.n_collision_free
    pb, pw = base.plan(), wpl.plan()
    assert pb.success and pw.success, (pb.message, pw.message)
    assert pw.gear_shifts == pb.gear_shifts
    assert np.abs(pw.path.poses - pb.path.poses).max() < 1e-9
    tf = wpl.scenario.world_transform
    ww = pw.in_frame("world")
    assert ww.frame == "world" and ww.reachable_set is None
    assert np.abs(ww.path.poses[:, :2] - tf.points_to_world(pb.path.poses[:, :2])).max() < 1e-9
    assert np.allclose(ww.path.end[:2], [25.0, -10.0], atol=0.03)
    assert np.allclose(ww.start, wpl.scenario.start.pose, atol=1e-9)
    back = ww.in_frame("parking")
    assert np.abs(back.path.poses - pw.path.poses).max() < 1e-12
    d = pw.to_dict(frame="world")
    assert d["frame"] == "world" and d["method"] == "reachable"
    assert np.allclose(d["goal"][:2], [25.0, -10.0])
    a0 = np.asarray(d["lot"]["restricted_areas"][0])
    a0p = np.asarray(pw.lot.to_dict()["restricted_areas"][0])
    assert np.abs(tf.points_to_parking(a0) - a0p).max() < 1e-12
    assert pw.to_dict()["frame"] == "parking"
    with pytest.raises(ConfigError, match="frame"):
        plan_in_frame(pw, "map")


def test_simulation_in_frame_moves_the_log(rotated):
    from reachpark.simulation.run import SimulationResult
    from reachpark.simulation.tracking import LOG_COLUMNS, TrackingResult

    _, wpl = rotated
    p = wpl.plan()
    n = 5
    log = {k: np.zeros(n) for k in LOG_COLUMNS}
    log["x"] = np.linspace(0, 4, n)
    log["x_ref"] = log["x"].copy()
    log["e_lat"] = np.full(n, 0.01)
    tr = TrackingResult(True, "parked", "ok", log, {})
    res = SimulationResult(True, "completed", "ok", wpl.scenario, p, tr, {})
    w = simulation_in_frame(res, "world")
    tf = wpl.scenario.world_transform
    xy = tf.points_to_world(np.column_stack([log["x"], log["y"]]))
    assert np.allclose(w.tracking.log["x"], xy[:, 0]) and np.allclose(w.tracking.log["y"], xy[:, 1])
    assert np.allclose(w.tracking.log["psi"], tf.se2.theta)
    assert np.array_equal(w.tracking.log["e_lat"], log["e_lat"])
    assert w.plan.frame == "world"
    back = simulation_in_frame(w, "parking")
    assert np.abs(back.tracking.log["x"] - log["x"]).max() < 1e-12
    assert simulation_in_frame(res, "parking") is res


def test_corridor_lots_classify_as_reverse_perpendicular(planners):
    pl = planners["7m-free"]
    c = classify_slot(pl.lot, pl.vehicle)
    assert c.perpendicular_reverse, c.message


def test_world_toml_plans_and_takes_explicit_grid_bounds(tmp_path):
    f = tmp_path / "w.toml"
    f.write_text(WORLD_TOML)
    # the start drives towards -y of the parking frame: the mirrored psi_pref
    s = reachpark.load_scenario(f, {"planner.selection.psi_pref_deg": -45.0})
    p = Planner(s).plan()
    assert p.success, p.message
    assert p.verification.ok and p.intermediate[2] < 0
    w = p.in_frame("world")
    assert np.allclose(w.path.end[:2], s.world_transform.goal[:2], atol=0.03)
    ov = {"planner.reachable.x_range": [6.8, 8.0], "planner.reachable.y_range": [-5.0, 5.0]}
    s2 = reachpark.load_scenario(f, ov)
    xs, ys, _ = grid_axes(s2.build_lot(), s2.vehicle, s2.planner.reachable)
    assert (xs[0], ys[0], ys[-1]) == (6.8, -5.0, 5.0) and xs[-1] == pytest.approx(8.0)
