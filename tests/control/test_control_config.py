"""Validation of the controller configuration."""

from __future__ import annotations

import pytest

from reachpark.control import ControllerConfig, FeedforwardConfig, LongitudinalConfig, MPCConfig
from reachpark.errors import ConfigError


@pytest.mark.parametrize(
    ("cls", "kwargs", "name"),
    [
        (MPCConfig, {"dt": 0.0}, "dt"),
        (MPCConfig, {"horizon": 1}, "horizon"),
        (MPCConfig, {"q_lat": -1.0}, "q_lat"),
        (MPCConfig, {"steer_margin": 1.5}, "steer_margin"),
        (MPCConfig, {"polishing": 1}, "polishing"),
        (FeedforwardConfig, {"method": "magic"}, "method"),
        (FeedforwardConfig, {"steer_margin": 0.0}, "steer_margin"),
        (FeedforwardConfig, {"ds": float("nan")}, "ds"),
        (LongitudinalConfig, {"nu": 0.0}, "nu"),
        (LongitudinalConfig, {"creep_speed": -0.1}, "creep_speed"),
        (LongitudinalConfig, {"approach_distance": 0.0}, "approach_distance"),
        (LongitudinalConfig, {"creep_tick_rate": -1.0}, "creep_tick_rate"),
        (ControllerConfig, {"standstill_steering": "yes"}, "standstill_steering"),
        (ControllerConfig, {"mpc": {"dt": 0.05}}, "mpc"),
    ],
)
def test_invalid_values_name_parameter(cls, kwargs, name):
    with pytest.raises(ConfigError, match=name):
        cls(**kwargs)


def test_from_dict_nested_and_unknown_key():
    cfg = ControllerConfig.from_dict({"mpc": {"horizon": 20}, "standstill_steering": False})
    assert cfg.mpc.horizon == 20
    assert cfg.standstill_steering is False
    with pytest.raises(ConfigError, match="bogus"):
        MPCConfig.from_dict({"bogus": 1})


def test_frozen():
    cfg = ControllerConfig()
    with pytest.raises(AttributeError):
        cfg.standstill_steering = False  # type: ignore[misc]
