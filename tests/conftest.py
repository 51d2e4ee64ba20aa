"""Shared fixtures of the test suite."""

from __future__ import annotations

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# No per-example deadline (hypothesis's default is 200 ms): a loaded or slower machine
# must not fail a property test on time; speed targets live in benchmarks/.
settings.register_profile("portable", deadline=None)
settings.load_profile("portable")


@pytest.fixture(scope="session")
def rs_cache(tmp_path_factory: pytest.TempPathFactory):
    """A session-wide reachable-set cache directory."""
    return tmp_path_factory.mktemp("rscache")


@pytest.fixture(scope="session")
def planners(rs_cache):
    """One Planner per built-in scenario (reachable sets computed once per session)."""
    from reachpark.planning.pipeline import Planner
    from reachpark.scenario import builtin_scenarios, load_scenario

    return {n: Planner(load_scenario(n), cache_dir=rs_cache) for n in builtin_scenarios()}
