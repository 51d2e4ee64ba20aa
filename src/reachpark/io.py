"""File formats of reachpark runs and safe writes (thin layer at the edge; numerics
never import it).

* ``plan.json`` -- ``reachpark.plan/1`` (see :meth:`reachpark.Plan.to_dict`);
* ``trajectory.csv`` -- one row per plant step, header
  ``t,x,y,psi,v,steer,steer_cmd,direction,x_ref,y_ref,psi_ref,e_lat,e_psi``;
* ``metrics.json`` -- the metrics of the run plus every parameter, and ``files``: the
  SHA-256 of every file the run wrote, so that a reader can tell files of one run from
  leftovers of another.

Every write goes through :func:`atomic_path`: a unique temporary file in the target's
directory, renamed into place when complete and removed on failure, so a reader sees
the old file or the new one, never a part. :func:`output_lock` keeps a second process
from writing an output that one is writing.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from reachpark._version import __version__
from reachpark.atomic import atomic_path, umask, write_text
from reachpark.config import to_mapping
from reachpark.errors import ConfigError, OutputError
from reachpark.limits import read_input_text

if TYPE_CHECKING:
    from reachpark.planning.plan import Plan
    from reachpark.simulation.run import SimulationResult
    from reachpark.simulation.tracking import TrackingResult

__all__ = [
    "RUN_FILES",
    "TRAJECTORY_COLUMNS",
    "FigureWriter",
    "RunRecord",
    "atomic_path",
    "check_metrics",
    "check_run_dir_target",
    "file_digest",
    "fresh_directory",
    "number_text",
    "output_lock",
    "read_run_dir",
    "read_trajectory_csv",
    "safe_name",
    "save_simulation",
    "write_json",
    "write_plan_json",
    "write_text",
]

#: Files of a run directory that :func:`save_simulation` owns (figures come on top).
RUN_FILES = ("plan.json", "trajectory.csv", "metrics.json")
_RUN_FIGURES = ("plan.png", "tracking.png", "steering.png", "errors.png")


#: Columns of ``trajectory.csv``, in order: the closed-loop log of the tracking module
#: (``reachpark.simulation.tracking.LOG_COLUMNS``, spelt out here so that this module
#: stays light for the command line and the caches).
TRAJECTORY_COLUMNS = (
    "t",
    "x",
    "y",
    "psi",
    "v",
    "steer",
    "steer_cmd",
    "direction",
    "x_ref",
    "y_ref",
    "psi_ref",
    "e_lat",
    "e_psi",
)


#: Characters a name keeps in a file name; every other one becomes ``-``.
_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-")


def safe_name(text: str) -> str:
    """The one way a name (of a run, scenario, study, section) becomes a file name.

    The result is a single path component inside the directory it is joined to (no
    ``/``, no ``..``, no leading dot or dash, ASCII letters, digits, ``.``, ``_`` and
    ``-`` only, at most 120 characters) and distinct names give distinct results: a
    name that is already safe is kept as it is, any other gets the first 8 hex digits
    of its SHA-256 appended (``a/b`` and ``a b`` no longer share ``a-b``).

    Examples
    --------
    >>> safe_name("7m-bottom")
    '7m-bottom'
    >>> safe_name("a/b"), safe_name("a b")
    ('a-b-c14cddc0', 'a-b-c8687a08')
    >>> safe_name("../../etc")
    'etc-74ccf3c5'
    """
    text = str(text)
    kept = "".join(c if c in _NAME_CHARS else "-" for c in text)
    kept = kept.lstrip(".-")[:120]
    if kept == text and kept:
        return kept
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{kept.rstrip('.-')}-{digest}" if kept.rstrip(".-") else f"n-{digest}"


def file_digest(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@contextlib.contextmanager
def output_lock(path: str | os.PathLike[str]) -> Iterator[None]:
    """Hold an exclusive lock on an output while writing it, or refuse at once.

    The lock is ``.<name>.lock`` next to ``path`` (an advisory ``flock``, released by
    the operating system when the holder dies, so a killed process never leaves a
    stale lock); it is removed on release.

    Raises
    ------
    OutputError
        Another process holds the lock.
    """
    p = FsPath(path)
    lock = p.with_name(f".{p.name}.lock")
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no locking
        yield
        return
    p.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise OutputError(
                f"{p}: another process (pid {holder}) is writing it; wait for it to finish "
                "or choose another output"
            ) from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:  # not a lock file its previous holder removed meanwhile
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(fd)


@contextlib.contextmanager
def fresh_directory(
    out: str | os.PathLike[str], *, marker: str, what: str, force: bool = False
) -> Iterator[FsPath]:
    """A fresh temporary directory to write the output directory ``out`` into, swapped
    in when the writer succeeds and removed when it fails.

    ``out`` must be new, empty, or an output of the same kind (it holds ``marker``,
    e.g. ``report.json``); a non-empty directory of something else is refused unless
    ``force``. The swap merges: what ``out`` held and the new output does not write
    (inputs, the user's files, subdirectories) is carried over (hard links, or moved
    after the swap), so nothing is deleted; files of the same name are replaced. One
    writer at a time (:func:`output_lock`), so two commands never mix their outputs; a
    reader sees the old directory or the new one.

    Raises
    ------
    OutputError
        ``out`` is a file, another process writes it, or it is a non-empty directory
        without ``marker`` (and not ``force``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()) / "rep"
    >>> d.mkdir(); _ = (d / "report.json").write_text("{}"); _ = (d / "mine.txt").write_text("x")
    >>> with fresh_directory(d, marker="report.json", what="report") as tmp:
    ...     _ = (tmp / "report.json").write_text("{}")
    ...     _ = (tmp / "index.html").write_text("<html>")
    >>> sorted(p.name for p in d.iterdir())
    ['index.html', 'mine.txt', 'report.json']
    """
    out = FsPath(os.path.abspath(out))
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a directory; expected a {what} directory")
    if out.is_dir() and any(out.iterdir()) and not (out / marker).is_file() and not force:
        raise OutputError(
            f"{out}: a non-empty directory that holds no {what} (no {marker}); refusing to "
            f"write into it (its files of the same names would be replaced): choose a new "
            "or empty directory, or --force"
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    with output_lock(out):
        tmp = FsPath(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
        try:
            yield tmp
            os.chmod(tmp, 0o777 & ~umask())
            _merge_swap(tmp, out)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise


def _carry_over(old: FsPath, new: FsPath, rel: FsPath, moves: list[FsPath]) -> None:
    """Link into ``new`` every file of ``old`` that ``new`` lacks (recursively);
    directories ``new`` lacks are listed in ``moves`` (moved after the swap)."""
    for entry in old.iterdir():
        target = new / entry.name
        if entry.is_symlink() or not (entry.is_file() or entry.is_dir()):
            if not target.exists() and not target.is_symlink():
                moves.append(rel / entry.name)
        elif entry.is_dir():
            if target.is_dir() and not target.is_symlink():
                _carry_over(entry, target, rel / entry.name, moves)
            elif not target.exists():
                moves.append(rel / entry.name)
        elif not target.exists():
            try:
                os.link(entry, target)
            except OSError:
                shutil.copy2(entry, target)


def _merge_swap(new: FsPath, out: FsPath) -> None:
    cwd = FsPath.cwd()
    if out.exists() and (out == cwd or out in cwd.parents):
        # never rename the working directory away: swap entry by entry instead
        for entry in sorted(new.iterdir()):
            if entry.is_dir() and not entry.is_symlink():
                _merge_swap(entry, out / entry.name)
            else:
                os.replace(entry, out / entry.name)
        new.rmdir()
        return
    if not out.exists():
        os.rename(new, out)
        return
    moves: list[FsPath] = []
    _carry_over(out, new, FsPath(), moves)
    aside = FsPath(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".old"))
    os.rename(out, aside / "d")
    try:
        os.rename(new, out)
    except BaseException:
        os.rename(aside / "d", out)
        aside.rmdir()
        raise
    for rel in moves:  # the old directory's own subdirectories and links
        os.rename(aside / "d" / rel, out / rel)
    shutil.rmtree(aside, ignore_errors=True)


def _clean(obj: Any) -> Any:
    obj = to_mapping(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    return obj


def write_json(data: Any, path: str | os.PathLike[str]) -> None:
    """Write JSON atomically (a temporary file, then rename); NaN/inf become null."""
    write_text(path, json.dumps(_clean(data), indent=1))


def write_plan_json(plan: Plan, path: str | os.PathLike[str]) -> None:
    """Write a plan in the ``reachpark.plan/1`` format.

    The heading of the path is unwrapped (continuous from sample to sample, no 2 pi
    jumps), so that consumers can difference and interpolate it.
    """
    doc = plan.to_dict()
    path_doc = doc.get("path")
    if isinstance(path_doc, dict) and path_doc.get("psi"):
        path_doc["psi"] = np.unwrap(np.asarray(path_doc["psi"], dtype=float)).tolist()
    write_json(doc, path)


def number_text(v: Any) -> str:
    """The text of a number in every file reachpark writes: exact round trip.

    Floats are written as their shortest ``repr`` (``float(number_text(v)) == v`` for
    every finite float, and ``nan`` / ``inf`` / ``-inf`` as such), integers and
    booleans as integers, so a coordinate of 3.46e6 m keeps every bit instead of the
    six digits of ``%g`` (32 cm at that distance from the origin).

    Examples
    --------
    >>> number_text(3456789.0123456789), number_text(np.float32(0.1)), number_text(True)
    ('3456789.012345679', '0.10000000149011612', '1')
    >>> float(number_text(0.1 + 0.2)) == 0.1 + 0.2
    True
    """
    if isinstance(v, bool | np.bool_):
        return str(int(v))
    if isinstance(v, int | np.integer):
        return str(int(v))
    return repr(float(v))


def write_trajectory_csv(tracking: TrackingResult, path: str | os.PathLike[str]) -> None:
    """Write the closed-loop log, one row per plant step (heading unwrapped)."""
    columns = TRAJECTORY_COLUMNS
    table = tracking.log_table()
    cols = [np.asarray(table[c]) for c in columns]
    for i, c in enumerate(columns):
        if c in ("psi", "psi_ref") and cols[i].size:
            cols[i] = np.unwrap(cols[i].astype(float))
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in zip(*cols, strict=True):
            w.writerow([number_text(v) for v in row])


#: What draws the figures of a run into a directory and returns their paths (e.g.
#: :func:`reachpark.reports.plots.save_run_figures`): file formats never draw.
FigureWriter = Callable[["SimulationResult", FsPath], Iterable[FsPath]]


def _write_run_files(
    result: SimulationResult, out: FsPath, figures: FigureWriter | None
) -> list[str]:

    names = ["plan.json"]
    write_plan_json(result.plan, out / "plan.json")
    if result.tracking is not None:
        write_trajectory_csv(result.tracking, out / "trajectory.csv")
        names.append("trajectory.csv")
    if figures:
        names.extend(FsPath(p).name for p in figures(result, out))
    metrics = {
        "format": "reachpark.metrics/1",
        "scenario": result.scenario.name,
        "success": bool(result.success),
        "status": result.status,
        "message": result.message,
        "reachpark_version": __version__,
        **result.metrics,
        **({"safety_log": log} if (log := _safety_log(result)) else {}),
        "parameters": result.scenario.to_dict(),
        "files": {n: file_digest(out / n) for n in names},
    }
    write_json(metrics, out / "metrics.json")
    return [*names, "metrics.json"]


def _safety_log(result: SimulationResult) -> dict[str, Any]:
    """The safety monitor's stops and replans of a run (empty without events)."""
    return result.tracking.safety_log if result.tracking is not None else {}


def _read_metrics(path: FsPath) -> dict[str, Any] | None:
    try:
        doc = json.loads(read_input_text(path, "MAX_DATA_BYTES"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def check_run_dir_target(out: FsPath) -> set[str]:
    """Files of an earlier run in ``out`` that a new run replaces.

    Only files this module writes are ever replaced or removed: the run files, the
    figures, and a file ``metrics.json`` lists only while its digest is still the one
    recorded there (a file the user put there or edited under a listed name is kept).

    Raises
    ------
    OutputError
        ``out`` is a file, or a non-empty directory that holds no run.
    """
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a directory")
    if not out.is_dir() or not any(out.iterdir()):
        return set()
    old = _read_metrics(out / "metrics.json")
    if old is None or old.get("format") != "reachpark.metrics/1":
        raise OutputError(
            f"{out}: a directory that is not a reachpark run directory (no metrics.json "
            "of a run); refusing to write into it: choose a new or empty directory"
        )
    listed = old.get("files")
    owned = set(RUN_FILES) | set(_RUN_FIGURES)
    if isinstance(listed, dict):
        for n, digest in listed.items():
            if not isinstance(n, str) or n in owned or safe_name(n) != n:
                continue
            f = out / n
            if f.is_file() and not f.is_symlink() and file_digest(f) == digest:
                owned.add(n)
    return {n for n in owned if (out / n).is_file() and not (out / n).is_symlink()}


def save_simulation(
    result: SimulationResult,
    out_dir: str | os.PathLike[str],
    *,
    figures: FigureWriter | None = None,
) -> list[FsPath]:
    """Write ``plan.json``, ``trajectory.csv``, ``metrics.json`` (and figures) of a run.

    ``figures(result, directory)``, when given, draws the run's figures into the
    directory the files are written to and returns their paths (the command line passes
    :func:`reachpark.reports.plots.save_run_figures`); they are part of the run like
    its other files.

    The files are written into a temporary directory next to ``out_dir`` first; a new
    ``out_dir`` is that directory renamed into place. An existing run directory is
    swapped: it is renamed aside, the new one renamed into place, and the files there
    that are no run's (see :func:`check_run_dir_target`) moved over, so a failure at
    any step leaves the old run (or the new one) whole, and the directory always holds
    one run. A directory that is not empty and holds no run is refused.
    ``metrics.json`` records the SHA-256 of every other file (checked by
    :func:`read_run_dir`).

    Returns the paths written.

    Raises
    ------
    OutputError
        ``out_dir`` is a file, or a non-empty directory that is not a run directory.
    """
    if figures and not callable(figures):
        raise ConfigError(
            f"figures = {figures!r}: expected None or a callable figures(result, directory) "
            "that draws the run's figures (reachpark.reports.plots.save_run_figures)"
        )
    out = FsPath(out_dir)
    stale = check_run_dir_target(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = FsPath(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        names = _write_run_files(result, tmp, figures)
        os.chmod(tmp, 0o777 & ~umask())
        if out.is_dir() and any(out.iterdir()):
            _swap_run_dir(tmp, out, stale | set(names))
        else:
            os.replace(tmp, out)  # a new (or empty) directory: one atomic step
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return [out / n for n in names]


def _swap_run_dir(new: FsPath, out: FsPath, replaced: set[str]) -> None:
    """Put the run directory ``new`` in place of the run directory ``out``; the files
    of ``out`` not in ``replaced`` (the user's) move into it."""
    for f in out.iterdir():
        if f.name not in replaced and f.is_file() and not f.is_symlink():
            os.link(f, new / f.name)  # the user's file, in both until the swap
    keep = [f.name for f in out.iterdir() if f.name not in replaced]
    if any(not (new / n).exists() for n in keep):  # a directory or a link: keep it all
        raise OutputError(
            f"{out}: holds {', '.join(sorted(n for n in keep if not (new / n).exists()))} "
            "besides the run; refusing to replace it: choose a new or empty directory"
        )
    old = FsPath(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".old"))
    os.rename(out, old / "run")
    try:
        os.rename(new, out)
    except BaseException:
        os.rename(old / "run", out)
        old.rmdir()
        raise
    shutil.rmtree(old, ignore_errors=True)


@dataclass(frozen=True)
class RunRecord:
    """The files of one ``reachpark simulate`` output directory."""

    path: FsPath
    plan: dict[str, Any]
    trajectory: dict[str, np.ndarray]
    metrics: dict[str, Any]


def _read_json(p: FsPath, name: str) -> dict[str, Any]:
    try:
        doc = json.loads(read_input_text(p / name, "MAX_DATA_BYTES"))
    except FileNotFoundError:
        raise ConfigError(f"{p}: not a reachpark run directory (missing {name})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{p / name}: not a UTF-8 text file") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{p / name}: invalid JSON ({exc})") from None
    except OSError as exc:
        raise ConfigError(f"{p / name}: cannot read ({exc.strerror})") from None
    if not isinstance(doc, dict):
        raise ConfigError(f"{p / name}: expected a JSON object, got {type(doc).__name__}")
    return doc


def read_trajectory_csv(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Columns of a ``trajectory.csv`` (float arrays by header name).

    Raises
    ------
    ConfigError
        The file is not UTF-8, lacks the ``t, x, y, psi`` columns, has a row of another
        length than the header (a cut file) or a cell that is not a number.
    """
    p = FsPath(path)
    try:
        text = read_input_text(p, "MAX_DATA_BYTES")
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except UnicodeDecodeError:
        raise ConfigError(f"{p}: not a trajectory file (not UTF-8 text)") from None
    except csv.Error as exc:
        raise ConfigError(f"{p}: not a trajectory file ({exc})") from None
    header = rows[0] if rows else []
    missing = [c for c in ("t", "x", "y", "psi") if c not in header]
    if missing:
        raise ConfigError(f"{p}: not a trajectory file (no column {', '.join(missing)})")
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ConfigError(
                f"{p}: line {i + 2} has {len(row)} fields, the header {len(header)} "
                "(a cut or damaged file)"
            )
        try:
            data[i] = [float(v) for v in row]
        except ValueError:
            raise ConfigError(f"{p}: line {i + 2}: expected numbers, got {row!r}") from None
    return {name: data[:, j] for j, name in enumerate(header)}


#: Keys of ``metrics.json`` and the types a reader relies on (``bool`` is checked
#: before numbers: JSON ``true`` is no metric value).
_METRIC_TYPES: dict[str, tuple[type, ...]] = {
    "format": (str,),
    "scenario": (str,),
    "success": (bool,),
    "status": (str,),
    "message": (str,),
    "collision_free": (bool,),
    "plan_success": (bool,),
    "parameters": (dict,),
    "files": (dict,),
}


def check_metrics(doc: dict[str, Any], where: str | os.PathLike[str]) -> None:
    """Check the types of a ``metrics.json`` document before anything reads it.

    ``"success": "no"`` must never show as a success, and a metric that is a string
    never as a number: ``success``, ``collision_free`` and ``plan_success`` are JSON
    booleans, ``format``, ``scenario``, ``status`` and ``message`` strings, and every
    other top-level value a number, ``null`` (not finite), a string, a list or a table.
    ``format`` is ``reachpark.metrics/1``.

    Raises
    ------
    ConfigError
        Naming the file, the key, its value and the type expected.

    Examples
    --------
    >>> check_metrics({"format": "reachpark.metrics/1", "success": "no"}, "metrics.json")
    Traceback (most recent call last):
    ...
    reachpark.errors.ConfigError: metrics.json: success = 'no': expected true or false ...
    """
    fmt = doc.get("format")
    if fmt != "reachpark.metrics/1":
        raise ConfigError(
            f"{where}: format = {fmt!r}: expected 'reachpark.metrics/1' (not a metrics file "
            "of 'reachpark simulate')"
        )
    if "success" not in doc:
        raise ConfigError(f"{where}: success: missing (a damaged or edited file; run it again)")
    for key, types in _METRIC_TYPES.items():
        v = doc.get(key)
        if key not in doc or (v is None and key not in ("success", "format")):
            continue
        ok = isinstance(v, types) and (bool in types or not isinstance(v, bool))
        if not ok:
            what = "true or false" if bool in types else f"a JSON {types[0].__name__}"
            raise ConfigError(
                f"{where}: {key} = {v!r}: expected {what} (a damaged or edited file; run it again)"
            )
    for key, v in doc.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{where}: {key} = {v!r}: expected a finite number or null")


def read_run_dir(path: str | os.PathLike[str]) -> RunRecord:
    """Read a run directory written by :func:`save_simulation`.

    Files listed in ``metrics.json`` must have the digests recorded there (they belong
    to that run); a ``trajectory.csv`` the run did not write is ignored.

    Raises
    ------
    ConfigError
        If the directory is missing, lacks ``plan.json`` / ``metrics.json``, a file is
        unreadable, or its files do not belong to one run.
    """
    p = FsPath(path)
    if not p.is_dir():
        raise ConfigError(f"{p}: not a directory")
    plan = _read_json(p, "plan.json")
    metrics = _read_json(p, "metrics.json")
    check_metrics(metrics, p / "metrics.json")
    listed = metrics.get("files")
    if isinstance(listed, dict):
        for name, digest in listed.items():
            f = p / str(name)
            if not f.is_file():
                raise ConfigError(f"{p}: {name} of this run is missing; run it again")
            if file_digest(f) != digest:
                raise ConfigError(
                    f"{p}: {name} was changed or comes from another run (its digest differs "
                    "from the one in metrics.json); run it again"
                )
    tpath = p / "trajectory.csv"
    traj: dict[str, np.ndarray] = {}
    if tpath.is_file() and (not isinstance(listed, dict) or "trajectory.csv" in listed):
        traj = read_trajectory_csv(tpath)
    return RunRecord(p, plan, traj, metrics)
