"""The in-memory stores of :mod:`reachpark.planning.context`: lot contexts and the
vehicles' S_r, both emptied by :func:`clear_lot_cache`."""

from reachpark.planning.clothoid import ClothoidConfig
from reachpark.planning.context import (
    VEHICLE_CACHE_SIZE,
    clear_lot_cache,
    remember_vehicle_set,
    remembered_vehicle_set,
)
from reachpark.planning.pipeline import vehicle_reachable_set
from reachpark.planning.reachable import ReachableConfig, compute_vehicle_reachable_set
from reachpark.vehicle import VehicleParams

COARSE = ReachableConfig(resolution_x=1.0, resolution_y=1.0, resolution_psi_deg=30.0)


def test_clear_lot_cache_forgets_the_vehicle_sets():
    vs = compute_vehicle_reachable_set(VehicleParams(), config=COARSE)
    remember_vehicle_set("a", vs)
    assert remembered_vehicle_set("a") is vs
    clear_lot_cache()
    assert remembered_vehicle_set("a") is None


def test_vehicle_store_keeps_the_most_recently_used():
    clear_lot_cache()
    vs = compute_vehicle_reachable_set(VehicleParams(), config=COARSE)
    keys = [f"k{i}" for i in range(VEHICLE_CACHE_SIZE + 1)]
    remember_vehicle_set(keys[0], vs)
    for k in keys[1:-1]:
        remember_vehicle_set(k, vs)
    assert remembered_vehicle_set(keys[0]) is vs  # used again: now the newest
    remember_vehicle_set(keys[-1], vs)
    assert remembered_vehicle_set(keys[1]) is None  # the oldest went
    assert all(remembered_vehicle_set(k) is vs for k in [keys[0], *keys[2:]])
    clear_lot_cache()


def test_vehicle_set_is_computed_stored_and_remembered(tmp_path):
    """Not in memory nor on disk: computed (with its notice), written to the cache
    directory and remembered; a fresh memory reads it back from the file."""
    clear_lot_cache()
    veh, cl = VehicleParams(), ClothoidConfig()
    vs = vehicle_reachable_set(veh, cl, COARSE, tmp_path)
    assert vs is not None and vs.n_reachable > 0
    assert list(tmp_path.glob("*.npz")) == [tmp_path / f"{vs.key}.npz"]
    assert vehicle_reachable_set(veh, cl, COARSE, None) is vs  # from memory
    clear_lot_cache()
    assert vehicle_reachable_set(veh, cl, COARSE, None) is None  # no memory, no directory
    back = vehicle_reachable_set(veh, cl, COARSE, tmp_path)
    assert back is not vs and back.key == vs.key
    assert (back.reachable == vs.reachable).all()
    clear_lot_cache()
