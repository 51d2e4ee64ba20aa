"""Tests of reachpark.planning.goal_set and the goal-set search of Hybrid A*."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reachpark.geometry import wrap_angle
from reachpark.planning.clothoid import rollout
from reachpark.planning.goal_set import GoalSet, clothoid_length_estimate


@pytest.fixture(scope="module")
def goal_set(planners):
    return GoalSet.from_reachable_set(planners["7m-free"].reachable_set, reverse_cost=1.5)


def test_length_estimate_closed_forms():
    # straight back along the slot axis: the length is x
    assert clothoid_length_estimate(np.array([[5.0, 0.0, 0.0]]))[0] == pytest.approx(5.0)
    # a constant slope t: the cubic is a line only for y = x t with psi = t; then
    # theta = 0 + ... is not constant, so compare with a fine trapezoid of the same law
    x, y, psi = 8.0, 1.0, 0.6
    c2, c3 = (3 * y - x * psi) / x**2, (x * psi - 2 * y) / x**3
    t = np.linspace(0, x, 20001)
    ref = np.trapezoid(1 / np.cos(2 * c2 * t + 3 * c3 * t**2), t)
    assert clothoid_length_estimate(np.array([[x, y, psi]]))[0] == pytest.approx(ref, rel=1e-6)


def test_length_estimate_against_the_rollout(planners, goal_set):
    """The estimate ranks poses; it agrees with the real clothoid stage within 10 %."""
    pl = planners["7m-free"]
    rng = np.random.default_rng(3)
    poses = pl.reachable_set.poses()
    for p in poses[rng.choice(len(poses), 20, replace=False)]:
        r = rollout(p, pl.vehicle, pl.scenario.planner.clothoid)
        assert r.success
        assert clothoid_length_estimate(p[None])[0] == pytest.approx(r.path.length, rel=0.1)


def test_goal_set_mirrors_s_cfr(planners, goal_set):
    rs = planners["7m-free"].reachable_set
    assert np.array_equal(goal_set.mask, rs.collision_free)
    assert np.array_equal(np.isfinite(goal_set.terminal_cost), rs.collision_free)
    assert goal_set.n_poses == rs.n_collision_free
    assert goal_set.min_terminal_cost == pytest.approx(
        1.5 * clothoid_length_estimate(rs.poses()).min()
    )


def test_xy_costs_are_per_cell_minima(goal_set):
    cells, costs = goal_set.xy_costs(0.0, -6.0, 0.5, (40, 24))
    i, j, k = np.nonzero(goal_set.mask)
    ci = np.floor(goal_set.x[i] / 0.5).astype(int)
    cj = np.floor((goal_set.y[j] + 6.0) / 0.5).astype(int)
    t = goal_set.terminal_cost[i, j, k]
    for (a, b), c in list(zip(cells, costs, strict=True))[::7]:
        assert c == pytest.approx(t[(ci == a) & (cj == b)].min())
    assert len(cells) == len({(a, b) for a, b in zip(ci, cj, strict=True)})


def test_representatives_belong_to_the_set(goal_set):
    reps, term = goal_set.representatives()
    assert len(reps) == len(term) > 10
    x0, dx, y0, dy, p0, dp = goal_set.axes
    for p, t in zip(reps, term, strict=True):
        idx = (round((p[0] - x0) / dx), round((p[1] - y0) / dy), round((p[2] - p0) / dp))
        assert goal_set.mask[idx] and goal_set.terminal_cost[idx] == t
    bins = {
        (math.floor((p[1] - y0) / 0.5), math.floor((p[2] - p0) / math.radians(10))) for p in reps
    }
    assert len(bins) == len(reps)  # one per bin


def test_search_ends_in_the_set(planners, goal_set):
    ha = planners["7m-free"].hybrid_astar
    start = planners["7m-free"].scenario.start_pose
    res = ha.plan(start, goal_set)
    assert res.success, res.message
    end = res.path.end
    x0, dx, y0, dy, p0, dp = goal_set.axes
    i = int(math.floor((end[0] - x0) / dx))
    j = int(math.floor((end[1] - y0) / dy))
    k = int(math.floor((wrap_angle(end[2]) - p0) / dp))
    near = goal_set.mask[i : i + 2, j : j + 2, k : k + 2]
    assert near.any()  # a grid pose of the set, or inside a cell of them
    assert np.allclose(res.path.start, start) and res.stats.goal_records >= 1


def test_refused_end_poses_are_dropped(planners, goal_set):
    ha = planners["7m-free"].hybrid_astar
    start = planners["7m-free"].scenario.start_pose
    seen = []

    def accept(path):
        seen.append(path.end.copy())
        return len(seen) > 2

    res = ha.plan(start, goal_set, accept=accept)
    assert res.success and res.stats.rejected == 2 and len(seen) == 3
    a, b = seen[0], seen[-1]
    assert np.hypot(*(a[:2] - b[:2])) > 1e-3 or abs(wrap_angle(a[2] - b[2])) > 1e-3
    res = ha.plan(start, goal_set, accept=lambda p: False)
    assert not res.success and res.status == "no_path" and "refused" in res.message


def test_empty_goal_set(planners, goal_set):
    import dataclasses

    empty = dataclasses.replace(
        goal_set,
        mask=np.zeros_like(goal_set.mask),
        terminal_cost=np.full(goal_set.mask.shape, np.inf),
        key="empty",
        _cache={},
    )
    res = planners["7m-free"].hybrid_astar.plan((8.15, -4.5, math.pi / 2), empty)
    assert not res.success and res.status == "no_path" and "empty" in res.message
