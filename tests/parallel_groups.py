"""Which tests run on one pytest-xdist worker, one after another (``xdist_group``).

The README's test command runs the suite on one pytest-xdist worker per core
(``-n auto --dist loadgroup``): every test is its own unit of work, handed to the next
free worker, except the tests of one ``xdist_group``, which run on one worker in turn.
``tests/conftest.py`` marks the tests named here; a test's own ``xdist_group`` mark wins.

What makes every other test safe beside any other:

* every file a test writes lies in its own ``tmp_path``; the reachable-set caches write
  atomically (a unique temporary file renamed onto the target), so workers sharing a
  cache directory read either a whole set or none;
* numba's on-disk cache (``cache=True``) writes each index and data file through a
  unique temporary file renamed onto the target;
* hypothesis's example database keeps one file per example: concurrent writers add or
  delete files, they never rewrite one in place;
* environment variables, working directories and CPU affinities a test changes are its
  worker's own (one process per worker).
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["GROUPED_FIXTURES", "GROUPED_MODULES", "MACHINE_GROUP", "MODULE_FIXTURES", "group_of"]

MACHINE_GROUP = "machine"
#: Test modules (paths below ``tests/``) whose tests load the machine on purpose or time
#: a process: the determinism tests start busy-loop children pinned to one core (and a
#: process pool beside two of them); the kill tests require a killed run's processes
#: to be gone within 30 s. In one group: no kill test beside busy children, no two sets
#: of busy children at once. (Beside the other worker's ordinary tests they still pass:
#: their promise is that results do not depend on load.)
#: The lane kernel's tests compare it with the plain per-pose kernel, which nothing but
#: them compiles: on one worker, so that two workers do not both compile it at the same
#: moment (in CI's log two of its tests, one per worker, took 78 and 83 s). A run of the
#: whole suite compiles it in its warm-up (``tests/warm_up.py``) before the workers start.
#: The modules of :data:`MODULE_FIXTURES` each on one worker too.
GROUPED_MODULES: dict[str, str] = {
    "reliability/test_determinism.py": MACHINE_GROUP,
    "reliability/test_kill.py": MACHINE_GROUP,
    "planning/test_reach_kernel.py": "plain-kernel",
}
#: Modules whose module-scoped fixture computes reachable sets (the vehicle set and its
#: tubes; a paper set and the swept regions of its rollouts; the paper set on its full
#: grid): a fixture is computed once per worker that runs a test of its module, so on
#: one worker it is computed once, not once on each.
MODULE_FIXTURES = (
    "planning/test_reachable_tubes.py",
    "planning/test_reachable_update.py",
    "planning/test_reachable.py",
)
GROUPED_MODULES.update({m: m.removesuffix(".py") for m in MODULE_FIXTURES})
#: Session fixtures that compute reachable sets: the tests using one run on one worker,
#: so that a set is computed once, not by two workers at the same moment. The report
#: tests' coarse planner (``tests/reports/conftest.py``) and the closed-loop run made
#: with it: once, not once per worker.
GROUPED_FIXTURES: dict[str, str] = {"planners": "planners", "coarse_planner": "report-run"}


def group_of(module: str | None, fixturenames: Iterable[str]) -> str | None:
    """The group of a test in ``module`` (a path below ``tests/``, None for a doctest
    of the package) using ``fixturenames``; None when it is a unit of its own.

    >>> group_of("reliability/test_kill.py", [])
    'machine'
    >>> group_of("planning/test_pipeline.py", ["tmp_path", "planners"])
    'planners'
    >>> group_of("planning/test_reachable_tubes.py", ["vehicle"])
    'planning/test_reachable_tubes'
    >>> group_of("test_lot.py", ["tmp_path"]) is None
    True
    """
    if module in GROUPED_MODULES:
        return GROUPED_MODULES[module]
    for name in fixturenames:
        if name in GROUPED_FIXTURES:
            return GROUPED_FIXTURES[name]
    return None
