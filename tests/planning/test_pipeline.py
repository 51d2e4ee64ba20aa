import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reachpark.errors import CacheMismatchError
from reachpark.geometry import wrap_angle
from reachpark.planning.clothoid import rollout
from reachpark.planning.pipeline import (
    LOT_CACHE_SIZE,
    Planner,
    PlanStatus,
    lot_context,
    with_start,
)
from reachpark.planning.verify import verify_path, verify_plan
from reachpark.scenario import load_scenario

#: Gear shifts of the default (goal_set) plans today.
GOAL_SET_SHIFTS = {
    "7m-free": 1,
    "7m-top": 1,
    "7m-bottom": 1,
    "6m-free": 1,
    "6m-top": 3,
    "6m-bottom": 1,
}

PAPER_SHIFTS = {
    "7m-free": 1,
    "7m-top": 3,
    "7m-bottom": 1,
    "6m-free": 1,
    "6m-top": 5,
    "6m-bottom": 3,
}


@pytest.mark.parametrize("name", list(PAPER_SHIFTS))
def test_paper_scenarios_plan_and_verify(planners, name):
    pl = planners[name]
    p = pl.plan()
    assert p.success, p.message
    assert p.gear_shifts <= PAPER_SHIFTS[name]
    assert p.gear_shifts == p.path.n_direction_changes
    # independent re-check with the exact footprint at 2 cm
    v = verify_path(
        p.path, pl.lot, pl.vehicle, step=0.02, eps_xy=0.03, eps_psi=0.01, local_start=p.local_start
    )
    assert v.ok, v.failures
    assert np.all(p.path.direction[p.local_start :] == -1)
    assert set(p.stage.tolist()) <= {"global", "local"}
    assert np.allclose(p.path.start, p.start) and np.allclose(p.path.end[:2], 0, atol=0.03)
    assert np.max(np.abs(p.path.kappa)) <= pl.vehicle.max_curvature + 1e-9
    doc = p.to_dict()
    assert doc["format"] == "reachpark.plan/1"
    assert len(doc["path"]["stage"]) == len(doc["path"]["x"])
    assert set(doc["timing_s"]) == {
        "reachable_set",
        "selection",
        "global",
        "smoothing",
        "local",
        "total",
    }


def _cost_j(pl):
    scen = pl.scenario.with_overrides({"planner.selection.mode": "cost_j"})
    return Planner(scen, reachable_set=pl.reachable_set, fallbacks=())


def test_fallback_to_next_candidate(planners, monkeypatch):
    pl = _cost_j(planners["7m-free"])
    real = pl._global
    calls = []

    def flaky(start, goal, **kw):
        calls.append(goal)
        assert kw == {"final_direction": -1}  # the clothoid stage reverses into the slot
        res = real(start, goal, **kw)
        if len(calls) < 3:  # the two best candidates "time out"
            import dataclasses

            return dataclasses.replace(
                res, success=False, status="time_limit", path=None, message="time limit (test)"
            )
        return res

    monkeypatch.setattr(pl, "_global", flaky)
    p = pl.plan()
    # candidates whose local path fails are tried too (without a global search)
    assert p.success and len(calls) == 3 and p.candidates_tried >= 3
    assert np.allclose(p.intermediate, calls[-1])
    # a plan made after the wall-clock guard fired says so
    assert "wall-clock guard" in p.message and "machine load" in p.message
    assert [q["status"] for q in p.stats["hybrid_astar"]] == ["time_limit"] * 2 + ["solved"]


def test_wall_clock_guard_is_reported_by_status_and_fallback_reasons(planners):
    pl = planners["7m-free"]
    scen = pl.scenario.with_overrides({"planner.hybrid_astar.wall_time_limit_s": 1e-9})
    p = Planner(scen, reachable_set=pl.reachable_set, fallbacks=("direct",)).plan()
    assert not p.success and p.status == PlanStatus.TIME_LIMIT
    assert "wall_time_limit_s" in p.message
    assert [(r["method"], r["status"]) for r in p.fallback_reasons] == [
        ("reachable", "time_limit"),
        ("direct", "time_limit"),
    ]
    assert json.loads(json.dumps(p.to_dict()))["status"] == "time_limit"


def test_default_planning_reads_no_clock(planners, monkeypatch):
    """With the defaults the plan cannot depend on the clock: the search never reads it
    (``perf_counter`` is made to jump an hour per call)."""
    from reachpark.planning import hybrid_astar

    pl = planners["6m-top"]
    ref = Planner(pl.scenario, reachable_set=pl.reachable_set).plan()
    ticks = iter(range(10**9))
    monkeypatch.setattr(hybrid_astar.time, "perf_counter", lambda: 3600.0 * next(ticks))
    p = Planner(pl.scenario, reachable_set=pl.reachable_set).plan()
    assert p.success and p.status == ref.status and p.method == ref.method
    assert np.array_equal(p.path.poses, ref.path.poses)


def test_all_candidates_fail(planners, monkeypatch):
    pl = _cost_j(planners["7m-free"])
    import dataclasses

    real = pl.hybrid_astar.plan
    monkeypatch.setattr(
        pl.hybrid_astar,
        "plan",
        lambda s, g, **kw: dataclasses.replace(
            real(s, g, **kw), success=False, status="expansion_limit", path=None, message="limit"
        ),
    )
    p = pl.plan()
    assert not p.success and p.status == "no_candidate_reachable"
    assert p.candidates_tried == pl.scenario.planner.selection.max_candidates
    assert "Hybrid A*" in p.message and p.path is None


def test_empty_reachable_set_message(planners):
    scen = load_scenario("6m-free", {"lot.corridor_width": 4.5})
    p = Planner(scen, fallbacks=()).plan()
    assert not p.success and p.status == "empty_reachable_set"
    assert "S_cfr is empty" in p.message
    assert [r["method"] for r in p.fallback_reasons] == ["reachable"]


def test_mismatched_reachable_set_is_refused(planners):
    with pytest.raises(CacheMismatchError):
        Planner(load_scenario("6m-free"), reachable_set=planners["7m-free"].reachable_set)


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.floats(6.0, 10.5), st.floats(-5.0, 5.0), st.sampled_from([90.0, -90.0]))
def test_random_starts_plan_or_fail_with_reason(planners, x, y, psi_deg):
    pl = planners["7m-free"]
    start = np.array([x, y, math.radians(psi_deg)])
    if not (pl.lot.footprint_free(start[None], pl.vehicle)[0]):
        p = pl.plan(start)
        assert not p.success and p.status == "start_in_collision"
        return
    p = pl.plan(start)
    if p.success:
        assert p.verification.ok
        assert pl.lot.footprint_free(p.path.resample(0.05).poses, pl.vehicle).all()
    else:
        assert p.message and p.path is None


def test_start_closer_to_a_wall_than_the_circle_covers(planners):
    """Exact footprint free, every circle cover collides: an escape move gets out."""
    import dataclasses

    base = planners["6m-free"]
    start = np.array([8.25, 2.17, math.pi / 2])  # nose 0.35 m from the corridor's end
    assert base.lot.footprint_free(start[None], base.vehicle)[0]
    assert base.hybrid_astar.pose_free(start)  # the default exact body searches from it
    assert base.plan(start).success
    cfg = base.scenario.planner
    scen = dataclasses.replace(
        base.scenario,
        planner=dataclasses.replace(
            cfg, hybrid_astar=dataclasses.replace(cfg.hybrid_astar, body="circles4")
        ),
    )
    pl = Planner(scen, reachable_set=base.reachable_set)
    assert not pl.hybrid_astar.pose_free(start)
    p = pl.plan(start)
    assert p.success, p.message
    assert p.verification.ok
    assert np.allclose(p.path.start, start)


# ------------------------------------------------------------ selection modes
#: Today's plans of the paper's rule (cost_j): gear shifts and path length [m], with the
#: exact footprint, the quartic law, smoothing and set-consistent rollouts (lengths
#: measured; 0.05 m of tolerance for smoother and platform differences). Hybrid A*'s
#: heuristic weight is 1.2: with 1.5 the search to 6m-top's J-optimal pose took 7
#: gear shifts. 7m-top: the J-optimal pose of the exact S_cfr, (6.82, 1.5, 57 deg),
#: cannot be reached driving backwards; 3 shifts, as in the paper.
COST_J_REGRESSION = {  # the clothoid stage at 0.85 of the steering limit (its default)
    "7m-free": (1, 15.01),
    "7m-top": (3, 18.47),
    "7m-bottom": (1, 15.78),
    "6m-free": (1, 14.50),
    "6m-top": (5, 26.41),
    "6m-bottom": (1, 15.65),
}


def _mode(pl, mode):
    scen = pl.scenario.with_overrides({"planner.selection.mode": mode})
    return Planner(scen, reachable_set=pl.reachable_set)


@pytest.mark.parametrize("name", list(PAPER_SHIFTS))
def test_cost_j_reproduces_the_paper_rule(planners, name):
    p = _mode(planners[name], "cost_j").plan()
    assert p.success and p.method == "reachable" and not p.fallback, p.message
    shifts, length = COST_J_REGRESSION[name]
    assert p.gear_shifts == shifts
    assert p.path.length == pytest.approx(length, abs=0.05)
    assert p.to_dict()["selection_mode"] == "cost_j"


@pytest.mark.parametrize("name", list(PAPER_SHIFTS))
def test_goal_set_ends_in_s_cfr_with_one_reverse_maneuver(planners, name):
    pl = planners[name]
    assert pl.scenario.planner.selection.mode == "goal_set"  # the default
    p = pl.plan()
    assert p.success and p.method == "reachable" and not p.fallback, p.message
    assert p.gear_shifts <= PAPER_SHIFTS[name]
    assert p.gear_shifts <= COST_J_REGRESSION[name][0]
    assert p.gear_shifts <= GOAL_SET_SHIFTS[name]
    rs = pl.reachable_set
    i, j, k = (
        int(np.argmin(np.abs(ax - v)))
        for ax, v in zip((rs.x, rs.y, rs.psi), p.intermediate, strict=True)
    )
    # the end of the global stage lies in S_cfr (a grid pose or inside a cell of them)
    assert rs.collision_free[i, j, k]
    joint = p.path.poses[p.local_start]
    segments = p.stats["smoother"].get("segments", [])
    if any(seg.get("junction_mode") == "extended" for seg in segments):
        # the junction moved onto the clothoid stage from the intermediate pose: the
        # joint is one of that stage's poses
        loc = rollout(p.intermediate, pl.vehicle, pl.scenario.planner.clothoid)
        d = np.hypot(*(loc.path.poses[:, :2] - joint[:2]).T)
        k = int(np.argmin(d))
        assert d[k] < 1e-6 and abs(wrap_angle(loc.path.psi[k] - joint[2])) < 1e-6
    else:
        assert np.allclose(joint[:2], p.intermediate[:2], atol=1e-9)
        assert abs(wrap_angle(joint[2] - p.intermediate[2])) < 1e-9  # continuous headings
    assert np.max(np.abs(np.diff(p.path.psi))) < 0.1
    assert np.all(p.path.direction[p.local_start :] == -1)
    assert p.verification.ok


def test_goal_set_beats_the_fixed_intermediate_pose(planners):
    """The issue's example: the argmin of J took 4 gear shifts and 25.6 m (circle
    covers, the paper's law); with the exact footprint, the quartic law and the
    set-consistent rollouts (0.05 m steps) it takes 2 and 17.5 m."""
    start = np.array([10.14, -1.57, math.radians(81)])
    pl = planners["7m-free"]
    old = _mode(pl, "cost_j").plan(start)
    new = pl.plan(start)
    assert old.success and new.success
    assert old.gear_shifts == 2 and old.path.length == pytest.approx(17.53, abs=0.1)
    # a start 0.3 m from the far wall, nose to it: the goal set does no worse
    assert new.gear_shifts <= old.gear_shifts and new.path.length < 20.0


def test_already_parked_is_not_a_maneuver(planners):
    pl = planners["7m-free"]
    p = pl.plan(np.array([0.005, 0.002, 0.001]))
    assert p.success and p.status == "already_parked" and p.gear_shifts == 0
    assert len(p.path) == 1 and "already parked" in p.message
    doc = json.loads(json.dumps(p.to_dict()))
    assert doc["status"] == "already_parked"


def test_goal_and_start_collisions_are_named(planners):
    import dataclasses

    from shapely.geometry import box

    pl = Planner(planners["7m-free"].scenario, reachable_set=planners["7m-free"].reachable_set)
    p = pl.plan(np.array([2.0, 2.9, 0.0]))
    assert p.status == "start_in_collision" and "S_cfr" not in p.message
    pl.lot = dataclasses.replace(
        pl.lot, restricted_areas=(*pl.lot.restricted_areas, box(1.0, -0.2, 1.5, 0.2))
    )
    p = pl.plan()
    assert not p.success and p.status == "goal_in_collision" and "goal" in p.message


def test_status_is_a_str_enum(planners):
    p = planners["7m-free"].plan()
    assert isinstance(p.status, PlanStatus) and p.status == PlanStatus.PLANNED == "planned"
    doc = p.to_dict()
    assert json.loads(json.dumps(doc))["status"] == "planned"
    assert doc["method"] == "reachable" and doc["fallback"] is False
    assert doc["fallback_reasons"] == []


def test_narrow_aisle_falls_back_and_says_why():
    scen = load_scenario("6m-bottom", {"lot.corridor_width": 4.5})
    p = Planner(scen).plan()
    assert p.success, p.message
    assert p.fallback and p.method in ("extended", "direct")
    assert p.fallback_reasons[0]["method"] == "reachable"
    assert p.fallback_reasons[0]["status"] == "empty_reachable_set"
    doc = p.to_dict()
    assert doc["method"] == p.method and doc["fallback"] is True
    assert doc["fallback_reasons"][0]["status"] == "empty_reachable_set"
    assert p.verification.ok
    if p.method == "extended":  # still one reverse clothoid maneuver from S_cfr
        assert np.all(p.path.direction[p.local_start :] == -1)


def test_lot_structures_are_shared_and_bounded(planners):
    scen = planners["7m-free"].scenario
    a, b = lot_context(scen), lot_context(with_start(scen, (8.0, -3.0, 1.57)))
    assert a is b  # the start pose does not change the lot
    assert Planner(scen).lot is a.lot
    for w in np.linspace(6.5, 8.5, LOT_CACHE_SIZE + 2):
        lot_context(load_scenario("7m-free", {"lot.corridor_width": float(w)}))
    assert lot_context(scen) is not a  # evicted: the cache is bounded


def test_plan_function_reuses_the_lot(planners):
    import reachpark

    pl = planners["7m-bottom"]
    p1 = reachpark.plan(pl.scenario, reachable_set=pl.reachable_set)
    p2 = reachpark.plan(pl.scenario, reachable_set=pl.reachable_set, method="direct")
    assert p1.success and p2.success and p2.method == "direct"
    assert p1.lot is p2.lot is lot_context(pl.scenario).lot


@pytest.mark.parametrize(
    ("overrides", "smoother_status"),
    [
        ({}, "smoothed"),
        ({"planner.smoother.max_iter": 1}, "raw"),
        ({"planner.smoother.enabled": False}, "disabled"),
    ],
)
def test_plan_reports_the_clearance_of_the_path_it_returns(planners, overrides, smoother_status):
    # the raw plan's clearance is measured only where it stands (smoothing failed, off)
    pl = planners["7m-bottom"]
    scen = pl.scenario.with_overrides(overrides)
    p = Planner(scen, reachable_set=pl.reachable_set).plan()
    assert p.success, p.message
    assert p.stats["smoother"]["status"] == smoother_status
    ref = verify_plan(p.path, pl.lot, pl.vehicle, scen.planner, local_start=p.local_start)
    assert ref.ok, ref.failures
    assert p.verification.min_clearance_m == ref.min_clearance_m
    assert p.verification.n_checked == ref.n_checked
    assert 0.0 < p.verification.min_clearance_m < 1.0
