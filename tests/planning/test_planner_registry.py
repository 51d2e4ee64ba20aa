"""Tests of reachpark.planning.registry."""

from __future__ import annotations

import pytest

from reachpark.errors import ConfigError
from reachpark.planning.direct import DirectPlanner
from reachpark.planning.pipeline import Planner
from reachpark.planning.registry import METHODS, make_planner, plan, register_method
from reachpark.scenario import load_scenario


def test_builtin_methods():
    assert set(METHODS) == {"reachable", "extended", "direct"}
    assert METHODS["reachable"].perpendicular_only and not METHODS["direct"].perpendicular_only


def test_make_planner_types_and_options(planners):
    scen = planners["7m-free"].scenario
    pl = make_planner(scen, "reachable", max_expansions=10, cache_dir=None)
    assert isinstance(pl, Planner) and pl.method == "reachable"
    ext = make_planner(scen, "extended")
    assert isinstance(ext, Planner) and ext.method == "extended"
    d = make_planner(scen, "direct", max_expansions=10, wall_time_limit_s=0.5, cache_dir="ignored")
    assert isinstance(d, DirectPlanner) and d.config.wall_time_limit_s == 0.5
    assert d.config.max_expansions == 10


def test_unknown_method_names_the_choices(planners):
    with pytest.raises(ConfigError, match=r"method = 'rrt'.*'direct'"):
        plan(planners["7m-free"].scenario, method="rrt")


def test_registered_method_plans_through_the_entry_point(planners):
    calls = []

    class Echo:
        def __init__(self, scenario, **kw):
            self.scenario, self.kw = scenario, kw

        def plan(self, start=None):
            calls.append((start, self.kw))
            return "a plan"

    register_method("echo", Echo, description="test", options=("flag",))
    try:
        out = plan(
            planners["7m-free"].scenario, method="echo", start=(1, 2, 3), flag=1, cache_dir="x"
        )
        assert out == "a plan" and calls == [((1, 2, 3), {"flag": 1})]
    finally:
        METHODS.unregister("echo")


def test_plan_by_method(planners):
    pl = planners["7m-free"]
    p = plan(pl.scenario, reachable_set=pl.reachable_set)
    d = plan(pl.scenario, method="direct")
    assert p.success and p.method == "reachable" and d.success and d.method == "direct"
    q = plan(pl.scenario, reachable_set=pl.reachable_set, psi_pref_deg=30.0)
    assert q.scenario.planner.selection.psi_pref_deg == 30.0


def test_make_planner_refuses_an_option_no_method_takes():
    with pytest.raises(ConfigError, match=r"unknown options max_expansion, speed; expected one of"):
        make_planner(load_scenario("7m-free"), "reachable", max_expansion=10, speed=1.0)
    with pytest.raises(ConfigError, match=r"method='direct'\): unknown option cache_dirs;"):
        make_planner(load_scenario("7m-free"), "direct", cache_dirs="x")
