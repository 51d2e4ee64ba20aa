"""Swept tubes of blocks of rollouts: the collision pass with blocks decided by their
tubes gives the per-pose pass's set bit for bit (which is the plain kernel's,
``test_reach_kernel.py``), and the tubes decide blocks both ways."""

import dataclasses

import numpy as np
import pytest

from reachpark.errors import CacheMismatchError, ConfigError
from reachpark.planning.collision import collision_model
from reachpark.planning.reachable import (
    ReachableConfig,
    compute_reachable_set_for_lot,
    compute_vehicle_reachable_set,
    compute_vehicle_tubes,
)
from reachpark.planning.reachable_tubes import FREE, HIT, RolloutTubes, decide_blocks
from reachpark.tpcap import load_tpcap

WORLD = ReachableConfig(resolution_x=0.3, resolution_y=0.3, resolution_psi_deg=4.0)


@pytest.fixture(scope="module")
def vehicle():
    scen = load_tpcap("perp-basic")
    veh, cl = scen.vehicle, scen.planner.clothoid
    vs = compute_vehicle_reachable_set(veh, cl, WORLD)
    return veh, cl, vs, compute_vehicle_tubes(vs, veh, cl, WORLD)


@pytest.mark.parametrize("case", ["perp-basic", "perp-pillar", "perp-bay240-aisle55-left"])
def test_tube_pass_is_identical_to_the_per_pose_pass(vehicle, case):
    veh, cl, vs, tubes = vehicle
    lot = load_tpcap(case).build_lot()
    ref = compute_reachable_set_for_lot(lot, veh, cl, WORLD, vehicle_set=vs)
    got = compute_reachable_set_for_lot(lot, veh, cl, WORLD, vehicle_set=vs, tubes=tubes)
    assert ref.n_collision_free > 0
    assert np.array_equal(got.reachable, ref.reachable)
    assert np.array_equal(got.collision_free, ref.collision_free)


def test_tubes_decide_blocks_free_and_colliding(vehicle):
    """Not a vacuous pre-pass: on perp-basic some blocks are proven free, some
    colliding, and every pose they prove free is in S_cfr."""
    veh, cl, vs, tubes = vehicle
    lot = load_tpcap("perp-basic").build_lot()
    ref = compute_reachable_set_for_lot(lot, veh, cl, WORLD, vehicle_set=vs)
    cm = collision_model(lot, veh, WORLD.body, WORLD.safety_margin, WORLD.df_resolution)
    d = decide_blocks(tubes, np.arange(int(np.prod(tubes.shape))), cm.arrays)
    assert (d == FREE).sum() > 0 and (d == HIT).sum() > 0
    ix = int(np.rint((ref.x[0] - vs.x[0]) / (vs.x[1] - vs.x[0])))
    iy = int(np.rint((ref.y[0] - vs.y[0]) / (vs.y[1] - vs.y[0])))
    free, open_ = tubes.decide((ix, iy, 0), ref.reachable, cm.arrays)
    assert free.any() and open_.any()
    assert not (free & ~ref.collision_free).any()
    assert not (free & open_).any()


def test_tubes_with_a_margin_and_an_allowance(vehicle):
    veh, cl, _, _ = vehicle
    cfg = dataclasses.replace(WORLD, safety_margin=0.1, rollout_allowance=0.03)
    vs = compute_vehicle_reachable_set(veh, cl, cfg)
    tubes = compute_vehicle_tubes(vs, veh, cl, cfg)
    lot = load_tpcap("perp-basic").build_lot()
    ref = compute_reachable_set_for_lot(lot, veh, cl, cfg, vehicle_set=vs)
    got = compute_reachable_set_for_lot(lot, veh, cl, cfg, vehicle_set=vs, tubes=tubes)
    assert ref.n_collision_free > 0
    assert np.array_equal(got.collision_free, ref.collision_free)


def test_tubes_round_trip_through_arrays(vehicle):
    tubes = vehicle[3]
    back = RolloutTubes.from_arrays(tubes.arrays())
    assert (back.block, back.shape, back.rect, back.extra, back.grid) == (
        tubes.block,
        tubes.shape,
        tubes.rect,
        tubes.extra,
        tubes.grid,
    )
    for name in ("start", "hull", "core"):
        assert np.array_equal(getattr(back, name), getattr(tubes, name))
    assert tubes.nbytes == back.nbytes > 0


def test_tubes_are_refused_for_another_body_or_without_the_vehicle_set(vehicle):
    veh, cl, vs, tubes = vehicle
    lot = load_tpcap("perp-basic").build_lot()
    with pytest.raises(ConfigError, match="tubes: need vehicle_set"):
        compute_reachable_set_for_lot(lot, veh, cl, WORLD, tubes=tubes)
    other = dataclasses.replace(WORLD, safety_margin=0.1)
    vs2 = compute_vehicle_reachable_set(veh, cl, other)
    with pytest.raises(CacheMismatchError, match="tubes: built for another"):
        compute_reachable_set_for_lot(lot, veh, cl, other, vehicle_set=vs2, tubes=tubes)
    circles = dataclasses.replace(WORLD, body="circles4")
    vs3 = compute_vehicle_reachable_set(veh, cl, circles)
    with pytest.raises(ConfigError, match="exact body"):
        compute_reachable_set_for_lot(lot, veh, cl, circles, vehicle_set=vs3, tubes=tubes)
    with pytest.raises(CacheMismatchError, match="vehicle_set"):
        compute_vehicle_tubes(vs, veh, cl, dataclasses.replace(WORLD, resolution_x=0.5))
