"""The section "Tuned controllers on held-out seeds": from a comparison file of
``reachpark holdout`` (made here from hand-built results) to the tables, the text, the
figure, the escaping of hostile labels, and ``reachpark report --holdout``."""

from __future__ import annotations

import dataclasses
import re

import pytest

from reachpark.cli.main import main
from reachpark.errors import ConfigError
from reachpark.reports import html as rh
from reachpark.reports import study_sections as ss
from reachpark.studies.holdout import HoldoutResult, HoldoutStatus, VariantStats, write_holdout
from reachpark.studies.tune import StoredBest

HOSTILE = "<script>alert(1)</script>|x"


def _stats(objective: float, lat: float, *, n: int = 50, collisions: int = 0) -> VariantStats:
    return VariantStats(
        n_runs=n,
        n_completed=n,
        n_failed=0,
        n_errors=0,
        n_collisions=collisions,
        objective=objective,
        rmse_lat_p50_m=lat,
        rmse_lat_p95_m=2 * lat,
        rmse_psi_p50_rad=0.002,
        rmse_psi_p95_rad=0.003,
        max_lat_m=0.02,
        final_pos_p95_m=0.01,
        final_psi_p95_rad=0.004,
    )


def _result(controller: str, d: float, t: float, *, study: str = "") -> HoldoutResult:
    return HoldoutResult(
        success=True,
        status=HoldoutStatus.COMPLETED,
        message="",
        study=study or f"tune-{controller}",
        controller=controller,
        profile="paper",
        scenarios=("7m-bottom", "6m-bottom"),
        tuning_seeds=tuple(range(10)),
        holdout_seeds=tuple(range(1000, 1025)),
        best=StoredBest(
            {f"controller.{controller}.k": 2.5, f"controller.{controller}.ff": True},
            "sqlite:///x.db",
            n_trials=30,
            best_trial=7,
            best_value=0.9 * d,
            baseline_value=d,
        ),
        defaults_params={f"controller.{controller}.k": 1.0, f"controller.{controller}.ff": False},
        defaults=_stats(d, 0.005),
        tuned=_stats(t, 0.004, collisions=1 if t > d else 0),
        objective_terms="mean of 1 rmse_lat_m + 1 rmse_psi_rad; failed run 1, collision +1",
        n_pairs=50,
        n_better=40 if t < d else 10,
    )


def _file(tmp_path, results=None):
    results = results or [_result("mpc", 0.008, 0.006), _result("stanley", 0.02, 0.025)]
    return write_holdout(results, tmp_path / "tuned_holdout.csv")


def test_section_tables_text_and_figure(tmp_path):
    sec = ss.tuned_holdout_section(_file(tmp_path), tmp_path / "rep")
    assert sec.title == "Tuned controllers on held-out seeds" and sec.anchor == "tuned-holdout"
    assert (tmp_path / "rep" / "figures" / "tuned_holdout.png").stat().st_size > 1000
    main_t, studies_t = sec.tables
    body = [[c.text for c in row] for row in main_t.body]
    assert [r[:3] for r in body] == [
        ["mpc", "defaults", "50/50"],
        ["mpc", "tuned", "50/50"],
        ["stanley", "defaults", "50/50"],
        ["stanley", "tuned", "49/50"],  # one collision
    ]
    assert body[1][4] == "-25.0 %" and main_t.body[1][4].cls == "ok"
    assert body[3][4] == "+25.0 %" and main_t.body[3][4].cls == "fail"
    assert body[0][4] == body[0][5] == ""  # no change on the defaults' row
    assert body[1][5] == "40/50" and body[3][5] == "10/50"
    assert body[0][6] == "0.005 / 0.01"
    srow = [c.text for c in studies_t.body[0]]
    assert srow[:4] == ["mpc", "tune-mpc", "30", "0 to 9"]
    assert srow[5] == "-10.0 %" and srow[6] == "1000 to 1024" and srow[8] == "-25.0 %"
    assert srow[9] == "ff true, k 2.50"
    intro = re.sub(r"\s+", " ", str(sec.intro))
    for text in (
        "ran 30 Optuna trials",
        "7m-bottom and 6m-bottom",
        '"mild" disturbance profile',  # Markup escapes the quotes; "paper" was renamed
        "tuning seeds 0 to 9",
        "held-out seeds 1000 to 1024",
        "tuned_holdout.csv",
        "lower objective for 1 of 2 controllers; 2 lower the median lateral RMSE and 0 raise",
    ):
        assert text.replace('"', "&#34;") in intro, text
    assert "trades heading" not in intro  # no heading error rose
    assert "25 per scenario" in main_t.notes[0]


def test_hostile_labels_are_escaped(tmp_path):
    bad = _result(HOSTILE, 0.01, 0.009, study=HOSTILE)
    bad = dataclasses.replace(bad, profile=HOSTILE, scenarios=(HOSTILE,))
    sec = ss.tuned_holdout_section(_file(tmp_path, [bad]), tmp_path)
    built = rh.build_report(
        [rh.ReportEntry("7m-bottom", "7m-bottom", success=True, status="completed")],
        tmp_path,
        extra=[sec],
    )
    html = built.html.read_text(encoding="utf-8")
    assert "<script" not in html and "&lt;script&gt;alert(1)" in html
    md = built.summary.read_text(encoding="utf-8")
    assert "<script" not in md and "## Tuned controllers on held-out seeds" in md


def test_a_foreign_file_is_refused(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="not a comparison file of 'reachpark holdout'"):
        ss.tuned_holdout_section(p, tmp_path)


def test_report_holdout_on_the_command_line(tmp_path, capsys):
    rep = tmp_path / "rep"
    rh.build_report([rh.ReportEntry("7m-bottom", "7m-bottom", success=True)], rep)
    cmp = _file(tmp_path)
    assert main(["report", "--holdout", str(cmp), "--out", str(rep)]) == 0
    text = (rep / "index.html").read_text(encoding="utf-8")
    assert 'id="tuned-holdout"' in text and "figures/tuned_holdout.png" in text
    assert 'id="results"' in text  # the rest of the report kept
    assert "Tuned controllers on held-out seeds" in (rep / "summary.md").read_text()
    capsys.readouterr()
    empty = tmp_path / "empty"
    assert main(["report", "--holdout", str(cmp), "--out", str(empty)]) == 2
    assert "no report there" in capsys.readouterr().err and not empty.exists()


def test_the_text_names_a_trade_of_heading_for_lateral_error(tmp_path):
    from reachpark.studies.holdout import read_holdout

    rows = read_holdout(_file(tmp_path))
    for r in rows:
        if r["variant"] == "tuned":
            r["rmse_psi_p50_rad"] = 0.0025  # above the defaults' 0.002
    intro = re.sub(r"\s+", " ", str(ss.tuned_holdout_table_section(rows).intro))
    assert "2 lower the median lateral RMSE and 2 raise the median heading RMSE" in intro
    assert "trades heading accuracy for lateral accuracy" in intro


def test_reproduce_draws_the_section_from_the_file(tmp_path):
    from reachpark.reports.reproduce import reproduce

    cmp = _file(tmp_path)
    res = reproduce(tmp_path / "rep", scenarios=["no-such-scenario"], studies=False, holdout=cmp)
    text = res.index_html.read_text(encoding="utf-8")
    assert 'id="tuned-holdout"' in text and "tuned_holdout.csv" in text
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="not a comparison file"):
        reproduce(tmp_path / "rep2", scenarios=["no-such-scenario"], holdout=bad)
    assert not (tmp_path / "rep2").exists()  # refused before anything was written
