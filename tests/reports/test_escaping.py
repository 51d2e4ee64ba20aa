"""Hostile text in scenario names, descriptions, messages and extra sections comes out
escaped in ``index.html`` and inert in ``summary.md``."""

from __future__ import annotations

import re

import pytest

from reachpark.reports import html as rh
from reachpark.reports.table import Cell, Table, markdown_text, to_markdown

HOSTILE = "<script>alert(1)</script> \"q\" 'a' & b | c"


def _hostile_entry(name: str, variant: str = "") -> rh.ReportEntry:
    return rh.ReportEntry(
        name=name,
        scenario=name,
        variant=variant,
        success=True,
        status="completed",
        message=HOSTILE,
        metrics={"rmse_lat_m": 0.01, "gear_shifts": 1, "plan_gear_shifts": 1},
        parameters={
            "name": name,
            "description": HOSTILE,
            "lot": {"corridor_width": 7.0, "label": HOSTILE},
            "vehicle": {"wheelbase": 2.63, "note": HOSTILE},
        },
        figures={"plan": "figures/x.png"},
    )


@pytest.fixture
def hostile_report(tmp_path):
    entries = [_hostile_entry(HOSTILE), _hostile_entry(HOSTILE + "2", "no standstill steering")]
    table = Table([HOSTILE, "value"], [[Cell(HOSTILE, href="a b.html"), HOSTILE]])
    extra = rh.Section(HOSTILE, tables=[table], figures=[("figures/y.png", HOSTILE)])
    return rh.build_report(entries, tmp_path, title=HOSTILE, extra=[extra])


def test_html_escapes_every_value(hostile_report):
    text = hostile_report.html.read_text(encoding="utf-8")
    assert "<script" not in text
    assert "alert(1)" in text  # the text is shown, as text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "&#34;q&#34;" in text and "&#39;a&#39;" in text and "&amp; b" in text
    assert " & b" not in text
    # attributes stay well-formed: every quote inside a value is escaped
    for value in re.findall(r'(?:alt|href|src|id|class)="([^"]*)"', text):
        assert "<" not in value and ">" not in value, value


def test_markdown_cells_are_escaped(hostile_report):
    md = hostile_report.summary.read_text(encoding="utf-8")
    assert "<script" not in md
    assert "&lt;script&gt;" in md
    tables = [block.splitlines() for block in md.split("\n\n") if block.startswith("| ")]
    assert len(tables) >= 3
    for lines in tables:  # each row has as many unescaped separators as the header
        counts = {len(re.findall(r"(?<!\\)\|", ln)) for ln in lines}
        assert len(counts) == 1, lines


def test_state_keeps_hostile_sections_escaped(hostile_report, tmp_path):
    built = rh.add_sections(tmp_path, [])
    text = built.html.read_text(encoding="utf-8")
    assert "<script" not in text and "&lt;script&gt;" in text


def test_markdown_text():
    assert markdown_text("a|b", in_table=True) == "a\\|b"
    assert markdown_text("a|b") == "a|b"
    assert markdown_text("x\ny") == "x y"
    assert markdown_text("<i>") == "&lt;i&gt;"
    assert markdown_text("a\\|b", in_table=True) == "a\\\\\\|b"


def test_table_model():
    t = Table(
        ["run", Cell("x.y", code=True), "v"],
        [[Cell("r", href="runs/r/", strong=True), "1", "2"]],
        left=2,
        notes=["n"],
    )
    assert to_markdown(t).splitlines() == [
        "| run | `x.y` | v |",
        "|:---|:---|---:|",
        "| [**r**](runs/r/) | 1 | 2 |",
        "",
        "n",
    ]
    with pytest.raises(ValueError, match="rows\\[0\\]: 1 cells, expected 2"):
        Table(["a", "b"], [["only one"]])
