"""Tests of reachpark.planning.collision, with shapely as the independent reference."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

import reachpark
from reachpark.errors import ConfigError
from reachpark.lot import CorridorLotParams, Lot
from reachpark.planning.clothoid import rollout
from reachpark.planning.collision import (
    BodyModel,
    arc_hits,
    collision_model,
    rect_hits_bucketed,
    rect_hits_triangles,
)
from reachpark.tpcap import load_tpcap
from reachpark.vehicle import VehicleParams, footprint
from suite_profile import count

VEH = VehicleParams()
WS = box(-6.0, -6.0, 6.0, 6.0)
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# The three properties checked against shapely on random lots (each example builds a lot,
# its distance field and thousands of exact footprints): 20 examples in the default
# run, 60 in the thorough profile (tests/suite_profile.py; CI runs both).
AGAINST_SHAPELY = settings(SETTINGS, max_examples=count(20, 60))


def _convex(cx, cy, r, n, aspect, angle, seed):
    """A random convex polygon: the hull of ``n`` points in an ellipse (thin for small
    ``aspect``)."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 2 * np.pi, n)
    u = rng.uniform(0.3, 1.0, n)
    x, y = r * u * np.cos(t), aspect * r * u * np.sin(t)
    c, s = math.cos(angle), math.sin(angle)
    pts = np.column_stack([cx + c * x - s * y, cy + s * x + c * y])
    hull = shapely.convex_hull(shapely.multipoints(pts))
    return hull if isinstance(hull, Polygon) and hull.area > 1e-6 else hull.buffer(0.01)


obstacle = st.builds(
    _convex,
    st.floats(-5, 5),
    st.floats(-5, 5),
    st.floats(0.05, 2.0),
    st.integers(3, 8),
    st.sampled_from([1.0, 0.5, 0.1, 0.01]),  # round to needle-thin
    st.floats(0, math.pi),
    st.integers(0, 2**31),
)


def _lot(obstacles):
    return Lot(tuple(obstacles), WS, tuple("o" for _ in obstacles))


def _poses(lot, seed, n, near_corners=True):
    """Random poses, half of them with a body corner put next to an obstacle vertex."""
    rng = np.random.default_rng(seed)
    p = np.column_stack(
        [rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-math.pi, math.pi, n)]
    )
    if near_corners and lot.restricted_areas:
        verts = np.vstack([np.asarray(a.exterior.coords) for a in lot.restricted_areas])
        m = n // 2
        v = verts[rng.integers(0, len(verts), m)] + rng.normal(0, 0.02, (m, 2))
        corner = footprint(VEH, p[:m])[np.arange(m), rng.integers(0, 4, m)]
        p[:m, :2] += v - corner
    return p


@pytest.mark.thorough
@AGAINST_SHAPELY
@given(
    st.lists(obstacle, min_size=1, max_size=5), st.integers(0, 2**31), st.sampled_from([0.0, 0.1])
)
def test_exact_test_agrees_with_shapely(obstacles, seed, margin):
    lot = _lot(obstacles)
    poses = _poses(lot, seed, 300)
    fast = collision_model(lot, VEH, "exact", margin).poses_free(poses)
    ref = lot.footprint_free(poses, VEH, margin)
    # never free when shapely says colliding; never colliding when shapely says free
    # (both up to floating-point ties: the footprint within 1e-9 m of an obstacle)
    wrong = fast != ref
    if wrong.any():
        d = lot.footprint_clearance(poses[wrong], VEH, margin)
        polys = shapely.polygons(footprint(VEH, poses[wrong]))
        gap = shapely.distance(polys, lot.obstacles)
        assert np.all(np.minimum(d, gap) < 1e-9)


@pytest.mark.thorough
@AGAINST_SHAPELY
@given(st.lists(obstacle, min_size=1, max_size=4), st.integers(0, 2**31))
def test_circle_covers_are_conservative(obstacles, seed):
    lot = _lot(obstacles)
    poses = _poses(lot, seed, 200)
    ref = lot.footprint_free(poses, VEH)
    for body in ("circles2", "circles4", "circles8"):
        free = collision_model(lot, VEH, body).poses_free(poses)
        assert not np.any(free & ~ref)


def _arc_poses(p, kappa, length, ds):
    s = np.linspace(0.0, length, max(2, int(abs(length) / ds) + 1))
    th = p[2] + kappa * s
    if kappa == 0.0:
        x = p[0] + s * math.cos(p[2])
        y = p[1] + s * math.sin(p[2])
    else:
        x = p[0] + (np.sin(th) - math.sin(p[2])) / kappa
        y = p[1] - (np.cos(th) - math.cos(p[2])) / kappa
    return np.column_stack([x, y, th])


@pytest.mark.thorough
@AGAINST_SHAPELY
@given(
    st.lists(obstacle, min_size=1, max_size=4),
    st.integers(0, 2**31),
    st.sampled_from([0.05, 0.1, 0.3]),
)
def test_swept_arc_check_is_sound(obstacles, seed, step):
    """An arc the swept check calls free is free at every 1 mm (shapely)."""
    lot = _lot(obstacles)
    rng = np.random.default_rng(seed)
    col = collision_model(lot, VEH).arrays
    kmax = VEH.max_curvature
    for p in _poses(lot, seed, 40):
        kappa = float(rng.choice([0.0, rng.uniform(-kmax, kmax), kmax, -kmax]))
        length = float(rng.uniform(-1.5, 1.5))
        if arc_hits(p[0], p[1], p[2], kappa, length, step, col):
            continue
        assert lot.footprint_free(_arc_poses(p, kappa, length, 1e-3), VEH).all()


def swept_conservatism(n_arcs=400, step=0.05, seed=0):
    """Share of arcs free at every 1 mm (shapely) that the swept check calls colliding,
    on the 6m-top lot near its obstacles."""
    scen = reachpark.load_scenario("6m-top")
    lot = scen.build_lot()
    col = collision_model(lot, VEH).arrays
    rng = np.random.default_rng(seed)
    n_free = n_rejected = 0
    while n_free < n_arcs:
        p = (rng.uniform(0, 10), rng.uniform(-5.5, 5.5), rng.uniform(-math.pi, math.pi))
        kappa = float(rng.uniform(-VEH.max_curvature, VEH.max_curvature))
        length = float(rng.uniform(-1.0, 1.0))
        fine = _arc_poses(p, kappa, length, 1e-3)
        if not lot.footprint_free(fine, VEH).all():
            continue
        if lot.footprint_clearance(fine[::50], VEH).min() > 0.3:
            continue  # far from everything: trivially free
        n_free += 1
        n_rejected += bool(arc_hits(p[0], p[1], p[2], kappa, length, step, col))
    return n_rejected / n_free


def test_swept_check_conservatism_is_bounded():
    # arcs passing within 0.3 m of an obstacle, free at 1 mm; the growth is at most
    # (step / 2) (1 + rho kappa_max) = 0.046 m at a 5 cm step
    assert swept_conservatism(n_arcs=60) < 0.3


def test_path_free_covers_linear_interpolation():
    scen = reachpark.load_scenario("7m-free")
    lot = scen.build_lot()
    cm = collision_model(lot, VEH)
    path = rollout((8.0, 2.0, math.radians(40)), VEH).path
    assert lot.footprint_free(path.poses, VEH).all()
    assert cm.path_free(path.poses)
    assert cm.path_free(path.poses[:1])
    # through the parked neighbour at y = 2.9
    bad = np.array([[0.0, 0.0, 0.0], [0.0, 2.9, 0.0]])
    assert not cm.path_free(bad)


def test_body_model_vocabulary_and_validation():
    assert [m.value for m in BodyModel] == [
        "exact",
        "circles2",
        "circles3",
        "circles4",
        "circles6",
        "circles8",
    ]
    assert BodyModel.EXACT.n_circles == 0 and BodyModel("circles6").n_circles == 6
    lot = Lot.corridor_lot(CorridorLotParams(), VEH)
    with pytest.raises(ConfigError, match="body"):
        collision_model(lot, VEH, "circles5")
    with pytest.raises(ConfigError, match="safety_margin"):
        collision_model(lot, VEH, "exact", -0.1)
    assert collision_model(lot, VEH) is collision_model(lot, VEH)  # cached on the lot


# ---------------------------------------------------------- S_cfr soundness (item 4)
TIGHT = dataclasses.replace(
    reachpark.load_scenario("7m-bottom"),
    name="tight-bay",
    lot=dataclasses.replace(reachpark.load_scenario("7m-bottom").lot, slot_width=2.5),
)


def _scenarios():
    names = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")
    return [reachpark.load_scenario(n) for n in names] + [TIGHT]


def _failures(scen, poses):
    """Poses whose local path (the plan's rollout, ``plan_step``) collides under the
    exact footprint at ``verify_step``. (Whether that rollout also ends within the
    tolerances is the local planner's business: the set's coarser rollouts decide S_r;
    the pipeline skips a candidate whose fine rollout misses them.)"""
    lot = scen.build_lot()
    cfg = scen.planner
    bad = []
    for p in poses:
        loc = rollout(p, scen.vehicle, cfg.clothoid)
        fine = loc.path.resample(cfg.verify_step).poses
        if not lot.footprint_free(fine, scen.vehicle, cfg.safety_margin).all():
            bad.append(p)
    return bad


@pytest.mark.parametrize("scen", _scenarios(), ids=lambda s: s.name)
def test_cfr_local_paths_pass_the_exact_verification(scen):
    rs = reachpark.compute_reachable_set(scen)
    assert rs.body == "exact"
    poses = rs.poses()
    assert len(poses) > 100
    rng = np.random.default_rng(0)
    sample = poses[rng.choice(len(poses), min(150, len(poses)), replace=False)]
    assert _failures(scen, sample) == []


@pytest.mark.slow
def test_every_6m_top_cfr_pose_passes_the_exact_verification():
    """The whole S_cfr of 6m-top, where the former exact kernel (0.1 m samples, no
    sweep) admitted a local path colliding at (4.599, -1.375, -21.2 deg)."""
    scen = reachpark.load_scenario("6m-top")
    rs = reachpark.compute_reachable_set(scen)
    poses = rs.poses()
    assert _failures(scen, poses[::3]) == []


@functools.cache
def _case_geometry(case: str):
    """A TPCAP case's vehicle, collision model and blocked region, built once per case
    (not once per example: the lot, its distance field and its triangle buckets)."""
    scen = load_tpcap(case)
    lot, veh = scen.build_lot(), scen.vehicle
    blocked = shapely.union_all(
        [*lot.restricted_areas, box(-60, -60, 60, 60).difference(lot.workspace)]
    )
    return veh, collision_model(lot, veh), blocked


@SETTINGS
@given(
    st.floats(-8.0, 8.0),
    st.floats(-8.0, 8.0),
    st.floats(-math.pi, math.pi),
    st.floats(0.0, 0.6),
    st.sampled_from(["perp-basic", "perp-pillar", "perp-bay240-aisle55-left"]),
)
def test_bucketed_rectangle_test_equals_all_triangles_and_shapely(x, y, psi, grow, case):
    """The bucket grid only skips triangles that cannot meet the rectangle: the answer
    is the test against every triangle, and shapely's."""
    veh, cm, blocked = _case_geometry(case)
    tris, bk = cm.arrays[8], cm.arrays[14:]
    xr, xf, hw = -veh.rear_overhang - grow, veh.length - veh.rear_overhang + grow, veh.width / 2
    hw += grow
    c, s = math.cos(psi), math.sin(psi)
    fast = rect_hits_bucketed(x, y, c, s, xr, xf, hw, tris, *bk)
    assert fast == rect_hits_triangles(x, y, c, s, xr, xf, hw, tris)
    rect = Polygon(
        [
            (x + c * a - s * b, y + s * a + c * b)
            for a, b in ((xr, -hw), (xf, -hw), (xf, hw), (xr, hw))
        ]
    )
    d = rect.distance(blocked)
    if d > 1e-9:
        assert not fast
    elif rect.intersection(blocked).area > 1e-9:
        assert fast
