import pytest

from reachpark.planning.pipeline import Planner
from reachpark.presets import PAPER_METHOD, PRESETS, paper_method
from reachpark.scenario import load_scenario

#: Gear shifts of the paper's Table II (upper bounds for the paper's method).
PAPER_SHIFTS = {
    "7m-free": 1,
    "7m-top": 3,
    "7m-bottom": 1,
    "6m-free": 1,
    "6m-top": 5,
    "6m-bottom": 3,
}


def test_paper_method_overrides_only_the_planner():
    base = load_scenario("6m-top")
    scen = paper_method(base)
    p = scen.planner
    assert p.selection.mode == "cost_j" and p.reachable.body == "circles2"
    assert p.clothoid.law == "paper" and not p.smoother.enabled
    # the paper's clothoid without this project's curvature reserve (the default's 0.85)
    assert p.clothoid.steer_fraction == 0.9 != base.planner.clothoid.steer_fraction
    assert p.hybrid_astar.body == base.planner.hybrid_astar.body  # exact: see the module
    assert scen.lot == base.lot and scen.vehicle == base.vehicle
    assert base.planner.selection.mode == "goal_set"  # the input is not changed
    assert PRESETS["paper"] is PAPER_METHOD
    with pytest.raises(TypeError):
        PAPER_METHOD["planner.clothoid.law"] = "quartic"  # read-only


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PAPER_SHIFTS))
def test_paper_method_plans_the_six_scenarios_within_the_paper(rs_cache, name):
    p = Planner(paper_method(load_scenario(name)), cache_dir=rs_cache).plan()
    assert p.success and not p.fallback, p.message
    assert p.to_dict()["selection_mode"] == "cost_j"
    assert p.gear_shifts <= PAPER_SHIFTS[name]
    assert p.verification.ok
    # no smoothing: the global stage is Hybrid A*'s raw path
    assert p.stats["smoother"]["status"] != "smoothed"
