"""``metrics.csv``: one column per name, labels first, full precision."""

from __future__ import annotations

import csv

from reachpark.reports.entries import ReportEntry
from reachpark.reports.files import write_metrics_csv


def _rows(path):
    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.reader(f))


def test_each_column_once_and_the_run_label_wins(tmp_path):
    params = {"controller": {"type": "mpc", "estimator": "ekf"}, "disturbance": {"name": "mild"}}
    entries = [
        ReportEntry(
            "a",
            "7m-bottom",
            success=True,
            status="completed",
            parameters=params,
            metrics={"controller": "my-law", "rmse_lat_m": 0.1 + 0.2, "status": "ignored"},
            method="reachable",
        ),
        ReportEntry("b", "7m-top", parameters=params, metrics={"rmse_lat_m": float("nan")}),
    ]
    head, a, b = _rows(write_metrics_csv(entries, tmp_path / "metrics.csv"))
    assert len(head) == len(set(head)), head
    assert head[:10] == [
        "run",
        "scenario",
        "variant",
        "controller",
        "estimator",
        "disturbance_profile",
        "method",
        "fallback",
        "success",
        "status",
    ]
    col = dict(zip(head, a, strict=True))
    assert col["controller"] == "my-law"  # the label of simulate(controller=obj)
    assert col["status"] == "completed"
    assert float(col["rmse_lat_m"]) == 0.1 + 0.2  # round-trips
    colb = dict(zip(head, b, strict=True))
    assert colb["controller"] == "mpc" and colb["rmse_lat_m"] == ""
