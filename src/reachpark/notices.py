"""What takes time, said before it happens: one-line notices for a person waiting.

Two things make a first run slow: the numerical kernels are compiled by numba on first
use in an environment (then loaded from numba's cache, in well under a second), and a
reachable set of a lot the cache has not seen is computed. Before each, a one-line
notice with an estimate goes to the logger ``reachpark.notice`` at level INFO.

The library stays silent by default (Python shows only warnings of an unconfigured
logger); the ``reachpark`` command turns the notices on (``--quiet`` turns them off),
and a script calls :func:`enable`.

Examples
--------
>>> import io, logging
>>> from reachpark import notices
>>> out = io.StringIO()
>>> handler = notices.enable(out)
>>> notices.notice("computing the reachable set of %s", "7m-bottom")
>>> out.getvalue()
'reachpark: computing the reachable set of 7m-bottom\\n'
>>> notices.disable(handler)
>>> notices.notice("not shown")
>>> out.getvalue().count("\\n")
1
"""

from __future__ import annotations

import logging
import sys
import threading
from typing import Any, TextIO

__all__ = [
    "COMPILE_ESTIMATE",
    "NOTICE_LOGGER",
    "disable",
    "enable",
    "install_compile_notice",
    "notice",
    "reachable_set_estimate",
    "reachable_set_notice",
]

#: Name of the logger of the notices.
NOTICE_LOGGER = "reachpark.notice"

#: What the first compile of the kernels costs. ``python benchmarks/bench_first_use.py``
#: (``reachpark plan 7m-bottom`` with an empty numba cache, then with a warm one, both
#: with an empty set cache) measured 148 s against 7.6 s on a 2-core machine at load
#: 1.2, and 443 s against 14.7 s at load 11.
COMPILE_ESTIMATE = "about 2-3 minutes on 2 idle cores, longer on a busy machine"

_logger = logging.getLogger(NOTICE_LOGGER)
_lock = threading.Lock()
_compile_listener: Any = None
_compile_said = False


def notice(message: str, *args: Any) -> None:
    """Log a notice (``message % args``) on :data:`NOTICE_LOGGER` at INFO."""
    _logger.info(message, *args)


def enable(stream: TextIO | None = None, *, compile_notice: bool = True) -> logging.Handler:
    """Show the notices on ``stream`` (default ``sys.stderr``) as ``reachpark: ...``.

    Parameters
    ----------
    stream : file-like, optional
        Where the notices go.
    compile_notice : bool
        Also say when numba starts compiling a kernel of reachpark
        (:func:`install_compile_notice`; imports numba).

    Returns
    -------
    logging.Handler
        The handler added; pass it to :func:`disable` to stop.
    """
    handler = logging.StreamHandler(stream if stream is not None else sys.stderr)
    handler.setFormatter(logging.Formatter("reachpark: %(message)s"))
    _logger.addHandler(handler)
    _logger.setLevel(logging.INFO)
    _logger.propagate = False
    if compile_notice:
        install_compile_notice()
    return handler


def disable(handler: logging.Handler) -> None:
    """Remove a handler of :func:`enable` (the notices are silent again when it was the
    last one)."""
    _logger.removeHandler(handler)
    if not _logger.handlers:
        _logger.setLevel(logging.NOTSET)
        _logger.propagate = True


def install_compile_notice(prefix: str = "reachpark") -> None:
    """Say once per process, when numba starts compiling a kernel of a module under
    ``prefix`` (not when it loads one from its cache), that the kernels are being
    compiled and about how long that takes (:data:`COMPILE_ESTIMATE`). Idempotent."""
    global _compile_listener
    with _lock:
        if _compile_listener is not None:
            return
        from numba.core import event

        class _FirstCompile(event.Listener):
            def on_start(self, ev: event.Event) -> None:
                global _compile_said
                disp = (ev.data or {}).get("dispatcher")
                module = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
                if _compile_said or not module.startswith(prefix):
                    return
                _compile_said = True
                notice(
                    "compiling the numerical kernels for this machine on first use (%s; "
                    "cached for later runs)",
                    COMPILE_ESTIMATE,
                )

            def on_end(self, ev: event.Event) -> None:
                return None

        _compile_listener = _FirstCompile()
        event.register("numba:compile", _compile_listener)


def reachable_set_estimate(grid_points: int, collision_only: bool) -> float:
    """Seconds that a reachable set of ``grid_points`` poses takes, roughly: the
    S_r rollouts and the collision pass about 1.0e6 poses/s, the collision pass alone
    (S_r cut from the vehicle's set) about 2.5e6 poses/s, on 2 cores (7m-bottom's 591,327
    poses in 0.37 s warm; ``python benchmarks/bench_reachable.py``). An estimate for a
    notice, not a promise.

    Examples
    --------
    >>> round(reachable_set_estimate(2_000_000, collision_only=False), 1)
    2.0
    """
    rate = 2.5e6 if collision_only else 1.0e6
    return grid_points / rate


def reachable_set_notice(what: str, grid_points: int, collision_only: bool = False) -> None:
    """A notice before a reachable set of ``what`` that takes more than about a second
    (:func:`reachable_set_estimate`); nothing for a shorter one."""
    secs = reachable_set_estimate(grid_points, collision_only)
    if secs > 1.0:
        notice(
            "computing the reachable set of %s: %s grid poses, about %.0f s",
            what,
            f"{grid_points:,}",
            secs,
        )
