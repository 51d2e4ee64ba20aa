"""The controller example studies load, and vary what they say they vary."""

from __future__ import annotations

from pathlib import Path

import pytest

from reachpark.studies.study import load_study

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize(
    ("name", "controller"),
    [("tune_lqr", "lqr"), ("tune_stanley", "stanley"), ("tune_pure_pursuit", "pure_pursuit")],
)
def test_tuning_studies_tune_their_controller(name, controller):
    study = load_study(EXAMPLES / f"{name}.toml")
    assert study.tune is not None
    assert all(s.controller.type == controller for s in study.scenarios)
    names = [p.name for p in study.tune.parameters]
    assert names and all(n.startswith(f"controller.{controller}.") for n in names)
    # the defaults lie in the search space, so trial 0 is the baseline
    for p in study.tune.parameters:
        sub = getattr(study.scenarios[0].controller, controller)
        assert p.contains(getattr(sub, p.name.rsplit(".", 1)[1])), p.name
    assert study.n_runs == 2 * 10


def test_robustness_sweep_covers_every_controller():
    study = load_study(EXAMPLES / "robustness.toml")
    assert study.scenario_labels == ("7m-bottom", "6m-bottom")
    assert {p["controller.type"] for p in study.points()} == {
        "mpc",
        "lqr",
        "stanley",
        "pure_pursuit",
    }
    assert all(s.disturbance.name == "harsh" for s in study.scenarios)
    assert sorted({p["disturbance.scale"] for p in study.points()}) == [0.5, 1.0, 2.0, 3.5, 5.0]


def test_campaign_is_a_thousand_runs_with_distinct_keys():
    study = load_study(EXAMPLES / "campaign.toml")
    assert study.n_runs == 2 * 4 * 125 == 1000
    runs = list(study.runs())
    assert len({r.run_key for r in runs}) == 1000
    assert all(
        r.config is not None and r.config.controller.type == r.params["controller.type"]
        for r in runs
    )


def test_ticks_delay_sweep_varies_the_plant_not_the_controller():
    study = load_study(EXAMPLES / "robustness_ticks_delay.toml")
    assert study.parameter_names == (
        "disturbance.odometry_resolution",
        "disturbance.steer_dead_time",
    )
    assert study.n_runs == 2 * 4 * 4 * 5
    runs = list(study.runs())
    assert len({r.run_key for r in runs}) == study.n_runs
    for r in runs:
        d, c = r.config.disturbance, r.config.controller
        assert d.odometry_resolution == r.params["disturbance.odometry_resolution"]
        assert d.steer_dead_time == r.params["disturbance.steer_dead_time"]
        assert d.name == "mild" and c.estimator == "auto"
        # the controller is told nothing: it identifies the dead time itself
        assert c.mpc.steer_dead_time == 0.0 and c.mpc.identify_dead_time

