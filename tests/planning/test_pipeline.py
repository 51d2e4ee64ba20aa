import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reachpark.errors import CacheMismatchError
from reachpark.planning.pipeline import Planner
from reachpark.planning.verify import verify_path
from reachpark.scenario import load_scenario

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
    assert set(doc["timing_s"]) == {"reachable_set", "selection", "global", "local", "total"}


def _cost_j(pl):
    scen = pl.scenario.with_overrides({"planner.selection.mode": "cost_j"})
    return Planner(scen, reachable_set=pl.reachable_set, fallbacks=())


def test_fallback_to_next_candidate(planners, monkeypatch):
    pl = _cost_j(planners["7m-free"])
    real = pl._global
    calls = []

    def flaky(start, goal):
        calls.append(goal)
        res = real(start, goal)
        if len(calls) < 3:  # the two best candidates "time out"
            import dataclasses

            return dataclasses.replace(
                res, success=False, status="time_limit", path=None, message="time limit (test)"
            )
        return res

    monkeypatch.setattr(pl, "_global", flaky)
    p = pl.plan()
    assert p.success and p.candidates_tried == 3
    assert np.allclose(p.intermediate, calls[-1])


def test_all_candidates_fail(planners, monkeypatch):
    pl = _cost_j(planners["7m-free"])
    import dataclasses

    real = pl.hybrid_astar.plan
    monkeypatch.setattr(
        pl.hybrid_astar,
        "plan",
        lambda s, g: dataclasses.replace(
            real(s, g), success=False, status="expansion_limit", path=None, message="limit"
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
    pl = planners["6m-free"]
    start = np.array([8.25, 2.17, math.pi / 2])  # nose 0.35 m from the corridor's end
    assert pl.lot.footprint_free(start[None], pl.vehicle)[0]
    assert not pl.hybrid_astar.pose_free(start)
    p = pl.plan(start)
    assert p.success, p.message
    assert p.verification.ok
    assert np.allclose(p.path.start, start)
