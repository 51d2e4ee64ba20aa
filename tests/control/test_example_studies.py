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
    # each axis alone from "harsh" at scale 1, the same points for every controller
    base = {"disturbance.scale": 1.0, "disturbance.odometry_resolution": 0.0}
    base["disturbance.steer_dead_time"] = 0.0
    by_ctrl: dict[str, list] = {}
    for p in study.points():
        moved = [k for k, v in base.items() if p[k] != v]
        assert len(moved) <= 1, p
        by_ctrl.setdefault(p["controller.type"], []).append(tuple(p[k] for k in base))
    first = by_ctrl["mpc"]
    assert all(pts == first for pts in by_ctrl.values()) and len(first) == 11
    assert sorted({p[1] for p in first}) == [0.0, 0.01, 0.02, 0.04]
    assert sorted({p[2] for p in first}) == [0.0, 0.04, 0.08, 0.12]
    # the controller is told nothing of the dead time
    assert all(s.controller.mpc.steer_dead_time == 0.0 for s in study.scenarios)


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
