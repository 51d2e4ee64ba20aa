import dataclasses

import numpy as np
import pytest

import reachpark
from reachpark.errors import CacheMismatchError
from reachpark.lot import ObstacleZone
from reachpark.planning.clothoid import ClothoidConfig, rollout
from reachpark.planning.reachable import (
    ReachableConfig,
    ReachableSet,
    compute_reachable_set_for_lot,
)

COARSE = (0.3, 0.3, 3.0)


@pytest.fixture(scope="module")
def free7():
    return reachpark.load_scenario("7m-free")


@pytest.fixture(scope="module")
def rs_free(free7):
    return reachpark.compute_reachable_set(free7)


def test_paper_grid(rs_free):
    assert rs_free.shape == (27, 121, 181)
    assert rs_free.x[0] == pytest.approx(6.8175) and rs_free.x[-1] == pytest.approx(9.4175)
    assert rs_free.reachable.shape == rs_free.collision_free.shape
    assert 0 < rs_free.n_collision_free < rs_free.n_reachable


def test_cfr_subset_of_r(rs_free):
    assert not np.any(rs_free.collision_free & ~rs_free.reachable)


def test_free_lot_is_symmetric(rs_free):
    # (y, psi) -> (-y, -psi)
    assert np.array_equal(rs_free.reachable, rs_free.reachable[:, ::-1, ::-1])
    assert np.array_equal(rs_free.collision_free, rs_free.collision_free[:, ::-1, ::-1])


def test_numba_kernel_equals_numpy_reference(free7):
    lot = free7.build_lot()
    cfg = ReachableConfig(resolution_x=0.2, resolution_y=0.4, resolution_psi_deg=4, body="circles2")
    a = compute_reachable_set_for_lot(lot, free7.vehicle, config=cfg)
    b = compute_reachable_set_for_lot(lot, free7.vehicle, config=cfg, backend="numpy")
    assert np.array_equal(a.reachable, b.reachable)
    assert np.array_equal(a.collision_free, b.collision_free)


def test_asymmetric_grid_equals_numpy_reference(free7):
    """A grid without (y, psi) symmetry: no mirrored rollouts."""
    lot = free7.build_lot()
    cfg = ReachableConfig(
        resolution_x=0.3,
        resolution_y=0.35,
        resolution_psi_deg=4,
        y_range=(-5.0, 6.0),
        body="circles2",
    )
    a = compute_reachable_set_for_lot(lot, free7.vehicle, config=cfg)
    b = compute_reachable_set_for_lot(lot, free7.vehicle, config=cfg, backend="numpy")
    assert np.array_equal(a.collision_free, b.collision_free)


def test_adding_an_obstacle_never_grows_cfr(free7):
    base = reachpark.compute_reachable_set(free7, resolution=COARSE)
    zone = ObstacleZone("box", ((8.0, 1.0), (9.0, 1.0), (9.0, 3.0), (8.0, 3.0)))
    s2 = dataclasses.replace(free7, lot=dataclasses.replace(free7.lot, obstacle_zones=(zone,)))
    more = reachpark.compute_reachable_set(s2, resolution=COARSE)
    assert np.array_equal(base.reachable, more.reachable)
    assert not np.any(more.collision_free & ~base.collision_free)
    assert more.n_collision_free < base.n_collision_free


@pytest.mark.parametrize("body", ["circles2", "circles4", "exact"])
def test_cfr_rollouts_are_exactly_collision_free(body):
    scen = reachpark.load_scenario("7m-bottom")
    rs = reachpark.compute_reachable_set(scen, resolution=COARSE, body=body)
    lot = scen.build_lot()
    poses = rs.poses()
    rng = np.random.default_rng(0)
    pick = poses[rng.choice(len(poses), size=min(60, len(poses)), replace=False)]
    cfg = scen.planner.clothoid
    for p in pick:
        r = rollout(p, scen.vehicle, cfg, step=cfg.step)
        assert r.success
        # circle covers are conservative; the exact body is checked swept: the exact
        # footprint is free at every 5 cm
        assert lot.footprint_free(r.path.resample(0.05).poses, scen.vehicle).all()


def test_symmetric_grid_equals_asymmetric_grid(free7):
    """Mirrored rollouts (symmetric grid) give the sets of rolling every pose out
    (asymmetric grid); the plain kernel is compared in ``test_reach_kernel.py``."""
    scen = reachpark.load_scenario("6m-top")
    lot = scen.build_lot()
    base = dict(resolution_x=0.2, resolution_y=0.3, resolution_psi_deg=3)
    a = compute_reachable_set_for_lot(lot, scen.vehicle, config=ReachableConfig(**base))
    b = compute_reachable_set_for_lot(
        lot, scen.vehicle, config=ReachableConfig(**base, y_range=(-6.0, 6.0 + 1e-6))
    )
    assert a.n_collision_free > 0
    assert np.array_equal(a.collision_free, b.collision_free[:, : a.shape[1]])


def test_safety_margin_shrinks_cfr(free7):
    lot = free7.build_lot()
    base = dict(resolution_x=0.3, resolution_y=0.3, resolution_psi_deg=3)
    a = compute_reachable_set_for_lot(lot, free7.vehicle, config=ReachableConfig(**base))
    b = compute_reachable_set_for_lot(
        lot, free7.vehicle, config=ReachableConfig(**base, safety_margin=0.1)
    )
    assert not np.any(b.collision_free & ~a.collision_free)
    assert b.n_collision_free < a.n_collision_free
    assert a.body == "exact"


def test_coarse_step_agrees_with_ts_level_rollouts(free7):
    """The arc-length rollouts (0.1 m) agree with the paper's eq. (2) at Ts on >= 99 %."""
    lot = free7.build_lot()
    cfg = ReachableConfig(resolution_x=0.2, resolution_y=0.2, resolution_psi_deg=2)
    coarse = compute_reachable_set_for_lot(lot, free7.vehicle, ClothoidConfig(), cfg)
    fine = compute_reachable_set_for_lot(lot, free7.vehicle, ClothoidConfig(), cfg, mode="time")
    assert (coarse.reachable == fine.reachable).mean() >= 0.99
    # the exact body's check grows with the step's sweep (0.05-0.09 m at 0.1 m, under
    # 1 cm at Ts), so S_cfr from the coarse steps is a little smaller: 98.9 % measured
    assert (coarse.collision_free == fine.collision_free).mean() >= 0.985
    assert (coarse.collision_free & ~fine.collision_free).mean() <= 0.002


def test_save_load_and_hash_check(tmp_path, free7):
    rs = reachpark.compute_reachable_set(free7, resolution=COARSE)
    f = tmp_path / "rs.npz"
    rs.save(str(f))
    back = ReachableSet.load(str(f), expected_key=rs.key)
    assert np.array_equal(back.collision_free, rs.collision_free)
    with np.load(f) as z:
        assert set(z.files) >= {"x", "y", "psi", "reachable", "collision_free"}
    other = reachpark.compute_reachable_set(free7, resolution=COARSE, body="circles4")
    assert other.key != rs.key
    with pytest.raises(CacheMismatchError, match="other parameters"):
        ReachableSet.load(str(f), expected_key=other.key)


@pytest.mark.parametrize("name", ["7m-bottom", "6m-top"])
def test_plan_local_path_is_the_sets_rollout(name):
    """A plan's local path (``rollout`` with the defaults) follows the very exact arcs
    the set's rollout took (step ``planner.clothoid.step``): the set's rollout nodes are
    samples of the plan's path, to rounding, and its end is the set rollout's end."""
    from reachpark.planning.clothoid import _rollout_geometric

    scen = reachpark.load_scenario(name)
    rs = reachpark.compute_reachable_set(scen, resolution=COARSE)
    poses = rs.poses("reachable")
    rng = np.random.default_rng(1)
    c, v = scen.planner.clothoid, scen.vehicle
    for p in poses[rng.choice(len(poses), 100, replace=False)]:
        b = rollout(p, v, c)
        ok, *_, xs, ys, ps, _ks, ss = _rollout_geometric(
            *p, c.towing_distance, c.max_curvature(v), *c.law_gains, c.step,
            c.x_stop, c.max_length, True, c.step,
        )  # fmt: skip
        assert ok and b.success
        assert np.max(np.diff(b.path.s)) <= c.plan_step + 1e-9
        at = np.searchsorted(b.path.s, ss - 1e-12)
        assert np.allclose(b.path.s[at], ss, atol=1e-9)
        assert np.allclose(b.path.poses[at], np.column_stack([xs, ys, ps]), atol=1e-9)
