"""Regression bits of the closed loop: the same inputs give the same bits.

A few log samples, column sums and the RMSEs of seeded runs, stored as exact float hex
strings in ``tests/data/tracking_bits.json``. They guard refactors of the tracking
loop, the plant and the planners: a change of behaviour shows here first. Defaults
only (estimator "none", plant vehicle = nominal, no delays).

After an intended change of behaviour, regenerate the file and say why in the commit::

    REACHPARK_REGENERATE=1 python -m pytest tests/simulation/test_bit_identity.py -m ""
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from synthetic_paths import parking_path

from reachpark.simulation import DisturbanceConfig, track
from reachpark.vehicle import VehicleParams

DATA = Path(__file__).parent.parent / "data" / "tracking_bits.json"
REGENERATE = os.environ.get("REACHPARK_REGENERATE") == "1"
COLUMNS = ("x", "y", "psi", "steer", "steer_cmd")


def _record(r) -> dict:
    log = r.log
    n = len(log["t"])
    idx = sorted({0, n // 7, n // 3, n // 2, (2 * n) // 3, n - 1})
    out = {"status": str(r.status), "n": n, "idx": idx}
    for col in COLUMNS:
        out[col] = [float(log[col][i]).hex() for i in idx]
    out["sum_x"] = float(np.sum(log["x"])).hex()
    out["sum_steer"] = float(np.sum(log["steer"])).hex()
    out["rmse_lat"] = float(r.metrics["rmse_lat_m"]).hex()
    out["rmse_psi"] = float(r.metrics["rmse_psi_rad"]).hex()
    return out


def _check(key: str, r) -> None:
    got = _record(r)
    if REGENERATE:
        data = json.loads(DATA.read_text()) if DATA.exists() else {}
        data[key] = got
        DATA.write_text(json.dumps(dict(sorted(data.items())), indent=1) + "\n")
        return
    ref = json.loads(DATA.read_text())[key]
    assert got["status"] == ref["status"] == "parked"
    assert got["n"] == ref["n"]
    for col in COLUMNS:
        assert got[col] == ref[col], col
    for k in ("sum_x", "sum_steer", "rmse_lat", "rmse_psi"):
        assert got[k] == ref[k], k


@pytest.mark.parametrize("n_cusps", [1, 3])
@pytest.mark.parametrize("profile", ["paper", "noisy"])
def test_synthetic_paths_bit_for_bit(n_cusps, profile):
    veh = VehicleParams()
    path, ls = parking_path(n_cusps, veh)
    r = track(
        path, vehicle=veh, local_start=ls, disturbance=DisturbanceConfig.profile(profile), seed=3
    )
    _check(f"synthetic-{n_cusps}/{profile}", r)


@pytest.mark.slow
@pytest.mark.parametrize("profile", ["paper", "noisy", "none"])
def test_7m_bottom_seed0_bit_for_bit(planners, profile):
    sc = planners["7m-bottom"].scenario
    pl = planners["7m-bottom"].plan()
    r = track(
        pl.path,
        vehicle=sc.vehicle,
        controller=sc.controller,
        plant=sc.plant,
        disturbance=DisturbanceConfig.profile(profile),
        seed=0,
        local_start=pl.local_start,
    )
    _check(f"7m-bottom/{profile}", r)
