"""Shared fixtures of the test suite; the groups of the parallel run
(``tests/parallel_groups.py``); the warm-up before a parallel run of the whole suite
(``tests/warm_up.py``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import matplotlib
import pytest
from hypothesis import settings

_TESTS = Path(__file__).resolve().parent
if str(_TESTS) not in sys.path:  # --import-mode=importlib (the wheel stage of .ci/run)
    sys.path.insert(0, str(_TESTS))

import warm_up  # noqa: E402
from parallel_groups import group_of  # noqa: E402
from suite_profile import profile  # noqa: E402

matplotlib.use("Agg")

#: The run's reachable-set cache directory (in the run's temporary directory).
RS_CACHE = "rscache"

# No per-example deadline (hypothesis's default is 200 ms): a loaded or slower machine
# must not fail a property test on time; speed targets live in benchmarks/. The
# thorough profile (tests/suite_profile.py) takes five times hypothesis's default
# examples where a test does not set its own.
settings.register_profile("portable", deadline=None)
settings.register_profile("thorough", deadline=None, max_examples=500)


def pytest_configure(config: pytest.Config) -> None:
    """Load the hypothesis profile of ``$REACHPARK_TEST_PROFILE`` (one clear line when
    it names no profile)."""
    try:
        name = profile()
    except ValueError as exc:
        raise pytest.UsageError(str(exc)) from None
    settings.load_profile("thorough" if name == "thorough" else "portable")


#: The warm-up of this run (controller of a parallel run of the whole suite only).
_WARM_UP = pytest.StashKey["warm_up.WarmUp"]()


def pytest_sessionstart(session: pytest.Session) -> None:
    """Before the workers start (pytest-xdist starts them after this hook): start
    compiling the numba kernels and computing the paper scenarios' sets once
    (``tests/warm_up.py``); the workers start and collect meanwhile, and
    :func:`pytest_xdist_node_collection_finished` waits for it before any test runs."""
    workers = warm_up.workers(session.config)
    if workers < 2:
        return
    rs = session.config._tmp_path_factory.getbasetemp() / RS_CACHE  # the workers' shared_tmp
    rs.mkdir(exist_ok=True)
    session.config.stash[_WARM_UP] = warm_up.start(rs, workers)


def _finish_warm_up(config: pytest.Config) -> None:
    w = config.stash.get(_WARM_UP, None)
    if w is None or w.result is not None:
        return
    seconds, problems = w.wait()
    say = config.pluginmanager.get_plugin("terminalreporter")
    if say is not None:
        say.write_line(
            f"warm-up (tests/warm_up.py): numba kernels and paper sets in {seconds:.0f} s"
        )
        for p in problems:
            say.write_line(f"warm-up: {p}")


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_node_collection_finished(node: Any, ids: list[str]) -> None:
    """Before pytest-xdist schedules the first test (it does so once every worker has
    collected, after this hook): wait for the warm-up."""
    _finish_warm_up(node.config)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """A run that ends before scheduling (a collection error, Ctrl-C): stop the warm-up."""
    w = session.config.stash.get(_WARM_UP, None)
    if w is not None:
        w.stop()


def _module(item: pytest.Item) -> str | None:
    try:
        return item.path.resolve().relative_to(_TESTS).as_posix()
    except ValueError:  # a doctest of src/reachpark
        return None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Put the tests of ``parallel_groups`` into their ``xdist_group`` (a test's own
    mark wins)."""
    for item in items:
        group = group_of(_module(item), getattr(item, "fixturenames", ()))
        if group is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture(scope="session")
def shared_tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory of this test run shared by its xdist workers (the run's own
    temporary directory when it runs in one process)."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # each worker's directory lies in the run's one
    return base


@pytest.fixture(scope="session")
def rs_cache(shared_tmp: Path) -> Path:
    """A reachable-set cache directory of the whole run (shared by its workers)."""
    d = shared_tmp / RS_CACHE
    d.mkdir(exist_ok=True)
    return d


@pytest.fixture(scope="session")
def planners(rs_cache):
    """One Planner per built-in scenario (reachable sets computed once per session)."""
    from reachpark.planning.pipeline import Planner
    from reachpark.scenario import builtin_scenarios, load_scenario

    return {n: Planner(load_scenario(n), cache_dir=rs_cache) for n in builtin_scenarios()}
