"""Tuning into a storage that holds an Optuna study reachpark did not create (issue 23:
"foreign Optuna studies"), and the sampler seed at the top of its 32-bit range."""

from __future__ import annotations

import pytest
from study_helpers import write_study

from reachpark.errors import ConfigError
from reachpark.studies import load_study, run_tuning

optuna = pytest.importorskip("optuna")

STUDY = """
name = "fake-tune"
scenarios = ["7m-bottom"]
seeds = 1
[tune]
seed = {seed}
n_startup_trials = 1
[tune.parameters]
"controller.mpc.horizon" = {{low = 5, high = 40}}
[tune.objective]
weights = {{rmse_lat_m = 1.0}}
"""


def _foreign(url: str, direction: str, trials: int) -> None:
    """Someone else's study named like ours in the same storage."""
    st = optuna.create_study(study_name="fake-tune", storage=url, direction=direction)
    for _ in range(trials):
        st.optimize(lambda t: t.suggest_float("x", 0.0, 1.0), n_trials=1)


@pytest.mark.parametrize(
    ("direction", "trials", "needle"),
    [("minimize", 2, "2 trial(s), minimize"), ("maximize", 0, "0 trial(s), maximize")],
)
@pytest.mark.parametrize("force_new", [False, True])
def test_foreign_study_is_refused_and_left_as_it_was(
    tmp_path, fake_simulate, direction, trials, needle, force_new
):
    url = f"sqlite:///{tmp_path / 'shared.db'}"
    _foreign(url, direction, trials)
    study = load_study(write_study(tmp_path, STUDY.format(seed=3)))
    with pytest.raises(ConfigError) as err:
        run_tuning(study, 2, storage=url, progress=False, force_new=force_new)
    msg = str(err.value)
    assert "not created by reachpark" in msg and needle in msg and "--study-name" in msg
    assert fake_simulate.calls == []  # not a single run
    back = optuna.load_study(study_name="fake-tune", storage=url)
    assert len(back.trials) == trials  # no trial added, nothing deleted
    assert all(set(t.params) == {"x"} for t in back.trials)
    assert "reachpark_study" not in back.user_attrs


def test_empty_minimising_study_made_for_us_is_adopted(tmp_path, fake_simulate):
    url = f"sqlite:///{tmp_path / 'shared.db'}"
    _foreign(url, "minimize", 0)
    study = load_study(write_study(tmp_path, STUDY.format(seed=3)))
    res = run_tuning(study, 2, storage=url, progress=False)
    assert res.success and res.n_trials == 2
    back = optuna.load_study(study_name="fake-tune", storage=url)
    assert back.user_attrs["reachpark_study"] == "fake-tune"


def test_study_continued_with_the_largest_sampler_seed(tmp_path, fake_simulate):
    """``tune.seed + trials so far`` passes 2**32 - 1: the sampler seed wraps."""
    url = f"sqlite:///{tmp_path / 'opt.db'}"
    study = load_study(write_study(tmp_path, STUDY.format(seed=2**32 - 1)))
    first = run_tuning(study, 1, storage=url, progress=False)
    second = run_tuning(study, 2, storage=url, progress=False)
    assert first.success and second.success
    assert second.n_trials == 3 and second.n_new == 2
