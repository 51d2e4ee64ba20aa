"""``reachpark simulate`` with one real-car effect on "paper" (the deprecated alias of
"mild"), 7m-bottom, seed 0: the final error and the lateral RMSE recomputed from the
run's ``trajectory.csv`` (the done-means check of wheel ticks and an unknown
steering dead time)."""

from __future__ import annotations

import csv
import json
import math

import pytest

from reachpark.cli.main import main
from suite_profile import variants

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def _cache(rs_cache, monkeypatch):
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(rs_cache))


def _recomputed(run_dir):
    """``(lateral RMSE, final position error, final heading error [deg])`` from the
    logged samples and the plan's goal (both in the run's frame)."""
    with open(run_dir / "trajectory.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    gx, gy, gp = json.loads((run_dir / "plan.json").read_text())["goal"]
    e_lat = [float(r["e_lat"]) for r in rows]
    rmse = math.sqrt(sum(e * e for e in e_lat) / len(e_lat))
    last = rows[-1]
    dx, dy = float(last["x"]) - gx, float(last["y"]) - gy
    c, s = math.cos(gp), math.sin(gp)
    pos = math.hypot(c * dx + s * dy, -s * dx + c * dy)
    psi = math.degrees(abs(math.remainder(float(last["psi"]) - gp, 2 * math.pi)))
    return rmse, pos, psi


EFFECTS = ["odometry_resolution = 0.02", "odometry_resolution = 0.04", "steer_dead_time = 0.1"]


# A closed loop each: the 2 cm ticks and the dead time in the default run, the 4 cm
# ticks too in the thorough profile (tests/suite_profile.py).
@pytest.mark.thorough
@pytest.mark.parametrize("effect", variants(EFFECTS, EFFECTS[::2]))
def test_one_effect_on_paper_parks_within_3_cm(effect, tmp_path, capsys):
    cfg = tmp_path / "effect.toml"
    cfg.write_text(f"[disturbance]\n{effect}\n")
    out = tmp_path / "run"
    argv = ["simulate", "7m-bottom", "--disturbance", "paper", "--seed", "0"]
    code = main([*argv, "--config", str(cfg), "--out", str(out), "--no-figures"])
    assert code == 0, capsys.readouterr().err
    rmse, pos, psi = _recomputed(out)
    assert rmse <= 0.015
    assert pos <= 0.03 and psi <= 0.6
    # the run's own metrics say the same
    m = json.loads((out / "metrics.json").read_text())
    assert m["success"] and m["rmse_lat_m"] == pytest.approx(rmse, rel=1e-9)
