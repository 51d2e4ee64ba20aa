"""Same inputs, same results at any machine load and on any number of workers.

Every search and solver stops on counted work (expansions, iterations), never on the
wall clock, so a plan, a closed-loop run and a sweep give the same bits whether the
machine is idle or busy. These tests run the same work alone and again beside busy
child processes (and, where the platform allows, with this process and the busy
children pinned to one core, so that the work gets a fraction of it) and compare the
outputs exactly, timings aside. They assert nothing about time: a stop on the wall
clock (the former 1.0 s limit of Hybrid A*) changes the 6m-top plan under this load,
which is what they would catch.

They load the machine on purpose (busy children, this process pinned to one core):
under pytest-xdist they run in the ``machine`` group, on one worker, one after another,
so that two sets of busy children never run at once and the kill tests (the same
group) never run beside them.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from reachpark.studies import load_study, run_sweep

pytestmark = pytest.mark.xdist_group("machine")

SCENARIOS = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")

#: Keys of measured times (wall clock, CPU, solver times), of where a reachable set
#: came from (computed or cache) and of the output files' hashes (the files hold the
#: timings): everything else of a run must be equal.
_TIMING_KEYS = {
    "timing_s", "time_s", "seconds", "build_s", "solve_s", "reachable_set_source", "files",
}  # fmt: skip
_TIMING_PARTS = ("wall", "cpu", "plan_time_", "solve_ms")


def _is_timing(key: str) -> bool:
    return key in _TIMING_KEYS or any(p in key for p in _TIMING_PARTS)


def scrub(doc: Any) -> Any:
    """``doc`` (parsed JSON or a row) without its timing entries, at any depth."""
    if isinstance(doc, dict):
        return {k: scrub(v) for k, v in doc.items() if not _is_timing(str(k))}
    if isinstance(doc, list):
        return [scrub(v) for v in doc]
    return doc


@contextlib.contextmanager
def busy(n: int, *, pin: bool = True) -> Iterator[None]:
    """``n`` busy-loop child processes; with ``pin`` (Linux), this thread and the
    children share one core. Everything is undone on exit (children killed, this
    thread's affinity restored)."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    saved = os.sched_getaffinity(0) if pin and hasattr(os, "sched_setaffinity") else None
    try:
        if saved is not None:
            core = {min(saved)}
            os.sched_setaffinity(0, core)
            for p in procs:
                os.sched_setaffinity(p.pid, core)
        yield
    finally:
        if saved is not None:
            os.sched_setaffinity(0, saved)
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="Linux only")
def test_busy_pins_to_one_core_and_restores() -> None:
    before = os.sched_getaffinity(0)
    with busy(2):
        assert len(os.sched_getaffinity(0)) == 1
    assert os.sched_getaffinity(0) == before


def same(a: Any, b: Any) -> bool:
    """Equal after :func:`scrub`, float for float (NaN equal to NaN; ``repr`` of a
    float is exact, so this is bit for bit)."""

    def text(doc: Any) -> str:
        return json.dumps(scrub(doc), sort_keys=True, default=repr)

    return text(a) == text(b)


def _plans(cli, out: Path) -> dict[str, Any]:
    out.mkdir()
    docs = {}
    for name in SCENARIOS:
        f = out / f"{name}.json"
        code, stdout, err = cli("plan", name, "--out", f)
        assert code == 0, (name, stdout, err)
        docs[name] = json.loads(f.read_text())
    return docs


@pytest.mark.slow
def test_paper_plans_identical_alone_and_beside_busy_processes(cli, tmp_path) -> None:
    alone = _plans(cli, tmp_path / "alone")
    with busy(2):  # this thread gets a third of one core
        loaded = _plans(cli, tmp_path / "busy")
    for name in SCENARIOS:
        a, b = alone[name], loaded[name]
        assert same(a["path"], b["path"]), name  # every sample, bit for bit
        assert same(a, b), name
        assert a["status"] == "planned" and a["method"] == "reachable", (name, a["message"])


def _simulate(cli, out: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    code, stdout, err = cli("simulate", "7m-bottom", "--seed", "0", "--out", out, "--no-figures")
    assert code == 0, (stdout, err)
    metrics = json.loads((out / "metrics.json").read_text())
    plan = json.loads((out / "plan.json").read_text())
    return metrics, plan


@pytest.mark.slow
def test_closed_loop_identical_alone_and_beside_busy_processes(cli, tmp_path) -> None:
    m_alone, p_alone = _simulate(cli, tmp_path / "alone")
    with busy(2):
        m_busy, p_busy = _simulate(cli, tmp_path / "busy")
    assert same(m_alone, m_busy)
    assert same(p_alone, p_busy)
    assert "rmse_lat_m" in scrub(m_alone) and "path" in scrub(p_alone)  # kept by the scrub


#: Two runs (one per parameter value), so that each of the two workers gets one.
SWEEP = """
name = "determinism"
scenarios = ["6m-bottom"]
seeds = 1
[parameters]
"controller.mpc.horizon" = [15, 25]
"""


def _rows(rows: list[dict[str, Any]]) -> dict[str, Any]:
    return {r["run_key"]: r for r in rows}


@pytest.mark.slow
def test_sweep_rows_identical_on_one_and_two_workers_under_load(tmp_path) -> None:
    path = tmp_path / "study.toml"
    path.write_text(SWEEP)
    st = load_study(path)
    one = run_sweep(st, progress=False)  # in this process
    assert one.success, one.message
    # two busy children beside the two workers, not pinned: on a 2-core machine each
    # worker gets about half a core (more children load the whole machine, and so the
    # tests of the other pytest-xdist worker, without a different promise to check)
    with busy(2, pin=False), ProcessPoolExecutor(max_workers=2) as ex:
        two = run_sweep(st, executor=ex, progress=False)
    assert two.success, two.message
    a, b = _rows(one.rows), _rows(two.rows)
    assert len(a) == 2 and a.keys() == b.keys()
    for key in a:
        assert same(a[key], b[key]), key
    assert {r["status"] for r in one.rows} == {"completed"}
