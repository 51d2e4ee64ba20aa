import pytest

import reachpark
from reachpark.config import apply_overrides, dotted_fields
from reachpark.errors import ConfigError, ScenarioError

NAMES = ["7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom"]


def test_builtin_names():
    assert reachpark.builtin_scenarios() == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_builtin_scenarios_load(name):
    s = reachpark.load_scenario(name)
    assert s.lot.corridor_width == float(name[0])
    assert ("top" in name) == any(z.name == "top" for z in s.lot.obstacle_zones)
    assert ("bottom" in name) == any(z.name == "bottom" for z in s.lot.obstacle_zones)
    lot = s.build_lot()
    assert lot.footprint_free(s.start_pose[None], s.vehicle)[0]


def _write(tmp_path, body):
    base = reachpark.load_scenario("7m-free").source
    assert base
    f = tmp_path / "s.toml"
    f.write_text(body)
    return f


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("[lot]\ncorridor_widht = 7.0\n", "corridor_widht.*corridor_width"),
        ("[lot]\ncorridor_width = -7.0\n", "lot.corridor_width = -7.0"),
        ("[lot]\nslot_width = 1.5\n", "slot_width"),
        ("[start]\nx = 2.0\ny = 2.9\npsi_deg = 0.0\n", "start.*collides"),
        ("[start]\nx = 30.0\ny = 0.0\npsi_deg = 90.0\n", "start.*outside"),
        ('[vehicle]\nwheelbase = "long"\n', "vehicle.wheelbase"),
        ('colour = "red"\n', "colour"),
        ('[disturbance]\nprofile = "storm"\n', "storm"),
        ("[lot\n", "invalid TOML"),
    ],
)
def test_invalid_files_name_file_key_value(tmp_path, body, match):
    f = _write(tmp_path, body)
    with pytest.raises(ScenarioError, match=match) as exc:
        reachpark.load_scenario(f)
    assert str(f) in str(exc.value)


def test_unknown_and_missing():
    with pytest.raises(ScenarioError, match="unknown scenario"):
        reachpark.load_scenario("5m-free")
    with pytest.raises(ScenarioError, match="cannot read"):
        reachpark.load_scenario("no/such/file.toml")


def test_overrides_by_dotted_name():
    s = reachpark.load_scenario("7m-bottom")
    s2 = s.with_overrides({"planner.selection.a4": 3.0, "disturbance.profile": "none"})
    assert s2.planner.selection.a4 == 3.0 and s2.disturbance.name == "none"
    assert "controller.mpc.horizon" in dotted_fields(s) or any(
        k.startswith("controller.mpc.") for k in dotted_fields(s)
    )
    with pytest.raises(ConfigError, match="did you mean"):
        apply_overrides(s, {"planner.selection.a5": 1.0})


def test_overrides_that_change_a_builtin_lot_rename_it():
    base = reachpark.load_scenario("7m-bottom")
    wide = base.with_overrides({"lot.corridor_width": 6.5})
    assert wide.name == "7m-bottom-modified" and "lot.corridor_width = 6.5" in wide.description
    assert base.with_overrides({"controller.mpc.horizon": 30}).name == "7m-bottom"
    assert base.with_overrides({"lot.corridor_width": 7.0}).name == "7m-bottom"  # unchanged lot
    named = base.with_overrides({"lot.corridor_width": 6.5, "name": "mine"})
    assert named.name == "mine"
