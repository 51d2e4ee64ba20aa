import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.errors import ConfigError
from reachpark.lot import CorridorLotParams, Lot, ObstacleZone, mark_intersecting
from reachpark.vehicle import VehicleParams, body_circles, footprint

V = VehicleParams()


@pytest.fixture(scope="module")
def lot7():
    return Lot.corridor_lot(CorridorLotParams(corridor_width=7.0), V)


def test_table_one_geometry(lot7):
    assert lot7.slot.bounds == pytest.approx((-0.845, -1.45, 4.655, 1.45))
    assert lot7.corridor.bounds == pytest.approx((4.655, -6.0, 11.655, 6.0))
    names = set(lot7.zone_names)
    assert {"parked", "curb", "wall"} <= names


def test_goal_pose_is_free_with_every_body_model(lot7):
    goal = np.zeros((1, 3))
    assert lot7.footprint_free(goal, V)[0]
    for n in (2, 3, 4):
        assert lot7.circles_free(goal, body_circles(V, n))[0]


def test_parked_neighbours_are_obstacles(lot7):
    # the ego parked in the neighbouring slot overlaps the parked vehicle
    assert not lot7.footprint_free([[0.0, 2.9, 0.0]], V)[0]
    assert not lot7.footprint_free([[0.0, 0.0, np.pi / 2]], V)[0]


@settings(max_examples=60, deadline=None)
@given(st.floats(-1.0, 12.0), st.floats(-6.0, 6.0), st.floats(-np.pi, np.pi))
def test_exact_footprint_test_agrees_with_shapely(x, y, psi):
    lot = Lot.corridor_lot(CorridorLotParams(), V)
    poly = shapely.Polygon(footprint(V, [[x, y, psi]])[0])
    expected = lot.workspace.contains(poly) and not any(
        poly.intersects(a) for a in lot.restricted_areas
    )
    assert lot.footprint_free([[x, y, psi]], V)[0] == expected


def test_circle_test_is_conservative(lot7):
    rng = np.random.default_rng(1)
    poses = rng.uniform([-1, -6, -np.pi], [12, 6, np.pi], (5000, 3))
    for n in (2, 4):
        circ = lot7.circles_free(poses, body_circles(V, n))
        exact = lot7.footprint_free(poses, V)
        assert not np.any(circ & ~exact)


def test_distance_field_is_a_lower_bound(lot7):
    rng = np.random.default_rng(2)
    x = rng.uniform(-1.5, 12.0, 3000)
    y = rng.uniform(-6.5, 6.5, 3000)
    lb = lot7.distance_field().query(x, y)
    exact = lot7.clearance(x, y)
    assert np.all(lb <= exact + 1e-9)
    assert np.median(exact - lb) < 0.06  # and a tight one


def _polygon(cx, cy, r, n, seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    u = rng.uniform(0.2, 1.0, n)
    return shapely.make_valid(
        shapely.Polygon(np.column_stack([cx + r * u * np.cos(t), cy + r * u * np.sin(t)]))
    )


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-1, 4),
            st.floats(-1, 4),
            st.floats(0.01, 2),
            st.integers(3, 9),
            st.integers(0, 999),
        ),
        min_size=1,
        max_size=5,
    ),
    st.sampled_from([0.05, 0.1, 0.25]),
)
def test_mark_intersecting_equals_the_whole_grid_test(shapes, res):
    """Testing the points in each part's box marks what testing every point marks
    (also points exactly on a boundary: the grid and the polygons share coordinates)."""
    area = shapely.union_all([_polygon(*s) for s in shapes] + [shapely.box(0.0, 0.0, 1.0, 1.0)])
    gx = -1.5 + res * np.arange(int(7 / res))
    gy = -1.5 + res * np.arange(int(6 / res))
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    occ = np.zeros(X.shape, dtype=bool)
    mark_intersecting(occ, area, gx, gy)
    assert np.array_equal(occ, shapely.intersects_xy(area, X, Y))
    assert occ.any()


def test_obstacle_zone_validation():
    with pytest.raises(ConfigError, match="polygon"):
        ObstacleZone("z", ((0, 0), (1, 1)))
    with pytest.raises(ConfigError, match="corridor_width"):
        CorridorLotParams(corridor_width=-6.0)
    with pytest.raises(ConfigError, match="slot_width"):
        Lot.corridor_lot(CorridorLotParams(slot_width=1.8), V)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-1.0, 12.0), st.floats(-6.0, 6.0), st.floats(-np.pi, np.pi)),
        min_size=1,
        max_size=25,
    ),
    st.integers(1, 7),
    st.sampled_from([0.0, 0.1]),
)
def test_footprint_check_equals_the_two_tests(poses, stride, margin):
    lot = Lot.corridor_lot(CorridorLotParams(corridor_width=7.0), V)
    p = np.array(poses)
    free, clear = lot.footprint_check(p, V, margin, clearance_stride=stride)
    np.testing.assert_array_equal(free, lot.footprint_free(p, V, margin))
    np.testing.assert_array_equal(clear, lot.footprint_clearance(p[::stride], V, margin))
    assert clear.shape == (len(p[::stride]),)


def test_footprint_clearance_is_the_distance_of_a_free_footprint(lot7):
    # the goal footprint is free: its clearance is its exact distance to the areas
    poly = shapely.Polygon(footprint(V, [[0.0, 0.0, 0.0]])[0])
    d_areas = [poly.distance(a) for a in lot7.restricted_areas]
    expected = min([*d_areas, poly.distance(lot7.workspace.exterior)])
    assert lot7.footprint_clearance([[0.0, 0.0, 0.0]], V)[0] == pytest.approx(expected, abs=1e-12)
    # a colliding footprint (over the parked neighbour) has clearance 0
    assert lot7.footprint_clearance([[0.0, 2.9, 0.0]], V)[0] == 0.0


@pytest.mark.parametrize("stride", [0, -1, 1.5, True, "2"])
def test_footprint_check_refuses_a_bad_stride(lot7, stride):
    with pytest.raises(ConfigError, match=r"footprint\.clearance_stride"):
        lot7.footprint_check(np.zeros((1, 3)), V, clearance_stride=stride)
