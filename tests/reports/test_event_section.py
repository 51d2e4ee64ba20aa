"""The report's section on objects that appear: which runs it holds, the expected
outcome beside the status, the terminal table, and reproduce's success rule."""

from __future__ import annotations

from pathlib import Path

import pytest

from reachpark.reports import html as rh
from reachpark.reports.entries import VARIANT_EVENTS, _variant_of
from reachpark.reports.event_section import (
    event_entries,
    events_as_expected,
    events_section,
    events_text,
)
from reachpark.reports.reproduce import ReproduceResult
from reachpark.studies.reproduction import EVENT_OUTCOMES


def _entry(scenario: str, status: str, variant: str = VARIANT_EVENTS, **metrics):
    base = {
        "stops_for_objects": 1,
        "replans": 1,
        "replans_succeeded": 1,
        "min_clearance_m": 0.412,
        "object_contacts": 0,
        "final_long_m": 0.03,
        "final_lat_m": 0.04,
        "rmse_lat_m": 0.01,
    }
    return rh.ReportEntry(
        name=scenario,
        scenario=scenario,
        variant=variant,
        success=status == "completed",
        status=status,
        metrics={**base, **metrics},
        parameters={"name": scenario, "events": [{"name": "box", "t": 1.0}]}
        if variant
        else {"name": scenario},
        figures={"tracking": f"figures/{scenario}-tracking.png"},
    )


def test_every_built_in_event_scenario_has_a_stated_outcome():
    from reachpark.scenario import event_scenarios

    assert sorted(EVENT_OUTCOMES) == event_scenarios()


def test_section_holds_the_event_runs_with_expected_and_status():
    entries = [
        _entry("7m-bottom", "completed", variant=""),
        _entry("7m-bottom-box", "completed"),
        _entry("7m-bottom-blocked", "completed"),  # built to end blocked: a finding
    ]
    assert [e.scenario for e in event_entries(entries)] == ["7m-bottom-box", "7m-bottom-blocked"]
    sec = events_section(entries)
    assert sec is not None and sec.anchor == "events"
    (table,) = sec.tables
    rows = {r[0]: r for r in table.rows}
    assert set(rows) == {"7m-bottom-box", "7m-bottom-blocked"}
    assert rows["7m-bottom-box"][1] == "completed" and rows["7m-bottom-box"][2].cls == "ok"
    assert rows["7m-bottom-blocked"][1] == "blocked" and rows["7m-bottom-blocked"][2].cls == "fail"
    assert "0.412" in rows["7m-bottom-box"]  # min clearance
    assert "0.05" in rows["7m-bottom-box"]  # final position error: hypot(0.03, 0.04)
    assert [f.src for f in sec.figures] == [
        "figures/7m-bottom-box-tracking.png",
        "figures/7m-bottom-blocked-tracking.png",
    ]


def test_no_event_runs_no_section_no_text():
    entries = [_entry("7m-bottom", "completed", variant="")]
    assert events_section(entries) is None
    assert events_text(entries) == ""
    assert events_as_expected(entries)


@pytest.mark.parametrize(
    ("status", "contacts", "expected"),
    [("blocked", 0, True), ("completed", 0, False), ("blocked", 2, False), ("collision", 0, False)],
)
def test_success_rule_of_the_blocked_scenario(status, contacts, expected):
    entries = [
        _entry("7m-bottom", "completed", variant=""),
        _entry("7m-bottom-blocked", status, object_contacts=contacts),
    ]
    assert events_as_expected(entries) is expected
    res = ReproduceResult(
        Path("."), Path("i"), Path("s"), Path("m"), entries=entries, table=[], wall_s=0.0
    )
    assert res.success is expected


def test_terminal_text_lists_each_event_run():
    text = events_text([_entry("7m-bottom-pedestrian", "completed"), _entry("own", "blocked")])
    lines = text.splitlines()
    assert lines[0].startswith("objects that appear")
    assert lines[1].split()[:3] == ["7m-bottom-pedestrian", "completed", "completed"]
    assert lines[2].split()[:3] == ["own", "–", "blocked"]  # no stated outcome


def test_runs_read_from_files_with_events_are_event_runs():
    assert _variant_of({"events": [{"t": 1.0}]}) == VARIANT_EVENTS
    assert _variant_of({"events": []}) == ""


def test_report_of_event_runs_has_the_section(tmp_path):
    entries = [_entry("7m-bottom", "completed", variant=""), _entry("7m-bottom-box", "completed")]
    built = rh.build_report(entries, tmp_path)
    html = Path(built.html).read_text(encoding="utf-8")
    assert 'id="events"' in html and "Objects that appear" in html
    assert "built to end" in html
