"""Held-out evaluation of tuned parameters: the seeds, the statistics against values
computed by hand (a deterministic fake ``simulate``), resuming, the stored best trial,
the comparison file and the command line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from study_helpers import write_study

from reachpark.cli.main import main
from reachpark.errors import ConfigError
from reachpark.studies import load_study, read_holdout, run_holdout, run_tuning, write_holdout
from reachpark.studies.holdout import (
    HOLDOUT_COLUMNS,
    HoldoutStatus,
    best_from_toml,
    holdout_study,
    variant_stats,
)
from reachpark.studies.study import default_holdout_seeds, holdout_seed_range
from reachpark.studies.tune import stored_best

FAKE = """
name = "fake-hold"
scenarios = ["7m-bottom"]
seeds = 2
[tune]
holdout_seeds = "100:102"
[tune.parameters]
"controller.mpc.horizon" = {low = 5, high = 40}
[tune.objective]
weights = {rmse_lat_m = 1.0}
"""


def _study(tmp_path, body=FAKE, name="study.toml"):
    return load_study(write_study(tmp_path, body, name))


# ------------------------------------------------------------------------ seeds
def test_holdout_seeds_default_and_explicit(tmp_path):
    st = _study(tmp_path)
    assert st.tune.holdout_seeds == (100, 101)
    st2 = _study(tmp_path, FAKE.replace('holdout_seeds = "100:102"\n', ""), "s2.toml")
    assert st2.tune.holdout_seeds == tuple(range(1000, 1025))
    assert default_holdout_seeds(range(1000, 1500)) == tuple(range(2000, 2025))
    assert not set(default_holdout_seeds([999])) & {999}


@pytest.mark.parametrize(
    ("value", "pattern"),
    [
        ('"1:3"', r"tune\.holdout_seeds = '1:3': overlaps the tuning seeds \(1 to 1 of 0:2\)"),
        ('"0:100"', r"overlaps the tuning seeds \(0 to 1 of 0:2\)"),
        ('"5:5"', r"'5:5': expected \"START:STOP\" with integers 0 <= START < STOP"),
        ('"9:3"', r"'9:3': expected \"START:STOP\""),
        ('"a:b"', r"'a:b': expected \"START:STOP\""),
        ('"-3:4"', r"'-3:4': expected \"START:STOP\""),
        ("25", r"holdout_seeds = 25: expected \"START:STOP\""),
        ('"0:1000000"', r"expected at most 100000 seeds"),
    ],
)
def test_holdout_seeds_errors_name_the_file_key_and_value(tmp_path, value, pattern):
    body = FAKE.replace('"100:102"', value)
    with pytest.raises(ConfigError, match=r"study\.toml: .*" + pattern):
        _study(tmp_path, body)


def test_holdout_seed_range_refuses_overlap_with_a_seed_list():
    assert holdout_seed_range(" 10 : 12 ", [3, 7]) == (10, 11)
    with pytest.raises(ConfigError, match=r"--seeds = '5:9': overlaps the tuning seeds \(7 to 7"):
        holdout_seed_range("5:9", [3, 7], where="--seeds")


# -------------------------------------------------------------------- the runs
def test_run_holdout_against_hand_computed_values(tmp_path, fake_simulate):
    st = _study(tmp_path)
    h0 = st.scenarios[0].controller.mpc.horizon
    out = tmp_path / "runs.csv"
    kw = {"progress": False, "cache_dir": tmp_path / "cache", "out": out}
    res = run_holdout(st, {"controller.mpc.horizon": 10}, **kw)
    assert res.success and res.status is HoldoutStatus.COMPLETED
    assert {seed for _, seed in fake_simulate.calls} == {100, 101}  # never 0 or 1
    assert len(fake_simulate.calls) == 4
    assert res.defaults_params == {"controller.mpc.horizon": h0}
    assert res.best.params == {"controller.mpc.horizon": 10}
    for stats, h in ((res.defaults, h0), (res.tuned, 10)):
        lat = [0.01 * h + 0.001 * s for s in (100, 101)]
        assert stats.n_runs == stats.n_completed == 2
        assert stats.n_failed == stats.n_errors == stats.n_collisions == 0
        assert stats.objective == pytest.approx(np.mean(lat))  # weights {rmse_lat_m = 1}
        assert stats.rmse_lat_p50_m == pytest.approx(np.percentile(lat, 50))
        assert stats.rmse_lat_p95_m == pytest.approx(np.percentile(lat, 95))
        assert stats.max_lat_m == 0.05
        assert math.isnan(stats.final_pos_p95_m)  # the fake reports no final errors
    want = 1 - (0.1 + 0.1005) / (0.01 * h0 + 0.1005)
    assert res.improvement == pytest.approx(want)
    assert res.tuning_seeds == (0, 1) and res.holdout_seeds == (100, 101)
    assert res.controller == "mpc" and res.profile == st.scenarios[0].disturbance.name
    assert (res.n_pairs, res.n_better) == (2, 2)  # the tuned horizon costs less on each seed
    # resumed: the recorded runs are not run again
    again = run_holdout(st, {"controller.mpc.horizon": 10}, **kw)
    assert len(fake_simulate.calls) == 4
    assert again.tuned == res.tuned


def test_failures_and_errors_count_in_the_objective(tmp_path, fake_simulate):
    fake_simulate.fail_seed = 101
    st = _study(tmp_path)
    res = run_holdout(st, {"controller.mpc.horizon": 10}, progress=False)
    assert not res.success and res.status is HoldoutStatus.COMPLETED_WITH_ERRORS
    assert res.tuned.n_errors == 1 and res.tuned.n_completed == 1
    # the run that raised costs the failure penalty (1.0)
    assert res.tuned.objective == pytest.approx((0.1 + 0.1 + 1.0) / 2)


def test_variant_stats_collisions_and_final_errors(tmp_path):
    st = _study(tmp_path)
    rows = [
        {"status": "completed", "rmse_lat_m": 0.02, "collision_free": False, "max_lat_m": 0.1}
        | {"final_long_m": 0.03, "final_lat_m": 0.04, "final_psi_rad": -0.01},
        {"status": "diverged", "rmse_lat_m": 9.0, "max_lat_m": 9.0},
    ]
    s = variant_stats(rows, st)
    assert (s.n_runs, s.n_completed, s.n_failed, s.n_collisions) == (2, 1, 1, 1)
    assert s.objective == pytest.approx((0.02 + 1.0 + 1.0) / 2)  # collision +1, failure 1
    assert s.max_lat_m == 0.1  # the run that did not complete is left out
    assert s.final_pos_p95_m == pytest.approx(0.05) and s.final_psi_p95_rad == 0.01


def test_overlapping_seeds_and_empty_parameters_are_refused(tmp_path):
    st = _study(tmp_path)
    with pytest.raises(ConfigError, match=r"overlap the tuning seeds \(1 to 1 of 0:2\)"):
        holdout_study(st, {"controller.mpc.horizon": 10}, seeds=[1, 50])
    with pytest.raises(ConfigError, match="no tuned parameters"):
        run_holdout(st, {}, progress=False)
    hs = holdout_study(st, {"controller.mpc.horizon": 10})
    assert hs.mode == "zip" and hs.seeds == (100, 101) and hs.n_points == 2


# ------------------------------------------------------- stored and file values
def test_stored_best_matches_the_tuning_and_checks_the_definition(tmp_path, fake_simulate):
    pytest.importorskip("optuna")
    st = _study(tmp_path)
    with pytest.raises(ConfigError, match=r"no tuning results \(study\.optuna\.db does not"):
        stored_best(st)
    res = run_tuning(st, 3, progress=False, cache_dir=tmp_path / "cache")
    best = stored_best(st)
    assert best.params == res.best_params and best.best_trial == res.best_trial
    assert best.n_trials == 3 and best.best_value == pytest.approx(res.best_value)
    assert best.baseline_value == pytest.approx(res.baseline_value)
    edited = _study(tmp_path, FAKE.replace("seeds = 2", "seeds = 3"))
    with pytest.raises(ConfigError, match="created from another study definition"):
        stored_best(edited)
    # the TOML fragment of 'reachpark tune --out' reads back as the same values
    frag = tmp_path / "best.toml"
    res.write_toml(frag)
    assert best_from_toml(st, frag).params == res.best_params


def test_best_from_toml_refuses_other_parameters(tmp_path):
    st = _study(tmp_path)
    bad = tmp_path / "b.toml"
    bad.write_text("[controller.mpc]\nq_lat = 3.0\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"controller\.mpc\.q_lat: not a tuned parameter"):
        best_from_toml(st, bad)
    bad.write_text("[controller\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="invalid TOML"):
        best_from_toml(st, bad)


# -------------------------------------------------------------- comparison file
def test_comparison_file_round_trip_and_errors(tmp_path, fake_simulate):
    st = _study(tmp_path)
    res = run_holdout(st, {"controller.mpc.horizon": 10}, progress=False)
    path = write_holdout([res], tmp_path / "cmp.csv")
    rows = read_holdout(path)
    assert [r["variant"] for r in rows] == ["defaults", "tuned"]
    assert list(rows[0]) == list(HOLDOUT_COLUMNS)
    assert rows[1]["params"] == {"controller.mpc.horizon": 10}
    assert rows[1]["objective"] == pytest.approx(res.tuned.objective)
    assert rows[0]["n_holdout_seeds"] == 2 and rows[0]["holdout_seeds"] == "100:102"
    assert rows[0]["n_trials"] is None  # given as a dict: no tuning study behind them
    text = path.read_text(encoding="utf-8")
    cases = [
        ("a,b\n1,2\n", r"not a comparison file of 'reachpark holdout'"),
        (text.splitlines()[0] + "\n", r"no rows"),
        (text.replace(",2,", ",two,", 1), r"line 2: n_tuning_seeds = 'two': expected a number"),
    ]
    for content, pattern in cases:
        path.write_text(content, encoding="utf-8")
        with pytest.raises(ConfigError, match=pattern):
            read_holdout(path)
    with pytest.raises(ConfigError, match=r"expected a \.csv file"):
        write_holdout([res], tmp_path / "cmp.json")


# ---------------------------------------------------------------- command line
def _cli(*argv):
    return main([*argv, "--workers", "0", "--no-progress"])


def test_cli_tune_then_holdout(tmp_path, fake_simulate, capsys):
    pytest.importorskip("optuna")
    study = write_study(tmp_path, FAKE)
    cache = str(tmp_path / "cache")
    assert _cli("tune", str(study), "--trials", "3", "--cache-dir", cache) == 0
    out = tmp_path / "cmp.csv"
    assert _cli("holdout", str(study), "--out", str(out), "--cache-dir", cache) == 0
    text = capsys.readouterr().out
    assert "fake-hold" in text and f"comparison: {out}" in text
    rows = read_holdout(out)
    assert [r["variant"] for r in rows] == ["defaults", "tuned"]
    assert rows[1]["n_trials"] == 3 and rows[1]["holdout_seeds"] == "100:102"
    assert (tmp_path / "cmp_runs" / "fake-hold.csv").is_file()
    n = len(fake_simulate.calls)
    # --seeds overrides the study's; --best reads a TOML fragment
    best = tmp_path / "best.toml"
    best.write_text("[controller.mpc]\nhorizon = 7\n", encoding="utf-8")
    argv = ["holdout", str(study), "--out", str(out), "--cache-dir", cache, "--best", str(best)]
    assert _cli(*argv, "--seeds", "200:203", "--runs", str(tmp_path / "r2")) == 0
    assert {s for _, s in fake_simulate.calls[n:]} == {200, 201, 202}
    rows = read_holdout(out)
    assert rows[1]["params"] == {"controller.mpc.horizon": 7} and rows[1]["n_trials"] is None
