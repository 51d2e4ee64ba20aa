"""Plugins: module and file plugins, scenario and study ``plugins`` keys, --plugin,
``controller.params``."""

from __future__ import annotations

import pickle
import textwrap

import pytest

from reachpark.config import ParamTable, check_names, flatten
from reachpark.control.registry import CONTROLLERS, make_controller, unregister_controller
from reachpark.errors import ConfigError, PluginError
from reachpark.plugins import load_plugins, loaded_plugins, resolve_plugin
from reachpark.scenario import load_scenario

PLUGIN = textwrap.dedent(
    """
    from reachpark.control.lateral import LateralCommand
    from reachpark.control.registry import register_controller

    LOADS = globals().get("LOADS", 0) + 1

    class Gain:
        def __init__(self, vehicle, config, k=1.0, tag="x"):
            self.dt, self.horizon, self.k, self.tag = 0.05, 0, k, tag
        def reset(self):
            pass
        def command(self, request):
            return LateralCommand(steer=-self.k * request.e_lat, source="gain")

    register_controller("{name}", Gain, replace=True)
    """
)


@pytest.fixture
def plugin_file(tmp_path, request):
    name = f"gain_{request.node.name.replace('[', '_').replace(']', '').replace('-', '_')}"[:60]
    path = tmp_path / "my_gain.py"
    path.write_text(PLUGIN.replace("{name}", name))
    yield path, name
    unregister_controller(name)


def test_a_file_plugin_registers_once_per_process(plugin_file, tmp_path, monkeypatch):
    path, name = plugin_file
    monkeypatch.chdir(tmp_path)
    (spec,) = load_plugins(["my_gain.py"])
    assert spec == str(path.resolve()) and spec in loaded_plugins()
    assert name in CONTROLLERS
    assert load_plugins([str(path)]) == (spec,)  # the same file: not run again
    assert resolve_plugin("my_gain.py", tmp_path) == spec


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("missing_dir/none.py", "no such file"),
        ("", "expected a module name or a .py file path"),
        ("no_such_module_for_reachpark", "cannot import it"),
    ],
)
def test_bad_plugins_are_plugin_errors(spec, match, tmp_path):
    with pytest.raises(PluginError, match=match):
        load_plugins([spec], tmp_path)


def test_a_failing_plugin_file_names_the_cause(tmp_path):
    bad = tmp_path / "bad_plugin.py"
    bad.write_text("raise KeyError('oops')\n")
    with pytest.raises(PluginError, match=r"bad_plugin.py.*failed \(KeyError"):
        load_plugins([str(bad)])
    assert str(bad.resolve()) not in loaded_plugins()


def test_controller_params_reach_the_factory(plugin_file):
    path, name = plugin_file
    load_plugins([str(path)])
    scen = load_scenario("7m-free").with_overrides(
        {"controller.type": name, "controller.params.k": 2.5}
    )
    scen = scen.with_overrides({"controller.params.tag": "b"})  # merged, not replaced
    assert dict(scen.controller.params) == {"k": 2.5, "tag": "b"}
    ctl = make_controller(name, scen.vehicle, scen.controller)
    assert (ctl.k, ctl.tag) == (2.5, "b")
    assert flatten(scen.to_dict())["controller.params.k"] == 2.5
    check_names(scen, ["controller.params.k", "controller.params.anything"])
    with pytest.raises(ConfigError, match=r"controller.params.kk = 1.0: not a parameter of"):
        make_controller(
            name, scen.vehicle, scen.with_overrides({"controller.params.kk": 1.0}).controller
        )
    with pytest.raises(ConfigError, match="one key after it"):
        check_names(scen, ["controller.params.a.b"])
    with pytest.raises(ConfigError, match=r"controller.params.k = \[\{.*expected a number"):
        scen.with_overrides({"controller.params.k": [{"x": 1}]})
    assert pickle.loads(pickle.dumps(scen)) == scen


def test_param_tables_are_frozen_hashable_values():
    a, b = ParamTable({"k": 1, "v": [1, 2]}), ParamTable({"v": (1, 2), "k": 1})
    assert a == b and hash(a) == hash(b) and a["v"] == (1, 2)
    with pytest.raises(TypeError):
        a["k"] = 2  # type: ignore[index]
    with pytest.raises(ConfigError, match="identifier"):
        ParamTable({"a-b": 1})


def test_builtin_controllers_take_no_free_params():
    with pytest.raises(
        ConfigError, match=r"controller.params = \{'k': 1\}: expected an empty table"
    ):
        load_scenario("7m-free").with_overrides({"controller.params.k": 1})


def test_a_scenario_file_loads_its_plugins_relative_to_itself(plugin_file, tmp_path):
    path, name = plugin_file
    scen_file = tmp_path / "sub" / "mine.toml"
    scen_file.parent.mkdir()
    scen_file.write_text(
        f'plugins = ["../{path.name}"]\n[controller]\ntype = "{name}"\n'
        "[controller.params]\nk = 0.7\n"
    )
    scen = load_scenario(scen_file)
    assert scen.plugins == (str(path.resolve()),)
    assert scen.controller.type == name and scen.controller.params["k"] == 0.7


def test_an_unknown_controller_lists_the_registered_ones(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[controller]\ntype = "nobody"\n')
    with pytest.raises(ConfigError, match=r"controller.type = 'nobody': expected one of.*'mpc'"):
        load_scenario(f)


def test_a_study_file_loads_its_plugins_and_records_them(plugin_file, tmp_path):
    from reachpark.studies import load_study

    path, name = plugin_file
    study = tmp_path / "study.toml"
    study.write_text(
        f'plugins = ["{path.name}"]\nscenarios = ["7m-free"]\nseeds = 1\n'
        f'[overrides]\n"controller.type" = "{name}"\n'
        '[parameters]\n"controller.params.k" = [0.5, 1.0]\n'
    )
    st = load_study(study)
    assert all(s.plugins == (str(path.resolve()),) for s in st.scenarios)
    assert st.n_runs == 2
    assert [r.config.controller.params["k"] for r in st.runs()] == [0.5, 1.0]


def test_cli_plugin_errors_are_one_line(tmp_path, capsys):
    from reachpark.cli.main import main

    code = main(["--plugin", str(tmp_path / "nothing.py"), "scenarios"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "no such file" in err


def test_cli_plugin_names_are_valid_choices(plugin_file, capsys):
    from reachpark.cli.main import build_parser, main

    path, name = plugin_file
    load_plugins([str(path)])
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    ctl = next(a for a in sub.choices["simulate"]._actions if "--controller" in a.option_strings)
    assert name in ctl.choices
    with pytest.raises(SystemExit):
        main(["simulate", "7m-free", "--controller", "nobody_at_all"])
    assert "invalid choice: 'nobody_at_all'" in capsys.readouterr().err
