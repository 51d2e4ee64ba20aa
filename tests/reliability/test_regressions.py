"""Regression tests of issue 14: data loss, wrong results and leftovers, one by one."""

from __future__ import annotations

import csv
import json
import os
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from reliability_helpers import snapshot, study_file

import reachpark
from reachpark.errors import ConfigError, OutputError
from reachpark.io import atomic_path, output_lock, read_run_dir, write_plan_json
from reachpark.planning.cache import cache_path, load_cached, store_cached
from reachpark.studies import load_study, read_results, run_sweep, run_tuning

_COARSE_OV = {
    "planner.reachable.resolution_x": 0.3,
    "planner.reachable.resolution_y": 0.3,
    "planner.reachable.resolution_psi_deg": 3,
}


@dataclass
class _Result:
    success: bool = True
    status: str = "completed"
    message: str = "fake run"
    metrics: dict[str, Any] = field(default_factory=dict)


class Fake:
    """A fast, deterministic ``simulate`` (in-process sweeps and tuning)."""

    def __init__(self, interrupt_at: int | None = None):
        self.calls = 0
        self.interrupt_at = interrupt_at

    def __call__(self, scenario, *, seed=None, **kw):
        self.calls += 1
        if self.interrupt_at is not None and self.calls == self.interrupt_at:
            raise KeyboardInterrupt
        m = scenario.controller.mpc
        return _Result(metrics={"rmse_lat_m": 1.0 / m.q_lat + 0.001 * seed, "rmse_psi_rad": 0.0})


@pytest.fixture
def fake(monkeypatch):
    f = Fake()
    monkeypatch.setattr("reachpark.simulation.run.simulate", f)
    return f


SWEEP = """
scenarios = ["7m-free"]
seeds = 4
"""
TUNE_A = """
name = "tune-mpc"
scenarios = ["7m-free"]
seeds = 1
[tune]
sampler = "random"
[tune.parameters]
"controller.mpc.q_lat" = {low = 1.0, high = 50.0}
"""


# ------------------------------------------------------------------ 1, 2: sweeps
def test_sweep_refuses_a_foreign_csv_and_never_touches_it(tmp_path, fake, cli):
    study = study_file(tmp_path / "s.toml", SWEEP)
    out = tmp_path / "trajectory.csv"
    out.write_text("t,x,y\n1,2,3\n4,5", encoding="utf-8")  # no newline at the end either
    before = out.read_bytes()
    code, _, err = cli("sweep", study, "--workers", "0", "--out", out)
    assert code == 2 and "not a results file" in err
    assert out.read_bytes() == before and fake.calls == 0


def test_sweep_refuses_a_second_writer(tmp_path, fake, cli):
    study = study_file(tmp_path / "s.toml", SWEEP)
    out = tmp_path / "r.csv"
    with output_lock(out):
        code, _, err = cli("sweep", study, "--workers", "0", "--out", out)
    assert code == 2 and "another process" in err and not out.exists()
    assert fake.calls == 0
    code, _, _ = cli("sweep", study, "--workers", "0", "--out", out)
    assert code == 0 and len(read_results(out)) == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "s.toml"]  # no lock left


def test_resume_deduplicates_by_run_key(tmp_path, fake):
    study = load_study(study_file(tmp_path / "s.toml", SWEEP))
    out = tmp_path / "r.csv"
    run_sweep(study, out=out, progress=False)
    lines = out.read_text(encoding="utf-8").splitlines()
    out.write_text("\n".join([*lines, lines[1], lines[2], lines[1]]) + "\n", encoding="utf-8")
    res = run_sweep(study, out=out, progress=False)
    keys = [r["run_key"] for r in read_results(out)]
    assert len(keys) == len(set(keys)) == 4 and res.stats["n_new"] == 0


def test_sweep_results_of_another_study_are_refused(tmp_path, fake):
    a = load_study(study_file(tmp_path / "a.toml", SWEEP))
    b = load_study(study_file(tmp_path / "b.toml", SWEEP.replace("7m-free", "6m-free")))
    out = tmp_path / "r.csv"
    run_sweep(a, out=out, progress=False)
    before = out.read_bytes()
    with pytest.raises(OutputError, match="no runs of study 'b'"):
        run_sweep(b, out=out, progress=False)
    assert out.read_bytes() == before


def test_failed_results_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    from reachpark.studies import write_results

    def boom(self, rows):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(csv.DictWriter, "writerows", boom)
    with pytest.raises(OSError):
        write_results([{"run_key": "a", "x": 1}], tmp_path / "dir.csv")
    assert list(tmp_path.iterdir()) == []


def test_huge_grid_is_refused_before_building_it(tmp_path):
    body = 'scenarios = ["7m-free"]\n[parameters]\n' + "".join(
        f'"controller.mpc.{k}" = {{low = 1.0, high = 2.0, num = 10000}}\n'
        for k in ("q_lat", "q_psi", "q_steer", "r_rate")
    )
    study = load_study(study_file(tmp_path / "h.toml", body))
    assert study.n_runs == 10**16
    with pytest.raises(ConfigError, match=r"1e\+16 runs.*CPU hours"):
        run_sweep(study, progress=False)


# --------------------------------------------------------------- 3, 4: the cache
def _coarse(name: str = "7m-free"):
    return reachpark.load_scenario(name, _COARSE_OV)


@pytest.fixture(scope="module")
def coarse_set():
    return reachpark.Planner(_coarse()).reachable_set


def test_concurrent_writers_of_one_key_leave_one_good_file(tmp_path, coarse_set):
    threads = [threading.Thread(target=store_cached, args=(tmp_path, coarse_set)) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [p.name for p in tmp_path.iterdir()] == [f"{coarse_set.key}.npz"]
    assert load_cached(tmp_path, coarse_set.key).n_collision_free == coarse_set.n_collision_free


def _cut_axis(path: Path) -> None:
    with np.load(path) as f:
        data = {k: f[k] for k in f.files}
    data["x"] = data["x"][:-1]
    np.savez_compressed(path, **data)


@pytest.mark.parametrize(
    "damage",
    [
        lambda p: os.truncate(p, p.stat().st_size // 2),
        lambda p: os.truncate(p, 0),
        lambda p: p.write_bytes(b"garbage" * 100),
        _cut_axis,
    ],
    ids=["truncated", "empty", "garbage", "cut-axis"],
)
def test_damaged_cache_file_is_removed_and_recomputed(tmp_path, coarse_set, damage, caplog):
    path = store_cached(tmp_path, coarse_set)
    damage(path)
    planner = reachpark.Planner(_coarse(), cache_dir=tmp_path)
    rs = planner.reachable_set
    assert planner.rs_source == "computed" and rs.n_collision_free == coarse_set.n_collision_free
    assert "cannot be read" in caplog.text
    assert load_cached(tmp_path, coarse_set.key) is not None  # rewritten, readable


def test_damaged_cache_does_not_break_the_cli(tmp_path, coarse_set, cli, monkeypatch):
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(tmp_path))
    path = store_cached(tmp_path, coarse_set)
    os.truncate(path, path.stat().st_size // 2)
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "[planner.reachable]\nresolution_x = 0.3\nresolution_y = 0.3\nresolution_psi_deg = 3\n",
        encoding="utf-8",
    )
    code, out, err = cli("plan", "7m-free", "--config", cfg)
    assert code == 0 and "Traceback" not in err and "(computed)" in out


def test_unwritable_cache_runs_without_it(tmp_path, caplog):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory", encoding="utf-8")
    planner = reachpark.Planner(_coarse(), cache_dir=blocker / "cache")
    assert planner.reachable_set.n_collision_free > 0
    assert "running without the cache" in caplog.text
    assert not cache_path(blocker / "cache", planner.key).exists()


# ---------------------------------------------------------- 5: run directories
def test_reused_run_directory_holds_one_run(tmp_path, cli):
    run = tmp_path / "R"
    assert cli("simulate", "7m-free", "--seed", "1", "--out", run)[0] == 0
    assert (run / "trajectory.csv").is_file() and (run / "tracking.png").is_file()
    code, _, _ = cli(
        "simulate", "7m-free", "--direct", "--time-limit", "0.0001", "--out", run, "--no-figures"
    )
    assert code == 1
    assert sorted(p.name for p in run.iterdir()) == ["metrics.json", "plan.json"]
    rec = read_run_dir(run)
    assert rec.metrics["success"] is False and rec.trajectory == {}
    assert rec.metrics["status"] in ("no_path", "time_limit")
    assert [p.name for p in tmp_path.iterdir()] == ["R"]  # no temporary directory left


def test_report_refuses_files_of_different_runs(tmp_path, cli):
    a, b = tmp_path / "a", tmp_path / "b"
    for d, seed in ((a, "1"), (b, "2")):
        assert cli("simulate", "7m-free", "--seed", seed, "--out", d, "--no-figures")[0] == 0
    (a / "trajectory.csv").write_bytes((b / "trajectory.csv").read_bytes())
    code, _, err = cli("report", a, "--out", tmp_path / "rep")
    assert code == 2 and "comes from another run" in err
    assert not (tmp_path / "rep").exists()


def test_failed_report_leaves_no_directory(tmp_path, cli, monkeypatch):
    run = tmp_path / "R"
    assert cli("simulate", "7m-free", "--out", run, "--no-figures")[0] == 0

    def boom(records, out, **k):  # the disk fills half-way through the report
        Path(out).mkdir(exist_ok=True)
        (Path(out) / "index.html").write_text("<html>half", encoding="utf-8")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("reachpark.cli.report.build_report", boom)  # as the command calls it
    code, _, err = cli("report", run, "--out", tmp_path / "rep")
    assert code == 2 and "No space left" in err and not (tmp_path / "rep").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R"]  # no temporary left


# ---------------------------------------------------------------------- 6, 15: tune
def test_tune_refuses_a_study_of_another_definition(tmp_path, fake, cli):
    a = study_file(tmp_path / "a.toml", TUNE_A)
    b = study_file(tmp_path / "b.toml", TUNE_A.replace("q_lat", "q_psi"))
    url = f"sqlite:///{tmp_path / 'x.db'}"
    base = ("--trials", "2", "--workers", "0", "--no-progress", "--storage", url)
    assert cli("tune", a, *base, "--study-name", "tune-mpc")[0] == 0
    code, out, err = cli("tune", b, *base, "--study-name", "tune-mpc")
    assert code == 2 and "created from another study definition" in err and not out
    a.write_text(a.read_text().replace("high = 50.0", "high = 60.0"), encoding="utf-8")
    assert cli("tune", a, *base)[0] == 2  # an edited search space is another study too
    code, out, _ = cli("tune", b, *base, "--study-name", "tune-mpc", "--force-new")
    assert code == 0 and "controller.mpc.q_psi" in out and "q_lat" not in out


def test_tune_interrupted_keeps_the_best_so_far(tmp_path, monkeypatch, cli):
    monkeypatch.setattr("reachpark.simulation.run.simulate", Fake(interrupt_at=3))
    study = study_file(tmp_path / "t.toml", TUNE_A)
    best = tmp_path / "best.toml"
    code, _, err = cli(
        "tune", study, "--trials", "5", "--workers", "0", "--no-progress", "--out", best
    )
    assert code == 130 and "Traceback" not in err and "interrupted" in err
    assert "q_lat" in best.read_text()
    import optuna

    st = optuna.load_study(study_name="tune-mpc", storage=f"sqlite:///{tmp_path / 't.optuna.db'}")
    states = [t.state.name for t in st.trials]
    assert states == ["COMPLETE", "COMPLETE", "PRUNED"]


def test_trial_of_a_killed_run_is_marked_failed(tmp_path, fake):
    import socket

    import optuna

    study = load_study(study_file(tmp_path / "t.toml", TUNE_A))
    url = f"sqlite:///{tmp_path / 'x.db'}"
    run_tuning(study, 1, storage=url, progress=False)
    st = optuna.load_study(study_name="tune-mpc", storage=url)
    orphan = st.ask()
    orphan.set_user_attr("host", socket.gethostname())
    orphan.set_user_attr("pid", 2**22 + 12345)  # beyond pid_max: no such process
    res = run_tuning(study, 1, storage=url, progress=False)
    states = {t["number"]: t["state"] for t in res.trials}
    assert states[orphan.number] == "FAIL" and res.n_trials == 3
    assert sum(s == "RUNNING" for s in states.values()) == 0


def test_trial_killed_before_its_owner_was_recorded_is_failed_only_when_no_run_owns_it(
    tmp_path, fake
):
    """A run killed between Optuna's ask and the objective's first line leaves a RUNNING
    trial with no host / pid (found by tests/reliability/test_kill.py). The next run
    fails it when every open run recorded on the study is gone, and leaves it alone
    while a run that may own it is alive."""
    import os
    import socket

    import optuna

    host = socket.gethostname()
    study = load_study(study_file(tmp_path / "t.toml", TUNE_A))
    url = f"sqlite:///{tmp_path / 'x.db'}"
    run_tuning(study, 1, storage=url, progress=False)
    st = optuna.load_study(study_name="tune-mpc", storage=url)
    # the finished run closed its session record
    assert st.user_attrs[f"session {host} {os.getpid()}"] is None
    bare = st.ask()
    st.set_user_attr("session other-host 1", 0.0)  # a live run on another machine
    res = run_tuning(study, 1, storage=url, progress=False)
    assert {t["number"]: t["state"] for t in res.trials}[bare.number] == "RUNNING"
    st.set_user_attr("session other-host 1", None)  # it ended
    st.set_user_attr(f"session {host} {2**22 + 12345}", 0.0)  # killed here: no such pid
    res = run_tuning(study, 1, storage=url, progress=False)
    states = {t["number"]: t["state"] for t in res.trials}
    assert states[bare.number] == "FAIL"
    assert sum(s == "RUNNING" for s in states.values()) == 0


# ------------------------------------------------------------ 12, 14, 16: messages
def test_plot_without_suffix_says_what_it_wrote(tmp_path, cli):
    code, out, _ = cli("plan", "7m-free", "--plot", tmp_path / "name")
    assert code == 0 and f"wrote {tmp_path / 'name.png'}" in out
    assert [p.name for p in tmp_path.iterdir()] == ["name.png"]


def test_goal_inside_an_obstacle_names_the_cause(tmp_path, cli):
    from importlib import resources

    f = resources.files("reachpark").joinpath("cases", "perp-skewed.csv").read_text().split(",")
    gx, gy = float(f[3]), float(f[4])
    f[23:31] = [
        f"{v:.6f}"
        for v in (gx - 0.5, gy - 0.5, gx + 0.5, gy - 0.5, gx + 0.5, gy + 0.5, gx - 0.5, gy + 0.5)
    ]
    case = tmp_path / "goal.csv"
    case.write_text(",".join(f), encoding="utf-8")
    for cmd in ("plan", "simulate"):
        code, _, err = cli(cmd, "--tpcap", case)
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert "goal pose" in err and "collides with an obstacle" in err and "S_cfr" not in err


def test_plan_out_directory_leaves_nothing(tmp_path, cli):
    d = tmp_path / "DIR"
    d.mkdir()
    before = snapshot(tmp_path)
    code, _, err = cli("plan", "7m-free", "--out", d)
    assert code == 2 and "is a directory" in err and snapshot(tmp_path) == before


def test_atomic_path_cleans_up_on_failure(tmp_path):
    target = tmp_path / "a.json"
    target.write_text("old", encoding="utf-8")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half", encoding="utf-8")
        raise RuntimeError
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_plan_json_heading_is_unwrapped(tmp_path):
    psi = [3.0, 3.1, -3.1, -3.0]  # a 2 pi jump between samples 1 and 2

    class P:
        def to_dict(self):
            return {"path": {"psi": psi, "x": [0, 1, 2, 3]}}

    write_plan_json(P(), tmp_path / "p.json")
    out = json.loads((tmp_path / "p.json").read_text())["path"]["psi"]
    assert np.max(np.abs(np.diff(out))) < 0.3 and out[0] == 3.0


def test_written_plans_never_jump_by_two_pi(tmp_path, cli):
    for start in ("8,2,0", "8,-3,180", "8.5,3,-90"):
        f = tmp_path / "p.json"
        if cli("plan", "7m-free", "--start", start, "--out", f)[0] == 0:
            psi = np.asarray(json.loads(f.read_text())["path"]["psi"])
            assert np.max(np.abs(np.diff(psi))) < 1.0


def test_start_at_the_goal_is_already_parked():
    plan = reachpark.plan(_coarse(), start=(0.0, 0.0, 0.0))
    assert plan.success and (plan.path is None or plan.path.length < 0.1)
    assert "already" in plan.message
