import json

import numpy as np
import pytest
from shapely.geometry import box

from reachpark.cli.main import main
from reachpark.planning.direct import DirectPlanner, plan_direct, plan_metrics, steering_smoothness
from reachpark.planning.verify import verify_path


@pytest.mark.parametrize("name", ["7m-free", "6m-top"])
def test_direct_plans_are_verified_plans(planners, name):
    pl = planners[name]
    p = plan_direct(pl.scenario)
    assert p.success, p.message
    assert p.method == "direct" and p.intermediate is None and p.reachable_set is None
    assert set(p.stage.tolist()) == {"global"} and p.local_start is None
    assert p.verification.ok and p.gear_shifts == p.path.n_direction_changes
    assert np.allclose(p.path.end, 0.0, atol=1e-9)
    v = verify_path(p.path, pl.lot, pl.vehicle, step=0.02, eps_xy=1e-6, eps_psi=1e-6)
    assert v.ok, v.failures
    d = p.to_dict()
    assert d["method"] == "direct" and d["intermediate"] is None
    assert d["body_model"] == pl.scenario.planner.hybrid_astar.body


def test_metrics_compare_both_methods(planners):
    pl = planners["7m-bottom"]
    ours, direct = pl.plan(), plan_direct(pl.scenario)
    mo, md = plan_metrics(ours), plan_metrics(direct)
    keys = {"method", "success", "plan_time_s", "planning_time_s", "gear_shifts"}
    keys |= {"path_length_m", "max_dkappa_ds", "kappa_jumps", "max_abs_kappa"}
    assert keys <= set(mo) and keys <= set(md)
    assert mo["method"] == "reachable" and md["method"] == "direct"
    # Hybrid A*'s final approach has curvature steps, the clothoid stage has none (its
    # first sample is the joint with the global stage, which keeps that stage's kappa)
    local = ours.path[slice(ours.local_start + 1, None)]
    assert steering_smoothness(local)["kappa_jumps"] == 0
    # the raw direct plan (smoother off) has Hybrid A*'s curvature steps ...
    raw = plan_direct(pl.scenario.with_overrides({"planner.smoother.enabled": False}))
    mr = plan_metrics(raw)
    assert "smoother" not in raw.stats
    assert (
        mr["kappa_jumps"] >= 1 and mr["max_dkappa_ds"] > steering_smoothness(local)["max_dkappa_ds"]
    )
    # ... which the smoother removes, as for the reachable method's global stage
    assert direct.stats["smoother"]["status"] == "smoothed"
    assert md["kappa_jumps"] == 0 and md["max_dkappa_ds"] < mr["max_dkappa_ds"]
    assert direct.timing_s["smoothing"] > 0.0


def test_smoothed_direct_plan_verifies_and_keeps_its_end_poses(planners):
    pl = planners["6m-bottom"]
    p = plan_direct(pl.scenario)
    raw = plan_direct(pl.scenario.with_overrides({"planner.smoother.enabled": False}))
    assert p.success and p.stats["smoother"]["status"] in ("smoothed", "partial")
    assert np.allclose(p.path.start, raw.path.start, atol=1e-9)
    assert np.allclose(p.path.end, raw.path.end, atol=1e-6)
    assert p.gear_shifts == raw.gear_shifts
    v = verify_path(p.path, pl.lot, pl.vehicle, step=0.02, eps_xy=1e-3, eps_psi=1e-3)
    assert v.ok, v.failures
    veh = pl.vehicle
    for seg, info in zip(p.path.segments(), p.stats["smoother"]["segments"], strict=True):
        if info["used"] == "smoothed":
            assert np.abs(np.diff(seg.steering(veh.wheelbase))).max() < 0.2


def test_direct_failures_have_reasons(planners):
    import dataclasses

    pl = planners["7m-free"]
    dp = DirectPlanner(pl.scenario)
    p = dp.plan(np.array([2.0, 2.9, 0.0]))
    assert not p.success and p.status == "start_in_collision" and p.path is None
    blocked = dataclasses.replace(
        dp.lot, restricted_areas=(*dp.lot.restricted_areas, box(1.0, -0.2, 1.5, 0.2))
    )
    dp.lot = blocked
    p = dp.plan()
    assert not p.success and p.status == "goal_in_collision"
    dp2 = DirectPlanner(pl.scenario, max_expansions=5)
    p = dp2.plan()
    assert not p.success and p.status == "no_path" and "expansion limit of 5" in p.message
    assert p.stats["hybrid_astar"][0]["status"] == "expansion_limit"
    dp3 = DirectPlanner(pl.scenario, wall_time_limit_s=1e-9)
    p = dp3.plan()
    assert not p.success and p.status == "time_limit" and "wall_time_limit_s" in p.message
    with pytest.warns(FutureWarning, match="time_limit_s"):
        dp4 = DirectPlanner(pl.scenario, time_limit_s=2.0)
    assert dp4.config.wall_time_limit_s == 2.0


def test_direct_budget_is_counted_work(planners):
    scen = planners["7m-free"].scenario
    cfg = scen.planner.hybrid_astar
    dp = DirectPlanner(scen)
    assert dp.config.wall_time_limit_s is None
    assert dp.config.max_expansions == cfg.max_expansions


def test_cli_method_direct(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(tmp_path / "cache"))
    f = tmp_path / "plan.json"
    code = main(["plan", "7m-free", "--method", "direct", "--out", str(f)])
    out, _ = capsys.readouterr()
    assert code == 0, out
    doc = json.loads(f.read_text())
    assert doc["method"] == "direct" and doc["frame"] == "parking" and doc["success"]
    assert "direct Hybrid A*" in out


def test_cli_simulate_direct_world_frame(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(tmp_path / "cache"))
    out_dir = tmp_path / "run"
    argv = ["simulate", "--tpcap", "perp-basic", "--direct", "--out", str(out_dir)]
    code = main([*argv, "--no-figures"])
    out, _ = capsys.readouterr()
    assert code in (0, 1), out
    doc = json.loads((out_dir / "plan.json").read_text())
    assert doc["frame"] == "world" and doc["method"] == "direct"
    assert (out_dir / "trajectory.csv").is_file() or "planning failed" in out
    if (out_dir / "trajectory.csv").is_file():
        from reachpark.io import read_run_dir
        from reachpark.tpcap import load_tpcap

        run = read_run_dir(out_dir)
        tf = load_tpcap("perp-basic").world_transform
        end = np.array([run.trajectory["x"][-1], run.trajectory["y"][-1]])
        assert np.hypot(*(tf.points_to_parking(end))) < 0.1  # parked, in world coordinates


@pytest.mark.parametrize(
    ("flag", "value", "param"),
    [("--max-expansions", "0", "max_expansions"), ("--time-limit", "-1", "wall_time_limit_s")],
)
def test_cli_direct_budget_errors(capsys, tmp_path, monkeypatch, flag, value, param):
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(tmp_path / "cache"))
    code = main(["plan", "7m-free", "--method", "direct", flag, value])
    _, err = capsys.readouterr()
    assert code != 0
    assert param in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cli_direct_expansion_budget(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(tmp_path / "cache"))
    code = main(["plan", "7m-free", "--method", "direct", "--max-expansions", "3"])
    out, _ = capsys.readouterr()
    assert code != 0 and "expansion limit of 3" in out
