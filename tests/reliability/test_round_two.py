"""Regression tests of issue 23 (reliability, round two), one class of defect per group:
a plan tracked in another scenario, numbers written with fewer digits than they have,
names that leave their directory or collide, damaged run files read as good ones,
command-line values read as options, files of a run directory that were not its own."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reachpark
from reachpark.cli.main import build_parser
from reachpark.errors import ConfigError, ReachparkError
from reachpark.io import check_metrics, check_run_dir_target, number_text, read_run_dir, safe_name
from reachpark.limits import MAX_WORLD_COORDINATE_M, check_world_coordinates
from reachpark.scenario import load_scenario
from reachpark.simulation.disturbance import DisturbanceConfig
from reachpark.tpcap import load_tpcap

_COARSE = {
    "planner.reachable.resolution_x": 0.3,
    "planner.reachable.resolution_y": 0.3,
    "planner.reachable.resolution_psi_deg": 3,
}
_FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------- a plan and its scenario
@pytest.fixture(scope="module")
def free_plan(rs_cache):
    scen = load_scenario("7m-free", _COARSE)
    return reachpark.Planner(scen, cache_dir=rs_cache).plan()


def test_plan_of_another_lot_is_refused(free_plan):
    assert free_plan.success
    top = load_scenario("7m-top", _COARSE)
    with pytest.raises(ConfigError, match=r"plan: planned for the lot of scenario '7m-free'"):
        reachpark.simulate(top, plan=free_plan)


def test_plan_of_another_vehicle_is_refused(free_plan):
    other = load_scenario("7m-free", {**_COARSE, "vehicle.wheelbase": 2.5})
    with pytest.raises(ConfigError, match=r"planned for the vehicle of scenario"):
        reachpark.simulate(other, plan=free_plan)


def test_plan_in_the_world_frame_is_refused(free_plan):
    world = dataclasses.replace(free_plan, frame="world")
    with pytest.raises(ConfigError, match=r"frame = 'world': expected a plan in the parking"):
        reachpark.simulate(load_scenario("7m-free", _COARSE), plan=world)


def test_closed_loop_collision_check_uses_the_run_s_lot(free_plan, monkeypatch):
    """The closed loop checks collisions against the run's own scenario: when that
    scenario's lot is 7m-top's (obstacle zone on the free plan's way), the run is not
    collision free, though the plan's own lot is free."""
    top_lot = load_scenario("7m-top", _COARSE).build_lot()
    free = load_scenario("7m-free", {**_COARSE, "controller.type": "pure_pursuit"})
    ok = reachpark.simulate(free, plan=free_plan, disturbance="none")
    assert ok.success and ok.metrics["collision_free"] is True
    monkeypatch.setattr(reachpark.Scenario, "build_lot", lambda self: top_lot)
    res = reachpark.simulate(free, plan=free_plan, disturbance="none")
    assert res.metrics["collision_free"] is False


# ------------------------------------------------------------- full precision
@given(st.floats(allow_nan=False) | st.integers(-(2**62), 2**62))
@_FAST
def test_number_text_round_trips(v):
    assert float(number_text(v)) == float(v)
    assert number_text(v) == number_text(float(number_text(v))) or isinstance(v, int)


def test_number_text_of_non_finite_values():
    assert [number_text(v) for v in (math.nan, math.inf, -math.inf)] == ["nan", "inf", "-inf"]
    assert math.isnan(float(number_text(np.float64("nan"))))


@given(
    st.floats(-MAX_WORLD_COORDINATE_M, MAX_WORLD_COORDINATE_M),
    st.floats(-MAX_WORLD_COORDINATE_M, MAX_WORLD_COORDINATE_M),
)
@_FAST
def test_world_coordinates_inside_the_limit_keep_millimetres(x, y):
    check_world_coordinates([x, y], "lot")
    assert max(math.ulp(x), math.ulp(y)) < 2.5e-3


@pytest.mark.parametrize("origin", [(1e15, 1e15), (0.0, -2e13), (1e300, 0.0)])
def test_world_lot_beyond_double_precision_centimetres_is_refused(origin):
    base = load_tpcap("perp-basic")
    with pytest.raises(ConfigError, match=r"lot.origin = .*expected at most 1e\+13 m"):
        dataclasses.replace(base.lot, origin=origin)


def test_world_lot_beyond_the_limit_is_refused_on_the_command_line(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("far.toml").write_text("[lot]\norigin = [1e15, 1e15]\n", encoding="utf-8")
    code, _, err = cli("plan", "--tpcap", "perp-basic", "--config", "far.toml", "--out", "p.json")
    assert code == 2
    assert "lot.origin = [1000000000000000.0, 1000000000000000.0]" in err
    assert "at most 1e+13 m" in err
    assert "Traceback" not in err and not Path("p.json").exists()


def _final_error_from_file(run: Path, goal_world: np.ndarray) -> tuple[float, float]:
    """(longitudinal, lateral) offset of the last trajectory row from the goal, in the
    goal's frame, read from the world-frame trajectory file alone."""
    rec = read_run_dir(run)
    x, y = rec.trajectory["x"][-1], rec.trajectory["y"][-1]
    dx, dy = x - goal_world[0], y - goal_world[1]
    c, s = math.cos(goal_world[2]), math.sin(goal_world[2])
    return (c * dx + s * dy, -s * dx + c * dy)


@pytest.mark.slow
@pytest.mark.parametrize("origin", [(500_000.25, 5_000_000.75), (1e9 + 0.25, 1e9 + 0.75)])
def test_utm_coordinates_keep_millimetres_in_the_trajectory_file(cli, tmp_path, origin):
    """A case planned and tracked at UTM-like coordinates and at 1e9 m: the world-frame
    trajectory file ends where the run's own (parking-frame) metrics say, to 1 mm."""
    cfg = tmp_path / "far.toml"
    lines = [f"[lot]\norigin = [{origin[0]!r}, {origin[1]!r}]", "[planner.reachable]"]
    lines += [f"{k.rsplit('.', 1)[1]} = {v}" for k, v in _COARSE.items()]
    cfg.write_text("\n".join(lines) + "\n", encoding="utf-8")
    run = tmp_path / "run"
    argv = ["simulate", "--tpcap", "perp-basic", "--config", cfg, "--out", run]
    code, _, err = cli(*argv, "--no-figures", "--disturbance", "none")
    assert code == 0, err
    rec = read_run_dir(run)
    scen = load_tpcap("perp-basic")
    scen = dataclasses.replace(scen, lot=dataclasses.replace(scen.lot, origin=origin))
    goal = scen.world_transform.poses_to_world(np.zeros(3))
    assert abs(goal[0] - origin[0]) < 100 and abs(goal[1] - origin[1]) < 100
    along, across = _final_error_from_file(run, goal)
    assert along == pytest.approx(rec.metrics["final_long_m"], abs=1e-3)
    assert across == pytest.approx(rec.metrics["final_lat_m"], abs=1e-3)
    assert math.hypot(along, across) < 0.05  # parked, as the metrics say
    # the file holds every bit of the log: x and y are not rounded to 6 digits
    text = (run / "trajectory.csv").read_text(encoding="utf-8").splitlines()
    assert max(len(row.split(",")[1]) for row in text[1:]) > 10


# ---------------------------------------------------- names become file names
@given(st.text(max_size=40))
@settings(max_examples=80, deadline=None)
def test_safe_name_stays_inside_its_directory(text):
    name = safe_name(text)
    assert name and "/" not in name and "\\" not in name and "\0" not in name
    assert name not in (".", "..") and not name.startswith((".", "-"))
    assert len(name) <= 130
    root = Path("/srv/out")
    assert (root / name).parent == root
    assert safe_name(name) == name  # a safe name is kept as it is


@given(st.text(max_size=12), st.text(max_size=12))
@settings(max_examples=80, deadline=None)
def test_safe_name_keeps_distinct_names_distinct(a, b):
    if a != b:
        assert safe_name(a) != safe_name(b)


def test_safe_name_of_the_audit_pair():
    assert safe_name("a/b") != safe_name("a b")
    assert safe_name("7m-bottom") == "7m-bottom"


# ----------------------------------------------------------- damaged run files
def _run_dir(root: Path, metrics: dict) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "plan.json").write_text("{}", encoding="utf-8")
    (root / "metrics.json").write_text(json.dumps(metrics), encoding="utf-8")
    return root


def test_metrics_success_as_a_string_is_refused(tmp_path):
    run = _run_dir(tmp_path / "r", {"format": "reachpark.metrics/1", "success": "no"})
    with pytest.raises(ConfigError, match=r"success = 'no': expected true or false"):
        read_run_dir(run)


def test_report_of_a_run_with_success_no_exits_2(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _run_dir(tmp_path / "r", {"format": "reachpark.metrics/1", "success": "no", "files": {}})
    code, _, err = cli("report", "r", "--out", "rep")
    assert code == 2 and "success = 'no'" in err and "Traceback" not in err
    assert not (tmp_path / "rep").exists()


_JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
    lambda kids: (
        st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=4), kids, max_size=3)
    ),
    max_leaves=6,
)


@given(
    st.dictionaries(
        st.sampled_from(
            ["success", "status", "message", "collision_free", "rmse_lat_m", "files", "format"]
        ),
        _JSON,
        max_size=6,
    )
)
@_FAST
def test_damaged_metrics_are_refused_or_well_typed(doc):
    """Any document: either refused with a ConfigError naming the file, or every key a
    reader relies on has its type."""
    try:
        check_metrics(doc, "m.json")
    except ConfigError as exc:
        assert str(exc).startswith("m.json: ")
        return
    assert doc["format"] == "reachpark.metrics/1"
    assert isinstance(doc["success"], bool)
    for key in ("status", "message"):
        assert doc.get(key) is None or isinstance(doc[key], str)
    assert doc.get("collision_free") is None or isinstance(doc["collision_free"], bool)


def test_listed_file_the_user_changed_is_not_a_run_file(tmp_path):
    """``metrics.json`` lists notes.txt: it is replaced only while it is the file that
    run wrote (its digest); a file the user edited, or a name outside the directory,
    is never removed."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "notes.txt").write_text("mine", encoding="utf-8")
    (tmp_path / "outside.txt").write_text("mine too", encoding="utf-8")
    digest = hashlib.sha256(b"mine").hexdigest()
    files = {"notes.txt": digest, "../outside.txt": digest, "plan.json": "x"}
    _run_dir(run, {"format": "reachpark.metrics/1", "success": True, "files": files})
    assert check_run_dir_target(run) == {"plan.json", "metrics.json", "notes.txt"}
    (run / "notes.txt").write_text("edited", encoding="utf-8")
    assert check_run_dir_target(run) == {"plan.json", "metrics.json"}


# ------------------------------------------------------------ the command line
@pytest.mark.parametrize("value", ["-1,2,40", "-0.5,-2,-90", "-1e1,2,3", "-.5,1,0"])
def test_negative_numbers_are_values(value):
    args = build_parser().parse_args(["plan", "7m-free", "--start", value])
    assert args.start == value
    args = build_parser().parse_args(["rollout", "7m-free", value])
    assert args.pose == value


def test_negative_start_reaches_the_pose_check(cli):
    code, out, err = cli("rollout", "7m-free", "-1,2,40")
    assert "expected one argument" not in err and "Traceback" not in err
    assert code == 1 and "final pose (-1.0000, 2.0000" in out


def test_disturbance_profile_name_is_accepted_in_every_form(tmp_path):
    want = DisturbanceConfig.profile("harsh")
    a = load_scenario("7m-free", {"disturbance": "harsh"})
    b = load_scenario("7m-free", {"disturbance.profile": "harsh"})
    f = tmp_path / "s.toml"
    f.write_text('disturbance = "harsh"\n', encoding="utf-8")
    c = load_scenario(str(f))
    assert a.disturbance == b.disturbance == c.disturbance == want


def test_disturbance_profile_name_in_config_file(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("h.toml").write_text('disturbance = "harsh"\n', encoding="utf-8")
    Path("bad.toml").write_text('disturbance = "storm"\n', encoding="utf-8")
    code, _, err = cli("rollout", "7m-free", "8,2,40", "--config", "h.toml")
    assert code == 0, err
    code, _, err = cli("rollout", "7m-free", "8,2,40", "--config", "bad.toml")
    assert code == 2 and "disturbance.profile = 'storm'" in err


def test_reachpark_error_is_a_builtin_too():
    assert issubclass(ConfigError, ReachparkError) and issubclass(ConfigError, ValueError)


# ------------------------------------------------------------------ preflight
#: (dotted parameter, value, the limit the message names): each one of the audit's
#: hangs and allocations, refused before any work.
PREFLIGHT = [
    ("planner.clothoid.step", 1e-9, "MAX_ROLLOUT_STEPS"),
    ("planner.clothoid.plan_step", 1e-7, "MAX_ROLLOUT_STEPS"),
    ("controller.mpc.horizon", 5000, "MAX_MPC_WORK"),
    ("planner.hybrid_astar.xy_resolution", 1e-4, "of memory"),
    ("planner.hybrid_astar.yaw_resolution", 1e-9, "of memory"),
    ("planner.hybrid_astar.collision_step", 1e-300, "MAX_PATH_SAMPLES"),
    ("planner.hybrid_astar.distance_field_resolution", 1e-6, "of memory"),
    ("planner.reachable.resolution_x", 1e-300, "of memory"),
    ("planner.reachable.resolution_psi_deg", 5e-324, "of memory"),
    ("planner.reachable.df_resolution", 1e-300, "of memory"),
    ("planner.verify_step", 1e-12, "MAX_PATH_SAMPLES"),
    ("plant.ts", 1e-9, "MAX_SIM_STEPS"),
]


def _named(name: str) -> str:
    """The parameter a preflight message names (the reachable set's three steps as
    one ``resolution``)."""
    return name.removesuffix("_x").removesuffix("_psi_deg")


@pytest.mark.parametrize(("name", "value", "limit"), PREFLIGHT, ids=[r[0] for r in PREFLIGHT])
def test_preflight_refuses_before_any_work(cli, tmp_path, monkeypatch, name, value, limit):
    monkeypatch.chdir(tmp_path)
    table, key = name.rsplit(".", 1)
    Path("c.toml").write_text(f"[{table}]\n{key} = {value!r}\n", encoding="utf-8")
    code, _, err = cli("simulate", "7m-free", "--config", "c.toml", "--out", "run")
    assert code == 2, err
    assert err.count("error:") == 1 and "Traceback" not in err
    assert _named(name) in err and limit in err
    assert not Path("run").exists()


@given(
    st.sampled_from([r[0] for r in PREFLIGHT if r[0] != "controller.mpc.horizon"]),
    st.floats(min_value=5e-324, max_value=1e-6),
)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_preflight_of_any_tiny_step_is_a_clear_refusal(name, value):
    """Any tiny step: the scenario loads (or is refused by its own range check), and
    the preflight either passes or refuses with a ConfigError, never int(inf)."""
    from reachpark.limits import preflight

    try:
        scen = load_scenario("7m-free", {name: value})
    except ConfigError:
        return
    try:
        preflight(scen)
    except ConfigError as exc:
        assert _named(name).rsplit(".", 1)[1] in str(exc)


def test_api_plan_and_simulate_run_the_preflight():
    scen = load_scenario("7m-free", {"planner.clothoid.step": 1e-9})
    with pytest.raises(ConfigError, match="MAX_ROLLOUT_STEPS"):
        reachpark.Planner(scen)
    slow = load_scenario("7m-free", {"controller.mpc.horizon": 5000})
    with pytest.raises(ConfigError, match="MAX_MPC_WORK"):
        reachpark.simulate(slow)


# ------------------------------------------------------- damaged report state
@given(
    st.dictionaries(
        st.sampled_from(["format", "title", "intro", "meta", "entries", "sections"]),
        _JSON
        | st.lists(
            st.dictionaries(
                st.sampled_from(
                    [
                        "name",
                        "scenario",
                        "success",
                        "title",
                        "figures",
                        "tables",
                        "subsections",
                        "metrics",
                    ]
                ),
                _JSON,
                max_size=4,
            ),
            max_size=2,
        ),
        max_size=6,
    )
)
@_FAST
def test_damaged_report_state_is_one_clear_error(tmp_path_factory, doc):
    from reachpark.reports.files import read_state

    out = tmp_path_factory.mktemp("rep")
    (out / "report.json").write_text(json.dumps(doc), encoding="utf-8")
    try:
        _state, entries, sections = read_state(out)
    except ConfigError as exc:
        assert "report.json" in str(exc) and "\n" not in str(exc)
        return
    assert all(isinstance(e.name, str) for e in entries)
    assert all(isinstance(s.title, str) for s in sections)


# ------------------------------------------------------------ the environment
def test_numba_threads_zero_is_one_line(tmp_path):
    from reliability_helpers import env
    from reliability_helpers import reachpark as proc

    for bad in ("0", "-2", "many"):
        p = proc("rollout", "7m-free", "8,2,40", cwd=tmp_path, env=env(NUMBA_NUM_THREADS=bad))
        _, err = p.communicate(timeout=600)
        assert p.returncode == 2, err
        assert err.strip().splitlines() == [
            f"reachpark: error: NUMBA_NUM_THREADS = {bad!r}: expected an integer >= 1 (or unset it)"
        ]


@pytest.mark.parametrize(
    "extra",
    [
        {"LC_ALL": "C", "LANG": "C", "PYTHONIOENCODING": "ascii"},
        {"PYTHONIOENCODING": "latin-1", "LC_ALL": "POSIX"},
        {"NUMBA_CACHE_DIR": "/proc/no-such-dir", "HOME": "/proc/no-such-home"},
    ],
    ids=["ascii", "latin-1", "unwritable-homes"],
)
def test_environment_variations_never_trace_back(tmp_path, extra):
    from reliability_helpers import env
    from reliability_helpers import reachpark as proc

    p = proc("scenarios", cwd=tmp_path, env=env(**extra))
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0 and "Traceback" not in err, err
    assert "7m-free" in out
    p = proc("rollout", "7m-free", "8,2,40", "--out", "r.json", cwd=tmp_path, env=env(**extra))
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0 and "Traceback" not in err, err
    assert json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))["success"] is True


def test_custom_controller_returning_nan_is_a_failed_run(free_plan):
    from reachpark.control.lateral import LateralCommand
    from reachpark.control.registry import register_controller, unregister_controller

    class NaNSteer:
        def __init__(self, vehicle, config):
            self.dt, self.horizon = config.mpc.dt, 0

        def reset(self):
            pass

        def command(self, request):
            return LateralCommand(steer=float("nan"), source="nan")

    register_controller("nan_steer", NaNSteer)
    try:
        scen = load_scenario("7m-free", {**_COARSE, "controller.type": "nan_steer"})
        res = reachpark.simulate(scen, plan=free_plan, disturbance="none")
    finally:
        unregister_controller("nan_steer")
    assert not res.success and res.status == "controller_failed"
    assert "NaNSteer returned steering nan" in res.message


# ------------------------------------------------------------- size limits
def test_inputs_are_read_with_a_size_limit(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("reachpark.limits.MAX_INPUT_BYTES", 100)
    Path("big.toml").write_text("# padding\n" * 20, encoding="utf-8")
    code, _, err = cli("plan", "7m-free", "--config", "big.toml")
    assert code == 2 and "larger than the limit reachpark.limits.MAX_INPUT_BYTES" in err


def test_a_fifo_is_refused_without_blocking(cli, tmp_path, monkeypatch):
    import os

    monkeypatch.chdir(tmp_path)
    os.mkfifo("pipe.toml")
    code, _, err = cli("plan", "7m-free", "--config", "pipe.toml")
    assert code == 2 and "pipe.toml: not a regular file (a FIFO)" in err


# ------------------------------------------------- output directories: no mixing
def test_report_into_a_directory_being_written_is_refused(cli, tmp_path, monkeypatch):
    from reachpark.io import output_lock

    monkeypatch.chdir(tmp_path)
    _run_dir(tmp_path / "r", {"format": "reachpark.metrics/1", "success": True})
    with output_lock(Path(tmp_path / "rep").resolve()):
        code, _, err = cli("report", "r", "--out", "rep")
    assert code == 2 and "another process" in err and not (tmp_path / "rep").exists()


def test_fresh_directory_keeps_what_it_did_not_write(tmp_path, monkeypatch):
    """An existing report directory: the new files replace theirs, everything else
    (inputs, the user's files and folders) is still there; a failed writer leaves the
    old directory as it was."""
    from reachpark.io import fresh_directory

    rep = tmp_path / "rep"
    (rep / "figures").mkdir(parents=True)
    (rep / "runs" / "a").mkdir(parents=True)
    for name, text in {
        "report.json": "old",
        "index.html": "old",
        "robustness.csv": "input",
        "figures/mine.png": "user",
        "figures/7m-free-plan.png": "old",
        "runs/a/plan.json": "user run",
    }.items():
        (rep / name).write_text(text, encoding="utf-8")
    before = {p.relative_to(rep): p.read_text() for p in rep.rglob("*") if p.is_file()}
    with pytest.raises(RuntimeError), fresh_directory(rep, marker="report.json", what="r") as t:
        (t / "index.html").write_text("half", encoding="utf-8")
        raise RuntimeError("the writer failed")
    after = {p.relative_to(rep): p.read_text() for p in rep.rglob("*") if p.is_file()}
    assert after == before
    monkeypatch.chdir(rep)  # also when the output is the working directory
    with fresh_directory(".", marker="report.json", what="r") as t:
        for name in ("report.json", "index.html", "figures/7m-free-plan.png"):
            (t / name).parent.mkdir(exist_ok=True)
            (t / name).write_text("new", encoding="utf-8")
    now = {p.relative_to(rep): p.read_text() for p in rep.rglob("*") if p.is_file()}
    assert now == {
        **before,
        Path("report.json"): "new",
        Path("index.html"): "new",
        Path("figures/7m-free-plan.png"): "new",
    }
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no temporary left


# ------------------------------------------------------------ a cut sweep row
def test_sweep_row_cut_by_a_full_disk_is_not_resumed_as_complete(tmp_path, monkeypatch):
    """A row cut without its line end (a full disk) is dropped, recomputed, and never
    completed by the rows appended after it."""
    from reliability_helpers import study_file

    from reachpark.studies import load_study, read_results, run_sweep

    calls = []

    class _R:
        success, status, message = True, "completed", "fake"

        def __init__(self, seed):
            self.metrics = {"rmse_lat_m": 0.001 * (seed + 1), "rmse_psi_rad": 0.0}

    def fake(scenario, *, seed=None, **kw):
        calls.append(seed)
        return _R(seed)

    monkeypatch.setattr("reachpark.simulation.run.simulate", fake)
    study = load_study(study_file(tmp_path / "s.toml", 'scenarios = ["7m-free"]\nseeds = 3\n'))
    out = tmp_path / "r.csv"
    run_sweep(study, out=out, progress=False)
    lines = out.read_text(encoding="utf-8").splitlines(keepends=True)
    # the last row cut in its last field (all fields there, no line end)
    out.write_text("".join(lines[:-1]) + lines[-1].rstrip("\r\n")[:-2], encoding="utf-8")
    calls.clear()
    run_sweep(study, out=out, progress=False)
    rows = read_results(out)
    assert len(calls) == 1 and len(rows) == 3
    assert sorted(r["rmse_lat_m"] for r in rows) == pytest.approx([0.001, 0.002, 0.003])
