"""Tests of reachpark.planning.hybrid_astar."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reachpark.config import from_mapping
from reachpark.errors import ConfigError
from reachpark.geometry import wrap_angle
from reachpark.lot import CorridorLotParams, Lot, ObstacleZone
from reachpark.path import Path
from reachpark.planning.collision import BodyModel
from reachpark.planning.hybrid_astar import (
    HybridAStar,
    HybridAStarConfig,
    HybridAStarResult,
    HybridAStarStats,
    SearchStatus,
    plan_hybrid_astar,
)
from reachpark.scenario import load_scenario
from reachpark.vehicle import VehicleParams, body_circles
from suite_profile import count

VEH = VehicleParams()
STATUSES = {
    "solved",
    "time_limit",
    "expansion_limit",
    "no_path",
    "start_in_collision",
    "goal_in_collision",
    "verification_failed",
}
START_UP = (8.15, -4.5, math.pi / 2)
START_DOWN = (8.15, 4.5, -math.pi / 2)
INTERMEDIATE = (8.0, 2.5, 0.9)


@pytest.fixture(scope="module")
def lot() -> Lot:
    return Lot.corridor_lot(CorridorLotParams(corridor_width=7.0), VEH)


@pytest.fixture(scope="module")
def planner(lot: Lot) -> HybridAStar:
    return HybridAStar(lot, VEH)


def _end_error(path: Path, goal: tuple) -> float:
    e = path.end
    return max(abs(e[0] - goal[0]), abs(e[1] - goal[1]), abs(wrap_angle(e[2] - goal[2])))


def _check_solved(res: HybridAStarResult, lot: Lot, planner: HybridAStar, start, goal) -> None:
    assert res.success, res.message
    assert res.status == "solved"
    path = res.path
    assert isinstance(path, Path)
    assert len(path) >= 2
    assert np.allclose(path.start, start, atol=1e-12)
    assert _end_error(path, goal) <= 1e-6
    # exact footprint at every sample, and swept between the samples (1 cm)
    assert lot.footprint_free(path.poses, VEH).all()
    assert lot.footprint_free(path.resample(0.01).poses, VEH).all()
    # curvature within the planner's (and so the vehicle's) limit
    assert np.all(np.abs(path.kappa) <= planner.max_curvature + 1e-12)
    assert planner.max_curvature < VEH.max_curvature
    # sampling
    assert np.all(np.diff(path.s) <= 0.05 + 1e-9)
    assert np.all(np.hypot(np.diff(path.x), np.diff(path.y)) <= 0.05 + 1e-9)
    # cusps repeat the pose with the new direction
    for i in path.cusps:
        assert path.s[i] == path.s[i - 1]
        assert np.allclose(path.poses[i], path.poses[i - 1])
    # heading changes agree with curvature and direction
    ds = np.diff(path.s)
    assert np.allclose(np.diff(path.psi), path.kappa[1:] * path.direction[1:] * ds, atol=1e-6)
    assert res.body_model == planner.config.body
    assert res.stats.expansions >= 1
    assert res.stats.time_s > 0
    assert math.isfinite(res.cost)


# ---------------------------------------------------------------------- queries
def test_straight_goal_ahead(lot: Lot, planner: HybridAStar) -> None:
    start, goal = (8.15, -4.0, math.pi / 2), (8.15, 1.0, math.pi / 2)
    res = planner.plan(start, goal)
    _check_solved(res, lot, planner, start, goal)
    assert res.path is not None
    assert res.path.length == pytest.approx(5.0, abs=1e-9)
    assert res.path.n_direction_changes == 0
    assert np.all(res.path.direction == 1)
    assert np.allclose(res.path.kappa, 0.0)


def test_goal_behind_needs_reverse(lot: Lot, planner: HybridAStar) -> None:
    start, goal = (8.15, 1.0, math.pi / 2), (8.15, -3.0, math.pi / 2)
    res = planner.plan(start, goal)
    _check_solved(res, lot, planner, start, goal)
    assert res.path is not None
    assert np.all(res.path.direction == -1)
    assert res.path.length == pytest.approx(4.0, abs=1e-9)


@pytest.mark.parametrize("start", [START_UP, START_DOWN], ids=["heading+y", "heading-y"])
def test_typical_query(lot: Lot, planner: HybridAStar, start: tuple) -> None:
    res = planner.plan(start, INTERMEDIATE)
    _check_solved(res, lot, planner, start, INTERMEDIATE)
    if start == START_DOWN:
        assert res.path is not None
        assert res.path.n_direction_changes >= 1
    assert res.stats.closest_approach_m >= 0
    assert res.stats.n_nodes >= 1


def test_six_metre_corridor_turnaround() -> None:
    lot6 = Lot.corridor_lot(CorridorLotParams(corridor_width=6.0), VEH)
    ha = HybridAStar(lot6, VEH)
    start, goal = (7.65, 4.5, -math.pi / 2), (7.2, 2.0, 0.7)
    res = ha.plan(start, goal)
    _check_solved(res, lot6, ha, start, goal)


def test_convenience_function(lot: Lot) -> None:
    res = plan_hybrid_astar(lot, VEH, START_UP, INTERMEDIATE)
    assert res.success
    res2 = plan_hybrid_astar(lot, VEH, START_UP, INTERMEDIATE, HybridAStarConfig())
    assert res2.path is not None and res.path is not None
    assert np.allclose(res2.path.poses, res.path.poses)


def test_repeated_queries_are_deterministic(planner: HybridAStar) -> None:
    a = planner.plan(START_DOWN, INTERMEDIATE)
    b = planner.plan(START_DOWN, INTERMEDIATE)
    assert a.path is not None and b.path is not None
    assert a.stats.expansions == b.stats.expansions
    assert np.array_equal(a.path.poses, b.path.poses)


def test_result_to_dict(planner: HybridAStar) -> None:
    d = planner.plan(START_UP, INTERMEDIATE).to_dict()
    assert d["success"] is True and d["status"] == "solved"
    assert d["body_model"] == "exact"
    assert set(d["path"]) == {"s", "x", "y", "psi", "kappa", "direction"}
    f = planner.plan((8.15, -4.5, -math.pi / 2), INTERMEDIATE).to_dict()
    assert f["path"] is None and f["cost"] is None


def test_collision_test_matches_the_exact_footprint(planner: HybridAStar, lot: Lot) -> None:
    rng = np.random.default_rng(3)
    xmin, ymin, xmax, ymax = lot.bounds
    poses = np.column_stack(
        [
            rng.uniform(xmin, xmax, 400),
            rng.uniform(ymin, ymax, 400),
            rng.uniform(-math.pi, math.pi, 400),
        ]
    )
    ours = np.array([planner.pose_free(p) for p in poses])
    assert np.array_equal(ours, lot.footprint_free(poses, VEH))
    assert 0 < ours.sum() < len(ours)


def test_circle_cover_matches_lot_circles(lot: Lot) -> None:
    rng = np.random.default_rng(4)
    xmin, ymin, xmax, ymax = lot.bounds
    poses = np.column_stack(
        [
            rng.uniform(xmin, xmax, 400),
            rng.uniform(ymin, ymax, 400),
            rng.uniform(-math.pi, math.pi, 400),
        ]
    )
    ha = HybridAStar(lot, VEH, HybridAStarConfig(body="circles4"))
    ours = np.array([ha.pose_free(p) for p in poses])
    ref = lot.circles_free(poses, body_circles(VEH, 4), ha.config.distance_field_resolution)
    assert np.array_equal(ours, ref)
    # circle-free poses are footprint-free (the cover contains the body)
    assert np.all(lot.footprint_free(poses[ours], VEH))


def test_start_equals_goal(planner: HybridAStar) -> None:
    res = planner.plan(INTERMEDIATE, INTERMEDIATE)
    assert res.success
    assert res.path is not None
    assert len(res.path) >= 1
    assert res.path.length == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------------- failures
def _check_failed(res: HybridAStarResult, status: str) -> None:
    assert not res.success
    assert res.status == status
    assert res.path is None
    assert res.message
    assert isinstance(res.stats, HybridAStarStats)
    assert res.stats.time_s >= 0
    assert not math.isfinite(res.cost)


def test_wall_clock_guard_fires_and_says_so(lot: Lot) -> None:
    cfg = HybridAStarConfig(wall_time_limit_s=1e-9)
    ha = HybridAStar(lot, VEH, cfg)
    res = ha.plan(START_DOWN, INTERMEDIATE)
    _check_failed(res, "time_limit")
    assert res.status is SearchStatus.TIME_LIMIT
    assert "wall_time_limit_s" in res.message and "machine load" in res.message
    # the guard is read between chunks of 64 expansions: the first chunk ran
    assert 0 < res.stats.expansions <= 64
    assert res.stats.n_nodes > 1
    assert math.isfinite(res.stats.closest_approach_m)


def test_default_stop_is_counted_work_not_the_clock(lot: Lot) -> None:
    assert HybridAStarConfig().wall_time_limit_s is None
    cfg = HybridAStarConfig(max_expansions=50)
    res = HybridAStar(lot, VEH, cfg).plan(START_DOWN, INTERMEDIATE)
    _check_failed(res, "expansion_limit")
    assert res.status is SearchStatus.EXPANSION_LIMIT
    assert res.stats.expansions == 50
    assert "expansion limit of 50" in res.message


def test_same_budget_same_result(lot: Lot) -> None:
    """Two queries with the same budget expand the same nodes and find the same path."""
    runs = [HybridAStar(lot, VEH).plan(START_DOWN, INTERMEDIATE) for _ in range(2)]
    a, b = runs
    assert a.success and b.success
    assert a.stats.expansions == b.stats.expansions and a.stats.n_nodes == b.stats.n_nodes
    assert np.array_equal(a.path.poses, b.path.poses) and a.cost == b.cost


def test_time_limit_s_is_a_deprecated_name_of_the_guard() -> None:
    with pytest.warns(FutureWarning, match="time_limit_s"):
        cfg = from_mapping(HybridAStarConfig, {"time_limit_s": 2.0})
    assert cfg.wall_time_limit_s == 2.0
    with pytest.raises(ConfigError, match=r"time_limit_s.*not both"):
        from_mapping(HybridAStarConfig, {"time_limit_s": 2.0, "wall_time_limit_s": 1.0})
    with pytest.warns(FutureWarning, match="time_limit_s"):
        scen = load_scenario("7m-free", {"planner.hybrid_astar.time_limit_s": 3.0})
    assert scen.planner.hybrid_astar.wall_time_limit_s == 3.0
    with pytest.raises(ConfigError, match=r"planner\.hybrid_astar\.wall_time_limit_s = -1"):
        load_scenario("7m-free", {"planner.hybrid_astar.wall_time_limit_s": -1})


def test_expansion_limit_honoured(lot: Lot) -> None:
    ha = HybridAStar(lot, VEH, HybridAStarConfig(max_expansions=10))
    res = ha.plan(START_DOWN, INTERMEDIATE)
    _check_failed(res, "expansion_limit")
    assert res.stats.expansions == 10
    assert res.stats.rs_attempts >= 1
    assert "expansion limit of 10" in res.message
    d = res.stats.to_dict()
    assert set(d) == {
        "expansions", "time_s", "rs_attempts", "closest_approach_m", "n_nodes",
        "goal_records", "rejected",
    }  # fmt: skip


def test_start_in_collision(planner: HybridAStar) -> None:
    # heading -y at the bottom end of the corridor: the nose is in the wall
    res = planner.plan((8.15, -4.5, -math.pi / 2), INTERMEDIATE)
    _check_failed(res, "start_in_collision")
    assert "start" in res.message and "exact" in res.message


def test_goal_in_collision(planner: HybridAStar) -> None:
    res = planner.plan(START_UP, (8.15, 5.9, math.pi / 2))
    _check_failed(res, "goal_in_collision")
    assert "goal" in res.message


def test_no_path_when_the_corridor_is_blocked() -> None:
    wall = ObstacleZone("barrier", ((-2.0, -1.0), (12.0, -1.0), (12.0, -0.5), (-2.0, -0.5)))
    lot_b = Lot.corridor_lot(CorridorLotParams(obstacle_zones=(wall,)), VEH)
    ha = HybridAStar(lot_b, VEH)
    start, goal = (7.0, -4.5, 0.0), (7.0, 2.5, 0.0)
    assert ha.pose_free(start) and ha.pose_free(goal)
    res = ha.plan(start, goal)
    _check_failed(res, "no_path")
    assert "exhausted" in res.message


# ------------------------------------------------------------------ body models
@pytest.mark.parametrize("model", [m for m in BodyModel if m is not BodyModel.EXACT])
def test_body_models_cover_the_footprint(model: BodyModel) -> None:
    body = body_circles(VEH, int(model.removeprefix("circles")))
    xr, xf, hw = -VEH.rear_overhang, VEH.length - VEH.rear_overhang, VEH.width / 2
    u, v = np.meshgrid(np.linspace(xr, xf, 80), np.linspace(-hw, hw, 30))
    pts = np.column_stack([u.ravel(), v.ravel()])
    off = np.asarray(body.offsets)
    d = np.hypot(pts[:, :1] - off[None, :], pts[:, 1:2])
    assert np.all(d.min(axis=1) <= body.radius + 1e-12)


@pytest.mark.parametrize("model", ["circles2", "circles3", "circles4"])
def test_other_body_models_plan(lot: Lot, model: str) -> None:
    ha = HybridAStar(lot, VEH, HybridAStarConfig(body=model))
    res = ha.plan(START_UP, INTERMEDIATE)
    assert res.body_model == model
    if res.success:
        _check_solved(res, lot, ha, START_UP, INTERMEDIATE)
    else:
        assert model in res.message


# ----------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("xy_resolution", 0.0),
        ("yaw_resolution", -0.1),
        ("motion_length", 0.1),
        ("n_steer", 4),
        ("n_steer", 1),
        ("steer_fraction", 1.2),
        ("reverse_cost", 0.5),
        ("heuristic_weight", 0.9),
        ("rs_interval", 0),
        ("wall_time_limit_s", 0.0),
        ("wall_time_limit_s", float("nan")),
        ("max_expansions", 0),
        ("collision_step", 0.2),
        ("path_step", 0.1),
        ("body", "circles9"),
        ("body", "circles"),
        ("safety_margin", -0.1),
        ("verify_footprint", "yes"),
    ],
)
def test_config_validation(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        replace(HybridAStarConfig(), **{field: value})


def test_bad_query_input(planner: HybridAStar, lot: Lot) -> None:
    with pytest.raises(ConfigError, match="start"):
        planner.plan((1.0, 2.0), INTERMEDIATE)
    with pytest.raises(ConfigError, match="goal"):
        planner.plan(START_UP, (1.0, float("nan"), 0.0))
    with pytest.raises(ConfigError, match="config"):
        HybridAStar(lot, VEH, {"xy_resolution": 0.2})  # type: ignore[arg-type]


def test_config_to_dict_round_trip() -> None:
    cfg = HybridAStarConfig(xy_resolution=0.2, motion_length=0.4)
    assert HybridAStarConfig(**cfg.to_dict()) == cfg


# ------------------------------------------------------------------ properties
@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    x=st.floats(5.9, 10.4),
    y_frac=st.floats(0.0, 1.0),
    heading=st.sampled_from([math.pi / 2, -math.pi / 2]),
    dpsi=st.floats(-0.3, 0.3),
)
def test_random_starts_solve_or_explain(
    planner: HybridAStar, lot: Lot, x: float, y_frac: float, heading: float, dpsi: float
) -> None:
    # y range where the body fits between the corridor ends for this heading
    y = -4.5 + 6.3 * y_frac
    if heading < 0:
        y = -y
    start = (x, y, heading + dpsi)
    res = planner.plan(start, INTERMEDIATE)
    assert res.status in STATUSES
    if res.success:
        _check_solved(res, lot, planner, start, INTERMEDIATE)
    else:
        assert res.path is None
        assert res.message
        if res.status == "start_in_collision":
            assert not planner.pose_free(start)
        else:
            assert res.stats.expansions > 0


# ------------------------------------------------------------- grid heuristic
def test_grid_heuristic(planner: HybridAStar) -> None:
    grid = planner.grid
    d = grid.distances(*INTERMEDIATE[:2])
    assert d.shape == (grid.nx, grid.ny)
    c = grid.cell(*INTERMEDIATE[:2])
    assert c is not None
    assert d[c] == 0.0
    assert np.all(d[grid.free] >= 0)
    assert np.all(np.isinf(d[~grid.free]))
    # never below the straight-line distance between cell centres
    i, j = np.nonzero(np.isfinite(d))
    ci = grid.x0 + (c[0] + 0.5) * grid.resolution
    cj = grid.y0 + (c[1] + 0.5) * grid.resolution
    xs = grid.x0 + (i + 0.5) * grid.resolution
    ys = grid.y0 + (j + 0.5) * grid.resolution
    assert np.all(d[i, j] >= np.hypot(xs - ci, ys - cj) - 1e-9)
    # cached per goal cell
    assert grid.distances(*INTERMEDIATE[:2]) is d
    assert grid.cell(-100.0, 0.0) is None


def test_blocked_lot_gives_no_route_message() -> None:
    wall = ObstacleZone("barrier", ((-2.0, -1.0), (12.0, -1.0), (12.0, -0.5), (-2.0, -0.5)))
    lot_b = Lot.corridor_lot(CorridorLotParams(obstacle_zones=(wall,)), VEH)
    res = HybridAStar(lot_b, VEH).plan((7.0, -4.5, 0.0), (7.0, 2.5, 0.0))
    assert res.status == "no_path"
    assert "no route" in res.message
    assert res.stats.expansions <= 2


# ---------------------------------------------------------------- verification
class _RejectingLot:
    """A lot whose exact footprint test rejects everything (to exercise the check)."""

    def __init__(self, lot: Lot) -> None:
        self._lot = lot

    def __getattr__(self, name: str) -> object:
        return getattr(self._lot, name)

    def footprint_free(
        self, poses: np.ndarray, vehicle: VehicleParams, margin: float = 0.0
    ) -> np.ndarray:
        return np.zeros(len(np.atleast_2d(poses)), dtype=bool)


def test_exact_footprint_verification_failure_is_reported(lot: Lot) -> None:
    ha = HybridAStar(_RejectingLot(lot), VEH)  # type: ignore[arg-type]
    res = ha.plan(START_UP, INTERMEDIATE)
    _check_failed(res, "verification_failed")
    assert "exact footprint" in res.message
    off = HybridAStar(_RejectingLot(lot), VEH, HybridAStarConfig(verify_footprint=False))  # type: ignore[arg-type]
    assert off.plan(START_UP, INTERMEDIATE).success


# ------------------------------------------------------------------------ slow
@pytest.mark.slow
@pytest.mark.thorough
@pytest.mark.parametrize("width", [6.0, 7.0])
def test_many_random_queries(width: float) -> None:
    """Random aisle queries (the first 60 of the seeded 400 by default, all 400 in the
    thorough profile): every plan is checked, at least 37.5 % of the draws are solved."""
    lot_w = Lot.corridor_lot(CorridorLotParams(corridor_width=width), VEH)
    ha = HybridAStar(lot_w, VEH)
    rng = np.random.default_rng(42)
    xc = 4.655 + width / 2
    n_solved = 0
    n_draws = count(60, 400)
    for _ in range(n_draws):
        h = rng.choice([1.0, -1.0]) * math.pi / 2
        y = rng.uniform(-4.5, 1.8) * np.sign(h)
        start = (xc + rng.uniform(-0.6, 0.6), y, h + rng.uniform(-0.2, 0.2))
        goal = (xc + rng.uniform(-0.8, 0.3), rng.uniform(-2.5, 2.5), rng.uniform(0.4, 1.1))
        if not (ha.pose_free(start) and ha.pose_free(goal)):
            continue
        res = ha.plan(start, goal)
        if res.success:
            n_solved += 1
            _check_solved(res, lot_w, ha, start, goal)
        else:
            assert res.status in STATUSES - {"solved"}
            assert res.message
    assert n_solved >= 0.375 * n_draws  # 150 of 400


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("set_shot_offsets", ()),
        ("set_shot_offsets", (1.0, 20.0)),
        ("set_patience", -1),
        ("max_rejections", 0),
        ("set_representatives", 0),
        ("set_direction_change_cost", -1.0),
        ("set_probe_length", -0.5),
        ("set_probe_length", 12.0),
        ("set_probe_heading_tolerance", 2.0),
    ],
)
def test_goal_set_config_validation(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        HybridAStarConfig(**{field: value})
