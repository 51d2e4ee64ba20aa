"""Size preflight: the memory and work of a job, estimated before it starts.

A job that cannot fit (a reachable-set grid of 10^11 poses, a 10^5-step MPC horizon,
a sweep of 10^16 runs) is refused at once with the estimate in the message, instead
of running for minutes and dying on an allocation or filling the machine.

* :data:`MEMORY_LIMIT_GIB` -- the largest estimated allocation accepted, 4 GiB by
  default, or ``$REACHPARK_MEMORY_LIMIT_GIB`` (the command line's ``--force`` lifts it
  for the job it is given to);
* :data:`MAX_RUNS` -- runs of one sweep (each run is 1-2 s of CPU);
* :data:`MAX_LOT_EXTENT_M` -- the size of a lot (a parking lot, not a country).
"""

from __future__ import annotations

import math
import os
from typing import Any

from reachpark.errors import ConfigError

__all__ = [
    "MAX_LOT_EXTENT_M",
    "MAX_RUNS",
    "MEMORY_LIMIT_GIB",
    "check_lot_extent",
    "check_memory",
    "check_mpc_horizon",
    "check_reachable_grid",
    "check_runs",
    "format_bytes",
    "memory_limit",
]

#: Default limit of one estimated allocation [GiB].
MEMORY_LIMIT_GIB = 4.0
#: Runs of one sweep at most (without ``--force``).
MAX_RUNS = 100_000
#: Largest extent of a lot [m].
MAX_LOT_EXTENT_M = 1000.0
#: Bytes per grid pose of a reachable set (two boolean masks).
_BYTES_PER_POSE = 2
#: CPU seconds of one closed-loop run (for the work estimate of a sweep).
_SECONDS_PER_RUN = 1.5


def memory_limit() -> float:
    """The limit in bytes (``$REACHPARK_MEMORY_LIMIT_GIB`` or :data:`MEMORY_LIMIT_GIB`)."""
    env = os.environ.get("REACHPARK_MEMORY_LIMIT_GIB", "")
    try:
        gib = float(env) if env else MEMORY_LIMIT_GIB
    except ValueError:
        raise ConfigError(
            f"REACHPARK_MEMORY_LIMIT_GIB = {env!r}: expected a number of GiB"
        ) from None
    if not gib > 0:
        raise ConfigError(f"REACHPARK_MEMORY_LIMIT_GIB = {env!r}: expected a number > 0")
    return gib * 2**30


def format_bytes(n: float) -> str:
    """``1.5 GiB``, ``538 GiB``, ``1.2 TiB``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover


def check_memory(what: str, nbytes: float, *, force: bool = False) -> None:
    """Raise :class:`ConfigError` when ``nbytes`` exceeds :func:`memory_limit`."""
    limit = memory_limit()
    if force or nbytes <= limit:
        return
    raise ConfigError(
        f"{what}: needs about {format_bytes(nbytes)} of memory, more than the limit of "
        f"{format_bytes(limit)} (set $REACHPARK_MEMORY_LIMIT_GIB, or --force on the command "
        "line, to run it anyway)"
    )


def check_reachable_grid(shape: tuple[int, int, int], what: str, *, force: bool = False) -> None:
    """Refuse a reachable-set grid whose masks do not fit (``shape`` = (nx, ny, npsi))."""
    n = math.prod(shape)
    check_memory(
        f"{what}: a grid of {shape[0]} x {shape[1]} x {shape[2]} = {n:.3g} poses",
        _BYTES_PER_POSE * n,
        force=force,
    )


def check_mpc_horizon(horizon: int, *, force: bool = False) -> None:
    """Refuse an MPC horizon whose QP set-up (a dense cost matrix of the 4 N + 3
    variables) does not fit."""
    nv = 4 * int(horizon) + 3
    check_memory(f"controller.mpc.horizon = {horizon}", 8.0 * nv * nv, force=force)


def check_runs(n_runs: int, what: str, *, max_runs: int | None = MAX_RUNS) -> None:
    """Refuse a sweep of more than ``max_runs`` runs (None: no limit)."""
    if max_runs is None or n_runs <= max_runs:
        return
    cpu_h = n_runs * _SECONDS_PER_RUN / 3600
    raise ConfigError(
        f"{what}: {n_runs:.3g} runs, about {cpu_h:.3g} CPU hours at "
        f"{_SECONDS_PER_RUN} s per run; the limit is {max_runs} runs (--force to run it "
        "anyway, or fewer parameter values or seeds)"
    )


def check_lot_extent(bounds: Any, what: str) -> None:
    """Refuse a lot larger than :data:`MAX_LOT_EXTENT_M` (``bounds`` = xmin, ymin,
    xmax, ymax)."""
    xmin, ymin, xmax, ymax = (float(b) for b in bounds)
    extent = max(xmax - xmin, ymax - ymin)
    if not math.isfinite(extent) or extent > MAX_LOT_EXTENT_M:
        raise ConfigError(
            f"{what}: spans {extent:.4g} m; expected a lot of at most {MAX_LOT_EXTENT_M:g} m"
        )
