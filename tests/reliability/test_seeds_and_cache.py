"""Seeds at the edges of their type, and reachable-set cache files whose parameters
were damaged or edited (issue 23: "Parquet output of huge seeds", "cache entries with
bad params")."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest

from reachpark._validate import MAX_SEED
from reachpark.config import config_hash
from reachpark.errors import ConfigError
from reachpark.planning.cache import cache_path, load_cached, store_cached
from reachpark.planning.reachable import ReachableSet
from reachpark.scenario import load_scenario
from reachpark.studies import load_study
from reachpark.studies.journal import read_results
from reachpark.studies.results_file import arrow_table, write_results

# ---------------------------------------------------------------- seeds


@pytest.mark.parametrize("seed", [0, 1, 2**32, MAX_SEED, 7.0])
def test_scenario_seed_in_range_is_kept_exactly(seed):
    s = dataclasses.replace(load_scenario("7m-bottom"), seed=seed)
    assert s.seed == int(seed) and isinstance(s.seed, int)


@pytest.mark.parametrize("seed", [-1, MAX_SEED + 1, 2**70, 1.5, True, "3", 2.0**60])
def test_scenario_seed_out_of_range_is_refused(seed):
    with pytest.raises(ConfigError, match=r"seed = .*expected an integer seed from 0 to 92233"):
        dataclasses.replace(load_scenario("7m-bottom"), seed=seed)


def test_seed_on_the_command_line_beyond_64_bits_is_one_line(cli):
    code, _, err = cli("simulate", "7m-bottom", "--seed", str(2**64), "--out", "never")
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "seed = 18446744073709551616" in err and "from 0 to" in err


@pytest.mark.parametrize("seed", ["-1", str(2**63)])
def test_reproduce_with_a_bad_seed_is_one_line_and_writes_nothing(cli, tmp_path, seed):
    out = tmp_path / "rep"
    code, _, err = cli("reproduce", "--seed", seed, "--out", out)
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"--seed = {seed}: expected an integer seed" in err
    assert not out.exists()


def _study(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text('name = "t"\nscenarios = ["7m-bottom"]\n' + text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (f"seeds = [{2**64}]\n", "seeds[0] = 18446744073709551616"),
        ("seeds = [-3]\n", "seeds[0] = -3"),
        # a float seed above 2**53 is not the integer written in the file
        ("seeds = [1e300]\n", "seeds[0] = 1e+300"),
        (f"seeds = 3\nseed_start = {MAX_SEED - 1}\n", "with 3 seeds the last is above"),
        ("seeds = 3\nseed_start = -1\n", "seed_start = -1"),
        (
            '[parameters]\n"controller.mpc.q_lat" = {low = 1, high = 2, samples = 2, seed = -4}\n',
            "controller.mpc.q_lat.seed = -4",
        ),
        (
            '[tune]\nseed = 4294967296\n[tune.parameters]\n"controller.mpc.q_lat" = '
            "{low = 1.0, high = 2.0}\n",
            "tune.seed = 4294967296: expected an integer seed from 0 to 4294967295",
        ),
        (
            f'seeds = 2\n[tune]\nholdout_seeds = "{MAX_SEED}:{MAX_SEED + 2}"\n[tune.parameters]\n'
            '"controller.mpc.q_lat" = {low = 1.0, high = 2.0}\n',
            "expected seeds at most",
        ),
    ],
)
def test_study_seeds_out_of_range_are_refused(tmp_path, text, needle):
    with pytest.raises(ConfigError) as err:
        load_study(_study(tmp_path, text))
    assert needle in str(err.value)
    assert "s.toml" in str(err.value)


def test_study_seeds_at_the_edge_are_kept_exactly(tmp_path):
    st = load_study(_study(tmp_path, f"seeds = 2\nseed_start = {MAX_SEED - 1}\n"))
    assert st.seeds == (MAX_SEED - 1, MAX_SEED)


def _row(seed):
    return {
        "run_key": f"k{seed}",
        "scenario": "7m-bottom",
        "point": 0,
        "seed": seed,
        "message": "parked",
        "success": True,
        "status": "parked",
        "lat_rmse_m": 1.0 / 3.0 + (seed % 7) * 2.0**-50,  # full precision
    }


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_results_of_the_largest_seed_round_trip(tmp_path, suffix):
    rows = [_row(0), _row(MAX_SEED)]
    path = tmp_path / f"r{suffix}"
    write_results(rows, path)
    back = read_results(path)
    assert [r["seed"] for r in back] == [0, MAX_SEED]
    assert all(isinstance(r["seed"], int) for r in back)
    assert [r["lat_rmse_m"] for r in back] == [r["lat_rmse_m"] for r in rows]


def test_arrow_column_of_integers_beyond_64_bits_is_text_not_a_traceback():
    table = arrow_table([{"v": 2**70}, {"v": 1}], ["v"])
    assert table.column("v").to_pylist() == [str(2**70), "1"]


# ---------------------------------------------------------------- cache files


def _cached(tmp_path, params):
    """A small set in the cache whose key is the hash of ``params``."""
    ax = np.linspace(0.0, 1.0, 3)
    mask = np.ones((3, 3, 3), bool)
    rs = ReachableSet(ax, ax, ax, mask, mask.copy(), params, config_hash(params), {"n": 1})
    return rs, store_cached(tmp_path, rs)


def test_intact_cache_entry_is_read(tmp_path):
    rs, path = _cached(tmp_path, {"format": "reachpark.reachable/1", "a": [1.5, 2]})
    back = load_cached(tmp_path, rs.key)
    assert back is not None and back.params == rs.params and path.is_file()


@pytest.mark.parametrize(
    "damaged",
    ["[1, 2]", "null", '"text"', "NaN", '{"format": "reachpark.reachable/1", "a": [1.5, 3]}', "{}"],
)
def test_cache_entry_with_damaged_params_is_removed(tmp_path, caplog, damaged):
    rs, path = _cached(tmp_path, {"format": "reachpark.reachable/1", "a": [1.5, 2]})
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    arrays["params"] = np.array(damaged)
    np.savez(path, **arrays)
    with caplog.at_level(logging.WARNING, logger="reachpark.planning.cache"):
        assert load_cached(tmp_path, rs.key) is None
    assert not path.exists()
    assert "do not hash to the key" in caplog.text


def test_cache_entry_with_damaged_stats_is_removed(tmp_path):
    rs, path = _cached(tmp_path, {"format": "reachpark.reachable/1"})
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    arrays["stats"] = np.array("[3]")
    np.savez(path, **arrays)
    assert load_cached(tmp_path, rs.key) is None
    assert not cache_path(tmp_path, rs.key).exists()
