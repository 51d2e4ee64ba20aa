"""S_cfr of a lot after objects appeared, from the set kept from the start
(planning/reachable_update.py), against the set computed on the lot from scratch."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.errors import CacheMismatchError, ConfigError, ReachparkError
from reachpark.lot import footprint_distance
from reachpark.planning.clothoid import rollout
from reachpark.planning.config import ReachableConfig
from reachpark.planning.reachable import compute_reachable_set_for_lot
from reachpark.planning.reachable_update import (
    distance_field_with_areas,
    set_with_areas,
    swept_cells,
)
from reachpark.planning.replan import Replanner, ReplanStatus, in_set, with_objects
from reachpark.scenario import load_scenario

CFG = ReachableConfig(resolution_x=0.25, resolution_y=0.25, resolution_psi_deg=5)


def square(cx, cy, h=0.25):
    return np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]])


@pytest.fixture(scope="module")
def base():
    scen = load_scenario("7m-bottom")
    lot = scen.build_lot()
    return scen, compute_reachable_set_for_lot(lot, scen.vehicle, scen.planner.clothoid, CFG)


@pytest.fixture(scope="module")
def swept(base):
    scen, rs = base
    return swept_cells(rs, scen.vehicle, scen.planner.clothoid, CFG, scen.build_lot())


def _both(scen, rs, objects, swept=None):
    """The set with the objects from the kept set (every rollout of S_cfr again, and
    with ``swept`` only those whose region meets an object) and from scratch."""
    lot = with_objects(scen, objects).build_lot()
    cl = scen.planner.clothoid
    kept = set_with_areas(rs, lot, scen.vehicle, objects, cl, CFG)
    scratch = compute_reachable_set_for_lot(lot, scen.vehicle, cl, CFG)
    if swept is not None:
        only = set_with_areas(rs, lot, scen.vehicle, objects, cl, CFG, swept)
        assert np.array_equal(only.collision_free, kept.collision_free)
        assert only.stats["rechecked"] <= kept.stats["rechecked"]
    return kept, scratch


@pytest.mark.parametrize(
    "objects",
    [
        [square(10.6, 2.7)],  # the box of 7m-bottom-box, on the forward path
        [square(6.0, 0.0, 0.3)],  # in the slot mouth: most of S_cfr goes
        [square(8.0, -3.0), square(9.5, 3.5, 0.4)],  # two at once
        [square(11.3, -5.6, 0.1)],  # in a corner no rollout reaches
    ],
)
def test_the_kept_set_with_objects_is_the_set_from_scratch(base, swept, objects):
    scen, rs = base
    kept, scratch = _both(scen, rs, objects, swept)
    assert np.array_equal(kept.collision_free, scratch.collision_free)
    assert np.array_equal(kept.reachable, scratch.reachable)
    assert kept.key == scratch.key and kept.params == scratch.params
    assert kept.n_collision_free <= rs.n_collision_free
    assert kept.stats["reachable_from"] == "kept set"


@settings(max_examples=6, deadline=None)
@given(cx=st.floats(5.5, 11.0), cy=st.floats(-5.0, 5.0), h=st.floats(0.1, 0.6))
def test_objects_only_remove_poses_exactly_as_from_scratch(base, swept, cx, cy, h):
    scen, rs = base
    kept, scratch = _both(scen, rs, [square(cx, cy, h)], swept)
    assert np.array_equal(kept.collision_free, scratch.collision_free)
    assert not (kept.collision_free & ~rs.collision_free).any()


def test_no_areas_keep_the_set(base):
    scen, rs = base
    kept = set_with_areas(rs, scen.build_lot(), scen.vehicle, [], scen.planner.clothoid, CFG)
    assert np.array_equal(kept.collision_free, rs.collision_free)


def test_a_set_of_another_lot_or_grid_is_refused(base):
    scen, rs = base
    other = load_scenario("6m-bottom")
    obj = [square(8.0, 0.0)]
    with pytest.raises(CacheMismatchError, match="within"):
        set_with_areas(rs, with_objects(other, obj).build_lot(), other.vehicle, obj,
                       other.planner.clothoid, CFG)  # fmt: skip
    finer = dataclasses.replace(CFG, resolution_psi_deg=2.5)
    with pytest.raises(CacheMismatchError) as err:
        set_with_areas(rs, with_objects(scen, obj).build_lot(), scen.vehicle, obj,
                       scen.planner.clothoid, finer)  # fmt: skip
    assert isinstance(err.value, ReachparkError)


def test_swept_cells_are_conservative_and_tell_objects_apart(base, swept):
    scen, rs = base
    assert len(swept.index) == rs.n_collision_free
    corner, mouth = square(11.4, -5.7, 0.1), square(5.5, 0.0, 0.3)
    n_corner, n_mouth = (int(swept.meeting([o]).sum()) for o in (corner, mouth))
    assert n_corner < n_mouth // 4  # the slot mouth is on nearly every rollout's way
    # every pose an object removes from scratch is among those it meets
    for obj in (square(10.6, 2.7), square(7.0, -2.0, 0.4)):
        scratch = _both(scen, rs, [obj])[1]
        gone = rs.collision_free & ~scratch.collision_free
        met = np.zeros_like(gone)
        i = swept.index[swept.meeting([obj])]
        met[i[:, 0], i[:, 1], i[:, 2]] = True
        assert gone.any() and not (gone & ~met).any()
        assert met.sum() < rs.n_collision_free


def test_swept_cells_of_another_set_or_body_are_refused(base, swept):
    scen, rs = base
    obj = [square(8.0, 0.0)]
    lot = with_objects(scen, obj).build_lot()
    other = dataclasses.replace(swept, key="other")
    with pytest.raises(CacheMismatchError, match="swept"):
        set_with_areas(rs, lot, scen.vehicle, obj, scen.planner.clothoid, CFG, other)
    circles = dataclasses.replace(CFG, body="circles2")
    with pytest.raises(ConfigError, match=r"planner\.reachable\.body"):
        swept_cells(rs, scen.vehicle, scen.planner.clothoid, circles)


@pytest.mark.parametrize("res", [0.025, 0.1])
@pytest.mark.parametrize(
    "objects",
    [
        [square(8.0, 0.0)],
        [square(4.9, 1.5, 0.4)],  # over the parked neighbour's corner
        [square(11.5, 5.8, 0.3), square(6.0, -3.0, 0.1)],  # at the wall, and a small one
        [square(30.0, 0.0)],  # outside the lot
    ],
)
def test_the_derived_distance_field_is_the_lots_own(objects, res):
    scen = load_scenario("7m-bottom")
    new = distance_field_with_areas(scen.build_lot().distance_field(res), objects)
    own = with_objects(scen, objects).build_lot().distance_field(res)
    assert (new.x0, new.y0, new.resolution) == (own.x0, own.y0, own.resolution)
    assert np.array_equal(new.values, own.values)


def test_a_lot_keeps_a_derived_distance_field_unless_it_has_one():
    scen = load_scenario("7m-bottom")
    obj = [square(8.0, 0.0)]
    lot = with_objects(scen, obj).build_lot()
    derived = distance_field_with_areas(scen.build_lot().distance_field(0.05), obj)
    lot.keep_distance_field(derived)
    assert lot.distance_field(0.05) is derived
    lot.keep_distance_field(scen.build_lot().distance_field(0.05))  # has one: kept
    assert lot.distance_field(0.05) is derived


def test_the_pose_lookup_in_s_cfr(base):
    _, rs = base
    i, j, k = (int(v[0]) for v in np.nonzero(rs.collision_free))
    pose = (rs.x[i] + 0.1, rs.y[j] - 0.1, rs.psi[k] + 0.01)  # within half a cell
    assert in_set(rs, pose) is True
    ii, jj, kk = (int(v[0]) for v in np.nonzero(~rs.collision_free))
    assert in_set(rs, (rs.x[ii], rs.y[jj], rs.psi[kk])) is False
    assert in_set(rs, (rs.x[0] - 0.2, 0.0, 0.0)) is None  # in the slot: off the grid
    assert in_set(rs, (rs.x[0] - 0.1, rs.y[j], rs.psi[k])) is not None  # half a cell


def test_the_replanner_plans_around_an_object_with_the_kept_set_as_from_scratch(tmp_path):
    scen = load_scenario("7m-bottom")
    scen = dataclasses.replace(scen, planner=dataclasses.replace(scen.planner, reachable=CFG))
    rp = Replanner(scen, clearance=0.2, cache_dir=tmp_path).prepare()
    rs = rp.base.reachable_set
    poses = rs.poses()
    pose = poses[np.argmin(np.hypot(poses[:, 0] - 9.0, poses[:, 1] - 3.0))]
    r = rollout(pose, scen.vehicle, scen.planner.clothoid)
    mid = r.path.poses[len(r.path.poses) // 3]
    box = [square(mid[0], mid[1], 0.2)]  # on the clothoid from the pose: the planner
    kept = rp(pose, box)
    scratch = Replanner(scen, clearance=0.2, cache_dir=tmp_path, keep_set=False)(pose, box)
    assert kept.status == scratch.status == ReplanStatus.PLANNED, (kept.message, scratch.message)
    assert kept.method == scratch.method
    assert np.array_equal(kept.path.poses, scratch.path.poses)
    assert float(footprint_distance(scen.vehicle, kept.path.poses, box).min()) > 0.2 - 1e-9
