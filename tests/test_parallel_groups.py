"""The groups of the parallel test run (``tests/parallel_groups.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from parallel_groups import GROUPED_FIXTURES, GROUPED_MODULES, group_of

TESTS = Path(__file__).resolve().parent


@pytest.mark.parametrize("module", sorted(GROUPED_MODULES))
def test_every_grouped_module_exists(module: str) -> None:
    # a renamed module would silently leave its group
    assert (TESTS / module).is_file(), module


def test_a_test_using_planners_is_marked(request: pytest.FixtureRequest, planners) -> None:
    mark = request.node.get_closest_marker("xdist_group")
    assert mark is not None and mark.args == (GROUPED_FIXTURES["planners"],)
    assert "7m-bottom" in planners


def test_an_ordinary_test_is_its_own_unit(request: pytest.FixtureRequest) -> None:
    assert request.node.get_closest_marker("xdist_group") is None
    assert group_of("test_parallel_groups.py", request.fixturenames) is None


def test_shared_tmp_is_shared_by_the_workers(shared_tmp: Path, tmp_path: Path) -> None:
    # one worker's tmp_path lies below the run's shared directory
    assert shared_tmp in tmp_path.parents
