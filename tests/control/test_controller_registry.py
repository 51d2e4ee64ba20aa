"""Controllers by name: the registry, the configuration tree, dotted names."""

from __future__ import annotations

import pytest

from reachpark.config import dotted_fields
from reachpark.control import (
    CONTROLLERS,
    ControllerConfig,
    LateralCommand,
    LateralController,
    LQRConfig,
    PurePursuitConfig,
    StanleyConfig,
    controller_names,
    make_controller,
    register_controller,
    unregister_controller,
)
from reachpark.errors import ConfigError
from reachpark.scenario import load_scenario
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


@pytest.mark.parametrize("name", ["mpc", "lqr", "stanley", "pure_pursuit"])
def test_builtins_build_and_follow_the_interface(name):
    ctl = make_controller(name, VEH, ControllerConfig(type=name))
    assert isinstance(ctl, LateralController)
    assert ctl.dt == getattr(ControllerConfig(), name).dt
    assert isinstance(ctl.horizon, int) and ctl.horizon >= 1


def test_unknown_name_lists_the_registered_ones():
    with pytest.raises(ConfigError, match=r"controller.type = 'pp'.*'pure_pursuit'"):
        make_controller("pp", VEH, ControllerConfig())
    with pytest.raises(ConfigError, match=r"ControllerConfig.type = 'pp'"):
        ControllerConfig(type="pp")


def test_builtins_cannot_be_unregistered_or_silently_replaced():
    for name in ("mpc", "lqr", "stanley", "pure_pursuit"):
        with pytest.raises(ConfigError, match="built-in"):
            unregister_controller(name)
        with pytest.raises(ConfigError, match="already registered"):
            register_controller(name, lambda v, c: None)
    with pytest.raises(ConfigError, match="identifier"):
        register_controller("not a name", lambda v, c: None)
    with pytest.raises(ConfigError, match="callable"):
        register_controller("thing", 3)


class _Hold:
    """Holds the measured wheel angle (a controller of one's own)."""

    def __init__(self, vehicle, config):
        self.dt, self.horizon = config.stanley.dt, 0

    def reset(self):
        pass

    def command(self, request):
        return LateralCommand(steer=request.steer, source="hold")


def test_a_registered_controller_is_selectable_by_type():
    register_controller("hold", _Hold)
    try:
        assert "hold" in controller_names()
        scen = load_scenario("7m-bottom").with_overrides({"controller.type": "hold"})
        ctl = make_controller(scen.controller.type, scen.vehicle, scen.controller)
        assert isinstance(ctl, _Hold) and isinstance(ctl, LateralController)
    finally:
        unregister_controller("hold")
    assert "hold" not in CONTROLLERS


def test_every_parameter_has_a_dotted_name():
    names = dotted_fields(load_scenario("7m-bottom"))
    for sub, cls in (
        ("lqr", LQRConfig),
        ("stanley", StanleyConfig),
        ("pure_pursuit", PurePursuitConfig),
    ):
        for f in cls.__dataclass_fields__:
            assert f"controller.{sub}.{f}" in names


def test_dotted_overrides_reach_the_controllers():
    scen = load_scenario("6m-bottom").with_overrides(
        {
            "controller.type": "stanley",
            "controller.stanley.k": 1.5,
            "controller.pure_pursuit.min_lookahead": 2.0,
            "controller.lqr.n_speeds": 8,
        }
    )
    assert scen.controller.stanley.k == 1.5
    ctl = make_controller(scen.controller.type, scen.vehicle, scen.controller)
    assert ctl.cfg.k == 1.5
    assert scen.controller.pure_pursuit.min_lookahead == 2.0
    assert scen.controller.lqr.n_speeds == 8


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("controller.stanley.k", -1.0, r"k = -1.0: expected a number > 0"),
        ("controller.stanley.feedforward", 1, r"feedforward = 1: expected true or false"),
        ("controller.lqr.n_speeds", 1, r"n_speeds = 1: expected an integer >= 2"),
        ("controller.lqr.steer_margin", 1.2, r"steer_margin = 1.2: expected a number in"),
        ("controller.pure_pursuit.min_lookahead", 0.0, r"min_lookahead = 0.0: expected"),
        (
            "controller.pure_pursuit.lookahed_gain",
            1.0,
            r"did you mean 'controller.pure_pursuit.lookahead_gain'",
        ),
    ],
)
def test_bad_values_name_the_parameter(key, value, match):
    section = key.split(".")[1]
    with pytest.raises(ConfigError, match=match) as info:
        load_scenario("7m-bottom").with_overrides({key: value})
    assert str(info.value).startswith(f"controller.{section}")


def test_from_dict_builds_the_new_sections():
    cfg = ControllerConfig.from_dict(
        {"type": "pure_pursuit", "pure_pursuit": {"lookahead_gain": 2.0}, "lqr": {"q_lat": 5}}
    )
    assert cfg.pure_pursuit.lookahead_gain == 2.0 and cfg.lqr.q_lat == 5
    with pytest.raises(ConfigError, match="bogus"):
        StanleyConfig.from_dict({"bogus": 1})
