"""The planner protocol (:class:`reachpark.PlannerLike`): every method's planner has
it, and :func:`reachpark.simulate` refuses a planner of another lot or vehicle before
any planning work."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

import reachpark
from reachpark.errors import ConfigError
from reachpark.planning.plan import PlannerLike
from reachpark.planning.registry import METHODS, make_planner
from reachpark.scenario import load_scenario


@pytest.mark.parametrize("method", sorted(METHODS.builtins))
def test_every_built_in_planner_has_the_protocol(method):
    scen = load_scenario("7m-free")
    pl = make_planner(scen, method)  # binding is cheap: sets are built on first plan
    for name in ("scenario", "lot"):
        assert hasattr(pl, name), name
    assert pl.scenario.lot == scen.lot
    sig = inspect.signature(pl.plan)
    assert "start" in sig.parameters and sig.parameters["start"].default is None
    assert set(PlannerLike.__annotations__) == {"scenario", "lot"}


def test_protocol_is_the_public_name():
    assert reachpark.PlannerLike is PlannerLike


@pytest.mark.parametrize(
    ("other", "needle"),
    [
        (lambda s: load_scenario("7m-top"), "planner: made for the lot of scenario '7m-top'"),
        (
            lambda s: dataclasses.replace(
                s, vehicle=dataclasses.replace(s.vehicle, wheelbase=s.vehicle.wheelbase + 0.1)
            ),
            "planner: made for the vehicle of scenario",
        ),
    ],
)
def test_simulate_refuses_a_planner_of_another_problem(monkeypatch, other, needle):
    scen = load_scenario("7m-free")
    pl = make_planner(other(scen), "direct")

    def never(*a, **k):  # the refusal comes before any planning
        raise AssertionError("planned")

    monkeypatch.setattr(pl, "plan", never)
    with pytest.raises(ConfigError) as err:
        reachpark.simulate(scen, planner=pl)
    assert needle in str(err.value)
