"""A report about the runs it is given: runs labelled by what distinguishes them, the
planning stage and its fallback in every output, paper columns only for paper cases,
files 0644; and the same marks in the CLI's one-line summaries."""

from __future__ import annotations

import csv
import os
import stat

import pytest

from reachpark.cli.main import main
from reachpark.reports import html as rh
from reachpark.reports.labels import (
    FALLBACK_MARK,
    differing_parameters,
    method_label,
    run_label,
)
from reachpark.reports.results import paper_deviations
from reachpark.scenario import load_scenario

#: A coarse reachable-set grid (fast), as in the report tests' conftest.
COARSE = {"resolution_x": 0.3, "resolution_y": 0.3, "resolution_psi_deg": 5.0}


def _entry(name, scenario, params, *, method="reachable", fallback=False, **kw):
    m = {
        "rmse_lat_m": 0.011,
        "rmse_psi_rad": 0.004,
        "max_lat_m": 0.03,
        "max_psi_rad": 0.01,
        "plan_gear_shifts": 1,
        "gear_shifts": 1,
        "plan_success": True,
    }
    return rh.ReportEntry(
        name,
        scenario,
        success=True,
        status="completed",
        metrics=m,
        parameters=params,
        method=method,
        fallback=fallback,
        figures={"plan": f"figures/{name}-plan.png"},
        **kw,
    )


def _params(scenario="7m-bottom", **overrides):
    return load_scenario(scenario, overrides).to_dict()


def _first_table(summary: str) -> list[list[str]]:
    lines = summary.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| "))
    rows = []
    for ln in lines[start:]:
        if not ln.startswith("|"):
            break
        rows.append([c.strip() for c in ln.strip("|").split("|")])
    return [rows[0], *rows[2:]]  # without the alignment row


def test_two_runs_that_differ_only_in_the_controller_say_so_in_the_first_table(tmp_path):
    a = _entry("mpc-run", "7m-bottom", _params(**{"controller.type": "mpc"}))
    b = _entry("lqr-run", "7m-bottom", _params(**{"controller.type": "lqr"}))
    built = rh.build_report([a, b], tmp_path)
    head, *body = _first_table(built.summary.read_text(encoding="utf-8"))
    assert head[:2] == ["scenario", "controller"]
    assert [r[1] for r in body] == ["mpc", "lqr"]
    text = built.html.read_text(encoding="utf-8")
    assert "The runs differ in controller" in " ".join(text.split())
    assert "7m-bottom (controller mpc)" in text and "7m-bottom (controller lqr)" in text
    assert "controller None" not in text
    # the paper reports 7m-bottom: its columns are there, and what the runs do unlike it
    assert "paper" in head and "vs the paper's method" in head


def test_a_users_own_lot_gets_no_paper_columns(tmp_path):
    params = _params()
    params["name"] = "my-lot"
    built = rh.build_report([_entry("mine", "my-lot", params)], tmp_path)
    head, *_ = _first_table(built.summary.read_text(encoding="utf-8"))
    assert "paper" not in head and "ours/paper" not in head
    assert "vs the paper's method" not in head
    text = built.html.read_text(encoding="utf-8")
    assert "Results beside the paper" not in text
    assert "the six" not in text  # not the reproduction's intro
    assert "1 run of reachpark on 1 scenario" in " ".join(text.split())


def test_the_projects_profile_is_never_called_the_papers(tmp_path):
    built = rh.build_report([_entry("a", "7m-bottom", _params())], tmp_path)
    for path in (built.html, built.summary):
        text = path.read_text(encoding="utf-8")
        assert '"mild"' in text or "&#34;mild&#34;" in text
        assert "this project's choice" in text or "this project&#39;s choice" in text
        assert "paper's bounded disturbances" not in text


def test_a_fallback_is_marked_in_every_report_output_and_files_are_0644(tmp_path):
    ok = _entry("ok", "7m-bottom", _params())
    fb = _entry("fb", "6m-bottom", _params("6m-bottom"), method="extended", fallback=True)
    built = rh.build_report([ok, fb], tmp_path)
    mark = method_label("extended", True)
    assert FALLBACK_MARK in mark
    html = built.html.read_text(encoding="utf-8")
    md = built.summary.read_text(encoding="utf-8")
    # results, planning and all-runs tables
    assert html.count(mark) >= 3 and md.count(mark) >= 3
    with built.metrics.open(encoding="utf-8") as f:
        rows = {r["run"]: r for r in csv.DictReader(f)}
    assert rows["fb"]["method"] == "extended" and rows["fb"]["fallback"] == "True"
    assert rows["ok"]["method"] == "reachable" and rows["ok"]["fallback"] == "False"
    umask = os.umask(0o022)
    os.umask(umask)
    for p in (built.html, built.summary, built.metrics, tmp_path / "report.json"):
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask, p


def test_differing_parameters_put_the_labels_first():
    a = _params(**{"controller.mpc.horizon": 20, "controller.type": "mpc"})
    b = _params(**{"controller.mpc.horizon": 30, "controller.type": "lqr"})
    keys = differing_parameters([a, b])
    assert keys == ["controller.type", "controller.mpc.horizon"]
    assert run_label(b, keys) == "controller lqr, controller.mpc.horizon 30"
    assert differing_parameters([a]) == [] and differing_parameters([a, a]) == []


def test_paper_deviations_of_the_defaults_and_of_the_papers_way():
    from reachpark.presets import PAPER_WAY

    dev = paper_deviations(_params())
    assert "selection goal_set" in dev and "curvature law quartic" in dev
    assert "standstill steering true" in dev
    assert paper_deviations(_params(**dict(PAPER_WAY))) == []


@pytest.fixture(scope="module")
def fallback_config(tmp_path_factory):
    """6m-bottom in a 4.5 m aisle (S_cfr is empty: a fallback stage plans it)."""
    d = tmp_path_factory.mktemp("fallback")
    cfg = d / "narrow.toml"
    res = "\n".join(f"{k} = {v}" for k, v in COARSE.items())
    cfg.write_text(f"[lot]\ncorridor_width = 4.5\n\n[planner.reachable]\n{res}\n")
    return cfg


def test_the_cli_summaries_name_the_fallback(fallback_config, tmp_path, capsys):
    assert main(["plan", "6m-bottom", "--config", str(fallback_config)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "planned by" in first and FALLBACK_MARK in first and "fallback" in first
    out = tmp_path / "run"
    code = main(["simulate", "6m-bottom", "--config", str(fallback_config), "--out", str(out)])
    first = capsys.readouterr().out.splitlines()[0]
    assert code in (0, 1)
    assert "controller mpc" in first and "estimator auto" in first  # the defaults
    assert "disturbance mild" in first and FALLBACK_MARK in first
    # the run directory says it too, and a report of it marks it
    rep = rh.build_report([rh.make_entry(_read(out), tmp_path / "rep", kinds=())], tmp_path / "rep")
    assert method_label(rep.entries[0].method, True) in rep.html.read_text(encoding="utf-8")
    assert rep.entries[0].fallback


def _read(path):
    from reachpark.io import read_run_dir

    return read_run_dir(path)
