"""The comparison sections of ``reproduce`` (paper's method, estimator, controllers,
robustness) from hand-made study rows, the results table with the paper's behaviour,
and the sweep-to-curves path on a tiny sweep CSV (API and command line)."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest

from reachpark.cli.main import main
from reachpark.errors import ConfigError
from reachpark.reports import html as rh
from reachpark.reports import study_sections as ss
from reachpark.reports.results import EXTRA_METRICS, results_table
from reachpark.reports.studies import (
    CONTROLLER_PROFILES,
    CONTROLLERS,
    ESTIMATOR_PROFILES,
    ROW_METRICS,
    paper_method_scenario,
)
from reachpark.studies.plots import robustness_curves
from reachpark.studies.sweep import write_results

SCENARIOS = ("7m-free", "7m-bottom", "6m-bottom")
HOSTILE = "<script>alert(1)</script>|x"


def _metrics(k: int) -> dict:
    m = {key: 0.01 * (k + 1) for key in ROW_METRICS}
    m.update(collision_free=True, gear_shifts=1, plan_gear_shifts=1, n_collision_free=100 + k)
    m.update(final_long_m=0.003, final_lat_m=-0.004, final_psi_rad=-0.002)
    return m


def _row(study, scenario, k=0, **labels):
    row = {
        "study": study,
        "scenario": scenario,
        "controller": "mpc",
        "profile": "mild",
        "estimator": "none",
        "seed": 0,
        "success": True,
        "status": "completed",
        **_metrics(k),
    }
    row.update(labels)
    return row


def _rows():
    rows = [_row("paper_method", s, figure=f"figures/{s}-bodies.png") for s in SCENARIOS]
    for s, c in itertools.product(SCENARIOS, CONTROLLERS):
        rows.append(_row("controllers", s, controller=c))
    for s in ("7m-bottom", "6m-bottom"):
        for p, c, seed in itertools.product(CONTROLLER_PROFILES, CONTROLLERS, (0, 1)):
            if p == "mild" and seed == 0:
                continue  # already there (the status check's runs)
            rows.append(_row("controllers", s, seed, controller=c, profile=p, seed=seed))
        for p, e, seed in itertools.product(ESTIMATOR_PROFILES, ("none", "ekf"), (0, 1)):
            rows.append(_row("estimator", s, seed, profile=p, estimator=e, seed=seed))
    return rows


def _entries():
    out = []
    for s in SCENARIOS:
        m = _metrics(3)
        out.append(rh.ReportEntry(s, s, success=True, status="completed", metrics=m))
        if s != "7m-free":
            out.append(
                rh.ReportEntry(
                    s + "-no-standstill",
                    s,
                    variant=rh.VARIANT_NO_STANDSTILL,
                    success=True,
                    status="completed",
                    metrics=_metrics(5),
                )
            )
    return out


def _finite_numbers(table):
    cells = [c.text for row in table.body for c in row]
    nums = [float(x) for x in cells if re.fullmatch(r"-?\d+(\.\d+)?", x)]
    assert nums and all(math.isfinite(v) for v in nums)
    return cells


def test_paper_method_section_rows_and_columns():
    sec = ss.paper_method_section(
        _entries(), _rows(), [rh.Figure("figures/a.png", "S_cfr of both bodies")]
    )
    (table,) = sec.tables
    assert [c.text for c in table.header][:6] == [
        "scenario",
        "method",
        "status",
        "|S_cfr|",
        "gear shifts",
        "path length [m]",
    ]
    assert [r[1].text for r in table.body] == ["new defaults", "paper's method"] * 3
    assert [r[0].text for r in table.body] == [s for s in SCENARIOS for _ in (0, 1)]
    assert table.body[1][3].text == "100"  # |S_cfr| of the paper-method row
    _finite_numbers(table)
    assert sec.columns == 2 and len(sec.figures) == 1
    assert "two circles" in str(sec.intro)
    assert ss.paper_method_section(_entries(), [], []) is None


def test_paper_method_overrides():
    import reachpark

    s = paper_method_scenario(reachpark.load_scenario("7m-bottom"))
    assert s.planner.selection.mode == "cost_j"
    assert s.planner.reachable.body == "circles2"
    assert s.planner.clothoid.law == "paper"
    assert s.planner.smoother.enabled is False


def test_estimator_section_rows_and_columns():
    sec = ss.estimator_section(_rows())
    (table,) = sec.tables
    assert len(table.body) == 2 * len(ESTIMATOR_PROFILES) * 2
    keys = [(r[0].text, r[1].text, r[2].text) for r in table.body]
    assert keys[:2] == [("7m-bottom", "mild", "none"), ("7m-bottom", "mild", "ekf")]
    assert {k[1] for k in keys} == set(ESTIMATOR_PROFILES)
    header = [c.text for c in table.header]
    for h in ("lateral RMSE [m]", "heading max [rad]", "steering-rate RMS [rad/s]"):
        assert h in header
    assert all(r[3].text == "2/2" for r in table.body)  # two seeds each
    # the mean over the two seeds: 0.01 and 0.02
    assert table.body[0][header.index("lateral RMSE [m]")].text == "0.015"
    _finite_numbers(table)
    assert "2 disturbance seeds" in table.notes[0]


def test_controllers_section_tables():
    rows = _rows()
    bad = next(r for r in rows if r["study"] == "controllers" and r["controller"] == "stanley")
    bad.update(success=False, status="collision", collision_free=False)
    sec = ss.controllers_section(rows, [rh.Figure("figures/c.png", "c")])
    errors, status = sec.tables
    assert len(errors.body) == 2 * len(CONTROLLER_PROFILES) * len(CONTROLLERS)
    assert [c.text for c in errors.header][-1] == "solve time median [ms]"
    _finite_numbers(errors)
    assert [c.text for c in status.header] == ["controller", *SCENARIOS]
    assert [r[0].text for r in status.body] == list(CONTROLLERS)
    cells = {(r[0].text, s): r[i + 1] for r in status.body for i, s in enumerate(SCENARIOS)}
    assert cells[("stanley", bad["scenario"])].cls == "fail"
    assert "collision" in cells[("stanley", bad["scenario"])].text
    assert cells[("mpc", "6m-bottom")].text == "completed"
    assert cells[("mpc", "6m-bottom")].cls == "ok"


def test_results_table_has_the_papers_behaviour_row():
    rows = rh.paper_comparison(_entries())
    assert [(r["scenario"], r["standstill"]) for r in rows] == [
        ("7m-free", "yes (ours)"),
        ("7m-bottom", "yes (ours)"),
        ("7m-bottom", "no (paper)"),
        ("6m-bottom", "yes (ours)"),
        ("6m-bottom", "no (paper)"),
    ]
    table = results_table(rows)
    header = [c.text for c in table.header]
    for _, label, unit in EXTRA_METRICS:
        assert f"{label}{f' [{unit}]' if unit else ''}" in header
    assert header[1] == "vs the paper's method"  # no parameter tells these rows apart
    assert list(table.row_classes) == ["", "", "variant", "", "variant"]
    assert rows[2]["rmse_lat_m_paper"] == 0.02  # the paper's values on its behaviour's row
    _finite_numbers(table)


def test_added_sections_go_before_the_appendix(tmp_path):
    built = rh.build_report(_entries(), tmp_path, extra=[ss.estimator_section(_rows())])
    text = built.html.read_text(encoding="utf-8")
    ids = re.findall(r'<section id="([^"]+)"', text)
    assert ids.index("estimator") < ids.index("runs") < ids.index("parameters")
    assert ids.index("results") < ids.index("estimator")


def test_hostile_labels_are_escaped(tmp_path):
    rows = _rows()
    for r in rows:
        if r["study"] == "estimator":
            r["scenario"] = HOSTILE
        if r["study"] == "controllers" and r["controller"] == "lqr":
            r["status"] = HOSTILE
    extra = [ss.estimator_section(rows), ss.controllers_section(rows)]
    built = rh.build_report(_entries(), tmp_path, extra=extra)
    text = built.html.read_text(encoding="utf-8")
    assert "<script" not in text and "&lt;script&gt;alert(1)" in text
    md = built.summary.read_text(encoding="utf-8")
    assert "<script" not in md


# ------------------------------------------------------------- sweep -> curves
def _sweep_rows(rng_seed: int = 0):
    rng = np.random.default_rng(rng_seed)
    rows = []
    for scen, ctrl, scale, seed in itertools.product(
        ("7m-bottom", "6m-bottom"), ("mpc", "stanley"), (0.5, 1.0, 2.0), range(5)
    ):
        lat = 0.01 * scale * (1 + 0.1 * rng.random())
        rows.append(
            {
                "run_key": f"{scen}-{ctrl}-{scale}-{seed}",
                "scenario": scen,
                "point": 0,
                "seed": seed,
                "controller.type": ctrl,
                "disturbance.scale": scale,
                "status": "completed",
                "success": True,
                "message": "",
                "rmse_lat_m": lat,
                "rmse_psi_rad": 0.004 * scale,
            }
        )
    rows.append({**rows[0], "run_key": "err", "status": "error", "rmse_lat_m": None})
    return rows


def test_robustness_curves_quantiles_and_crossings():
    rows = _sweep_rows()
    curves = robustness_curves(rows)
    assert len(curves) == 2 * 2 * 2  # scenarios x controllers x metrics
    c = next(
        c
        for c in curves
        if (c["scenario"], c["controller"], c["metric"]) == ("7m-bottom", "mpc", "rmse_lat_m")
    )
    assert c["scales"] == [0.5, 1.0, 2.0] and c["n"] == [5, 5, 5]  # the error row left out
    vals = [
        r["rmse_lat_m"]
        for r in rows
        if r["status"] != "error"
        and r["scenario"] == "7m-bottom"
        and r["controller.type"] == "mpc"
        and r["disturbance.scale"] == 1.0
    ]
    assert c["p50"][1] == pytest.approx(np.percentile(vals, 50))
    assert c["p95"][1] == pytest.approx(np.percentile(vals, 95))
    assert c["paper"] == 0.02
    # the curve crosses 0.02 between 1.0 and 2.0, by linear interpolation
    (x0, y0), (x1, y1) = (1.0, c["p50"][1]), (2.0, c["p50"][2])
    assert c["cross_p50"] == pytest.approx(x0 + (0.02 - y0) * (x1 - x0) / (y1 - y0))
    h = next(c for c in curves if (c["scenario"], c["metric"]) == ("7m-bottom", "rmse_psi_rad"))
    assert h["cross_p50"] == pytest.approx(1.5)  # 0.004 at 1x, 0.008 at 2x, paper 0.006
    low = next(c for c in curves if (c["scenario"], c["metric"]) == ("6m-bottom", "rmse_psi_rad"))
    assert low["cross_p50"] is None  # 0.008 at 2x stays below 0.01


def test_robustness_figure_names_the_swept_parameter():
    from reachpark.studies.plots import AXIS_LABELS, plot_robustness

    rows = [
        {
            **r,
            "disturbance.odometry_resolution": r["disturbance.scale"] / 50,
            "disturbance.scale": 1,
        }
        for r in _sweep_rows()
    ]
    curves = robustness_curves(rows, parameter="disturbance.odometry_resolution")
    assert {c["parameter"] for c in curves} == {"disturbance.odometry_resolution"}
    assert curves[0]["scales"] == [0.01, 0.02, 0.04]
    fig = plot_robustness(curves)
    assert {ax.get_xlabel() for ax in fig.axes} == {AXIS_LABELS["disturbance.odometry_resolution"]}
    # a curve along one axis takes only the runs with the others at their base
    off_base = [{**r, "disturbance.steer_dead_time": 0.08} for r in rows]
    assert not any(
        c["scales"]
        for c in robustness_curves(off_base, parameter="disturbance.odometry_resolution")
    )
    fig = plot_robustness(robustness_curves(_sweep_rows()))
    assert {ax.get_xlabel() for ax in fig.axes} == {"disturbance scale (× the profile)"}


def test_sweep_csv_to_section(tmp_path):
    csv = tmp_path / "tiny.csv"
    write_results(_sweep_rows(), csv)
    sec = ss.sweep_robustness_section(csv, tmp_path / "rep")
    assert (tmp_path / "rep" / "figures" / "robustness.png").stat().st_size > 1000
    (table,) = sec.tables
    assert len(table.body) == 8
    header = [c.text for c in table.header]
    assert header[3:6] == ["0.5× p50 / p95", "1× p50 / p95", "2× p50 / p95"]
    assert [r[1].text for r in table.body[:4]] == ["mpc", "mpc", "stanley", "stanley"]
    assert "tiny.csv" in str(sec.intro)
    bad = tmp_path / "bad.csv"
    write_results([{**r, "disturbance.scale": None} for r in _sweep_rows()], bad)
    with pytest.raises(ConfigError, match=r"disturbance\.scale"):
        ss.sweep_robustness_section(bad, tmp_path / "rep")


def _axes_rows():
    """The scale rows, then each further axis alone at scale 1 (examples/robustness.toml)."""
    base = {"disturbance.odometry_resolution": 0.0, "disturbance.steer_dead_time": 0.0}
    rows = [{**r, **base} for r in _sweep_rows()]
    ones = [r for r in rows if r["disturbance.scale"] == 1.0 and r["status"] != "error"]
    for par, values in (
        ("disturbance.odometry_resolution", (0.02, 0.04)),
        ("disturbance.steer_dead_time", (0.04, 0.08, 0.12)),
    ):
        for v in values:
            rows += [
                {**r, par: v, "run_key": f"{r['run_key']}-{par}-{v}", "rmse_lat_m": 0.5 + v}
                for r in ones
            ]
    return rows


def test_sweep_with_tick_and_delay_axes(tmp_path):
    csv = tmp_path / "axes.csv"
    write_results(_axes_rows(), csv)
    sec = ss.sweep_robustness_section(csv, tmp_path / "rep")
    # the scale curves hold only the runs with exact odometry and no dead time
    (table,) = sec.tables
    header = [c.text for c in table.header]
    assert header[3:6] == ["0.5× p50 / p95", "1× p50 / p95", "2× p50 / p95"]
    lat = next(r for r in table.body if r[2].text.lower().startswith("lateral"))
    assert all(float(x) < 0.1 for x in lat[4].text.split(" / "))  # 0.5 + v left out
    ticks, dead = sec.subsections
    assert ticks.anchor == "robustness-ticks" and dead.anchor == "robustness-dead-time"
    assert [c.text for c in ticks.tables[0].header][3:6] == [
        "0 m p50 / p95",
        "0.02 m p50 / p95",
        "0.04 m p50 / p95",
    ]
    assert len(dead.tables[0].header) == 3 + 4 + 3
    for name in ("robustness-ticks.png", "robustness-dead-time.png"):
        assert (tmp_path / "rep" / "figures" / name).stat().st_size > 1000
    # rendered: the subsections' anchors and figures in the page, their tables in
    # summary.md
    built = rh.build_report(_entries(), tmp_path / "rep", extra=[sec])
    text = built.html.read_text(encoding="utf-8")
    for anchor in ("robustness", "robustness-ticks", "robustness-dead-time"):
        assert f'id="{anchor}"' in text
    assert "figures/robustness-ticks.png" in text
    assert "0.04 m p50 / p95" in built.summary.read_text(encoding="utf-8")
    # a sweep of the scale alone has no subsection
    write_results(_sweep_rows(), csv)
    assert ss.sweep_robustness_section(csv, tmp_path / "rep").subsections == ()


def test_report_sweep_on_the_command_line(tmp_path, capsys):
    csv = tmp_path / "tiny.csv"
    write_results(_sweep_rows(), csv)
    rep = tmp_path / "rep"
    rh.build_report(_entries(), rep)
    assert main(["report", "--sweep", str(csv), "--out", str(rep)]) == 0
    text = (rep / "index.html").read_text(encoding="utf-8")
    assert 'id="robustness"' in text and "figures/robustness.png" in text
    assert 'id="results"' in text  # the rest of the report kept
    capsys.readouterr()
    cases = [
        (["report", "--sweep", str(tmp_path / "nope.csv"), "--out", str(rep)], "no such file"),
        (["report", "--out", str(rep)], "expected RUN_DIR"),
        (["report", "--sweep", str(csv), "--out", str(tmp_path / "empty")], "no report there"),
        (["reproduce", "--sweep", str(tmp_path / "nope.csv")], "no such file"),
    ]
    for argv, msg in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and msg in err, err
    assert not (tmp_path / "empty").exists()


def test_a_sweep_is_described_as_it_was_run(tmp_path):
    # MPC only, no estimator, 0.5x to 2x of "harsh": the text says so, and nothing else
    rows = [
        {**r, "controller.estimator": "none", "disturbance.profile": "harsh"}
        for r in _sweep_rows()
        if r["controller.type"] == "mpc"
    ]
    csv = tmp_path / "mpc.csv"
    write_results(rows, csv)
    sec = ss.sweep_robustness_section(csv, tmp_path / "rep")
    intro = re.sub(r"\s+", " ", str(sec.intro))
    assert "0.5 to 2 times" in intro and "5 times" not in intro.replace("0.5 to", "")
    assert 'controller "mpc"' in intro and "stanley" not in intro
    assert 'estimator "none"' in intro and "EKF" not in intro
    assert '"harsh" profile' in intro and "this project" in intro
    assert "None" not in intro
    # a file that does not record the controller: its curves are not "controller None"
    old = tmp_path / "old.csv"
    write_results([{k: v for k, v in r.items() if k != "controller.type"} for r in rows], old)
    sec = ss.sweep_robustness_section(old, tmp_path / "rep2")
    assert {r[1].text for r in sec.tables[0].body} == {"all runs"}
    assert "not recorded" in str(sec.intro)
