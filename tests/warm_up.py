"""Before a parallel run of the whole suite: the numba kernels compiled and the paper
scenarios' reachable sets computed once, by as many processes as the run has workers.

A fresh clone has an empty numba cache: the first use of the planner compiles its
kernels (minutes of CPU on a small machine, ``benchmarks/bench_first_use.py``), and
every pytest-xdist worker that reaches a planning test before the other has written
the cache compiles them again, as does every ``reachpark`` subprocess a test starts
meanwhile. The six paper scenarios' sets (the ``planners`` fixture's, and those of
the command-line tests planning them) would likewise be computed by whichever workers
get there first. So ``tests/conftest.py`` starts this module first (the README's test
command and ``.ci/run``: the whole suite on workers, ``pytest_sessionstart`` of the
controller) and waits for it before the first test is handed to a worker (the
workers start and collect the tests meanwhile): a few processes take the tasks below
in turn, each task once, a task only after those it needs (a compiled kernel is then
loaded from numba's cache, not compiled again). What they write is what the tests
would have written: numba's cache and the run's set cache (``rs_cache``), both through
atomic renames.

Run by hand: ``python tests/warm_up.py CACHE_DIR [PROCESSES]``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import pytest

__all__ = ["TASKS", "TASKS_FAILED", "WarmUp", "run", "start", "work", "workers"]

#: The planner on a coarse grid: a fraction of a second of work once compiled.
COARSE = {
    "planner.reachable.resolution_x": 0.3,
    "planner.reachable.resolution_y": 0.3,
    "planner.reachable.resolution_psi_deg": 5.0,
}
PAPER_SCENARIOS = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")
_REACH_KERNEL_TESTS = Path(__file__).resolve().parent / "planning" / "test_reach_kernel.py"


def _coarse_set(cache: Path) -> object:
    """Compiles the reachable-set kernels (rollouts, lanes, collision tests)."""
    from reachpark.planning.pipeline import Planner
    from reachpark.scenario import load_scenario

    return Planner(load_scenario("7m-bottom", COARSE)).reachable_set


def _direct_plan(cache: Path) -> object:
    """Compiles Hybrid A*, Reeds-Shepp and the analytic expansion."""
    import reachpark
    from reachpark.scenario import load_scenario

    return reachpark.plan(load_scenario("7m-bottom", COARSE), method="direct")


def _goal_set_plan(cache: Path) -> object:
    """Compiles the goal-set search (on the coarse set of ``_coarse_set``)."""
    from reachpark.planning.pipeline import Planner
    from reachpark.scenario import load_scenario

    return Planner(load_scenario("7m-bottom", COARSE)).plan()


def _plain_kernel(cache: Path) -> object:
    """Compiles the plain per-pose kernel of ``planning/test_reach_kernel.py`` (which
    nothing but that file runs; a minute of one core on a 2-core machine) on a slice of
    its grid, through that file's own call."""
    from reachpark.planning.reachable import ReachableConfig
    from reachpark.scenario import load_scenario

    spec = importlib.util.spec_from_file_location("_warm_reach_kernel", _REACH_KERNEL_TESTS)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {_REACH_KERNEL_TESTS}")
    tests = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tests)
    one_slice = ReachableConfig(**tests.SUB, x_range=(6.8, 7.0))
    return tests._plain(load_scenario("7m-bottom"), one_slice)


def _paper_set(name: str) -> Callable[[Path], object]:
    def task(cache: Path) -> object:
        from reachpark.planning.pipeline import Planner
        from reachpark.scenario import load_scenario

        return Planner(load_scenario(name), cache_dir=cache).reachable_set

    task.__doc__ = f"The reachable set of {name} into the run's set cache."
    return task


#: name -> (the names it needs done first, the work). Taken in this order, each by the
#: first free process whose needs are met. The plain kernel needs nothing: a process
#: done with the direct plan compiles it while another still compiles the set's kernels
#: (which every later task waits for). The goal-set plan (compiling the goal-set
#: search, the longest task after the set's kernels) comes before the six sets (a few
#: seconds each), so that no process computes sets while the last one compiles it.
TASKS: dict[str, tuple[tuple[str, ...], Callable[[Path], object]]] = {
    "coarse set": ((), _coarse_set),
    "direct plan": ((), _direct_plan),
    "plain kernel": ((), _plain_kernel),
    "goal-set plan": (("coarse set", "direct plan"), _goal_set_plan),
    **{f"set {n}": (("coarse set",), _paper_set(n)) for n in PAPER_SCENARIOS},
}


def workers(config: pytest.Config) -> int:
    """The workers of a run when ``config`` is the pytest-xdist controller of a run of
    the whole suite (no paths, ``-m`` or ``-k`` given: the README's command), else 0."""
    if hasattr(config, "workerinput") or getattr(config.option, "dist", "no") == "no":
        return 0
    n = getattr(config.option, "numprocesses", None)
    if not isinstance(n, int) or config.args_source != pytest.Config.ArgsSource.TESTPATHS:
        return 0
    if config.option.markexpr or config.option.keyword or config.option.collectonly:
        return 0
    return n


def _claim(flags: Path, name: str) -> bool:
    try:
        os.close(os.open(flags / f"{name}.claimed", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def _done(flags: Path, name: str) -> bool:
    return (flags / f"{name}.done").exists()


#: Exit status of a warm-up process whose tasks raised (any other non-zero status: it
#: crashed, and the processes waiting for its tasks are stopped).
TASKS_FAILED = 3


def work(cache: Path) -> int:
    """One warm-up process: take the next task whose needs are met until none is left.
    A task that raises is reported on stderr and counts as done (the tests then meet
    the error themselves); returns the number of such tasks. The processes share their
    claims through files in ``warm-up`` beside ``cache``."""
    flags = cache.parent / "warm-up"
    flags.mkdir(parents=True, exist_ok=True)
    failed = 0
    while True:
        left = [n for n in TASKS if not (flags / f"{n}.claimed").exists()]
        if not left:
            return failed
        ready = [n for n in left if all(_done(flags, d) for d in TASKS[n][0])]
        name = next((n for n in ready if _claim(flags, n)), None)
        if name is None:
            time.sleep(0.2)
            continue
        t0 = time.perf_counter()
        try:
            TASKS[name][1](cache)
        except Exception as exc:  # reported, never fatal: the tests meet it too
            failed += 1
            print(f"warm-up: {name} raised {type(exc).__name__}: {exc}", file=sys.stderr)
        (flags / f"{name}.done").write_text(f"{time.perf_counter() - t0:.1f}\n", encoding="utf-8")


def _environment() -> dict[str, str]:
    """This process's environment, with the reachpark it would import first on the path."""
    env = dict(os.environ)
    spec = importlib.util.find_spec("reachpark")
    if spec is not None and spec.origin is not None:
        where = str(Path(spec.origin).resolve().parent.parent)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (where, env.get("PYTHONPATH")) if p)
    return env


class WarmUp:
    """The warm-up processes of :func:`start`, running until :meth:`wait` (or
    :meth:`stop`) is called."""

    def __init__(self, cache: Path, processes: int) -> None:
        self.t0 = time.perf_counter()
        n = max(1, min(processes, len(TASKS)))
        self._stack = contextlib.ExitStack()  # the logs, closed by stop()
        self.logs = [
            self._stack.enter_context(tempfile.TemporaryFile("w+"))  # noqa: SIM115
            for _ in range(n)
        ]
        self.procs = [
            subprocess.Popen(
                [sys.executable, __file__, str(cache)],
                env=_environment(),
                stdout=subprocess.DEVNULL,
                stderr=log,
            )
            for log in self.logs
        ]
        self.result: tuple[float, list[str]] | None = None

    def wait(self) -> tuple[float, list[str]]:
        """Wait until every process has ended (or one crashed: the others are then
        killed); returns the wall time since the start and the stderr of every
        process that reported a failure. Later calls return the same."""
        if self.result is not None:
            return self.result
        try:
            while None in (codes := [p.poll() for p in self.procs]):  # every process polled
                if any(c not in (None, 0, TASKS_FAILED) for c in codes):
                    break  # a crash: its tasks will never be done
                time.sleep(0.2)
        finally:
            result = self.stop()
        return result

    def stop(self) -> tuple[float, list[str]]:
        """Kill what still runs and collect the processes' reports; returns what
        :meth:`wait` returns (idempotent)."""
        if self.result is not None:
            return self.result
        for p in self.procs:
            with contextlib.suppress(ProcessLookupError):
                p.kill()
            p.wait()
        problems = []
        for p, log in zip(self.procs, self.logs, strict=True):
            log.seek(0)
            if p.returncode != 0:
                problems.append(log.read().strip() or f"exit status {p.returncode}")
        self._stack.close()
        self.result = (time.perf_counter() - self.t0, problems)
        return self.result


def start(cache: Path, processes: int) -> WarmUp:
    """Start the warm-up in ``processes`` processes (at most one per task) and return
    at once: the caller goes on (pytest-xdist starts its workers, which collect the
    tests meanwhile) and calls :meth:`WarmUp.wait` before the first test runs."""
    return WarmUp(cache, processes)


def run(cache: Path, processes: int) -> tuple[float, list[str]]:
    """Run the warm-up in ``processes`` processes (at most one per task); returns the
    wall time and the stderr of every process that reported a failure."""
    return start(cache, processes).wait()


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit("usage: python tests/warm_up.py CACHE_DIR [PROCESSES]")
    if len(sys.argv) == 3:
        seconds, errors = run(Path(sys.argv[1]), int(sys.argv[2]))
        print(f"warm-up: {seconds:.0f} s", *errors, sep="\n")
        sys.exit(1 if errors else 0)
    sys.exit(TASKS_FAILED if work(Path(sys.argv[1])) else 0)
