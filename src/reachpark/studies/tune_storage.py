"""Where tuning studies live: Optuna storages (a SQLite file beside the study file by
default, or an RDB URL), the study definition their trials depend on, the sessions
that own running trials (a killed run's trials are marked failed) and the stored best
trial. Optuna is imported on use (the ``study`` extra).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import socket
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from reachpark.config import config_hash
from reachpark.errors import ConfigError, MissingDependencyError
from reachpark.studies.definition import Study

__all__ = [
    "StoredBest",
    "default_storage",
    "fail_orphans",
    "import_optuna",
    "load_or_create",
    "open_storage",
    "session_mark",
    "storage_error",
    "stored_best",
    "study_definition",
]

logger = logging.getLogger(__name__)


def import_optuna():
    try:
        import optuna
    except ImportError:
        raise MissingDependencyError(
            "tuning needs optuna, which is not installed; install the 'study' extra: "
            "pip install 'reachpark[study]'"
        ) from None
    return optuna


def default_storage(study: Study) -> str | None:
    """``sqlite:///<study file without .toml>.optuna.db`` (None: in memory)."""
    if not study.path:
        return None
    p = FsPath(study.path).resolve()
    return f"sqlite:///{p.with_name(p.stem + '.optuna.db')}"


def study_definition(study: Study) -> dict[str, Any]:
    """What a tuning study's trials depend on: the scenarios (with the fixed
    overrides), the seeds, the search space and the objective, and its hash.

    Stored in the Optuna study's user attributes; continuing a study from a file that
    defines another one is refused (its trials would mean something else).
    """

    tune = study.tune
    assert tune is not None
    space = {
        p.name: {
            "kind": p.kind,
            "low": p.low,
            "high": p.high,
            "log": p.log,
            "step": p.step,
            "choices": list(p.choices),
        }
        for p in tune.parameters
    }
    body = {
        "scenarios": [
            config_hash(dataclasses.replace(s, source="").to_dict()) for s in study.scenarios
        ],
        "seeds": list(study.seeds),
        "space": space,
        "weights": [list(w) for w in tune.weights],
        "penalties": [tune.failure_penalty, tune.collision_penalty],
    }
    return {"hash": config_hash(body), "parameters": sorted(space)}


def storage_error(url: str, exc: BaseException) -> ConfigError:
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    if len(first) > 160:
        first = first[:157] + "..."
    return ConfigError(f"storage = {url!r}: cannot open the Optuna storage ({first})")


def _check_sqlite(url: str) -> None:
    """Refuse an SQLite URL whose file cannot hold a database, before SQLAlchemy does
    (with a long traceback)."""
    path = FsPath(url.split(":///", 1)[1].split("?", 1)[0]) if ":///" in url else None
    if path is None or str(path) in ("", ":memory:"):
        return
    if path.is_dir():
        raise ConfigError(f"storage = {url!r}: {path} is a directory")
    if not path.parent.is_dir():
        raise ConfigError(f"storage = {url!r}: no directory {path.parent}")
    if path.is_file() and path.stat().st_size > 0:
        with path.open("rb") as fh:
            if fh.read(16) != b"SQLite format 3\x00":
                raise ConfigError(f"storage = {url!r}: {path} is not an SQLite database")
        _check_optuna_tables(url, path)
    elif not os.access(path.parent, os.W_OK):
        raise ConfigError(f"storage = {url!r}: directory {path.parent} is not writable")


def _check_optuna_tables(url: str, path: FsPath) -> None:
    """Refuse an SQLite database of another application: Optuna would add its tables
    to it (the database is opened read-only to look)."""
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            tables = {
                r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")
            }
        finally:
            con.close()
    except sqlite3.Error as exc:
        raise ConfigError(f"storage = {url!r}: {path}: cannot read the database ({exc})") from None
    if tables and "studies" not in tables:
        raise ConfigError(
            f"storage = {url!r}: {path} is a database of another application (tables "
            f"{', '.join(sorted(tables)[:5])}), not an Optuna storage; refusing to add "
            "Optuna's tables to it: choose another --storage"
        )


def open_storage(optuna: Any, url: str | None) -> Any:
    """The storage object of a URL (None: in memory); every failure is one line."""
    if url is None:
        return None
    if not isinstance(url, str) or "://" not in url:
        raise ConfigError(f"storage = {url!r}: expected an SQLAlchemy URL such as sqlite:///x.db")
    if url.startswith("sqlite:"):
        _check_sqlite(url)
    try:
        return optuna.storages.RDBStorage(url)
    except (ImportError, ValueError, TypeError, OSError) as exc:
        raise storage_error(url, exc) from None
    except Exception as exc:  # sqlalchemy.exc.SQLAlchemyError and driver errors
        if type(exc).__module__.split(".")[0] in ("sqlalchemy", "psycopg2", "pymysql", "optuna"):
            raise storage_error(url, exc) from None
        raise


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _session_key(host: str, pid: int) -> str:
    return f"session {host} {pid}"


def _sessions(ostudy: Any) -> list[tuple[str, int]]:
    """The ``(host, pid)`` of every run working on the study that has not ended (a
    run closes its record when it ends; a killed one cannot)."""
    out = []
    for key, value in ostudy.user_attrs.items():
        parts = key.split(" ")
        if value is not None and len(parts) == 3 and parts[0] == "session" and parts[2].isdigit():
            out.append((parts[1], int(parts[2])))
    return out


def session_mark(ostudy: Any, storage: Any, *, open_: bool) -> None:
    """Open (before the first trial is asked for) or close this run's record on the
    study: a trial killed before it got its ``host`` and ``pid`` can then still be
    told from one of a live run."""
    if storage is not None:
        value = time.time() if open_ else None
        ostudy.set_user_attr(_session_key(socket.gethostname(), os.getpid()), value)


def fail_orphans(ostudy: Any, storage: Any, *, pid: int | None = None) -> int:
    """Mark FAIL the RUNNING trials of this machine whose process is gone (a killed
    run), or those of ``pid``; returns how many. A RUNNING trial without ``host`` /
    ``pid`` (killed, or interrupted by Ctrl-C, between Optuna's ask and the objective's
    first line) is failed when no other run can own it: every open run record of the
    study is of this machine and is ``pid``'s or of a process that is gone. So is a
    trial with only one of the two (the objective writes them one after the other: a
    kill can land between them)."""
    if storage is None:
        return 0
    host = socket.gethostname()
    sessions = _sessions(ostudy)
    nobody = all(h == host and (p == pid or not _pid_alive(p)) for h, p in sessions)
    n = 0
    for t in ostudy.get_trials(deepcopy=False):
        if t.state.name != "RUNNING":
            continue
        tpid = t.user_attrs.get("pid")
        if "host" not in t.user_attrs or not isinstance(tpid, int):
            orphan = nobody  # unclaimed, or claimed halfway
        elif t.user_attrs["host"] != host:
            continue
        else:
            orphan = (pid is not None and tpid == pid) or (pid is None and not _pid_alive(tpid))
        if orphan:
            tid = storage.get_trial_id_from_study_id_trial_number(
                storage.get_study_id_from_name(ostudy.study_name), t.number
            )
            storage.set_trial_state_values(tid, state=t.state.__class__.FAIL)
            n += 1
    if n:
        logger.warning("study %r: %d trial(s) of a killed run marked failed", ostudy.study_name, n)
    return n


def _refuse_foreign(optuna: Any, probe: Any, name: str, url: str | None, n_trials: int) -> None:
    """Refuse an Optuna study that reachpark did not create (every version marks its
    studies with ``reachpark_study``) when adding to it would mix or misread trials:
    it holds trials, or it does not minimise one objective. Never deleted, even with
    ``--force-new``: it is someone else's data."""
    if "reachpark_study" in probe.user_attrs or "reachpark_definition" in probe.user_attrs:
        return
    directions = [d.name.lower() for d in probe.directions]
    if n_trials == 0 and directions == ["minimize"]:
        return  # an empty study created for us (e.g. by a dashboard): adopted
    raise ConfigError(
        f"study {name!r} in {url or 'memory'}: an Optuna study not created by reachpark "
        f"({n_trials} trial(s), {' and '.join(directions)}); refusing to add trials to it: "
        "use another --study-name or --storage"
    )


def load_or_create(
    optuna: Any, study: Study, storage: Any, name: str, force_new: bool, url: str | None
) -> Any:
    """The Optuna study, checked against the study definition."""
    definition = study_definition(study)
    try:
        probe = optuna.create_study(
            storage=storage, study_name=name, direction="minimize", load_if_exists=True
        )
    except Exception as exc:
        if type(exc).__module__.split(".")[0] in ("sqlalchemy", "optuna"):
            raise storage_error(str(url), exc) from None
        raise
    trials = probe.get_trials(deepcopy=False)
    _refuse_foreign(optuna, probe, name, url, len(trials))
    stored = probe.user_attrs.get("reachpark_definition")
    if not trials and stored is None:
        return probe
    if stored is None:  # a study of an older version: compare the parameter names
        seen = sorted({k for t in trials for k in t.params})
        stored = {"hash": None, "parameters": seen}
        same = set(seen) <= set(definition["parameters"])
    else:
        same = stored.get("hash") == definition["hash"]
    if same:
        return probe
    if force_new:
        logger.warning("study %r: replaced (--force-new)", name)
        optuna.delete_study(study_name=name, storage=storage)
        return optuna.create_study(storage=storage, study_name=name, direction="minimize")
    raise ConfigError(
        f"study {name!r} in {url or 'memory'}: created from another study definition "
        f"(tunes {', '.join(stored.get('parameters') or []) or 'nothing'}; "
        f"{study.path or study.name} tunes {', '.join(definition['parameters'])}, or its "
        "scenarios, seeds or objective differ); use another --study-name or --force-new"
    )


@dataclass(frozen=True)
class StoredBest:
    """The best trial of a stored tuning study (what ``reachpark holdout`` evaluates).

    Attributes
    ----------
    params : dict
        The best trial's parameters (dotted names).
    source : str
        Where they come from (the storage URL, or a TOML fragment's path).
    n_trials : int or None
        Completed trials of the study (None: unknown, e.g. from a TOML fragment).
    best_trial : int or None
        Number of the best trial.
    best_value, baseline_value : float
        Tuning objective of the best and of the baseline trial (NaN: unknown).
    """

    params: dict[str, Any]
    source: str
    n_trials: int | None = None
    best_trial: int | None = None
    best_value: float = math.nan
    baseline_value: float = math.nan


def _sqlite_file(url: str) -> FsPath | None:
    if not url.startswith("sqlite:") or ":///" not in url:
        return None
    path = url.split(":///", 1)[1].split("?", 1)[0]
    return FsPath(path) if path not in ("", ":memory:") else None


def stored_best(
    study: Study, storage: str | None = None, study_name: str | None = None
) -> StoredBest:
    """The best trial of the tuning study stored for ``study``.

    Parameters
    ----------
    study : Study
        With a ``[tune]`` section.
    storage : str, optional
        Optuna storage URL (default :func:`default_storage`).
    study_name : str, optional
        Default: the study's name.

    Raises
    ------
    ConfigError
        No stored study (or no completed trial), or the stored study was created from
        another study definition (the study file was edited after tuning).
    """
    label = study.path or study.name
    if study.tune is None:
        raise ConfigError(f"{label}: no [tune] section")
    url = storage if storage is not None else default_storage(study)
    if url is None:
        raise ConfigError(f"{label}: a study without a file has no stored tuning study")
    run_hint = f"run 'reachpark tune {label} --trials N' first"
    db = _sqlite_file(url)
    if db is not None and not db.is_file():
        raise ConfigError(f"{label}: no tuning results ({db.name} does not exist); {run_hint}")
    optuna = import_optuna()
    storage_obj = open_storage(optuna, url)
    name = study_name or study.name
    try:
        ostudy = optuna.load_study(study_name=name, storage=storage_obj)
    except KeyError:
        raise ConfigError(f"{label}: no tuning study {name!r} in {url}; {run_hint}") from None
    stored = ostudy.user_attrs.get("reachpark_definition") or {}
    if stored.get("hash") != study_definition(study)["hash"]:
        raise ConfigError(
            f"{label}: tuning study {name!r} in {url} was created from another study "
            "definition (the file was edited after tuning); tune again (--force-new)"
        )
    complete = [t for t in ostudy.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    if not complete:
        raise ConfigError(f"{label}: tuning study {name!r} has no completed trial; {run_hint}")
    best = min(complete, key=lambda t: t.value)
    base = [t for t in complete if t.user_attrs.get("baseline")]
    return StoredBest(
        params=dict(best.params),
        source=url,
        n_trials=len(complete),
        best_trial=best.number,
        best_value=float(best.value),
        baseline_value=float(base[0].value) if base else math.nan,
    )
