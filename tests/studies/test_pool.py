"""The sweep's process pool: one thread per worker, this process's numba untouched;
stopped at once after Ctrl-C."""

from __future__ import annotations

import multiprocessing
import os
import time

from reachpark.studies.pool import process_pool, stop_pool, worker_gone


def _threads() -> int:
    import numba

    return numba.get_num_threads()


def test_pool_sets_numba_threads_in_the_workers_only(monkeypatch):
    # numba re-reads NUMBA_NUM_THREADS at every compile and refuses a value other than
    # the one its threads started with: the pool must not change it in this process
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    pool = process_pool(1, threads_per_worker=1)
    try:
        assert "NUMBA_NUM_THREADS" not in os.environ
        assert pool.submit(_threads).result(timeout=120) == 1
    finally:
        pool.shutdown()
    assert "NUMBA_NUM_THREADS" not in os.environ


def _pid() -> int:
    return os.getpid()


def test_stop_pool_terminates_a_worker_in_the_middle_of_a_run():
    # after Ctrl-C a sweep stops its pool; a worker still running its run would keep
    # the command from exiting until the run ends (the interpreter joins the pool)
    pool = process_pool(1)
    try:
        pid = pool.submit(_pid).result(timeout=120)  # the worker is up
        running = pool.submit(time.sleep, 600)
        deadline = time.monotonic() + 120
        while not running.running() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert running.running()
        workers = list(pool._processes.values())
        assert [w.pid for w in workers] == [pid]
    finally:
        stop_pool(pool)
    # ended: its exit code known, or reaped by another waiter of this process (then
    # multiprocessing never learns the exit code; CI saw ``is_alive()`` stay true)
    assert worker_gone(workers[0])
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        pass  # reaped: gone
    else:
        assert workers[0].exitcode is not None  # a pid that exists is no zombie of ours


def test_a_worker_reaped_by_another_waiter_counts_as_gone():
    proc = multiprocessing.get_context("spawn").Process(target=time.sleep, args=(2.0,))
    proc.start()
    assert not worker_gone(proc)  # sleeping
    os.waitpid(proc.pid, 0)  # someone else's waitpid takes the exit status
    assert proc.is_alive()  # multiprocessing cannot tell any more ...
    assert worker_gone(proc)  # ... but the pid is gone
