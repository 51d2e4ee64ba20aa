"""Sweeps: rows, failures as rows, resume, Parquet journal, executors agree."""

from __future__ import annotations

import csv
import math
from concurrent.futures import ProcessPoolExecutor

import pytest
from study_helpers import FakeSimulate, write_study

from reachpark.simulation.run import METRIC_KEYS
from reachpark.studies import load_study, read_results, run_sweep
from reachpark.studies.sweep import HEAD_COLUMNS, STATUS_COLUMNS

FAKE = """
name = "fake"
scenarios = ["7m-bottom", "6m-bottom"]
seeds = 3
[parameters]
"controller.mpc.horizon" = [10, 20]
"vehicle.max_steer_rate" = [0.4, 0.5]
"""


def test_rows_one_per_run(tmp_path, fake_simulate):
    st = load_study(write_study(tmp_path, FAKE))
    res = run_sweep(st, progress=False)
    assert res.success and res.status == "completed"
    assert len(res.rows) == st.n_runs == 2 * 4 * 3 == len(fake_simulate.calls)
    assert len({r["run_key"] for r in res.rows}) == st.n_runs
    for c in (*HEAD_COLUMNS, *st.parameter_names, *STATUS_COLUMNS, "rmse_lat_m", "run_wall_s"):
        assert c in res.columns
    r = next(r for r in res.rows if r["scenario"] == "6m-bottom" and r["seed"] == 2)
    assert r["rmse_lat_m"] == pytest.approx(0.01 * r["controller.mpc.horizon"] + 0.002)
    # run keys depend on the configuration and the seed only
    assert [r["run_key"] for r in run_sweep(st, progress=False).rows] == [
        r["run_key"] for r in res.rows
    ]


def test_failures_are_rows_and_the_sweep_goes_on(tmp_path, monkeypatch):
    fake = FakeSimulate(fail_seed=1)
    monkeypatch.setattr("reachpark.simulation.run.simulate", fake)
    text = FAKE.replace("[10, 20]", "[1, 10]")  # horizon 1 fails validation at run time
    st = load_study(write_study(tmp_path, text))
    res = run_sweep(st, progress=False, out=tmp_path / "r.csv")
    assert not res.success and res.status == "completed_with_errors"
    by = {(r["scenario"], r["point"], r["seed"]): r for r in res.rows}
    bad = [r for r in res.rows if r["controller.mpc.horizon"] == 1]
    assert bad and all(r["status"] == "error" for r in bad)
    assert all("horizon" in r["message"] and "= 1" in r["message"] for r in bad)
    boom = by[("7m-bottom", 2, 1)]
    assert boom["status"] == "error" and "boom at seed 1" in boom["message"]
    ok = [r for r in res.rows if r["status"] == "completed"]
    assert len(ok) == 2 * 2 * 2  # horizon 10 x 2 rates x seeds 0, 2 x 2 scenarios
    assert res.stats["n_errors"] == st.n_runs - len(ok)
    assert len(read_results(tmp_path / "r.csv")) == st.n_runs


def test_resume_skips_finished_runs(tmp_path, fake_simulate):
    st = load_study(write_study(tmp_path, FAKE))
    out = tmp_path / "results.csv"
    first = run_sweep(st, out=out, progress=False)
    assert len(fake_simulate.calls) == st.n_runs
    again = run_sweep(st, out=out, progress=False)
    assert len(fake_simulate.calls) == st.n_runs  # nothing re-run
    assert again.stats["n_resumed"] == st.n_runs and again.stats["n_new"] == 0
    assert [r["run_key"] for r in again.rows] == [r["run_key"] for r in first.rows]
    assert again.rows[3]["rmse_lat_m"] == pytest.approx(first.rows[3]["rmse_lat_m"])
    # an interrupted file: 5 complete rows and a line cut short
    lines = out.read_text(encoding="utf-8").splitlines(keepends=True)
    out.write_text("".join(lines[:6]) + lines[6][:20], encoding="utf-8")
    fake_simulate.calls.clear()
    third = run_sweep(st, out=out, progress=False)
    assert len(fake_simulate.calls) == st.n_runs - 5
    assert third.stats["n_resumed"] == 5
    with out.open(newline="") as fh:
        keys = [r["run_key"] for r in csv.DictReader(fh)]
    assert sorted(k for k in keys if len(k) == 16) == sorted(r["run_key"] for r in first.rows)


def test_parquet_journal_survives_an_interruption(tmp_path, monkeypatch):
    pq = pytest.importorskip("pyarrow.parquet")
    st = load_study(write_study(tmp_path, FAKE))
    out = tmp_path / "results.parquet"
    journal = tmp_path / "results.parquet.journal.csv"
    monkeypatch.setattr("reachpark.simulation.run.simulate", FakeSimulate(interrupt_after=7))
    with pytest.raises(KeyboardInterrupt):
        run_sweep(st, out=out, progress=False)
    assert not out.exists() and len(read_results(out)) == 7
    fake = FakeSimulate()
    monkeypatch.setattr("reachpark.simulation.run.simulate", fake)
    res = run_sweep(st, out=out, progress=False)
    assert len(fake.calls) == st.n_runs - 7
    assert out.exists() and not journal.exists()
    table = pq.read_table(out)
    assert table.num_rows == st.n_runs
    assert sorted(table.column("run_key").to_pylist()) == sorted(r["run_key"] for r in res.rows)


def test_retry_errors(tmp_path, monkeypatch):
    monkeypatch.setattr("reachpark.simulation.run.simulate", FakeSimulate(fail_seed=0))
    st = load_study(write_study(tmp_path, FAKE))
    out = tmp_path / "r.csv"
    assert run_sweep(st, out=out, progress=False).stats["n_errors"] == 8
    fake = FakeSimulate()
    monkeypatch.setattr("reachpark.simulation.run.simulate", fake)
    assert run_sweep(st, out=out, progress=False).stats["n_errors"] == 8  # skipped
    res = run_sweep(st, out=out, progress=False, retry_errors=True)
    assert len(fake.calls) == 8 and res.success
    assert len(read_results(out)) == st.n_runs


# ----------------------------------------------------------------- real runs
#: Two real runs (one per horizon), so that each of two pool workers gets one.
REAL = """
name = "tiny"
scenarios = ["6m-bottom"]
seeds = 1
[parameters]
"controller.mpc.horizon" = [15, 25]
"""


_TIMING = ("wall", "cpu", "plan_time", "_ms")


def _comparable(rows):
    """Rows by run key without timing columns (wall and CPU times, solve times)."""
    return {
        r["run_key"]: {k: v for k, v in r.items() if not any(t in k for t in _TIMING)} for r in rows
    }


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        for c in a[k]:
            x, y = a[k][c], b[k].get(c)
            if isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), (k, c)
            else:
                assert x == y, (k, c, x, y)


def test_reachable_set_computed_once_per_lot(tmp_path, monkeypatch):
    from reachpark.planning import pipeline

    calls = []
    real = pipeline.compute_reachable_set_for_lot

    def counting(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(pipeline, "compute_reachable_set_for_lot", counting)
    pipeline.clear_lot_cache()
    st = load_study(write_study(tmp_path, REAL))
    res = run_sweep(st, progress=False)
    assert res.success, res.message
    assert len(calls) == 1
    assert {r["status"] for r in res.rows} == {"completed"}
    assert all(r[m] is not None for r in res.rows for m in METRIC_KEYS)


def test_process_pool_and_dask_cluster_agree(tmp_path):
    distributed = pytest.importorskip("distributed")
    st = load_study(write_study(tmp_path, REAL))
    with ProcessPoolExecutor(max_workers=2) as ex:
        a = run_sweep(st, executor=ex, progress=False, out=tmp_path / "a.csv")
    assert a.success, a.message
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        b = run_sweep(st, executor=client.get_executor(), progress=False)
    assert b.success, b.message
    assert len(a.rows) == len(b.rows) == 2
    _same(_comparable(a.rows), _comparable(b.rows))
    # and the CSV round trip keeps the values
    _same(_comparable(a.rows), _comparable(read_results(tmp_path / "a.csv")))


def test_invalid_lot_is_an_error_row(tmp_path, fake_simulate):
    text = FAKE.replace('"vehicle.max_steer_rate" = [0.4, 0.5]', '"lot.corridor_width" = [-1.0]')
    st = load_study(write_study(tmp_path, text))
    res = run_sweep(st, progress=False)
    assert {r["status"] for r in res.rows} == {"error"}
    assert all("corridor_width" in r["message"] for r in res.rows)
    assert not fake_simulate.calls


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_results_file_rows_in_point_and_seed_order(tmp_path, fake_simulate, suffix):
    """Rows are written as runs finish (any order with workers, a resume appends the
    missing ones last); the finished file holds them in the study's order."""
    import random

    st = load_study(write_study(tmp_path, FAKE))
    out = tmp_path / f"r{suffix}"
    first = run_sweep(st, out=out, progress=False)
    order = [r["run_key"] for r in first.rows]
    assert [r["run_key"] for r in read_results(out)] == order
    if suffix == ".csv":  # finishing order shuffled, and three runs lost
        lines = out.read_text(encoding="utf-8").splitlines(keepends=True)
        body = lines[1:]
        random.Random(7).shuffle(body)
        out.write_text("".join([lines[0], *body[3:]]), encoding="utf-8")
        assert [r["run_key"] for r in read_results(out)] != order
    again = run_sweep(st, out=out, progress=False)
    assert [r["run_key"] for r in again.rows] == order
    rows = read_results(out)
    assert [r["run_key"] for r in rows] == order
    assert [(r["scenario"], int(r["point"]), int(r["seed"])) for r in rows] == sorted(
        [(r["scenario"], int(r["point"]), int(r["seed"])) for r in rows],
        key=lambda k: (st.scenario_labels.index(k[0]), k[1], k[2]),
    )
