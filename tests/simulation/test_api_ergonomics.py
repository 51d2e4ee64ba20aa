"""The Python API as the ecosystem expects: ``simulate(controller=...)``, compact
``repr``, ``to_pandas()``, sweep summaries over completed runs only."""

from __future__ import annotations

import pytest

import reachpark
from reachpark.errors import ConfigError
from reachpark.scenario import Scenario, load_scenario
from reachpark.simulation.run import SimulationResult
from reachpark.studies.study import Study
from reachpark.studies.sweep import SweepResult


def _result(**metrics) -> SimulationResult:
    return SimulationResult(True, "completed", "ok", Scenario(name="7m-free"), None, None, metrics)


def test_repr_and_str_are_one_short_line():
    r = _result(
        controller="lqr", rmse_lat_m=0.00461, rmse_psi_rad=0.0021, wall_s=3.2, big=[0.0] * 10**5
    )
    text = repr(r)
    assert text == str(r) and "\n" not in text and len(text) < 200
    assert text.startswith("<SimulationResult completed: 7m-free, controller lqr, seed 0")
    assert "rmse_lat_m 0.00461" in text and "big" not in text


@pytest.mark.parametrize(
    ("controller", "match"),
    [
        (3, "expected a registered controller name or an object"),
        ("nobody", "controller.type = 'nobody'"),
    ],
)
def test_bad_controller_arguments_are_config_errors(controller, match):
    with pytest.raises(ConfigError, match=match):
        reachpark.simulate(load_scenario("7m-free"), controller=controller)


def test_a_run_without_a_log_is_an_empty_frame():
    pytest.importorskip("pandas")
    assert _result().to_pandas().shape == (0, 0)
    assert _result().to_dataframe().empty


def test_missing_pandas_says_how_to_install(monkeypatch):
    import builtins

    from reachpark.errors import MissingDependencyError

    real = builtins.__import__

    def no_pandas(name, *args, **kw):
        if name == "pandas":
            raise ImportError("no pandas")
        return real(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    monkeypatch.delitem(__import__("sys").modules, "pandas", raising=False)
    with pytest.raises(MissingDependencyError, match=r"reachpark\[dataframe\]"):
        _result().to_pandas()


def _sweep(rows) -> SweepResult:
    cols = ("scenario", "point", "seed", "status", "rmse_lat_m")
    study = Study(name="t", scenario_labels=("a",), scenarios=(Scenario(),))
    return SweepResult(True, "completed", "", study, tuple(rows), cols)


def test_sweep_medians_leave_failed_runs_out():
    rows = [
        {"scenario": "a", "point": 0, "seed": 0, "status": "completed", "rmse_lat_m": 0.01},
        {"scenario": "a", "point": 0, "seed": 1, "status": "completed", "rmse_lat_m": 0.03},
        {"scenario": "a", "point": 0, "seed": 2, "status": "collision", "rmse_lat_m": 0.9},
        {"scenario": "a", "point": 0, "seed": 3, "status": "error", "rmse_lat_m": None},
    ]
    (entry,) = _sweep(rows).summary(["rmse_lat_m"])
    assert entry["rmse_lat_m"] == pytest.approx(0.02)
    assert (entry["runs"], entry["completed"], entry["failed"], entry["errors"]) == (4, 2, 1, 1)


def test_sweep_rows_as_a_dataframe():
    pytest.importorskip("pandas")
    rows = [
        {"scenario": "a", "point": 0, "seed": s, "status": "completed", "rmse_lat_m": s}
        for s in range(3)
    ]
    df = _sweep(rows).to_dataframe()
    assert list(df.columns) == ["scenario", "point", "seed", "status", "rmse_lat_m"]
    assert df["seed"].tolist() == [0, 1, 2]


@pytest.mark.slow
def test_simulate_with_a_controller_object():
    pytest.importorskip("pandas")
    from reachpark.control.lqr import LQRController

    scen = load_scenario("7m-free")
    ctl = LQRController(scen.vehicle, scen.controller)
    run = reachpark.simulate(scen, controller=ctl)
    assert run.metrics["controller"] == "LQRController" and run.success
    df = run.to_pandas()
    assert len(df) > 100 and {"t", "x", "y"} <= set(df.columns)
    assert len(repr(run)) < 200 and len(repr(run.plan)) < 120 and len(repr(run.tracking)) < 120
