import json
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from reachpark.cli.main import main
from reachpark.errors import ConfigError, ScenarioError
from reachpark.planning.direct import DirectPlanner
from reachpark.planning.pipeline import Planner
from reachpark.tpcap import (
    TPCAP_VEHICLE,
    builtin_cases,
    classify_scenario,
    format_tpcap,
    load_tpcap,
    parse_tpcap,
    perpendicular_case,
    scenario_from_case,
)
from suite_profile import count, variants

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


def test_parse_wraps_headings_and_reads_either_layout():
    text = format_tpcap([1.0, 2.0, 7 * math.pi / 2], [3.0, 4.0, -5 * math.pi], [SQUARE])
    c = parse_tpcap(text)
    assert c.raw_headings == pytest.approx((7 * math.pi / 2, -5 * math.pi))
    assert c.start[2] == pytest.approx(-math.pi / 2) and c.goal[2] == pytest.approx(-math.pi)
    assert -math.pi <= c.start[2] < math.pi and -math.pi <= c.goal[2] < math.pi
    assert np.array_equal(c.obstacles[0], np.asarray(SQUARE))
    column = "\n".join(text.strip().split(",")) + "\n"
    assert np.array_equal(parse_tpcap(column).obstacles[0], c.obstacles[0])


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("1,2,3", "expected at least 7"),
        ("0,0,0,1,1,0,1.5,4", r"value 7 \(m\) = 1.5"),
        ("0,0,0,1,1,0,1,2,0,0,1,1", r"value 8 \(n_1\) = 2.0: expected a vertex count >= 3"),
        ("0,0,0,1,1,0,1,3,0,0,1,1", r"12 values: expected 14 \(7 \+ m \+ 2 \* sum"),
        ("0,0,0,1,x,0,0", "value 5 = 'x': expected a number"),
        ("0,0,0,1,nan,0,0", "expected a finite number"),
    ],
)
def test_parse_errors_name_value_and_expectation(text, match):
    with pytest.raises(ConfigError, match=match):
        parse_tpcap(text, "case.csv")


def test_builtin_cases_classify():
    names = builtin_cases()
    assert {"perp-basic", "perp-skewed", "perp-pillar", "perp-huge", "parallel"} <= set(names)
    kinds = {n: classify_scenario(load_tpcap(n)).kind for n in names}
    assert kinds["parallel"] == "parallel"
    assert kinds["perp-forward"] == "perpendicular_forward"
    for n in ("perp-basic", "perp-skewed", "perp-pillar", "perp-huge"):
        assert kinds[n] == "perpendicular_reverse", n


def test_default_vehicle_and_model():
    s = load_tpcap("perp-basic")
    v = s.vehicle
    assert (v.wheelbase, v.rear_overhang, v.width) == (2.8, 0.929, 1.942)
    assert v.length == pytest.approx(4.689) and v.front_overhang == pytest.approx(0.96)
    assert v.max_steer == 0.75  # the benchmark's steering limit [rad], not 35 deg
    assert s.planner.reachable.body == "exact" and s.frame == "world"
    other = load_tpcap("perp-basic", vehicle=TPCAP_VEHICLE.__class__())
    assert other.vehicle.wheelbase == 2.63


def test_huge_offsets_are_recentred():
    base = load_tpcap("perp-basic")
    huge = load_tpcap("perp-huge")
    assert base.lot.origin == (0.0, 0.0)
    assert min(map(abs, huge.lot.origin)) > 1e5
    # the same case in the parking frame (the file keeps 6 decimals)
    assert np.allclose(huge.start_pose, base.start_pose, atol=1e-5)
    assert abs(huge.lot.goal.x) < 1e-9 and abs(huge.lot.goal.y) < 1e-9
    # world-frame outputs are in the file's coordinates again
    from reachpark.tpcap import read_tpcap

    raw, _, _ = read_tpcap("perp-huge")
    g = huge.world_transform.goal
    assert np.allclose(g[:2], raw.goal[:2], atol=1e-8, rtol=0)
    assert abs(math.remainder(g[2] - raw.goal[2], 2 * math.pi)) < 1e-12
    w = huge.world_transform.poses_to_world(huge.start_pose)
    assert np.allclose(w[:2], raw.start[:2], atol=1e-8, rtol=0)


def test_perpendicular_case_plans_and_outputs_world_frame():
    s = load_tpcap("perp-pillar")
    p = Planner(s).plan()
    assert p.success, p.message
    assert p.verification.ok and p.gear_shifts == p.path.n_direction_changes
    w = p.in_frame("world")
    raw_goal = s.world_transform.goal
    assert np.allclose(w.path.end[:2], raw_goal[:2], atol=0.03)
    assert w.to_dict()["frame"] == "world"


# Each generated lot is a reachable set of its own and a direct search (the five took
# 59 s in CI on 2 cores): 2 random lots in the default run, 4 in the thorough profile
# (tests/suite_profile.py; CI runs both), and the one below in both.
@pytest.mark.thorough
@settings(max_examples=count(2, 4), deadline=None)
@given(st.integers(0, 2**31 - 1))
@example(41804)  # both slots beside the target were empty: no slot to classify
def test_generated_lots_plan_or_fail_with_reason(rs_cache, seed):
    case = perpendicular_case(seed)
    s = load_tpcap_text(case["text"])
    assert classify_scenario(s).perpendicular_reverse
    # the run's set cache: the TPCAP car's S_r once for the run, each lot's collision
    # pass its own
    p = Planner(s, cache_dir=rs_cache).plan()
    if p.success:
        assert p.verification.ok
        assert p.lot.footprint_free(p.path.resample(0.05).poses, p.vehicle).all()
    else:
        assert p.status in {"empty_reachable_set", "no_candidate_reachable"}
        assert p.message and p.path is None
    d = DirectPlanner(s).plan()
    if d.success:
        assert d.verification.ok and np.allclose(d.path.end, 0.0, atol=1e-9)
    else:
        assert d.status in {"no_path", "goal_in_collision"} and d.message and d.path is None


def load_tpcap_text(text):
    return scenario_from_case(text, name="generated")


def test_start_in_collision_is_a_scenario_error(tmp_path):
    text = format_tpcap([0.5, 0.5, 0.0], [20.0, 20.0, 0.0], [SQUARE])
    f = tmp_path / "hit.csv"
    f.write_text(text)
    with pytest.raises(ScenarioError, match=r"hit.csv: start .* collides"):
        load_tpcap(f)


# ----------------------------------------------------------------- command line
@pytest.fixture(autouse=True)
def _cache(rs_cache, monkeypatch):
    # the run's set cache (shared by its workers): a set is computed once per run
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(rs_cache))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_tpcap_plan_frames(capsys, tmp_path):
    f = tmp_path / "plan.json"
    code, out, _ = run(capsys, "plan", "--tpcap", "perp-basic", "--out", str(f))
    assert code == 0, out
    doc = json.loads(f.read_text())
    s = load_tpcap("perp-basic")
    assert doc["frame"] == "world" and doc["method"] == "reachable"
    assert np.allclose(doc["goal"], s.world_transform.goal)
    code, _, _ = run(capsys, "plan", "--tpcap", "perp-basic", "--frame", "parking", "--out", str(f))
    doc = json.loads(f.read_text())
    assert code == 0 and doc["frame"] == "parking" and np.allclose(doc["goal"], 0.0)
    assert np.allclose(doc["path"]["x"][-1], 0.0, atol=0.03)


def test_cli_start_is_given_in_the_output_frame(capsys, tmp_path):
    s = load_tpcap("perp-basic")
    w = s.world_transform.poses_to_world(s.start_pose)
    f = tmp_path / "plan.json"
    start = f"{w[0]},{w[1]},{math.degrees(w[2])}"
    code, out, _ = run(capsys, "plan", "--tpcap", "perp-basic", f"--start={start}", "--out", str(f))
    assert code == 0, out
    doc = json.loads(f.read_text())
    assert np.allclose(doc["start"][:2], w[:2], atol=1e-9)
    p = s.start_pose
    start = f"{p[0]},{p[1]},{math.degrees(p[2])}"
    argv = ["plan", "--tpcap", "perp-basic", "--frame", "parking", f"--start={start}"]
    code, _, _ = run(capsys, *argv, "--out", str(f))
    assert code == 0 and np.allclose(json.loads(f.read_text())["start"], p, atol=1e-9)


def test_cli_parallel_case_needs_direct(capsys, tmp_path):
    code, _, err = run(capsys, "plan", "--tpcap", "parallel")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "looks like a parallel slot" in err and "--direct" in err
    f = tmp_path / "plan.json"
    code, out, _ = run(capsys, "plan", "--tpcap", "parallel", "--direct", "--out", str(f))
    doc = json.loads(f.read_text())
    assert code == 0, out
    assert doc["method"] == "direct" and set(doc["path"]["stage"]) == {"global"}


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["plan", "--tpcap", "no/such/case.csv"], "cannot read TPCAP case"),
        (["plan", "--tpcap", "nosuchcase"], "no such TPCAP case"),
        (["plan", "--tpcap", "BAD"], "expected a number"),
        (["plan", "--tpcap", "SHORT"], "expected at least 7"),
        (["simulate", "--tpcap", "BAD"], "expected a number"),
        (["plan"], "SCENARIO: required"),
        (["plan", "7m-free", "--tpcap", "perp-basic"], "not both"),
        (["plan", "--tpcap", "perp-forward"], "forward-in perpendicular"),
        (["plan", "--tpcap", "perp-basic", "--direct", "--method", "reachable"], "one method"),
    ],
)
def test_cli_tpcap_errors_are_one_line(capsys, tmp_path, argv, match):
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0,0,1,1,0,1,4,0,0,1,0,1,oops,0,1\n")
    short = tmp_path / "short.csv"
    short.write_text("1,2,3\n")
    argv = [{"BAD": str(bad), "SHORT": str(short)}.get(a, a) for a in argv]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_cli_tpcap_vehicle_is_overridable(capsys, tmp_path):
    cfg = tmp_path / "steer.toml"
    cfg.write_text("[vehicle]\nmax_steer = 0.6\n")
    f = tmp_path / "plan.json"
    # the case and its --config are loaded alike for every method (cli.core._load);
    # --direct spares the other vehicle's reachable set (a set of its own)
    argv = ["plan", "--tpcap", "perp-basic", "--config", str(cfg), "--direct", "--out", str(f)]
    code = main(argv)
    out, _ = capsys.readouterr()
    assert code in (0, 1), out
    doc = json.loads(f.read_text())
    assert doc["vehicle"]["max_steer"] == 0.6
    assert doc["parameters"]["vehicle"]["wheelbase"] == 2.8


TIGHT = [c for c in builtin_cases() if c.startswith("perp-bay")]


def test_tight_bay_cases_cover_widths_sides_and_aisles():
    assert len(TIGHT) == 6
    bays, sides = set(), set()
    for name in TIGHT:
        s = load_tpcap(name)
        assert classify_scenario(s).perpendicular_reverse, name
        lot = s.build_lot()
        assert not lot.footprint_free(np.array([[0.0, 1.3, 0.0]]), s.vehicle)[0]  # a neighbour
        assert not lot.footprint_free(np.array([[0.0, -1.3, 0.0]]), s.vehicle)[0]  # and one more
        bays.add(name.split("-")[1])
        sides.add(name.rsplit("-", 1)[1])
        assert abs(s.lot.goal.psi_deg) > 1.0  # a skewed world frame
    assert bays == {"bay240", "bay250", "bay260"} and sides == {"left", "right"}


# Each tight bay is a reachable set of its own (a collision pass of its own): one bay of each
# width in the default run, both sides among them, all six in the thorough profile.
@pytest.mark.slow
@pytest.mark.thorough
@pytest.mark.parametrize(
    "name",
    variants(
        TIGHT,
        ("perp-bay240-aisle55-left", "perp-bay250-aisle60-right", "perp-bay260-aisle70-left"),
    ),
)
def test_tight_bay_cases_plan(name):
    p = Planner(load_tpcap(name)).plan()
    assert p.success, p.message
    assert p.verification.ok
