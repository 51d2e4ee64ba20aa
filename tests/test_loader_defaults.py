"""Every loader yields the default planner configuration unless the user asked
otherwise: no loader, preset or built-in case changes a body model, margin or grid."""

import dataclasses

import pytest

import reachpark
from reachpark.config import to_mapping
from reachpark.scenario import Scenario, builtin_scenarios
from reachpark.tpcap import builtin_cases, load_tpcap, perpendicular_case, scenario_from_case

DEFAULT = Scenario().planner


def _diff(a, b, prefix="planner."):
    out = {}
    for k, v in a.items():
        if isinstance(v, dict):
            out.update(_diff(v, b[k], f"{prefix}{k}."))
        elif v != b[k]:
            out[prefix + k] = v
    return out


def _planner_diff(scen):
    return _diff(to_mapping(scen.planner), to_mapping(DEFAULT))


@pytest.mark.parametrize("name", builtin_scenarios())
def test_builtin_scenarios_keep_the_defaults(name):
    assert _planner_diff(reachpark.load_scenario(name)) == {}


@pytest.mark.parametrize("name", builtin_cases())
def test_tpcap_cases_keep_the_defaults(name):
    s = load_tpcap(name)
    # the one documented derived value: psi_pref leans towards the start's direction
    assert set(_planner_diff(s)) <= {"planner.selection.psi_pref_deg"}
    assert abs(s.planner.selection.psi_pref_deg) == DEFAULT.selection.psi_pref_deg
    assert s.planner.reachable == DEFAULT.reachable
    assert s.planner.hybrid_astar == DEFAULT.hybrid_astar


@pytest.mark.parametrize("seed", range(5))
def test_generated_cases_keep_the_defaults(seed):
    s = scenario_from_case(perpendicular_case(seed)["text"])
    assert set(_planner_diff(s)) <= {"planner.selection.psi_pref_deg"}
    assert s.planner.reachable.body == "exact" and s.planner.reachable.safety_margin == 0.0


def test_overrides_are_what_the_user_asked():
    s = reachpark.load_scenario("7m-free", {"planner.reachable.body": "circles2"})
    assert _planner_diff(s) == {"planner.reachable.body": "circles2"}
    margins = {"planner.reachable.safety_margin": 0.05, "planner.hybrid_astar.safety_margin": 0.05}
    t = load_tpcap("perp-basic").with_overrides(margins)
    assert _planner_diff(t) == margins
    assert dataclasses.replace(t.planner.reachable, safety_margin=0.0) == DEFAULT.reachable
