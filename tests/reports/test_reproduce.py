"""``reproduce``: one small end-to-end run (slow: the full six are exercised in CI)."""

from __future__ import annotations

import csv
import functools
import math
import re

import pytest

from reachpark.reports import reproduce as rp
from reachpark.reports.reproduce import reproduce
from reachpark.studies import comparison, reproduction
from reachpark.studies.effects import effect_profiles
from suite_profile import count

#: Seeds of the comparison runs in the two-scenario run: each seed is 16 closed loops
#: of the paper's case, so the default profile runs the first of reproduce's seeds,
#: the thorough one (``tests/suite_profile.py``) all of them, as ``reproduce`` does.
SEEDS = count(1, comparison.STUDY_SEEDS)


@pytest.mark.slow
@pytest.mark.thorough
def test_reproduce_two_scenarios(tmp_path, rs_cache, monkeypatch):
    # the session's set cache (shared with the planners fixture): the sets are not what
    # this test checks, and each would otherwise be computed again
    if SEEDS != comparison.STUDY_SEEDS:
        fewer = functools.partial(comparison.comparison_rows, seeds=SEEDS)
        monkeypatch.setattr(reproduction, "comparison_rows", fewer)
    lines = []
    res = reproduce(
        tmp_path / "rep",
        scenarios=["7m-free", "7m-bottom"],
        progress=lines.append,
        jobs=1,
        cache_dir=rs_cache,
        effects=False,
    )
    assert len(lines) == 2 and lines[0].startswith("[1/2] 7m-free")
    names = [e.name for e in res.entries]
    assert names == ["7m-free", "7m-bottom", "7m-bottom-no-standstill", "7m-bottom-paper-way"]
    for n in names:
        assert (tmp_path / "rep" / "runs" / n / "plan.json").is_file()
    fig = res.entries[1].figures
    for k in ("plan", "tracking", "steering", "rs2d", "rs3d", "comparison"):
        assert (tmp_path / "rep" / fig[k]).is_file(), k
    assert "rs2d" in res.entries[0].figures
    text = res.index_html.read_text(encoding="utf-8")
    assert not re.search(r"https?://", text)
    with res.metrics_csv.open(encoding="utf-8") as f:
        assert [r["run"] for r in csv.DictReader(f)] == names
    assert [(r["scenario"], r["standstill"], r["variant"]) for r in res.table] == [
        ("7m-free", "yes (ours)", ""),
        ("7m-bottom", "yes (ours)", ""),
        ("7m-bottom", "no (paper)", "no standstill steering"),
        ("7m-bottom", "no (paper)", "paper's method, paper's way"),
    ]
    way = res.table[-1]
    assert way["deviations"] == [] and way["rmse_lat_m_paper"] == 0.02
    assert "selection goal_set" in res.table[1]["deviations"]
    assert "7m-bottom" in res.table_text()
    # the comparison runs: the paper's method per scenario, the status check in both,
    # controllers x profiles x seeds and the estimator study in the paper's case
    studies = [(r["study"], r["scenario"]) for r in res.study_rows]
    assert studies.count(("paper_method", "7m-free")) == 1
    assert studies.count(("controllers", "7m-free")) == 4
    assert studies.count(("controllers", "7m-bottom")) == 4 * 2 * SEEDS
    assert studies.count(("estimator", "7m-bottom")) == 4 * 2 * SEEDS
    assert {r["seed"] for r in res.study_rows if r["study"] != "paper_method"} == set(range(SEEDS))
    for anchor in ("paper-method", "estimator", "controllers"):
        assert f'id="{anchor}"' in text
    assert (tmp_path / "rep" / "figures" / "7m-bottom-bodies.png").is_file()
    assert (tmp_path / "rep" / "figures" / "controllers.png").is_file()
    for r in res.study_rows:
        assert all(math.isfinite(r[k]) for k in ("rmse_lat_m", "rmse_psi_rad")), r


@pytest.mark.slow
def test_reproduce_process_pool(tmp_path, rs_cache, monkeypatch):
    # the real-car effects of one of the scenarios, in the same pool
    monkeypatch.setattr(rp, "EFFECT_CASES", ("7m-free",))
    res = reproduce(
        tmp_path / "rep",
        scenarios=["7m-free", "6m-free"],
        jobs=2,
        studies=False,
        cache_dir=rs_cache,
    )
    assert [e.name for e in res.entries] == ["7m-free", "6m-free"]
    assert set(res.timings) == {"7m-free", "6m-free", "7m-free (real-car effects)"}
    assert [r["effect"] for r in res.effect_rows] == [p[0] for p in effect_profiles()]
    assert all(r["case"] == "7m-free" and r["n"] == 1 for r in res.effect_rows)
    assert res.effect_rows[0]["statuses"] == "parked"
    assert 'id="effects"' in res.index_html.read_text(encoding="utf-8")
    assert res.index_html.is_file()
    assert res.study_rows == []


def test_reproduce_reports_a_failing_scenario(tmp_path):
    lines = []
    res = reproduce(tmp_path / "rep", scenarios=["no-such-scenario"], progress=lines.append)
    assert not res.success
    assert res.entries[0].status == "error"
    assert "unknown scenario" in res.entries[0].message
    assert "error" in lines[0]
    assert res.index_html.is_file()
