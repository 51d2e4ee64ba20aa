"""One configuration path: the same bad value gives the same message from a scenario
file, a ``--config`` file, a study file and the API (after the source's prefix)."""

from __future__ import annotations

import json

import pytest

from reachpark.cli.main import main
from reachpark.config import anchor, apply_overrides, flatten, from_mapping, unflatten
from reachpark.control.config import ControllerConfig, MPCConfig
from reachpark.errors import ConfigError
from reachpark.scenario import Scenario, load_scenario
from reachpark.studies.study import load_study
from reachpark.vehicle import VehicleParams

#: (dotted name, bad value, the message every source gives).
CASES = [
    ("controller.mpc.horizon", -3, "controller.mpc.horizon = -3: expected an integer >= 2"),
    ("vehicle.max_steer", "x", "vehicle.max_steer = 'x': expected a number"),
    ("planner.clothoid.eps_y", 0, "planner.clothoid.eps_y = 0.0: expected a number > 0"),
    ("disturbance.scale", -1, "disturbance.scale = -1.0: expected a number >= 0"),
    ("vehicle.wheelbase", -1.0, "vehicle.wheelbase = -1.0: expected a number > 0"),
    (
        "plant.vehicle.wheelbase",
        -1.0,
        "plant.vehicle.wheelbase = -1.0: expected a number > 0",
    ),
    ("controller.type", "pid", "controller.type = 'pid': expected one of"),
    ("plant.dt", 0.01, "plant.dt: unknown parameter; did you mean 'plant.ts'?"),
    (
        "controller.mpc.horizn",
        30,
        "controller.mpc.horizn: unknown parameter; did you mean 'controller.mpc.horizon'",
    ),
    # a removed parameter says what took its place, not a similar name (k_stop)
    (
        "controller.longitudinal.x_stop",
        0.1,
        "controller.longitudinal.x_stop: removed; the final stop aims at the plan's end",
    ),
]
IDS = [c[0] for c in CASES]


def _toml_value(value):
    return json.dumps(value)  # a JSON scalar is a TOML scalar


def _nested_toml(name: str, value) -> str:
    *table, leaf = name.split(".")
    return f"[{'.'.join(table)}]\n{leaf} = {_toml_value(value)}\n"


def _message(exc: BaseException | str, prefix: str) -> str:
    text = str(exc).strip()
    assert text.startswith(prefix), text
    return text[len(prefix) :]


@pytest.mark.parametrize(("name", "value", "expected"), CASES, ids=IDS)
def test_scenario_file(tmp_path, name, value, expected):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\n' + _nested_toml(name, value), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert _message(info.value, f"{path}: ").startswith(expected)


@pytest.mark.parametrize(("name", "value", "expected"), CASES, ids=IDS)
def test_cli_config_file(tmp_path, capsys, name, value, expected):
    path = tmp_path / "cfg.toml"
    path.write_text(_nested_toml(name, value), encoding="utf-8")
    code = main(["plan", "7m-bottom", "--config", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert _message(err, f"reachpark plan: error: --config {path}: ").startswith(expected)


@pytest.mark.parametrize(("name", "value", "expected"), CASES, ids=IDS)
def test_study_file(tmp_path, name, value, expected):
    path = tmp_path / "study.toml"
    path.write_text(
        f'scenarios = ["7m-bottom"]\n[overrides]\n"{name}" = {_toml_value(value)}\n',
        encoding="utf-8",
    )
    with pytest.raises(ConfigError) as info:
        load_study(path)
    # a name that is no parameter is the study's error, a bad value the scenario's
    no_name = "unknown" in expected or "removed" in expected
    prefix = f"{path}: overrides: " if no_name else f"{path}: overrides "
    msg = _message(info.value, prefix)
    if not no_name:
        msg = _message(msg, "(scenario 7m-bottom): ")
    assert msg.startswith(expected)


@pytest.mark.parametrize(("name", "value", "expected"), CASES, ids=IDS)
def test_api_overrides(name, value, expected):
    with pytest.raises(ConfigError) as info:
        Scenario().with_overrides({name: value})
    assert str(info.value).startswith(expected)
    with pytest.raises(ConfigError) as nested:
        Scenario().with_overrides(unflatten({name: value}))
    assert str(nested.value) == str(info.value)


@pytest.mark.parametrize(("name", "value", "expected"), CASES, ids=IDS)
def test_api_from_mapping(name, value, expected):
    with pytest.raises(ConfigError) as info:
        from_mapping(Scenario, unflatten({name: value}))
    assert str(info.value).startswith(expected)


def test_constructors_name_the_field_and_the_loader_the_path():
    with pytest.raises(ConfigError, match=r"^MPCConfig\.horizon = -3: expected an integer >= 2$"):
        MPCConfig(horizon=-3)
    with pytest.raises(ConfigError) as info:
        ControllerConfig.from_dict({"mpc": {"horizon": -3}})
    assert str(info.value) == "mpc.horizon = -3: expected an integer >= 2"
    with pytest.raises(ConfigError) as info:
        from_mapping(MPCConfig, {"horizon": -3}, "controller.mpc")
    assert str(info.value) == "controller.mpc.horizon = -3: expected an integer >= 2"
    # Built on its own, a class names its fields by its usual owner.
    with pytest.raises(ConfigError, match=r"^vehicle\.max_speed = -1\.0: expected a number > 0$"):
        apply_overrides(VehicleParams(), {"max_speed": -1.0})


def test_anchor_structured_and_hand_written_messages():
    e = ConfigError(param="x", detail=" = 1: expected 2", owner="Owner")
    assert str(e) == "Owner.x = 1: expected 2"
    assert str(anchor(e, "a.b")) == "a.b.x = 1: expected 2"
    # Hand-written messages: the class's own name for itself is replaced once.
    assert str(anchor(ConfigError("MPCConfig.dt = 0: bad"), "mpc", MPCConfig)) == "mpc.dt = 0: bad"
    assert str(anchor(ConfigError("vehicle.length = 0: bad"), "plant.vehicle")) == (
        "plant.vehicle.length = 0: bad"
    )
    assert str(anchor(ConfigError("dt = 0: bad"), "mpc")) == "mpc.dt = 0: bad"
    assert str(anchor(ConfigError("no name here"), "mpc")) == "mpc: no name here"
    assert anchor(e, "") is e


def test_flatten_unflatten_round_trip():
    nested = {"controller": {"mpc": {"horizon": 30, "dt": 0.05}}, "seed": 1}
    flat = flatten(nested)
    assert flat == {"controller.mpc.horizon": 30, "controller.mpc.dt": 0.05, "seed": 1}
    assert unflatten(flat) == nested
    assert flatten({"p": {"x": {"low": 1}}}, leaves={"p.x"}) == {"p.x": {"low": 1}}
    with pytest.raises(ConfigError, match="both as a value and as a table"):
        unflatten({"a": 1, "a.b": 2})
