"""The report's section "which real-car effect costs what": the table from the rows,
its terminal text, and ``reproduce`` running the rows in its pool (``--no-effects``)."""

from __future__ import annotations

import pytest

from reachpark.cli.main import main
from reachpark.reports import reproduce as rp
from reachpark.reports.effects_section import effects_section, effects_text
from reachpark.studies.effects import effect_profiles


def _row(effect: str, statuses: str = "parked", n: int = 1, lat: float = 0.0047):
    return {
        "case": "7m-bottom",
        "effect": effect,
        "n": n,
        "p50_rmse_lat_m": lat,
        "p95_rmse_lat_m": lat,
        "p95_rmse_psi_rad": 0.0022,
        "max_lat_m": 0.0129,
        "p95_final_pos_m": 0.0137,
        "p95_final_psi_deg": 0.099,
        "collisions": 0,
        "not_parked": 0 if statuses == "parked" else 1,
        "statuses": statuses,
    }


def test_one_row_per_effect_with_its_status():
    labels = [label for label, _ in effect_profiles()]
    rows = [_row(label) for label in labels]
    rows[-1] = _row(labels[-1], "parked 2, off_goal 1", n=3, lat=0.0334)
    sec = effects_section(rows)
    assert sec is not None and sec.anchor == "effects"
    (table,) = sec.tables
    assert [r[1].text for r in table.body] == labels
    assert [c.text for c in table.header][-1] == "status"
    assert table.body[0][-1].cls == "ok" and table.body[-1][-1].cls == "fail"
    assert table.body[-1][3].text == "0.0334"
    # labelled as ours; p95 over the most seeds of any row
    assert "not the paper's" in table.notes[0] and "p95 over 3 seeds" in table.notes[0]
    assert "ours" in str(sec.intro) and "--no-effects" in str(sec.intro)


def test_one_seed_says_so_and_no_rows_no_section():
    (table,) = effects_section([_row("wheel ticks 2 cm")]).tables
    assert "One seed per row" in table.notes[0]
    assert effects_section([]) is None and effects_text([]) == ""


def test_text_has_a_line_per_row():
    text = effects_text([_row("wheel ticks 2 cm"), _row("all together (production)", "off_goal")])
    lines = text.splitlines()
    assert len(lines) == 3 and "real-car effect" in lines[0]
    assert lines[1].split()[-1] == "parked" and lines[2].split()[-1] == "off_goal"


def _fake_rows(case, seeds, *, cache_dir=None):
    return [{**_row(label), "case": case, "n": len(seeds)} for label, _ in effect_profiles()]


def test_reproduce_takes_the_effect_rows_into_its_report(monkeypatch, tmp_path):
    """The effect cases among the scenarios become tasks of their own; their rows reach
    the result, the report and the terminal table (the scenario itself is one that
    fails at once: only the wiring is checked here; the pool runs real rows in
    tests/reports/test_reproduce.py)."""
    monkeypatch.setattr(rp, "case_effect_rows", _fake_rows)
    monkeypatch.setattr(rp, "EFFECT_CASES", ("no-such-scenario",))
    res = rp.reproduce(tmp_path / "rep", scenarios=["no-such-scenario"])
    assert [r["case"] for r in res.effect_rows] == ["no-such-scenario"] * len(effect_profiles())
    assert "no-such-scenario (real-car effects)" in res.timings
    assert 'id="effects"' in res.index_html.read_text(encoding="utf-8")
    assert "real-car effect" in res.table_text()
    off = rp.reproduce(tmp_path / "off", scenarios=["no-such-scenario"], effects=False)
    assert off.effect_rows == [] and 'id="effects"' not in off.index_html.read_text("utf-8")


def test_a_failing_effect_case_leaves_no_rows(monkeypatch, tmp_path):
    def boom(case, seeds, *, cache_dir=None):
        raise RuntimeError("no plan")

    monkeypatch.setattr(rp, "case_effect_rows", boom)
    monkeypatch.setattr(rp, "EFFECT_CASES", ("no-such-scenario",))
    res = rp.reproduce(tmp_path / "rep", scenarios=["no-such-scenario"])
    assert res.effect_rows == [] and 'id="effects"' not in res.index_html.read_text("utf-8")


def test_cli_no_effects(monkeypatch, tmp_path, capsys):
    seen = {}

    def fake(out, **kw):
        seen.update(kw)
        raise SystemExit(0)

    monkeypatch.setattr("reachpark.cli.report.reproduce", fake)
    for argv, want in ((["--no-effects"], False), ([], True)):
        with pytest.raises(SystemExit):
            main(["reproduce", "--out", str(tmp_path / f"r{want}"), "--no-cache", *argv])
        assert seen["effects"] is want
