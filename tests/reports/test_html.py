"""The report: files, columns, no external resources, the paper table, extra sections."""

from __future__ import annotations

import csv
import math
import re

import pytest
from matplotlib.figure import Figure

from reachpark.errors import ConfigError
from reachpark.io import read_run_dir
from reachpark.reports import html as rh


def _entry(scenario, variant="", **metrics):
    return rh.ReportEntry(
        name=scenario + ("-v" if variant else ""),
        scenario=scenario,
        variant=variant,
        success=True,
        status="completed",
        metrics=metrics,
    )


def test_ratio():
    assert rh.ratio(0.01, 0.02) == pytest.approx(0.5)
    assert rh.ratio(3, 3) == pytest.approx(1.0)
    assert rh.ratio(0.01, None) is None
    assert rh.ratio(None, 0.02) is None
    assert rh.ratio(0.01, 0.0) is None
    assert rh.ratio(math.nan, 0.02) is None
    assert rh.ratio("x", 0.02) is None


def test_paper_comparison_values_and_ratios():
    ours = {
        "rmse_lat_m": 0.01,
        "rmse_psi_rad": 0.012,
        "max_lat_m": 0.13,
        "max_psi_rad": 0.1,
        "plan_gear_shifts": 2,
        "gear_shifts": 2,
        "final_long_m": 0.03,
        "final_lat_m": 0.04,
        "final_psi_rad": 0.001,
    }
    rows = rh.paper_comparison(
        [_entry("7m-bottom", **ours), _entry("6m-top", **ours), _entry("7m-bottom", "v", **ours)]
    )
    assert [r["scenario"] for r in rows] == ["7m-bottom", "6m-top"]  # variants left out
    r = rows[0]
    assert r["rmse_lat_m_paper"] == 0.02
    assert r["rmse_lat_m_ratio"] == pytest.approx(0.5)
    assert r["rmse_psi_rad_ratio"] == pytest.approx(2.0)
    assert r["max_lat_m_ratio"] == pytest.approx(0.5)
    assert r["max_psi_rad_ratio"] == pytest.approx(2.0)
    assert r["gear_shifts_paper"] == 1 and r["gear_shifts_ratio"] == pytest.approx(2.0)
    assert r["final_pos_m"] == pytest.approx(0.05)
    r = rows[1]
    assert r["rmse_lat_m_paper"] is None and r["rmse_lat_m_ratio"] is None
    assert r["gear_shifts_paper"] == 5 and r["gear_shifts_ratio"] == pytest.approx(0.4)


def test_paper_values():
    assert rh.PAPER_RESULTS["6m-bottom"] == {
        "rmse_lat_m": 0.06,
        "rmse_psi_rad": 0.01,
        "max_lat_m": 0.3,
        "max_psi_rad": 0.17,
        "gear_shifts": 3,
    }
    assert rh.PAPER_GEAR_SHIFTS == {
        "7m-free": 1,
        "7m-top": 3,
        "7m-bottom": 1,
        "6m-free": 1,
        "6m-top": 5,
        "6m-bottom": 3,
    }


def _check_self_contained(out):
    text = (out / "index.html").read_text(encoding="utf-8")
    assert not re.search(r"https?://", text), "external reference in index.html"
    assert "<script" not in text
    for src in re.findall(r'(?:src|href)="([^"#]+)"', text):
        assert not src.startswith("/"), src
        assert (out / src).exists(), src
    return text


def test_build_report_from_runs(sim_result, run_dir, tmp_path):
    out = tmp_path / "rep"

    def sweep(report):
        fig = Figure()
        fig.add_subplot(1, 1, 1).plot([0, 1], [1, 0])
        url = report.add_image(fig, "sweep")
        report.add_section("Seed sweep", "<p>sweep text</p>", images=[(url, "sweep figure")])

    # two runs of the same scenario need distinct names: use one live, one from file
    e_live = rh.make_entry(sim_result, out, name="live")
    e_file = rh.make_entry(read_run_dir(run_dir), out, name="file")
    built = rh.build_report(
        [e_live, e_file],
        out,
        title="test report",
        extra=[sweep, rh.Section("Notes", "<p>note text</p>")],
    )
    for p in (built.html, built.summary, built.metrics):
        assert p.is_file()
    text = _check_self_contained(out)
    assert "test report" in text
    assert "Seed sweep" in text and "sweep text" in text and "figures/sweep.png" in text
    assert "Notes" in text and "note text" in text
    assert "Results beside the paper" in text
    assert "0.02" in text  # the paper's lateral RMSE for 7m-bottom
    assert "reachpark version" in text
    with built.metrics.open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [r["run"] for r in rows] == ["live", "file"]
    cols = rows[0].keys()
    for c in (
        "run",
        "scenario",
        "variant",
        "success",
        "status",
        "rmse_lat_m",
        "rmse_psi_rad",
        "max_lat_m",
        "max_psi_rad",
        "final_long_m",
        "final_lat_m",
        "final_psi_rad",
        "gear_shifts",
        "plan_gear_shifts",
        "n_reachable",
        "n_collision_free",
        "plan_time_reachable_set_s",
        "plan_time_selection_s",
        "plan_time_global_s",
        "plan_time_local_s",
        "plan_time_total_s",
    ):
        assert c in cols, c
    for key in sim_result.metrics:
        assert key in cols, key
    assert float(rows[0]["rmse_lat_m"]) == pytest.approx(sim_result.metrics["rmse_lat_m"])
    assert float(rows[1]["rmse_lat_m"]) == pytest.approx(sim_result.metrics["rmse_lat_m"], rel=1e-4)
    md = built.summary.read_text(encoding="utf-8")
    assert "| scenario |" in md and "7m-bottom" in md


def test_build_report_comparison_from_files(sim_result, run_dir, tmp_path):
    from reachpark.io import save_simulation
    from reachpark.simulation.run import simulate

    off = simulate(sim_result.scenario, plan=sim_result.plan, standstill_steering=False)
    d_off = tmp_path / "off"
    save_simulation(off, d_off, figures=False)
    out = tmp_path / "rep"
    built = rh.build_report([read_run_dir(run_dir), read_run_dir(d_off)], out)
    names = [e.name for e in built.entries]
    assert names == ["7m-bottom", "7m-bottom-no-standstill"]
    assert built.entries[1].variant == "no standstill steering"
    text = _check_self_contained(out)
    assert "Standstill steering at cusps" in text
    assert "figures/7m-bottom-comparison.png" in text


def test_build_report_errors(tmp_path):
    with pytest.raises(ConfigError, match="at least one"):
        rh.build_report([], tmp_path)
    e = _entry("7m-free")
    with pytest.raises(ConfigError, match="more than once"):
        rh.build_report([e, e], tmp_path)
    with pytest.raises(ConfigError, match="extra"):
        rh.build_report([e], tmp_path, extra=[42])


def test_report_without_figures_or_metrics(tmp_path):
    built = rh.build_report([_entry("x")], tmp_path)
    _check_self_contained(tmp_path)
    assert built.table[0]["rmse_lat_m"] is None
    assert "–" in built.table_text()


def test_build_report_same_scenario_twice(run_dir, tmp_path):
    built = rh.build_report([read_run_dir(run_dir), read_run_dir(run_dir)], tmp_path)
    assert [e.name for e in built.entries] == ["7m-bottom", "7m-bottom-2"]
    assert (tmp_path / built.entries[1].figures["plan"]).is_file()


def test_plan_figure_usescached_reachable_set(coarse_planner, sim_result, run_dir, tmp_path):
    from reachpark.reports.entries import cached_reachable_set

    cache = tmp_path / "cache"
    cache.mkdir()
    assert cached_reachable_set(sim_result.scenario, cache) is None
    coarse_planner.reachable_set.save(str(cache / f"{coarse_planner.key}.npz"))
    rs = cached_reachable_set(sim_result.scenario, cache)
    assert rs is not None and rs.key == coarse_planner.key
    e = rh.make_entry(read_run_dir(run_dir), tmp_path / "rep", cache_dir=cache)
    assert (tmp_path / "rep" / e.figures["plan"]).is_file()


def test_add_sections_to_written_report(tmp_path):
    e = _entry("7m-bottom", rmse_lat_m=0.01, final_long_m=float("nan"))
    rh.build_report([e], tmp_path, extra=[rh.Section("Old", "<p>old</p>")])
    assert (tmp_path / rh.REPORT_STATE).is_file()

    def sweep(report):
        fig = Figure()
        fig.add_subplot(1, 1, 1).plot([0, 1], [0, 1])
        report.add_section("Sweep", "<p>swept</p>", [(report.add_image(fig, "sw.png"), "cap")])

    built = rh.add_sections(tmp_path, [sweep, rh.Section("Old", "<p>new</p>")])
    text = _check_self_contained(tmp_path)
    assert "swept" in text and "figures/sw.png" in text
    assert "<p>new</p>" in text and "<p>old</p>" not in text
    assert [x.name for x in built.entries] == ["7m-bottom"]
    assert "Sweep" in built.summary.read_text(encoding="utf-8")
    with pytest.raises(ConfigError, match="not a reachpark report"):
        rh.add_sections(tmp_path / "nothing", [])


def test_report_of_a_failed_run_from_files(failed_plan, tmp_path):
    from reachpark.io import save_simulation
    from reachpark.simulation.run import simulate

    res = simulate(failed_plan.scenario, plan=failed_plan)
    save_simulation(res, tmp_path / "run", figures=False)
    built = rh.build_report([read_run_dir(tmp_path / "run")], tmp_path / "rep")
    e = built.entries[0]
    assert not e.success and e.status == "start_in_collision"
    assert list(e.figures) == ["plan"]
    text = _check_self_contained(tmp_path / "rep")
    assert "start_in_collision" in text


def test_extra_section_as_tuple_with_png_bytes(tmp_path):
    import io

    fig = Figure()
    fig.add_subplot(1, 1, 1).plot([0, 1], [0, 1])
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    section = (
        "Sweep: s",
        "<p>t</p><img src='sweep-a.png' alt='a'>",
        {"sweep-a.png": buf.getvalue()},
    )
    rh.build_report([_entry("7m-free")], tmp_path, extra=[section])
    text = _check_self_contained(tmp_path)
    assert "src='figures/sweep-a.png'" in text
    assert (tmp_path / "figures" / "sweep-a.png").read_bytes() == buf.getvalue()
    # the state keeps the rewritten fragment: adding another section keeps this one
    rh.add_sections(tmp_path, [rh.Section("Other", "<p>o</p>")])
    text = _check_self_contained(tmp_path)
    assert "src='figures/sweep-a.png'" in text and "<p>o</p>" in text
