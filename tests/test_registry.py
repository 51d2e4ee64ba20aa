"""The registry helper: names, built-ins, lazy references, entry points."""

from __future__ import annotations

import sys

import pytest

from reachpark.errors import ConfigError, ReachparkError
from reachpark.registry import Registry, resolve_reference


def test_builtins_come_first_and_cannot_be_removed_or_replaced():
    reg = Registry("colour", "paint.colour", builtins={"red": 1})
    reg.register("blue", 2)
    assert reg.names() == ("red", "blue") and len(reg) == 2 and dict(reg) == {"red": 1, "blue": 2}
    with pytest.raises(ConfigError, match="built-in colour cannot be unregistered"):
        reg.unregister("red")
    with pytest.raises(ConfigError, match="already registered as a built-in"):
        reg.register("red", 3, replace=True)
    with pytest.raises(ConfigError, match="pass replace=True"):
        reg.register("blue", 3)
    reg.register("blue", 3, replace=True)
    assert reg["blue"] == 3
    reg.unregister("blue")
    reg.unregister("blue")  # unknown: ignored
    assert "blue" not in reg


@pytest.mark.parametrize("name", ["", "two words", "1st", None])
def test_names_are_identifiers(name):
    with pytest.raises(ConfigError, match="expected an identifier"):
        Registry("colour", "paint.colour").register(name, 1)


def test_unknown_name_names_the_parameter_and_the_choices():
    reg = Registry("colour", "paint.colour", builtins={"red": 1, "green": 2})
    with pytest.raises(
        ConfigError, match=r"^paint.colour = 'teal': expected one of 'red', 'green'$"
    ):
        reg.get_entry("teal")
    with pytest.raises(ReachparkError):
        reg.get_entry(3)  # type: ignore[arg-type]


def test_string_entries_are_imported_on_first_use():
    reg = Registry("function", "f", builtins={"sqrt": "math:sqrt"}, lazy_strings=True)
    assert reg["sqrt"](9.0) == 3.0
    reg.register("loads", "json:loads")
    assert reg["loads"]("[1]") == [1]
    reg.register("nothing", "math:no_such_function")
    with pytest.raises(ConfigError, match="has no attribute 'no_such_function'"):
        reg["nothing"]


def test_resolve_reference_forms():
    assert resolve_reference("os.path:join")("a", "b") == resolve_reference("os.path.join")(
        "a", "b"
    )
    with pytest.raises(ConfigError, match="cannot import"):
        resolve_reference("no_such_package_xyz:thing")
    with pytest.raises(ConfigError, match="expected 'module:attribute'"):
        resolve_reference("nodots")


def _distribution(tmp_path, group: str, lines: list[str]) -> None:
    """A minimal installed distribution on sys.path that declares entry points."""
    info = tmp_path / "demo_dist-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: demo-dist\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[{group}]\n" + "\n".join(lines) + "\n")


def test_entry_points_are_listed_and_loaded_lazily(tmp_path, monkeypatch):
    group = "reachpark.test_registry_group"
    (tmp_path / "demo_plugin_mod.py").write_text("VALUE = 42\nLOADED = True\n")
    _distribution(
        tmp_path, group, ["answer = demo_plugin_mod:VALUE", "red = demo_plugin_mod:VALUE"]
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = Registry("thing", "thing.type", builtins={"red": 1}, group=group)
    assert reg.names() == ("red", "answer")  # a built-in name wins over an entry point
    assert "demo_plugin_mod" not in sys.modules  # listed, not imported
    assert reg["answer"] == 42 and reg["red"] == 1


def test_a_broken_entry_point_is_a_config_error(tmp_path, monkeypatch):
    group = "reachpark.test_registry_broken"
    (tmp_path / "demo_broken_mod.py").write_text("raise RuntimeError('boom')\n")
    _distribution(tmp_path, group, ["broken = demo_broken_mod:X"])
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = Registry("thing", "thing.type", group=group)
    with pytest.raises(ConfigError, match=r"entry point broken .*RuntimeError: boom"):
        reg["broken"]
