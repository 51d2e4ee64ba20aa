"""The lane kernel of the reachable set against the plain per-pose kernel.

:func:`reach_slice` rolls every pose out on its own and runs the full collision test at
every step; :func:`reach_grid_lanes` (the default) advances rollouts in SIMD lanes,
computes S_r first, then runs the collision tests only for S_r, stops a rollout at its
first collision and skips checks the cover clearance proves free. The sets must be
bit-identical.
"""

import dataclasses

import numpy as np
import pytest

import reachpark
from reachpark.errors import CacheMismatchError
from reachpark.planning._reach_kernel import reach_grid_lanes, reach_slice
from reachpark.planning.collision import collision_model
from reachpark.planning.reachable import (
    ReachableConfig,
    approach_mask,
    compute_reachable_set_for_lot,
    compute_vehicle_reachable_set,
    grid_axes,
    on_vehicle_grid,
)
from reachpark.tpcap import load_tpcap
from reachpark.vehicle import VehicleParams

SUB = dict(resolution_x=0.4, resolution_y=0.3, resolution_psi_deg=3.0)


def _law(clothoid, vehicle):
    return (
        clothoid.towing_distance,
        clothoid.max_curvature(vehicle),
        *clothoid.law_gains,
        clothoid.step,
        clothoid.x_stop,
        clothoid.max_length,
        clothoid.eps_y,
        clothoid.eps_psi,
    )


def _plain(scen, cfg):
    """S_r and S_cfr from the plain kernel, one pose at a time (no mirror)."""
    lot, veh, cl = scen.build_lot(), scen.vehicle, scen.planner.clothoid
    xs, ys, ps = grid_axes(lot, veh, cfg)
    cm = collision_model(lot, veh, cfg.body, cfg.safety_margin, cfg.df_resolution)
    reach = np.zeros((len(xs), len(ys), len(ps)), dtype=bool)
    free = np.zeros_like(reach)
    for i, x in enumerate(xs):
        reach_slice(
            float(x),
            ys,
            ps,
            _law(cl, veh),
            0,
            veh.wheelbase,
            cl.ts,
            cl.nu,
            veh.max_speed,
            cfg.rollout_allowance,
            cm.arrays,
            reach[i],
            free[i],
            False,
        )
    return reach, free


CASES = [
    ("7m-bottom", dict(body="exact")),
    ("7m-bottom", dict(body="circles2")),
    ("6m-top", dict(body="exact")),
    ("6m-top", dict(body="exact", safety_margin=0.1, rollout_allowance=0.03)),
    ("7m-top", dict(body="circles4")),
    ("6m-bottom", dict(body="exact", y_range=(-5.0, 6.0))),  # no mirror symmetry
]


@pytest.mark.parametrize(("name", "opts"), CASES)
def test_lanes_kernel_is_identical_to_the_plain_kernel(name, opts):
    scen = reachpark.load_scenario(name)
    cfg = ReachableConfig(**SUB, **opts)
    rs = compute_reachable_set_for_lot(scen.build_lot(), scen.vehicle, config=cfg)
    reach, free = _plain(scen, cfg)
    assert rs.n_reachable > 0 and rs.n_collision_free > 0
    assert np.array_equal(rs.reachable, reach)
    assert np.array_equal(rs.collision_free, free)


@pytest.mark.parametrize("n_share", [1, 3, 64])
def test_lanes_kernel_does_not_depend_on_the_share_count(n_share):
    """Shares and lane refills only reorder independent rollouts."""
    scen = reachpark.load_scenario("7m-bottom")
    cfg = ReachableConfig(**SUB)
    lot, veh = scen.build_lot(), scen.vehicle
    xs, ys, ps = grid_axes(lot, veh, cfg)
    cm = collision_model(lot, veh, cfg.body)
    ref = compute_reachable_set_for_lot(lot, veh, config=cfg)
    reach = np.zeros(ref.shape, dtype=bool)
    free = np.zeros_like(reach)
    law = _law(scen.planner.clothoid, veh)
    reach_grid_lanes(xs, ys, ps, law, 0.0, cm.arrays, reach, free, True, n_share)
    assert np.array_equal(reach, ref.reachable)
    assert np.array_equal(free, ref.collision_free)


def test_pose_at_the_goal_needs_no_step():
    """A grid slice at x <= x_stop: the start pose alone decides (no rollout step)."""
    scen = reachpark.load_scenario("7m-free")
    cl = dataclasses.replace(scen.planner.clothoid, x_stop=7.0)
    cfg = ReachableConfig(**SUB, x_range=(6.8, 7.6))
    lot, veh = scen.build_lot(), scen.vehicle
    rs = compute_reachable_set_for_lot(lot, veh, cl, cfg)
    s2 = dataclasses.replace(scen, planner=dataclasses.replace(scen.planner, clothoid=cl))
    reach, free = _plain(s2, cfg)
    assert rs.x[0] <= cl.x_stop
    assert rs.reachable[0].any()
    assert np.array_equal(rs.reachable, reach)
    assert np.array_equal(rs.collision_free, free)


def test_progress_reports_blocks_of_slices_and_the_same_sets():
    scen = reachpark.load_scenario("7m-top")
    cfg = ReachableConfig(**SUB)
    lot, veh = scen.build_lot(), scen.vehicle
    calls = []
    a = compute_reachable_set_for_lot(
        lot, veh, config=cfg, progress=lambda d, t: calls.append((d, t))
    )
    b = compute_reachable_set_for_lot(lot, veh, config=cfg)
    n = a.shape[0]
    assert calls[-1] == (n, n) and 1 < len(calls) <= 8
    assert [d for d, _ in calls] == sorted({d for d, _ in calls})
    assert np.array_equal(a.reachable, b.reachable)
    assert np.array_equal(a.collision_free, b.collision_free)


# ------------------------------------------------- the vehicle's S_r, lot by lot
WORLD = ReachableConfig(resolution_x=0.3, resolution_y=0.3, resolution_psi_deg=4.0)


@pytest.mark.parametrize("case", ["perp-basic", "perp-pillar", "perp-bay240-aisle55-left"])
def test_collision_pass_on_the_vehicle_set_is_identical_to_the_plain_kernel(case):
    """A new lot of a known vehicle: S_r cut from the vehicle's set, only the collision
    pass runs; bit-identical to the plain kernel limited to the approach bound."""
    scen = load_tpcap(case)
    lot, veh, cl = scen.build_lot(), scen.vehicle, scen.planner.clothoid
    assert on_vehicle_grid(lot, veh, WORLD)
    vs = compute_vehicle_reachable_set(veh, cl, WORLD)
    rs = compute_reachable_set_for_lot(lot, veh, cl, WORLD, vehicle_set=vs)
    own = compute_reachable_set_for_lot(lot, veh, cl, WORLD)
    assert rs.stats["reachable_from"] == "vehicle" and own.stats["reachable_from"] == "computed"
    reach, free = _plain(scen, WORLD)
    mask = approach_mask(lot, veh, WORLD, rs.x, rs.psi)
    assert mask is not None and not mask.all()
    assert rs.n_collision_free > 0
    for r in (rs, own):
        assert np.array_equal(r.reachable, reach & mask)
        assert np.array_equal(r.collision_free, free & mask)


def test_vehicle_set_of_another_vehicle_is_refused():
    scen = load_tpcap("perp-basic")
    vs = compute_vehicle_reachable_set(VehicleParams(), scen.planner.clothoid, WORLD)
    with pytest.raises(CacheMismatchError, match="vehicle_set"):
        compute_reachable_set_for_lot(
            scen.build_lot(), scen.vehicle, scen.planner.clothoid, WORLD, vehicle_set=vs
        )


def test_corridor_lots_keep_the_papers_grid_and_compute_their_own_set():
    scen = reachpark.load_scenario("7m-bottom")
    lot, veh = scen.build_lot(), scen.vehicle
    assert not on_vehicle_grid(lot, veh, ReachableConfig())  # the paper's 6.8175 offset
    assert approach_mask(lot, veh, ReachableConfig(), np.zeros(1), np.zeros(1)) is None
    vs = compute_vehicle_reachable_set(veh, scen.planner.clothoid, SUBCFG)
    rs = compute_reachable_set_for_lot(lot, veh, config=SUBCFG, vehicle_set=vs)
    assert rs.stats["reachable_from"] == "computed"


SUBCFG = ReachableConfig(**SUB)


# ------------------------------------------ incremental S_cfr around a new object
BOX = np.array([[6.0, 1.5], [7.0, 1.5], [7.0, 2.5], [6.0, 2.5]])


@pytest.mark.parametrize(("case", "cfg"), [("perp-basic", WORLD), ("7m-bottom", SUBCFG)])
def test_incremental_set_around_an_object_equals_the_full_recomputation(case, cfg):
    """S_cfr(lot + object) from the collision pass over S_cfr(lot) only: bit for bit
    the set computed from scratch (the object removes poses, adds none)."""
    from reachpark.planning.replan import with_objects

    scen = load_tpcap(case) if case.startswith("perp") else reachpark.load_scenario(case)
    veh, cl = scen.vehicle, scen.planner.clothoid
    vs = compute_vehicle_reachable_set(veh, cl, cfg) if case.startswith("perp") else None
    before = compute_reachable_set_for_lot(scen.build_lot(), veh, cl, cfg, vehicle_set=vs)
    lot2 = with_objects(scen, [BOX]).build_lot()
    full = compute_reachable_set_for_lot(lot2, veh, cl, cfg, vehicle_set=vs)
    inc = compute_reachable_set_for_lot(lot2, veh, cl, cfg, vehicle_set=vs, within=before)
    assert full.n_collision_free < before.n_collision_free  # the object matters
    assert np.array_equal(inc.reachable, full.reachable)
    assert np.array_equal(inc.collision_free, full.collision_free)


def test_incremental_set_refuses_a_set_of_another_lot():
    a, b = reachpark.load_scenario("7m-bottom"), reachpark.load_scenario("7m-top")
    other = compute_reachable_set_for_lot(b.build_lot(), b.vehicle, config=SUBCFG)
    with pytest.raises(CacheMismatchError, match="within"):
        compute_reachable_set_for_lot(a.build_lot(), a.vehicle, config=SUBCFG, within=other)
