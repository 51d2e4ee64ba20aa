"""Study-file validation: every error names the file, the key and the value."""

from __future__ import annotations

import pytest
from study_helpers import write_study

from reachpark.errors import ConfigError
from reachpark.studies import load_study

BASE = """
name = "t"
scenarios = ["7m-bottom", "6m-bottom"]
seeds = 3
"""


def test_valid_study_values_and_points(tmp_path):
    p = write_study(
        tmp_path,
        BASE
        + """
[parameters]
"controller.mpc.horizon" = {low = 10, high = 30, num = 3}
vehicle.max_steer_rate = {low = 0.3, high = 0.5, step = 0.1}
"controller.mpc.q_lat" = {low = 1, high = 100, samples = 4, seed = 2, log = true}
"disturbance.profile" = ["paper", "noisy"]
""",
    )
    st = load_study(p)
    vals = {s.name: s.values for s in st.parameters}
    assert vals["controller.mpc.horizon"] == (10, 20, 30)
    assert all(isinstance(v, int) for v in vals["controller.mpc.horizon"])
    assert vals["vehicle.max_steer_rate"] == (0.3, 0.4, 0.5)
    assert len(vals["controller.mpc.q_lat"]) == 4
    assert all(1 <= v <= 100 for v in vals["controller.mpc.q_lat"])
    assert st.seeds == (0, 1, 2)
    assert st.n_runs == 2 * 3 * 3 * 4 * 2 * 3
    assert st.scenarios[0].planner.reachable.resolution_x == 0.3
    # random samples are reproducible
    assert load_study(p).parameters[2].values == vals["controller.mpc.q_lat"]


def test_nested_tables_and_zip_mode(tmp_path):
    p = write_study(
        tmp_path,
        BASE
        + """
mode = "zip"
[parameters.controller.mpc]
horizon = [10, 20]
q_lat = [5.0, 50.0]
""",
    )
    st = load_study(p)
    assert st.points() == [
        {"controller.mpc.horizon": 10, "controller.mpc.q_lat": 5.0},
        {"controller.mpc.horizon": 20, "controller.mpc.q_lat": 50.0},
    ]


def test_zip_mode_takes_repeated_values_but_not_repeated_points(tmp_path):
    """Each axis varied alone from a base point: values repeat across the points."""
    axes = (
        BASE
        + """
mode = "zip"
[parameters]
"disturbance.scale" = [0.5, 1.0, 1.0]
"disturbance.odometry_resolution" = [0.0, 0.0, 0.02]
"""
    )
    st = load_study(write_study(tmp_path, axes))
    assert [p["disturbance.odometry_resolution"] for p in st.points()] == [0.0, 0.0, 0.02]
    assert st.n_points == 3
    twice = axes.replace("[0.0, 0.0, 0.02]", "[0.0, 0.0, 0.0]")
    with pytest.raises(ConfigError, match=r"point 2 \(1\.0, 0\.0\) repeats point 1"):
        load_study(write_study(tmp_path, twice))
    # a grid still refuses a value twice
    grid = axes.replace('mode = "zip"\n', "")
    with pytest.raises(ConfigError, match="duplicate values"):
        load_study(write_study(tmp_path, grid))


@pytest.mark.parametrize(
    ("extra", "needles"),
    [
        ('[parameters]\n"controller.mpc.horizn" = [10]\n', ["controller.mpc.horizon", "horizn"]),
        ('[parameters]\n"vehicle.max_steer_rat" = [0.4]\n', ["vehicle.max_steer_rate"]),
        ('[parameters]\n"controler.mpc.horizon" = [10]\n', ["controller.mpc.horizon"]),
        ("[parameters]\ncontroller.mpc.horizon = {low = 1, hihg = 2, num = 2}\n", ["high"]),
        ('[parameters]\n"controller.mpc.horizon" = {low = 1, high = 2}\n', ["num"]),
        ('[parameters]\n"controller.mpc.horizon" = {low = "a", high = 2, num = 2}\n', ["'a'"]),
        ('[parameters]\n"disturbance.profile" = ["paper", "windy"]\n', ["'windy'", "noisy"]),
        ('[parameters]\n"controller.mpc.horizon" = 10\n', ["[overrides]"]),
        ("[parameters]\nseed = [1, 2]\n", ["seeds"]),
        ('[overrides]\n"controller.mpc.q_lta" = 3.0\n', ["controller.mpc.q_lat"]),
        ("metrics = ['rmse_lat']\n", ["rmse_lat_m"]),
        ("sedes = 3\n", ["seeds"]),
        (
            '[tune]\nsampler = "tpe"\n[tune.parameters]\n"controller.mpc.q_lta" = {low = 1.0, '
            "high = 2.0}\n",
            ["controller.mpc.q_lat"],
        ),
        (
            '[tune]\nsampler = "grid"\n[tune.parameters]\n"controller.mpc.q_lat" = {low = 1.0, '
            "high = 2.0}\n",
            ["tune.sampler", "'grid'"],
        ),
    ],
)
def test_errors_name_file_key_and_closest(tmp_path, extra, needles):
    text = BASE + extra if not extra.startswith(("metrics", "sedes")) else extra + BASE
    p = write_study(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_study(p)
    msg = str(exc.value)
    assert str(p) in msg
    for n in needles:
        assert n in msg, msg


def test_unknown_scenario_and_bad_toml(tmp_path):
    p = write_study(tmp_path, 'scenarios = ["7m-botom"]\n')
    with pytest.raises(ConfigError, match=r"scenarios\[0\] = '7m-botom'.*7m-bottom"):
        load_study(p)
    q = tmp_path / "bad.toml"
    q.write_text("scenarios = [", encoding="utf-8")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_study(q)
    with pytest.raises(ConfigError, match="cannot read"):
        load_study(tmp_path / "missing.toml")


def test_scenario_path_relative_to_study(tmp_path):
    (tmp_path / "sc").mkdir()
    (tmp_path / "sc" / "mine.toml").write_text(
        'name = "mine"\n[lot]\ncorridor_width = 7.0\n', encoding="utf-8"
    )
    p = write_study(tmp_path, 'scenarios = ["sc/mine.toml", "6m-free"]\n')
    st = load_study(p)
    assert st.scenario_labels == ("mine", "6m-free")
