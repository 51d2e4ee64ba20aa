"""The report's files besides the pages: ``metrics.csv``, ``report.json`` (the state to
render the report again) and the source revision; every write is atomic."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

from markupsafe import Markup

from reachpark.errors import ConfigError
from reachpark.io import atomic_path
from reachpark.limits import read_input_text
from reachpark.reports.entries import ReportEntry
from reachpark.reports.labels import flatten
from reachpark.reports.sections import Figure, Section
from reachpark.reports.table import Cell, Table

__all__ = [
    "REPORT_STATE",
    "git_commit",
    "read_state",
    "section_from_state",
    "section_state",
    "write_metrics_csv",
    "write_state",
    "write_text",
]

#: Parameters that label a run in ``metrics.csv``: dotted name -> column.
_CSV_LABELS = {
    "controller.type": "controller",
    "controller.estimator": "estimator",
    "disturbance.name": "disturbance_profile",
}

#: File name of the report's state in the report directory.
REPORT_STATE = "report.json"


def write_text(path: str | os.PathLike[str], text: str) -> FsPath:
    """Write ``text`` (UTF-8) atomically: a temporary file beside ``path``, renamed
    (:func:`reachpark.io.atomic_path`), with the mode of a new file under the umask
    (0644 under the usual 022), not the temporary file's 0600."""
    p = FsPath(path)
    with atomic_path(p) as tmp, tmp.open("w", encoding="utf-8", newline="") as f:
        f.write(text)
    return p


#: The columns before the metrics (a metric of the same name is not repeated).
_HEAD = (
    "run",
    "scenario",
    "variant",
    *_CSV_LABELS.values(),
    "method",
    "fallback",
    "success",
    "status",
)


def _metric_columns(entries: Sequence[ReportEntry]) -> list[str]:
    cols: list[str] = []
    for e in entries:
        for k, v in e.metrics.items():
            if k not in cols and k not in _HEAD and not isinstance(v, dict | list):
                cols.append(k)
    for must in ("n_reachable", "n_collision_free", "plan_gear_shifts", "gear_shifts"):
        if must not in cols:
            cols.append(must)
    return cols


def _csv_value(v: Any) -> Any:
    return "" if v is None else v


def write_metrics_csv(entries: Sequence[ReportEntry], path: str | os.PathLike[str]) -> FsPath:
    """One row per run: ``run, scenario, variant``, the labelling parameters (``controller,
    estimator, disturbance_profile``), the planning stage (``method``), whether it is a
    fallback (``fallback``), ``success, status``, then every metric (the union over the
    runs, in first-seen order, each column once; planning time per stage ``plan_time_*_s``,
    ``n_reachable`` = |S_r|, ``n_collision_free`` = |S_cfr|, ``plan_gear_shifts``,
    ``gear_shifts`` included)."""
    cols = _metric_columns(entries)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow([*_HEAD, *cols])
    for e in entries:
        flat = flatten(e.parameters or {})
        vals = []
        for c in cols:
            v = e.metrics.get(c)
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            vals.append("" if v is None else v)
        # A metric of a head column's name wins (``simulate(controller=obj)`` labels
        # the run by the object's name, not by ``controller.type``).
        lab = [_csv_value(e.metrics.get(c, flat.get(k))) for k, c in _CSV_LABELS.items()]
        head = [e.name, e.scenario, e.variant, *lab]
        w.writerow([*head, e.method, e.fallback, e.success, e.status, *vals])
    return write_text(path, buf.getvalue())


def git_commit(path: str | os.PathLike[str] | None = None) -> str | None:
    """The git commit of the source tree (with ``+modified`` if the work tree differs),
    or None where git or the repository is not available."""
    where = FsPath(path) if path is not None else FsPath(__file__).resolve().parent

    def git(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["git", *args], cwd=where, capture_output=True, text=True, timeout=5, check=False
        )

    try:
        head = git("rev-parse", "HEAD")
        commit = head.stdout.strip()
        if head.returncode != 0 or not commit:
            return None
        st = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("+modified" if st.returncode == 0 and st.stdout.strip() else "")


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, str | bytes):
        obj = obj.item()  # numpy scalars
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return str(obj)


def _table_state(t: Table) -> dict[str, Any]:
    fields = ("left", "notes", "row_classes", "title", "collapsed", "in_summary", "css_class")
    d: dict[str, Any] = {k: getattr(t, k) for k in fields}
    d["columns"] = [dataclasses.asdict(c) for c in t.header]
    d["rows"] = [[dataclasses.asdict(c) for c in r] for r in t.body]
    return d


def _table_from_state(d: Mapping[str, Any]) -> Table:
    kw = {k: v for k, v in d.items() if k not in ("columns", "rows")}
    return Table(
        [Cell(**c) for c in d["columns"]], [[Cell(**c) for c in r] for r in d["rows"]], **kw
    )


def section_state(s: Section) -> dict[str, Any]:
    """A section as JSON-ready data (:func:`section_from_state` reads it back)."""
    return {
        "title": s.title,
        "intro": str(s.intro),
        "figures": [[f.src, str(f.caption), isinstance(f.caption, Markup)] for f in s.figures],
        "anchor": s.anchor,
        "tables": [_table_state(t) for t in s.tables],
        "columns": s.columns,
        "subsections": [section_state(x) for x in s.subsections],
        "notes": str(s.notes),
    }


def section_from_state(d: Mapping[str, Any]) -> Section:
    """The section of :func:`section_state` (also reads the ``html``/``images`` keys of
    earlier versions)."""
    figures = []
    for im in d.get("figures", d.get("images", [])):
        if isinstance(im, str):
            figures.append(Figure(im))
        else:
            src, cap, *markup = im
            figures.append(Figure(src, Markup(cap) if markup and markup[0] else cap))
    return Section(
        d["title"],
        d.get("intro", d.get("html", "")),
        figures,
        d.get("anchor"),
        tables=[_table_from_state(t) for t in d.get("tables", [])],
        columns=d.get("columns", 1),
        subsections=[section_from_state(x) for x in d.get("subsections", [])],
        notes=d.get("notes", ""),
    )


def write_state(
    out: FsPath,
    title: str,
    intro: str | None,
    info: Mapping[str, Any],
    entries: Sequence[ReportEntry],
    sections: Sequence[Section],
) -> FsPath:
    """``report.json``: everything needed to render the report again (the entries and
    the added sections; see :func:`reachpark.reports.html.add_sections`)."""
    state = {
        "format": "reachpark.report/1",
        "title": title,
        "intro": intro,
        "meta": dict(info),
        "entries": [dataclasses.asdict(e) for e in entries],
        "sections": [section_state(s) for s in sections],
    }
    return write_text(out / REPORT_STATE, json.dumps(_jsonable(state), indent=1))


def read_state(out: FsPath) -> tuple[dict[str, Any], list[ReportEntry], list[Section]]:
    """The state of a written report: (the rest of the state, entries, added sections).

    Raises
    ------
    ConfigError
        If ``out`` holds no readable ``report.json``.
    """
    path = out / REPORT_STATE
    try:
        state = json.loads(read_input_text(path, "MAX_DATA_BYTES"))
    except FileNotFoundError:
        raise ConfigError(f"{out}: not a reachpark report (no {REPORT_STATE})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: invalid JSON ({exc})") from None
    _check_state(state, path)
    try:
        entries = [ReportEntry(**e) for e in state.pop("entries", [])]
        sections = [section_from_state(s) for s in state.pop("sections", [])]
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise ConfigError(
            f"{path}: a damaged report state ({type(exc).__name__}: {exc}); write the report again"
        ) from None
    return state, entries, sections


#: Top-level keys of ``report.json`` and their JSON types.
_STATE_TYPES: dict[str, tuple[type, ...]] = {
    "format": (str,),
    "title": (str,),
    "intro": (str, type(None)),
    "meta": (dict,),
    "entries": (list,),
    "sections": (list,),
}
_ENTRY_FIELDS = {f.name: f for f in dataclasses.fields(ReportEntry)}


def _check_state(state: Any, path: FsPath) -> None:
    """The shape of a ``report.json`` before anything is built from it: a damaged or
    edited file is one clear error, never a traceback deep in the renderer."""
    if not isinstance(state, dict):
        raise ConfigError(f"{path}: expected a JSON object, got {type(state).__name__}")
    if state.get("format", "reachpark.report/1") != "reachpark.report/1":
        raise ConfigError(f"{path}: format = {state['format']!r}: expected 'reachpark.report/1'")
    for key, types in _STATE_TYPES.items():
        if key in state and not isinstance(state[key], types):
            raise ConfigError(
                f"{path}: {key} = {state[key]!r:.60}: expected a JSON {types[0].__name__}"
            )
    for i, e in enumerate(state.get("entries", [])):
        bad = not isinstance(e, dict) or not isinstance(e.get("name"), str)
        bad = bad or not isinstance(e.get("scenario"), str)
        bad = bad or any(k not in _ENTRY_FIELDS for k in e)
        bad = bad or not isinstance(e.get("success", False), bool)
        if bad:
            raise ConfigError(
                f"{path}: entries[{i}] = {e!r:.60}: expected a run of the report (name, "
                "scenario, success, ...)"
            )
    for i, sec in enumerate(state.get("sections", [])):
        if not isinstance(sec, dict) or not isinstance(sec.get("title"), str):
            raise ConfigError(
                f"{path}: sections[{i}] = {sec!r:.60}: expected a section with a title"
            )
