"""Which real-car effect costs what: the effect profiles, the summary, the rows."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reachpark.errors import ConfigError, ReachparkError
from reachpark.scenario import load_scenario
from reachpark.simulation.config import PRODUCTION, DisturbanceConfig
from reachpark.studies.effects import (
    EFFECT_COLUMNS,
    EFFECTS,
    effect_profiles,
    effect_rows,
    summarise_runs,
)

MILD = DisturbanceConfig.profile("mild")
PROD = DisturbanceConfig.profile("production")
_FIELDS = [f.name for f in dataclasses.fields(DisturbanceConfig) if f.name != "name"]


def _differs(a: DisturbanceConfig, b: DisturbanceConfig) -> set[str]:
    return {k for k in _FIELDS if getattr(a, k) != getattr(b, k)}


def test_each_effect_adds_only_its_fields_to_mild():
    profiles = effect_profiles()
    assert [p[0] for p in profiles[1:-1]] == list(EFFECTS)
    assert profiles[0][1] == MILD and profiles[-1][1] == PROD
    for (label, dist), keys in zip(profiles[1:-1], EFFECTS.values(), strict=True):
        assert _differs(dist, MILD) == set(keys), label
        assert all(getattr(dist, k) == PRODUCTION[k] for k in keys), label


def test_the_effects_together_are_the_production_profile():
    # every field where "production" differs from "mild" belongs to exactly one effect
    keys = [k for ks in EFFECTS.values() for k in ks]
    assert len(keys) == len(set(keys))
    assert _differs(PROD, MILD) == set(keys)


def _run(lat, pos=(0.0, 0.0), psi=0.0, status="parked"):
    return {
        "rmse_lat_m": lat,
        "rmse_psi_rad": lat / 10,
        "max_lat_m": 2 * lat,
        "final_long_m": pos[0],
        "final_lat_m": pos[1],
        "final_psi_rad": psi,
        "status": status,
    }


def test_summary_closed_form():
    runs = [_run(0.01 * (i + 1), (0.03, 0.04), math.radians(-0.5)) for i in range(20)]
    runs[3]["status"] = "collision"
    runs[4]["status"] = "off_goal"
    s = summarise_runs(runs)
    assert s["n"] == 20
    # numpy's linear percentile of 0.01 .. 0.20: rank 0.95 * 19 = 18.05
    assert s["p95_rmse_lat_m"] == pytest.approx(0.19 + 0.05 * 0.01, rel=1e-12)
    assert s["p50_rmse_lat_m"] == pytest.approx(0.105, rel=1e-12)
    assert s["max_lat_m"] == pytest.approx(0.40, rel=1e-12)
    assert s["p95_final_pos_m"] == pytest.approx(0.05, rel=1e-12)
    assert s["p95_final_psi_deg"] == pytest.approx(0.5, rel=1e-12)
    assert s["collisions"] == 1 and s["not_parked"] == 1


@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=30))
def test_summary_percentiles_are_ordered(lats):
    s = summarise_runs([_run(v) for v in lats])
    assert min(lats) <= s["p50_rmse_lat_m"] <= s["p95_rmse_lat_m"] <= max(lats)
    assert s["max_lat_m"] == pytest.approx(2 * max(lats))


def test_misuse_is_refused():
    with pytest.raises(ConfigError, match="no runs") as ei:
        summarise_runs([])
    assert isinstance(ei.value, ReachparkError) and isinstance(ei.value, ValueError)
    with pytest.raises(ConfigError, match="seeds is empty"):
        effect_rows(["7m-free"], seeds=[])


@pytest.mark.slow
def test_rows_of_a_small_case(tmp_path):
    coarse = {
        "planner.reachable.resolution_x": 0.3,
        "planner.reachable.resolution_y": 0.3,
        "planner.reachable.resolution_psi_deg": 3,
    }
    scen = load_scenario("7m-free", coarse)
    rows = effect_rows([scen], seeds=[0], cache_dir=tmp_path)
    assert [r["effect"] for r in rows] == [p[0] for p in effect_profiles()]
    assert all(tuple(r) == EFFECT_COLUMNS for r in rows)
    assert all(r["case"] == scen.name and r["n"] == 1 for r in rows)
    base, together = rows[0], rows[-1]
    assert base["collisions"] == 0 and base["not_parked"] == 0
    assert base["p95_final_pos_m"] < 0.05
    # the real-car effects together cost lateral accuracy
    assert together["p95_rmse_lat_m"] > base["p95_rmse_lat_m"]
    assert np.isfinite([r["p95_rmse_psi_rad"] for r in rows]).all()
