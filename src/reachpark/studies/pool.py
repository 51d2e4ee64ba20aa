"""Executors of sweeps: a local process pool that does not oversubscribe the CPUs, its
workers' initialiser (they die with their parent) and an immediate stop after Ctrl-C;
an executor that runs each task in this process.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import threading
import time
from typing import Any

from reachpark.errors import ConfigError


class InlineExecutor(cf.Executor):
    """Runs each task at submission, in this process (``executor=None``)."""

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        fut: cf.Future[Any] = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # pragma: no cover - execute_run never raises
            if isinstance(exc, KeyboardInterrupt):
                raise
            fut.set_exception(exc)
        return fut


#: Thread-count variables of the numerical libraries (OpenMP, OpenBLAS, MKL, numba).
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)

__all__ = [
    "THREAD_VARIABLES",
    "InlineExecutor",
    "process_pool",
    "stop_pool",
    "worker_gone",
    "worker_init",
]


def process_pool(workers: int, *, threads_per_worker: int = 1) -> cf.ProcessPoolExecutor:
    """A local process pool for sweeps that does not oversubscribe the CPUs.

    ``workers`` fresh (spawned) processes whose numerical libraries use
    ``threads_per_worker`` threads each: a simulation is small linear algebra, where
    extra BLAS/OpenMP threads only compete with the other workers. The thread-count
    variables of OpenMP, OpenBLAS, MKL and numexpr (:data:`THREAD_VARIABLES` but numba's)
    are set in ``os.environ`` where they are not set already (the spawned workers
    inherit them; this process's own libraries are initialised and keep their thread
    counts). numba's is set in each worker only (:func:`worker_init`): numba re-reads
    ``NUMBA_NUM_THREADS`` whenever it compiles and refuses a value other than the one
    its threads started with, so changing it here would break this process's next
    compile. As with every spawned pool, a script that creates one must guard its
    entry point with ``if __name__ == "__main__":``.

    Parameters
    ----------
    workers : int
        Number of processes (>= 1).
    threads_per_worker : int
        Threads per process of OpenMP, OpenBLAS, MKL and numba.
    """
    import multiprocessing

    if workers < 1 or threads_per_worker < 1:
        raise ConfigError(
            f"workers = {workers!r}, threads_per_worker = {threads_per_worker!r}: "
            "expected integers >= 1"
        )
    for var in THREAD_VARIABLES:
        if var != "NUMBA_NUM_THREADS":
            os.environ.setdefault(var, str(threads_per_worker))
    return cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=worker_init,
        initargs=(os.getpid(), threads_per_worker),
    )


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def worker_init(parent: int, numba_threads: int | None = None) -> None:
    """Initialiser of sweep worker processes: they die with their parent.

    A worker ignores SIGINT (Ctrl-C reaches the whole process group; the parent
    decides what to do with the runs in flight) and exits when ``parent`` dies, even by
    SIGKILL: ``PR_SET_PDEATHSIG`` on Linux, a thread watching the parent elsewhere. The
    multiprocessing resource tracker exits in turn when its last client is gone. With
    ``numba_threads``, the worker's numba uses that many threads (unless the user set
    ``NUMBA_NUM_THREADS``).
    """
    import signal

    if numba_threads is not None and "NUMBA_NUM_THREADS" not in os.environ:
        if "numba" in sys.modules:  # imported with the parent's main module
            import numba

            numba.set_num_threads(max(1, min(numba_threads, numba.config.NUMBA_NUM_THREADS)))
        else:
            os.environ["NUMBA_NUM_THREADS"] = str(numba_threads)

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        if libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl")
    except (OSError, AttributeError):
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:  # the parent died before the death signal was set
        os._exit(1)


def stop_pool(executor: cf.Executor) -> None:
    """Stop a process pool now: queued runs cancelled, running workers terminated
    (after Ctrl-C, instead of waiting for the runs in flight).

    A worker still alive 5 s after SIGTERM gets SIGKILL, and the call returns once
    every worker has ended (:func:`worker_gone`; at most 10 s more). The workers are taken before
    the shutdown: ``ProcessPoolExecutor.shutdown`` drops
    its table of processes, and a worker left running would keep this process from
    exiting until its run ends (the interpreter joins the pool's threads at exit).
    """
    procs = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=5)
        if proc.is_alive():  # SIGTERM blocked (a mask inherited from a thread) or ignored
            proc.kill()
            proc.join(timeout=5)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not all(worker_gone(p) for p in procs):
        time.sleep(0.02)


def worker_gone(proc: Any) -> bool:
    """Whether the worker process ``proc`` has ended: its exit code is known, or its
    pid no longer exists (another waiter of this process reaped it, e.g. a
    ``waitpid(-1)`` of a library's child watcher: then ``multiprocessing`` never
    learns its exit code and ``is_alive()`` stays true)."""
    if proc.exitcode is not None:
        return True
    try:
        os.kill(proc.pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # the pid was reused by another user's process
        return True
    return False
