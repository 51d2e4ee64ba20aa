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


def _probe_reference(pose, gset, rev_cost, steer_cost):
    """Plain-Python :func:`probe_targets`: per probe arc, the set pose of least
    estimated cost among those within the heading tolerance of the arc's samples."""
    mask, term, (x0, dx, y0, dy, p0, dp), probes = gset[0], gset[1], gset[2], gset[10]
    length, step, tol, x_lo, x_hi, y_lo, y_hi = gset[11]
    gap = math.hypot(max(x_lo - pose[0], pose[0] - x_hi, 0), max(y_lo - pose[1], pose[1] - y_hi, 0))
    if length <= 0 or gap > length:
        return []
    k_max = np.abs(probes[:, 0]).max()
    out = []
    for kappa, d in probes:
        w = (rev_cost if d < 0 else 1.0) + steer_cost * abs(kappa) / k_max
        cands = []
        n = math.ceil(length / step - 1e-9)
        for t in range(1, n + 1):
            a = t * length / n
            th = pose[2] + kappa * d * a
            if abs(kappa) < 1e-12:
                x = pose[0] + d * a * math.cos(pose[2])
                y = pose[1] + d * a * math.sin(pose[2])
            else:
                x = pose[0] + (math.sin(th) - math.sin(pose[2])) / kappa
                y = pose[1] + (math.cos(pose[2]) - math.cos(th)) / kappa
            i, j = round((x - x0) / dx), round((y - y0) / dy)
            if not (0 <= i < mask.shape[0] and 0 <= j < mask.shape[1]):
                continue
            th = float(wrap_angle(th))
            ks = [k for k in np.flatnonzero(mask[i, j]) if abs(p0 + k * dp - th) <= tol + 1e-12]
            if ks:
                k = min(ks, key=lambda k: (abs(p0 + k * dp - th), -k))
                cands.append((w * a + term[i, j, k], t, (i, j, k)))
        if cands:
            out.append(min(cands)[2])
    return out


def test_probe_targets_match_a_python_reference(planners, goal_set):
    from reachpark.planning.goal_set_search import probe_targets

    ha = planners["7m-free"].hybrid_astar
    cfg = ha.config
    length, tol = cfg.set_probe_length, cfg.set_probe_heading_tolerance
    gset = (
        goal_set.mask, goal_set.terminal_cost, goal_set.axes, None, None, None, None, None,
        None, None, ha._probes,
        (length, min(goal_set.resolution[:2]), tol, *goal_set.xy_bounds),
        goal_set.heading_ranges,
    )  # fmt: skip
    i, j, k = np.nonzero(goal_set.mask)
    rng = np.random.default_rng(11)
    hits = 0
    for q in rng.choice(len(i), 60, replace=False):
        # a set pose driven back along a random arc: its probes should find set poses
        p = np.array([goal_set.x[i[q]], goal_set.y[j[q]], goal_set.psi[k[q]]])
        p[:2] -= rng.uniform(0.3, 2.5) * np.array([math.cos(p[2]), math.sin(p[2])])
        p[2] += rng.uniform(-0.2, 0.2)
        got = probe_targets(tuple(p), gset, cfg.reverse_cost, cfg.steer_cost)
        ref = _probe_reference(p, gset, cfg.reverse_cost, cfg.steer_cost)
        assert [tuple(r) for r in got] == ref
        hits += len(ref)
        for a, b, c in got:
            assert goal_set.mask[a, b, c]
    assert hits > 60  # the probes do find set poses
    far = (goal_set.xy_bounds[1] + length + 0.5, 0.0, 0.0)
    assert len(probe_targets(far, gset, cfg.reverse_cost, cfg.steer_cost)) == 0


def test_goal_set_plan_of_7m_top_has_one_gear_shift(planners):
    """The cusp of the one-shift plan lies where S_cfr is one or two degrees wide in
    heading (no full cell of the set there); the probe arcs find it."""
    p = planners["7m-top"].plan()
    assert p.success and not p.fallback, p.message
    assert p.gear_shifts == 1
    assert p.path.length < 16.0


def test_probes_off_keeps_the_offset_shots(planners, goal_set):
    """``set_probe_length = 0`` turns the probe arcs off; the search still ends in the
    set through the fixed-offset shots and the cells of the set."""
    import dataclasses

    from reachpark.planning.hybrid_astar import HybridAStar

    pl = planners["7m-free"]
    cfg = dataclasses.replace(pl.hybrid_astar.config, set_probe_length=0.0)
    on = pl.hybrid_astar.plan(pl.scenario.start_pose, goal_set)
    off = HybridAStar(pl.lot, pl.vehicle, cfg).plan(pl.scenario.start_pose, goal_set)
    assert on.success and off.success
    assert off.stats.rs_attempts < on.stats.rs_attempts
    assert on.cost <= off.cost + 1e-9


def test_heading_ranges_bound_each_column(goal_set):
    kr = goal_set.heading_ranges
    for a, b in [(0, 0), (5, 60), (10, 80), (20, 100), (26, 120), (3, 70)]:
        ks = np.flatnonzero(goal_set.mask[a, b])
        if len(ks):
            assert tuple(kr[a, b]) == (ks[0], ks[-1])
        else:
            assert kr[a, b, 1] < kr[a, b, 0]
    assert (kr[..., 1] >= kr[..., 0]).sum() == goal_set.mask.any(axis=2).sum()


def test_shot_targets_match_a_python_reference(planners, goal_set):
    """Offset targets, then probe targets unless their straight-line bound cannot beat
    the best record, then the representative; repeats dropped."""
    from reachpark.planning.goal_set_search import probe_targets, set_target, shot_targets
    from reachpark.planning.reeds_shepp import reeds_shepp_distances

    ha = planners["7m-free"].hybrid_astar
    cfg = ha.config
    reps, rep_term = goal_set.representatives()
    gset = (
        goal_set.mask, goal_set.terminal_cost, goal_set.axes, None,
        np.asarray(cfg.set_shot_offsets), None, cfg.set_max_heading_error, None, reps,
        rep_term, ha._probes,
        (cfg.set_probe_length, 0.1, cfg.set_probe_heading_tolerance, *goal_set.xy_bounds),
        goal_set.heading_ranges,
    )  # fmt: skip
    x0, dx, y0, dy, p0, dp = goal_set.axes
    costs = (ha.turning_radius, cfg.reverse_cost, cfg.steer_cost)
    rng = np.random.default_rng(5)
    n_pruned = 0
    for _ in range(40):
        pose = (rng.uniform(7.0, 10.0), rng.uniform(-3.0, 3.0), rng.uniform(0.3, 2.8))
        g = rng.uniform(0.0, 10.0)
        rec_cost = np.array([rng.uniform(15.0, 30.0)])
        for best in (-1, 0):
            counters = np.array([0, 0, 0, 0, -1, 1, 0, best])
            got = shot_targets(pose, g, True, gset, counters, rec_cost, costs)
            ref = [set_target(pose, o, gset) for o in cfg.set_shot_offsets]
            for i, j, k in probe_targets(pose, gset, cfg.reverse_cost, cfg.steer_cost):
                lb = g + math.hypot(x0 + i * dx - pose[0], y0 + j * dy - pose[1])
                if best < 0 or lb + goal_set.terminal_cost[i, j, k] < rec_cost[0]:
                    ref.append((i, j, k))
                else:
                    n_pruned += 1
            q = int(np.argmin(reeds_shepp_distances(reps, pose, ha.turning_radius) + rep_term))
            ref.append(tuple(round(v) for v in ((reps[q] - (x0, y0, p0)) / (dx, dy, dp))))
            want = []
            for t in ref:
                t = tuple(int(v) for v in t)
                if t[2] >= 0 and t not in want:
                    want.append(t)
            assert [tuple(r) for r in got if r[2] >= 0] == want
    assert n_pruned > 0


def _final_run_reference(lens, pdir, min_run):
    dirs = [1 if v > 0 else -1 for v in lens if v != 0.0]
    if not dirs:
        return True, pdir
    last = dirs[-1]
    run = 0.0
    for v in reversed([v for v in lens if v != 0.0]):
        if (v > 0) != (last > 0):
            break
        run += abs(v)
    cusp = any(d != last for d in dirs) or pdir not in (0, last)
    return not cusp or run >= min_run, last


def test_final_run_refuses_stubs_after_a_cusp():
    from reachpark.planning.analytic_expansion import final_run

    assert final_run(np.array([2.0, 1.0, -0.03, 0.0, 0.0]), 1, 0.5) == (False, -1)  # a stub
    assert final_run(np.array([2.0, 1.0, -0.6, 0.0, 0.0]), 1, 0.5) == (True, -1)
    assert final_run(np.array([-0.2, -0.2, 0.0, 0.0, 0.0]), 1, 0.5) == (False, -1)
    assert final_run(np.array([-0.2, -0.2, 0.0, 0.0, 0.0]), -1, 0.5) == (True, -1)
    assert final_run(np.array([-0.2, 0.0, 0.0, 0.0, 0.0]), 0, 0.5) == (True, -1)  # the start
    assert final_run(np.zeros(5), 1, 0.5) == (True, 1)
    rng = np.random.default_rng(2)
    for _ in range(500):
        lens = rng.choice([0.0, 1.0], 5) * rng.uniform(-1.0, 1.0, 5)
        pdir = int(rng.choice([-1, 0, 1]))
        assert final_run(lens, pdir, 0.5) == _final_run_reference(lens, pdir, 0.5)
