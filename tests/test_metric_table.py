"""The metric table: every derived list comes from it, and names agree with units."""

from __future__ import annotations

import pytest

from reachpark.metric_table import METRIC, METRICS, RUN_METRICS, Better, known_metrics, names

#: Name suffix -> unit.
SUFFIX_UNITS = {"_m": "m", "_rad": "rad", "_rad_s": "rad/s", "_s": "s", "_ms_median": "ms"}


@pytest.mark.parametrize("metric", METRICS, ids=lambda m: m.name)
def test_the_name_ends_with_the_unit(metric):
    suffix = max((s for s in SUFFIX_UNITS if metric.name.endswith(s)), key=len, default=None)
    if metric.name.endswith("_ms_p99"):
        assert metric.unit == "ms"
    elif suffix is None:
        assert metric.unit == "", metric
    else:
        assert metric.unit == SUFFIX_UNITS[suffix], metric


def test_names_are_unique_and_indexed():
    assert len(METRIC) == len(METRICS)
    assert all(METRIC[m.name] is m for m in METRICS)


def test_derived_lists_are_subsets_in_table_order():
    order = [m.name for m in METRICS]
    for key in ("run", "plan", "cli", "row", "plot", "robustness", "stage"):
        got = names(key)
        assert got, key
        assert [order.index(n) for n in got] == sorted(order.index(n) for n in got)
    assert set(names("cli")) <= set(RUN_METRICS)
    assert not set(names("run")) & set(names("plan"))


def test_known_metrics_has_the_per_stage_variants_once():
    known = known_metrics()
    assert len(known) == len(set(known))
    assert "rmse_lat_m_global" in known and "max_psi_rad_local" in known
    assert set(RUN_METRICS) | set(names("plan")) <= set(known)


def test_title_and_direction():
    assert METRIC["gear_shifts"].title == "gear shifts"
    assert METRIC["final_lat_m"].better is Better.NEARER_ZERO
    assert METRIC["collision_free"].better == "higher"
