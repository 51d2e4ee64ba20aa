"""The warm-up before a parallel run of the whole suite (``tests/warm_up.py``)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

import warm_up


def _config(args_source=pytest.Config.ArgsSource.TESTPATHS, **option):
    opts = {"dist": "loadgroup", "numprocesses": 2, "markexpr": "", "keyword": ""}
    opts.update({"collectonly": False, **option})
    return SimpleNamespace(option=SimpleNamespace(**opts), args_source=args_source)


def test_only_the_controller_of_a_whole_parallel_run_warms_up():
    assert warm_up.workers(_config()) == 2
    assert warm_up.workers(_config(numprocesses=5)) == 5
    worker = _config()
    worker.workerinput = {}
    assert warm_up.workers(worker) == 0
    assert warm_up.workers(_config(dist="no", numprocesses=0)) == 0
    assert warm_up.workers(_config(args_source=pytest.Config.ArgsSource.ARGS)) == 0
    assert warm_up.workers(_config(markexpr="thorough")) == 0
    assert warm_up.workers(_config(keyword="lanes")) == 0
    assert warm_up.workers(_config(collectonly=True)) == 0


def _fail(cache: Path) -> None:
    raise ValueError("no lot")


def test_each_task_runs_once_after_the_tasks_it_needs(tmp_path, monkeypatch, capsys):
    order: list[str] = []
    tasks = {
        "second": (("first",), lambda cache: order.append("second")),
        "first": ((), lambda cache: order.append(f"first in {cache.name}")),
        "raises": (("second",), _fail),
    }
    monkeypatch.setattr(warm_up, "TASKS", tasks)
    cache = tmp_path / "rscache"
    assert warm_up.work(cache) == 1  # the task that raised
    assert order == ["first in rscache", "second"]
    assert "raises raised ValueError: no lot" in capsys.readouterr().err
    flags = sorted(p.name for p in (tmp_path / "warm-up").iterdir())
    assert flags == sorted(f"{n}.{s}" for n in tasks for s in ("claimed", "done"))
    assert warm_up.work(cache) == 0 and len(order) == 2  # another process: nothing left


CRASH_OR_WAIT = """
import os, sys, time
from pathlib import Path
first = Path(sys.argv[1]).parent / "first"
try:
    os.close(os.open(first, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
except FileExistsError:  # the other process: waits, as for a task of the crashed one
    time.sleep(600)
os._exit(7)
"""


def test_a_crashed_process_stops_the_processes_waiting_for_it(tmp_path, monkeypatch):
    script = tmp_path / "crash.py"
    script.write_text(CRASH_OR_WAIT, encoding="utf-8")
    monkeypatch.setattr(warm_up, "__file__", str(script))
    _, problems = warm_up.run(tmp_path / "rscache", 2)
    assert sorted(problems) == ["exit status -9", "exit status 7"]  # the waiting one killed


SLEEP = """
import time
time.sleep(600)
"""


def test_start_returns_at_once_and_stop_ends_the_processes(tmp_path, monkeypatch):
    """``start`` does not wait (the workers collect meanwhile); ``stop`` (a run ended
    before its first test) kills what still runs, and ``wait`` then reports the same."""
    script = tmp_path / "sleep.py"
    script.write_text(SLEEP, encoding="utf-8")
    monkeypatch.setattr(warm_up, "__file__", str(script))
    w = warm_up.start(tmp_path / "rscache", 2)
    assert len(w.procs) == 2 and [p.poll() for p in w.procs] == [None, None]
    seconds, problems = w.stop()
    assert problems == ["exit status -9", "exit status -9"]
    assert all(p.returncode == -9 for p in w.procs)
    assert w.wait() == (seconds, problems) and w.stop() == (seconds, problems)
