"""The per-rollout profile of the collision pass gives the pass's own verdicts.

:func:`profile_collision_pass` rolls each pose out with the pass's checks and skipping
rule: a pose of S_r is in S_cfr exactly when its profile has no hit, its counts are
consistent (checks at most the steps plus the start, the exact tests among them, the
first hit within the rollout), and a start pose inside an obstacle hits at step 0.
"""

import numpy as np
import pytest

import reachpark
from reachpark.errors import ConfigError, ReachparkError
from reachpark.planning.collision import collision_model
from reachpark.planning.reach_profile import PassProfile, profile_collision_pass
from reachpark.planning.reachable import (
    ReachableConfig,
    compute_reachable_set_for_lot,
    rollout_law,
)
from reachpark.tpcap import load_tpcap

COARSE = ReachableConfig(resolution_x=0.3, resolution_y=0.3, resolution_psi_deg=4.0)


def _scenario(case):
    return load_tpcap(case) if case.startswith("perp") else reachpark.load_scenario(case)


@pytest.mark.parametrize("case", ["7m-bottom", "perp-basic"])
def test_profile_verdicts_are_the_collision_pass(case):
    scen = _scenario(case)
    lot, veh, cl = scen.build_lot(), scen.vehicle, scen.planner.clothoid
    rs = compute_reachable_set_for_lot(lot, veh, cl, COARSE)
    idx = np.argwhere(rs.reachable)
    # a seeded sample of S_r: the verdicts are per pose, so any subset checks them (the
    # whole S_r costs tens of seconds in the per-pose profile)
    pick = np.random.default_rng(20).choice(len(idx), size=min(4000, len(idx)), replace=False)
    idx = idx[np.sort(pick)]
    poses = np.column_stack([rs.x[idx[:, 0]], rs.y[idx[:, 1]], rs.psi[idx[:, 2]]])
    cm = collision_model(lot, veh, COARSE.body, COARSE.safety_margin, COARSE.df_resolution)
    prof = profile_collision_pass(poses, rollout_law(veh, cl), COARSE.rollout_allowance, cm)
    assert np.array_equal(prof.free, rs.collision_free[tuple(idx.T)])
    assert 0 < prof.free.sum() < len(poses)
    assert (prof.checks >= 1).all() and (prof.checks <= prof.steps + 1).all()
    assert (prof.exact <= prof.checks).all() and prof.exact.sum() > 0
    assert (prof.first_hit <= prof.steps).all()
    s = prof.summary()
    assert s["rollouts"] == len(poses) and s["colliding"] == int((~prof.free).sum())
    assert s["stepped"] == s["stepped_free"] + int(prof.first_hit[~prof.free].sum())
    assert 0.0 <= s["hit_at_start"] <= 1.0 and s["first_hit_q"] == sorted(s["first_hit_q"])


def test_start_pose_in_an_obstacle_hits_at_step_zero():
    scen = reachpark.load_scenario("7m-bottom")
    lot, veh = scen.build_lot(), scen.vehicle
    cm = collision_model(lot, veh)
    law = rollout_law(veh, scen.planner.clothoid)
    # the slot's goal pose is free; the same pose 3 m to the side is in the slot wall
    prof = profile_collision_pass([[0.0, 0.0, 0.0], [0.0, 3.0, 0.0]], law, 0.0, cm)
    assert prof.first_hit.tolist() == [-1, 0]
    assert prof.steps.tolist() == [0, 0] and prof.checks.tolist() == [1, 1]


def test_profile_refuses_circle_bodies_and_bad_poses():
    scen = reachpark.load_scenario("7m-bottom")
    lot, veh = scen.build_lot(), scen.vehicle
    law = rollout_law(veh, scen.planner.clothoid)
    with pytest.raises(ConfigError, match=r"planner\.reachable\.body = 'circles2'") as e:
        profile_collision_pass([[5.0, 0.0, 0.0]], law, 0.0, collision_model(lot, veh, "circles2"))
    assert isinstance(e.value, ReachparkError) and isinstance(e.value, ValueError)
    with pytest.raises(ConfigError, match=r"shape \(1, 2\)"):
        profile_collision_pass([[5.0, 0.0]], law, 0.0, collision_model(lot, veh))


def test_summary_of_a_pass_without_collisions():
    p = PassProfile(*(np.array(v) for v in ([3, 4], [-1, -1], [2, 3], [0, 1])))
    s = p.summary()
    assert (s["colliding"], s["hit_at_start"], s["first_hit_q"]) == (0, 0.0, [])
    assert (s["stepped"], s["checks"], s["exact"]) == (7, 5, 1)
