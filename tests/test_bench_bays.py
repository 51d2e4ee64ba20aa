"""The real-bay case generator and the shapely check of ``benchmarks/bench_bays.py``.

Seeded (the same cases for a seed, other cases for another), every drawn parameter in
the issue's ranges, every case a valid TPCAP row whose start and goal footprints are
free, the goal's rear gap to the curb as drawn; the shapely check accepts a free path
and rejects one through an obstacle, and a planned case passes it. No timing.
"""

import importlib.util
import json
import math
import pathlib
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from reachpark.path import Path
from reachpark.tpcap import parse_tpcap, scenario_from_case
from reachpark.vehicle import footprint

_FILE = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "bench_bays.py"
_SPEC = importlib.util.spec_from_file_location("bench_bays", _FILE)
bench_bays = importlib.util.module_from_spec(_SPEC)
sys.modules.setdefault("bench_bays", bench_bays)
_SPEC.loader.exec_module(bench_bays)

N = 40


@pytest.fixture(scope="module")
def cases():
    return bench_bays.draw_cases(N, 7, 0.3)


def test_generator_is_seeded(cases):
    again = bench_bays.draw_cases(N, 7, 0.3)
    assert [t for t, _ in again] == [t for t, _ in cases]
    other = bench_bays.draw_cases(N, 8, 0.3)
    assert [t for t, _ in other] != [t for t, _ in cases]


def test_drawn_parameters_are_in_the_ranges(cases):
    bays = [b for _, b in cases]
    for b in bays:
        assert 2.35 <= b.bay_width <= 3.1
        assert 4.9 <= b.depth <= 5.5
        assert 0.15 <= b.rear_gap <= 1.2
        assert 5.0 <= b.aisle <= 8.5
        assert 60.0 <= b.angle_deg <= 80.0 or 80.0 <= b.angle_deg <= 100.0
        assert b.side in (1, -1)
    angled = [b for b in bays if b.angle_deg < 80.0]
    assert 0 < len(angled) < N  # both kinds are drawn
    assert all(b.side == 1 for b in angled)  # the side the bay opens to
    assert {b.side for b in bays if b.angle_deg >= 80.0} == {1, -1}
    assert {b.far_row for b in bays} == {True, False}


def test_every_case_is_a_valid_tpcap_row_with_free_end_poses(cases):
    for text, bay in cases:
        case = parse_tpcap(text)
        scen = scenario_from_case(text)
        blocked = shapely.union_all([Polygon(o) for o in case.obstacles])
        for pose in (case.start, case.goal):
            fp = Polygon(footprint(scen.vehicle, np.asarray(pose)[None, :])[0])
            assert not fp.intersects(blocked)
        goal_fp = Polygon(footprint(scen.vehicle, np.asarray(case.goal)[None, :])[0])
        # the curb is the nearest obstacle behind the bumper: the drawn rear gap
        assert goal_fp.distance(blocked) <= bay.rear_gap + 1e-5
        assert goal_fp.distance(blocked) > min(0.08, bay.rear_gap) - 1e-5
        goal = scen.world_transform.poses_to_parking(np.asarray(case.goal)[None, :])
        assert scen.build_lot().footprint_free(goal, scen.vehicle)[0]


def _fake_plan(text, poses):
    """A plan-like object of a reverse path given by world poses (the lot's frame)."""
    scen = scenario_from_case(text)
    p = scen.world_transform.poses_to_parking(np.asarray(poses, dtype=float))
    return SimpleNamespace(path=Path.from_poses(p, -1), scenario=scen, lot=scen.build_lot())


def test_shapely_check_accepts_a_free_path_and_rejects_a_colliding_one(cases):
    text, _ = cases[0]
    case = parse_tpcap(text)
    gx, gy, gp = case.goal
    back = np.array([[gx + 0.3 * math.cos(gp), gy + 0.3 * math.sin(gp), gp], [gx, gy, gp]])
    assert bench_bays.shapely_free(_fake_plan(text, back))
    # driving on past the goal backwards runs into the curb
    past = np.array([[gx, gy, gp], [gx - 2.0 * math.cos(gp), gy - 2.0 * math.sin(gp), gp]])
    assert not bench_bays.shapely_free(_fake_plan(text, past))


@pytest.mark.slow
def test_a_planned_case_passes_the_shapely_check(cases, rs_cache):
    text, _ = cases[0]
    # the run's set cache: the TPCAP car's S_r (once per vehicle and grid) is shared
    # with the other tests planning TPCAP lots; this lot's collision pass is its own
    rows = bench_bays.run_case(text, str(rs_cache), None)
    assert set(rows) == {"reachable", "paper", "direct"}
    assert rows["reachable"]["label"] in ("stage", "fallback:direct", "fallback:extended")
    assert rows["reachable"]["shifts"] is not None and rows["reachable"]["length"] > 0


def _store(path, items):
    path.write_text("".join(json.dumps(d) + "\n" for d in items), encoding="utf-8")


def test_resume_keeps_stored_cases_and_refuses_other_draws(cases, tmp_path):
    from dataclasses import asdict

    out = tmp_path / "rows.jsonl"
    assert bench_bays.stored_rows(str(out), cases) == []  # no file yet: nothing stored
    methods = {"direct": {"label": "stage", "shifts": 1}}
    _store(out, [{"case": i, "bay": asdict(cases[i][1]), "methods": methods} for i in (3, 0)])
    rows = bench_bays.stored_rows(str(out), cases)
    assert [i for i, _, _ in rows] == [0, 3]
    assert rows[1][1] == cases[3][1] and rows[1][2] == methods
    # a case of another seed at the same index is refused, as is an index beyond the run
    other = bench_bays.draw_cases(N, 8, 0.3)
    _store(out, [{"case": 2, "bay": asdict(other[2][1]), "methods": methods}])
    with pytest.raises(SystemExit, match="case 2 is not the case drawn"):
        bench_bays.stored_rows(str(out), cases)
    _store(out, [{"case": N, "bay": asdict(cases[0][1]), "methods": methods}])
    with pytest.raises(SystemExit, match=f"case {N} is not"):
        bench_bays.stored_rows(str(out), cases)


def test_resume_drops_a_last_line_cut_short(cases, tmp_path):
    from dataclasses import asdict

    out = tmp_path / "rows.jsonl"
    whole = json.dumps({"case": 1, "bay": asdict(cases[1][1]), "methods": {}}) + "\n"
    out.write_text(whole + whole[: len(whole) // 2], encoding="utf-8")
    rows = bench_bays.stored_rows(str(out), cases)
    assert [i for i, _, _ in rows] == [1]
    assert out.read_text(encoding="utf-8") == whole  # the cut line is gone, the rest kept
    out.write_text(whole[:10] + "\n" + whole, encoding="utf-8")  # damage inside the file
    with pytest.raises(SystemExit, match="line 1 is not JSON"):
        bench_bays.stored_rows(str(out), cases)
