import numpy as np
import pytest

from reachpark.lot import CorridorLotParams, Lot
from reachpark.path import Path
from reachpark.planning.verify import min_clearance, verify_path
from reachpark.vehicle import VehicleParams

V = VehicleParams()


@pytest.fixture(scope="module")
def lot7():
    return Lot.corridor_lot(CorridorLotParams(corridor_width=7.0), V)


def _reverse_in(x0: float, y: float) -> Path:
    """A straight reverse move along the slot's axis from ``x0`` to 0 at ``y``."""
    xs = np.linspace(x0, 0.0, 40)
    return Path.from_poses(np.column_stack([xs, np.full(40, y), np.zeros(40)]), -1)


@pytest.mark.parametrize(("x0", "y", "ok"), [(6.0, 0.0, True), (6.0, 1.5, False)])
def test_clearance_off_keeps_every_check(lot7, x0, y, ok):
    path = _reverse_in(x0, y)
    full = verify_path(path, lot7, V, step=0.05, margin=0.05)
    fast = verify_path(path, lot7, V, step=0.05, margin=0.05, clearance=False)
    assert full.ok is ok
    assert (fast.ok, fast.failures, fast.n_checked, fast.details) == (
        full.ok,
        full.failures,
        full.n_checked,
        full.details,
    )
    assert np.isnan(fast.min_clearance_m)
    assert np.isfinite(full.min_clearance_m)


def test_min_clearance_is_the_smallest_footprint_distance(lot7):
    path = _reverse_in(6.0, 0.0)
    v = verify_path(path, lot7, V, step=0.05)
    poses = path.resample(0.05).poses
    expected = lot7.footprint_clearance(poses[:: max(1, len(poses) // 400)], V).min()
    assert v.min_clearance_m == expected
    # every pose is checked here (121 < 400): at most the goal footprint's clearance
    assert len(poses) < 400
    assert 0.0 < v.min_clearance_m <= lot7.footprint_clearance(np.zeros((1, 3)), V)[0]


@pytest.mark.parametrize("margin", [0.0, 0.1])
def test_min_clearance_is_verify_paths(lot7, margin):
    # out of the slot and back in, 12 m at 1 cm: every third pose's clearance measured
    xs = np.linspace(0.0, 6.0, 40)
    out = Path.from_poses(np.column_stack([xs, np.zeros(40), np.zeros(40)]), 1)
    path = Path.concatenate([out, _reverse_in(6.0, 0.0)])
    assert len(path.resample(0.01)) // 400 == 3
    v = verify_path(path, lot7, V, step=0.01, margin=margin)
    assert v.ok, v.failures
    assert min_clearance(path, lot7, V, step=0.01, margin=margin) == v.min_clearance_m
