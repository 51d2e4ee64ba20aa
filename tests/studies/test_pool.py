"""The sweep's process pool: one thread per worker, this process's numba untouched."""

from __future__ import annotations

import os

from reachpark.studies.pool import process_pool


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
