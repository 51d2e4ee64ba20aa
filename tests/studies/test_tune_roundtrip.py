"""``tune --out`` writes a complete configuration: for every example tuning study, the
file reproduces the trial's runs (the same run keys); ``--show-best`` / ``--trials 0``
export the stored best trial without running anything."""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import pytest
from study_helpers import write_study

from reachpark.cli.core import args_scenario
from reachpark.cli.main import main
from reachpark.studies import load_study
from reachpark.studies.study import run_key
from reachpark.studies.tune import config_toml, fixed_config

pytest.importorskip("optuna")

EXAMPLES = Path(__file__).parents[2] / "examples"
TUNE_STUDIES = sorted(p.name for p in EXAMPLES.glob("*.toml") if "[tune]" in p.read_text())


def _inside(p) -> object:
    """A value inside the search space of the tuned parameter ``p`` (not the default)."""
    if p.choices:
        return p.choices[-1]
    lo, hi = p.low, p.high
    v = math.sqrt(lo * hi) if p.log else 0.5 * (lo + hi)
    return int(round(v)) if p.kind == "int" else float(v)


def test_every_example_tuning_study_is_found():
    assert len(TUNE_STUDIES) >= 6 and "tune_proportional.toml" in TUNE_STUDIES


@pytest.mark.parametrize("name", TUNE_STUDIES)
def test_the_written_config_reproduces_the_trial(name, tmp_path):
    study = load_study(EXAMPLES / name)
    params = {p.name: _inside(p) for p in study.tune.parameters}
    best = tmp_path / "best.toml"
    best.write_text(config_toml({**fixed_config(study), **params}, comment="test"))
    data = tomllib.loads(best.read_text())
    assert ("plugins" in data) == any(s.plugins for s in study.scenarios)
    trial = {(s.scenario, s.seed): s.run_key for s in study.runs(points=[params])}
    for label in study.scenario_labels:
        args = argparse.Namespace(scenario=label, config=str(best), tpcap=None, plugins=())
        scen = args_scenario(args)  # what `reachpark simulate LABEL --config best.toml` runs
        for seed in study.seeds[:2]:
            assert run_key(scen, seed) == trial[(label, seed)], (label, seed)


FAKE_TUNE = """
name = "fake-tune"
scenarios = ["7m-bottom"]
seeds = 2
[overrides]
"controller.mpc.q_psi" = 300.0
"disturbance.profile" = "harsh"
[tune]
[tune.parameters]
"controller.mpc.horizon" = {low = 5, high = 40}
[tune.objective]
weights = {rmse_lat_m = 1.0}
"""


def _tune(study: Path, tmp_path: Path, *extra: str) -> int:
    return main(
        ["tune", str(study), "--workers", "0", "--no-progress", "--cache-dir", str(tmp_path / "c")]
        + list(extra)
    )


def test_show_best_exports_without_running(tmp_path, fake_simulate, capsys):
    study = write_study(tmp_path, FAKE_TUNE)
    assert _tune(study, tmp_path, "--trials", "0") == 2
    assert "no tuning results" in capsys.readouterr().err
    out1, out2, out3 = (tmp_path / f"b{i}.toml" for i in (1, 2, 3))
    assert _tune(study, tmp_path, "--trials", "3", "--out", str(out1)) == 0
    n = len(fake_simulate.calls)
    assert _tune(study, tmp_path, "--trials", "0", "--out", str(out2)) == 0
    assert _tune(study, tmp_path, "--show-best", "--out", str(out3)) == 0
    assert len(fake_simulate.calls) == n  # nothing ran
    d1, d2, d3 = (tomllib.loads(p.read_text()) for p in (out1, out2, out3))
    assert d1 == d2 == d3
    assert d1["controller"]["mpc"]["q_psi"] == 300.0 and d1["disturbance"]["profile"] == "harsh"
    assert isinstance(d1["controller"]["mpc"]["horizon"], int)
    capsys.readouterr()
    assert _tune(study, tmp_path, "--show-best", "--trials", "2") == 2
    assert "expected one of them" in capsys.readouterr().err
    assert _tune(study, tmp_path) == 2
    assert "--trials N: required" in capsys.readouterr().err


def test_holdout_accepts_the_complete_config(tmp_path, fake_simulate):
    from reachpark.studies.holdout import best_from_toml

    study_file = write_study(tmp_path, FAKE_TUNE)
    study = load_study(study_file)
    best = tmp_path / "best.toml"
    best.write_text(config_toml({**fixed_config(study), "controller.mpc.horizon": 12}))
    assert best_from_toml(study, best).params == {"controller.mpc.horizon": 12}
    best.write_text(config_toml({"controller.mpc.q_psi": 1.0, "controller.mpc.horizon": 12}))
    with pytest.raises(ValueError, match="not a tuned parameter"):
        best_from_toml(study, best)


@pytest.mark.slow
def test_the_best_trial_runs_again_from_its_file(tmp_path, capsys):
    """Real runs: one trial of the proportional controller, then `simulate --config`."""
    from reachpark.studies.tune import run_cost

    text = (EXAMPLES / "tune_proportional.toml").read_text()
    text = text.replace('"proportional_controller/', f'"{EXAMPLES}/proportional_controller/')
    text = text.replace('scenarios = ["7m-bottom", "6m-bottom"]', 'scenarios = ["7m-free"]')
    text = text.replace("seeds = 5", "seeds = 1")
    study_file = write_study(tmp_path, text)
    best = tmp_path / "best.toml"
    assert _tune(study_file, tmp_path, "--trials", "1", "--out", str(best)) == 0
    value = float(capsys.readouterr().out.split("best trial 0: objective ")[1].split()[0])
    study = load_study(study_file)
    import reachpark

    args = argparse.Namespace(scenario="7m-free", config=str(best), tpcap=None, plugins=())
    res = reachpark.simulate(args_scenario(args), seed=0)
    assert res.metrics["controller"] == "proportional"
    assert run_cost({**res.metrics, "status": str(res.status)}, study.tune) == pytest.approx(
        value, rel=1e-5
    )
