"""Hypothesis-generated scenario and study files: loading one either works or raises a
ConfigError with a one-line message, whatever the keys, types and values."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reachpark.config import dotted_fields
from reachpark.errors import ConfigError
from reachpark.scenario import load_scenario
from reachpark.studies.study import load_study
from reachpark.studies.tune import overrides_to_toml

_BASE = load_scenario("7m-free")
_NAMES = [n for n in dotted_fields(_BASE) if n not in ("source",)]

_values = st.one_of(
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.0, 1e-9, 1e9, 1e300, "paper", "circles2", "", "x"]),
    st.text(max_size=8),
    st.lists(st.floats(-100, 100), max_size=4),
)
_names = st.one_of(
    st.sampled_from(_NAMES),
    st.sampled_from(_NAMES).map(lambda n: n + "x"),
    st.from_regex(r"[a-z]{1,6}(\.[a-z]{1,6}){0,2}", fullmatch=True),
)
_overrides = st.dictionaries(_names, _values, max_size=4)
_CHECKS = [HealthCheck.function_scoped_fixture]


def _value_text(v) -> str:
    return _toml({"v": v}).split("=", 1)[1].strip()


def _toml(ov: dict) -> str | None:
    """TOML text of dotted overrides, or None when they do not form a table tree."""
    keys = sorted(ov)
    if any(b.startswith(a + ".") for a in keys for b in keys):
        return None
    try:
        return overrides_to_toml(ov)
    except ConfigError:
        return None


def _one_line(exc: ConfigError) -> None:
    assert str(exc) and "\n" not in str(exc)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(ov=_overrides)
def test_generated_scenario_files(tmp_path_factory, ov):
    text = _toml(ov)
    if text is None:
        return
    f = tmp_path_factory.mktemp("scen") / "s.toml"
    f.write_text(text, encoding="utf-8")
    try:
        scen = load_scenario(f)
    except ConfigError as exc:
        _one_line(exc)
        return
    for v in (scen.vehicle.wheelbase, scen.start.x, scen.start.y):  # a valid scenario
        assert math.isfinite(v)


_scen_names = st.lists(
    st.sampled_from(["7m-free", "6m-top", "nope", "x.toml", ""]), min_size=0, max_size=2
)
_param_specs = st.one_of(
    st.lists(_values, max_size=3),
    st.fixed_dictionaries(
        {"low": _values, "high": _values},
        optional={"num": _values, "step": _values, "samples": _values, "log": _values},
    ),
    _values,
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    scenarios=_scen_names,
    seeds=_values,
    params=st.dictionaries(
        st.sampled_from(_NAMES[:40] + ["seed", "nope.x"]), _param_specs, max_size=2
    ),
    tune=st.dictionaries(st.sampled_from(_NAMES[:40]), _param_specs, max_size=2),
)
def test_generated_study_files(tmp_path_factory, scenarios, seeds, params, tune):
    lines = [
        f"scenarios = {_toml({'x': scenarios}).split('=', 1)[1].strip()}",
        _toml({"seeds": seeds}) or "",
    ]
    for section, table in (("parameters", params), ("tune.parameters", tune)):
        if table:
            lines.append(f"[{section}]")
            for k, v in table.items():
                body = _toml({"v": v})
                if body is None:
                    return
                if isinstance(v, dict):
                    items = ", ".join(
                        f"{kk} = {_toml({'v': vv}).split('=', 1)[1].strip()}"
                        for kk, vv in v.items()
                    )
                    lines.append(f'"{k}" = {{{items}}}')
                else:
                    lines.append(f'"{k}" = {body.split("=", 1)[1].strip()}')
    f = tmp_path_factory.mktemp("study") / "study.toml"
    f.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        study = load_study(f)
    except ConfigError as exc:
        _one_line(exc)
        return
    assert study.n_runs >= 1 and study.scenarios
