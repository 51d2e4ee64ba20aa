"""Size preflight: the memory and work of a job, estimated before it starts.

A job that cannot fit (a reachable-set grid of 10^11 poses, a 10^5-step MPC horizon,
a sweep of 10^16 runs) is refused at once with the estimate in the message, instead
of running for minutes and dying on an allocation or filling the machine.

* :data:`MEMORY_LIMIT_GIB` -- the largest estimated allocation accepted, 4 GiB by
  default, or ``$REACHPARK_MEMORY_LIMIT_GIB`` (the command line's ``--force`` lifts it
  for the job it is given to);
* :data:`MAX_RUNS` -- runs of one sweep (each run is 1-2 s of CPU);
* :data:`MAX_LOT_EXTENT_M` -- the size of a lot (a parking lot, not a country);
* :data:`MAX_WORLD_COORDINATE_M` -- the distance of a world lot from its frame's
  origin at which a double still keeps millimetres (map coordinates such as UTM are
  far inside it).
"""

from __future__ import annotations

import math
import os
import stat
from typing import Any

from reachpark.errors import ConfigError

__all__ = [
    "MAX_DATA_BYTES",
    "MAX_INPUT_BYTES",
    "MAX_LOT_EXTENT_M",
    "MAX_MPC_WORK",
    "MAX_PATH_SAMPLES",
    "MAX_ROLLOUT_STEPS",
    "MAX_RUNS",
    "MAX_SIM_STEPS",
    "MAX_WORLD_COORDINATE_M",
    "MEMORY_LIMIT_GIB",
    "cells",
    "check_lot_extent",
    "check_memory",
    "check_mpc_horizon",
    "check_planning",
    "check_reachable_grid",
    "check_reachable_steps",
    "check_runs",
    "check_tracking",
    "check_work",
    "check_world_coordinates",
    "format_bytes",
    "memory_limit",
    "preflight",
    "read_input",
    "read_input_text",
]

#: Default limit of one estimated allocation [GiB].
MEMORY_LIMIT_GIB = 4.0
#: Runs of one sweep at most (without ``--force``).
MAX_RUNS = 100_000
#: Largest extent of a lot [m].
MAX_LOT_EXTENT_M = 1000.0
#: Largest world coordinate of a lot [m]: a double's spacing there is 2 mm (at 1e15 m
#: it is 0.125 m).
MAX_WORLD_COORDINATE_M = 1e13
#: Largest input file of parameters (a scenario, study, --config, TPCAP case) [bytes].
MAX_INPUT_BYTES = 16 * 2**20
#: Largest input file of data (results, trajectories, run and report files) [bytes].
MAX_DATA_BYTES = 2**30
#: Steps of one clothoid rollout at most (30 m at 0.02 m: 1,500).
MAX_ROLLOUT_STEPS = 100_000
#: Samples of one path check at most (a 100 m path at 5 cm: 2,000).
MAX_PATH_SAMPLES = 10_000_000
#: Plant steps of one closed-loop run at most (120 s at 10 ms: 12,000).
MAX_SIM_STEPS = 10_000_000
#: MPC horizon x control steps of one run at most (25 x 12,000 = 3e5 by default).
MAX_MPC_WORK = 1.5e7
#: Length of the longest path a plan may have, per metre of the lot's extent.
_PATH_LENGTH_PER_EXTENT = 10.0
#: Bytes per cell of Hybrid A*'s search grid (cost and closed flag).
_BYTES_PER_SEARCH_CELL = 9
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


def check_reachable_steps(bounds: Any, config: Any, *, force: bool = False) -> None:
    """Refuse the steps of a reachable-set grid (``config``, a ReachableConfig) on a lot
    of ``bounds`` whose grid or distance field cannot fit in memory, before the grid's
    axes are built (a step of 1e-320 gives an infinite count, never an ``int(inf)``);
    :func:`reachpark.planning.reachable.check_reachable` then checks the exact grid."""
    xmin, ymin, xmax, ymax = (float(b) for b in bounds)
    steps = (config.resolution_x, config.resolution_y, config.resolution_psi_deg)
    rough = (
        (xmax - xmin) / steps[0] + 1,
        (ymax - ymin) / steps[1] + 1,
        360.0 / steps[2] + 1,
    )
    what = f"planner.reachable.resolution = {steps}"
    if not max(rough) <= 1e7:  # also inf / nan (a step of 1e-320): never int() them
        check_memory(
            f"{what}: a grid of {rough[0]:.3g} x {rough[1]:.3g} x {rough[2]:.3g} poses",
            _BYTES_PER_POSE * math.prod(rough),
            force=force,
        )
    df_cells = cells(xmax - xmin, config.df_resolution) * cells(ymax - ymin, config.df_resolution)
    check_memory(
        f"planner.reachable.df_resolution = {config.df_resolution!r}: a distance field of "
        f"{df_cells:.3g} cells",
        8.0 * df_cells,
        force=force,
    )


def cells(extent: float, step: float) -> float:
    """Samples of ``extent`` at ``step`` (+1), as a float: ``inf`` for a step so small
    that the quotient overflows, never an ``int(inf)``."""
    n = float(extent) / float(step) + 1.0  # a float quotient overflows to inf
    return n if math.isfinite(n) else math.inf


def check_work(what: str, units: float, limit: str, unit: str, *, force: bool = False) -> None:
    """Raise :class:`ConfigError` when a job's count of ``unit`` exceeds the limit
    named ``limit`` (a constant of this module, named in the message)."""
    bound = float(globals()[limit])
    if force or units <= bound:
        return
    raise ConfigError(
        f"{what}: {units:.3g} {unit}, more than the limit reachpark.limits.{limit} = "
        f"{bound:.3g}: expected a coarser step or a shorter job"
    )


def check_mpc_horizon(horizon: int, *, force: bool = False, n_steps: float = 12_000) -> None:
    """Refuse an MPC horizon whose QP set-up (a dense cost matrix of the 4 N + 3
    variables) does not fit, or whose solves over ``n_steps`` control steps exceed
    :data:`MAX_MPC_WORK` (horizon x steps: 25 x 12,000 by default)."""
    nv = 4 * int(horizon) + 3
    what = f"controller.mpc.horizon = {horizon}"
    check_memory(what, 8.0 * nv * nv, force=force)
    check_work(
        f"{what} over {n_steps:.3g} control steps",
        float(horizon) * n_steps,
        "MAX_MPC_WORK",
        "horizon-steps of QP solves",
        force=force,
    )


def check_tracking(scenario: Any, *, force: bool = False) -> None:
    """Preflight of a closed-loop run: the plant's steps (``plant.max_duration /
    plant.ts``, each logged) and the MPC's horizon (memory and work)."""
    plant = scenario.plant
    steps = cells(plant.max_duration, plant.ts)
    check_work(
        f"plant.ts = {plant.ts!r} with plant.max_duration = {plant.max_duration!r}",
        steps,
        "MAX_SIM_STEPS",
        "plant steps",
        force=force,
    )
    check_mpc_horizon(scenario.controller.mpc.horizon, force=force, n_steps=steps)


def check_planning(scenario: Any, lot: Any, *, force: bool = False) -> None:
    """Preflight of planning ``scenario`` on ``lot`` (its parking-frame geometry): the
    clothoid rollouts' steps, the samples of every path check, Hybrid A*'s search grid
    and distance field, and the reachable set's grid and distance field.

    Examples
    --------
    >>> from reachpark.scenario import load_scenario
    >>> s = load_scenario("7m-free", {"planner.clothoid.step": 1e-9})
    >>> check_planning(s, s.build_lot())
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: planner.clothoid.step = 1e-09: ... rollout steps, more than ...
    """
    pc = scenario.planner
    xmin, ymin, xmax, ymax = (float(b) for b in lot.bounds)
    extent = max(xmax - xmin, ymax - ymin)
    cl = pc.clothoid
    for name in ("step", "plan_step"):
        check_work(
            f"planner.clothoid.{name} = {getattr(cl, name)!r}: a rollout of "
            f"planner.clothoid.max_length = {cl.max_length!r} m",
            cells(cl.max_length, getattr(cl, name)),
            "MAX_ROLLOUT_STEPS",
            "rollout steps",
            force=force,
        )
    ha = pc.hybrid_astar
    path_len = _PATH_LENGTH_PER_EXTENT * extent + cl.max_length
    for what, step in (
        ("planner.verify_step", pc.verify_step),
        ("planner.hybrid_astar.collision_step", ha.collision_step),
        ("planner.hybrid_astar.path_step", ha.path_step),
    ):
        check_work(
            f"{what} = {step!r}: a path of up to {path_len:.3g} m",
            cells(path_len, step),
            "MAX_PATH_SAMPLES",
            "samples",
            force=force,
        )
    nxy = cells(xmax - xmin, ha.xy_resolution) * cells(ymax - ymin, ha.xy_resolution)
    nyaw = cells(2 * math.pi, ha.yaw_resolution)
    check_memory(
        f"planner.hybrid_astar.xy_resolution = {ha.xy_resolution!r}, "
        f"planner.hybrid_astar.yaw_resolution = "
        f"{ha.yaw_resolution!r}: a search grid of {nxy:.3g} x {nyaw:.3g} cells",
        _BYTES_PER_SEARCH_CELL * nxy * nyaw + 8.0 * nxy,
        force=force,
    )
    res = ha.distance_field_resolution
    check_memory(
        f"planner.hybrid_astar.distance_field_resolution = {res!r}: a distance field of "
        f"{cells(xmax - xmin, res) * cells(ymax - ymin, res):.3g} cells",
        8.0 * cells(xmax - xmin, res) * cells(ymax - ymin, res),
        force=force,
    )
    check_reachable_steps(lot.bounds, pc.reachable, force=force)


def preflight(scenario: Any, lot: Any = None, *, force: bool = False) -> None:
    """The one preflight of a run: :func:`check_planning` and :func:`check_tracking`
    (``lot`` default ``scenario.build_lot()``)."""
    check_planning(scenario, scenario.build_lot() if lot is None else lot, force=force)
    check_tracking(scenario, force=force)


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


def check_world_coordinates(coords: Any, what: str) -> None:
    """Refuse world coordinates (any nested sequence of numbers) farther than
    :data:`MAX_WORLD_COORDINATE_M` from the origin, where a double loses centimetres.

    Examples
    --------
    >>> check_world_coordinates([5e5, 5e6], "lot")
    >>> check_world_coordinates([1e15, 1e15], "lot.origin")
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: lot.origin: world coordinates up to 1e+15 m; expected at most ...
    """
    flat = [abs(float(v)) for v in _flat(coords)]
    far = max(flat, default=0.0)
    if math.isfinite(far) and far <= MAX_WORLD_COORDINATE_M:
        return
    raise ConfigError(
        f"{what}: world coordinates up to {far:.4g} m; expected at most "
        f"{MAX_WORLD_COORDINATE_M:.4g} m (a double's spacing at {far:.4g} m is "
        f"{math.ulp(far):.3g} m, so planned poses would lose their centimetres): give "
        "the lot relative to a nearer origin"
    )


def _flat(coords: Any) -> list[Any]:
    if isinstance(coords, list | tuple):
        return [v for c in coords for v in _flat(c)]
    return [coords]


def read_input(path: str | os.PathLike[str], limit: str = "MAX_INPUT_BYTES") -> bytes:
    """The bytes of an input file, read with a size limit (the constant named
    ``limit``), never from a special file.

    A FIFO, a device (``/dev/zero``, ``/dev/stdin``) or a directory is refused before
    anything is read (a FIFO is opened without blocking), and so is a file larger than
    the limit, whether its size says so or it grows while being read.

    Raises
    ------
    ConfigError
        Not a regular file, or larger than the limit (both named in the message).
    OSError
        The file cannot be opened or read.

    Examples
    --------
    >>> read_input("/dev/zero")
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: /dev/zero: not a regular file (a character device); ...
    """
    bound = int(globals()[limit])
    fd = os.open(os.fspath(path), os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = (
                "a directory"
                if stat.S_ISDIR(mode)
                else "a FIFO"
                if stat.S_ISFIFO(mode)
                else "a character device"
                if stat.S_ISCHR(mode)
                else "a special file"
            )
            raise ConfigError(f"{path}: not a regular file ({kind}); expected a file to read")
        chunks, size = [], 0
        while size <= bound:
            chunk = os.read(fd, min(1 << 20, bound + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > bound:
        raise ConfigError(
            f"{path}: larger than the limit reachpark.limits.{limit} = "
            f"{format_bytes(bound)}; expected a smaller file"
        )
    return b"".join(chunks)


def read_input_text(path: str | os.PathLike[str], limit: str = "MAX_INPUT_BYTES") -> str:
    """:func:`read_input` decoded as UTF-8 (a ``UnicodeDecodeError`` for other
    bytes, as :meth:`pathlib.Path.read_text` raises it)."""
    return read_input(path, limit).decode("utf-8")
