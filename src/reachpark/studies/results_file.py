"""Results files of sweeps: the columns of a row, CSV and Parquet reading and writing.

A results file has one row per run: :data:`HEAD_COLUMNS`, the varied parameters,
:data:`STATUS_COLUMNS`, the metrics, then the run's wall and CPU seconds. Writes are
atomic; reading keeps strings in the text columns and parses numbers and booleans in
the others.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

from reachpark.errors import OutputError
from reachpark.io import atomic_path
from reachpark.limits import read_input_text
from reachpark.studies.definition import KNOWN_METRICS

#: Columns that identify a run (then come the varied parameters).
HEAD_COLUMNS = ("run_key", "scenario", "point", "seed")


#: Outcome columns (then come the metrics, then ``run_wall_s`` and ``run_cpu_s``).
STATUS_COLUMNS = ("status", "success", "message")


TAIL_COLUMNS = ("run_wall_s", "run_cpu_s")


_STRING_COLUMNS = frozenset(
    (
        "run_key",
        "scenario",
        "status",
        "message",
        "plan_method",
        "controller.type",
        "controller.estimator",
        "disturbance.profile",
    )
)


#: Columns every row carries whatever metrics the study selects: the planning stage
#: that planned the run and whether it is a fallback.
PLAN_COLUMNS = ("plan_method", "plan_fallback")


#: Parameters every row carries, varied or not, so that a results file says what its
#: runs were (a report of it labels them by these).
LABEL_COLUMNS = (
    "controller.type",
    "controller.estimator",
    "disturbance.profile",
    "disturbance.scale",
)

__all__ = [
    "HEAD_COLUMNS",
    "LABEL_COLUMNS",
    "PLAN_COLUMNS",
    "STATUS_COLUMNS",
    "TAIL_COLUMNS",
    "arrow_table",
    "as_float",
    "check_header",
    "column_order",
    "not_results",
    "read_csv_rows",
    "write_results",
]


def _parse_cell(column: str, text: str) -> Any:
    if column in _STRING_COLUMNS:
        return text
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    if re.fullmatch(r"[+-]?\d+", text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def read_csv_rows(path: FsPath) -> tuple[list[dict[str, Any]], bool]:
    """Rows of a results CSV and whether its end was cut short (an interrupted write).

    Every row written ends with a line terminator, so text after the last newline is
    an incomplete row; a row with fewer fields than the header is dropped too.
    """
    text = read_input_text(path, "MAX_DATA_BYTES")
    cut = not text.endswith("\n")
    if cut:
        text = text[: text.rfind("\n") + 1]
    reader = csv.DictReader(io.StringIO(text, newline=""))
    rows = []
    for raw in reader:
        if not raw.get("run_key") or None in raw or any(v is None for v in raw.values()):
            cut = True
            continue
        rows.append({k: _parse_cell(k, v) for k, v in raw.items()})
    return rows, cut


def column_order(rows: Iterable[Mapping[str, Any]], parameters: Sequence[str] = ()) -> list[str]:
    seen: dict[str, None] = {}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    fixed = set(HEAD_COLUMNS) | set(STATUS_COLUMNS) | set(TAIL_COLUMNS)
    params = [p for p in parameters if p in seen] + [
        k for k in seen if k not in fixed and k not in KNOWN_METRICS and k not in parameters
    ]
    known = [m for m in KNOWN_METRICS if m in seen]
    others = [k for k in seen if k not in fixed and k not in params and k not in known]
    return [
        *(c for c in HEAD_COLUMNS if c in seen),
        *params,
        *(c for c in STATUS_COLUMNS if c in seen),
        *known,
        *others,
        *(c for c in TAIL_COLUMNS if c in seen),
    ]


def arrow_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]):
    import pyarrow as pa

    arrays = []
    for c in columns:
        vals = [r.get(c) for r in rows]
        try:
            arr = pa.array(vals)
        except (pa.ArrowInvalid, pa.ArrowTypeError, OverflowError):  # mixed or > 64 bits
            arr = pa.array([None if v is None else str(v) for v in vals], type=pa.string())
        arrays.append(arr)
    return pa.table(arrays, names=list(columns))


def write_results(rows: Sequence[Mapping[str, Any]], path: str | FsPath) -> None:
    """Write rows to ``path`` (``.csv`` or ``.parquet``), atomically."""

    p = FsPath(path)
    cols = column_order(rows)
    with atomic_path(p, fsync=True) as tmp:
        if p.suffix.lower() in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            pq.write_table(arrow_table(rows, cols), tmp)
        else:
            with tmp.open("w", newline="", encoding="utf-8") as fh:
                w = csv.DictWriter(fh, fieldnames=cols)
                w.writeheader()
                w.writerows(rows)


def not_results(path: FsPath, why: str) -> OutputError:
    return OutputError(
        f"{path}: not a results file of 'reachpark sweep' ({why}); refusing to overwrite "
        "it: choose another output"
    )


def check_header(path: FsPath, columns: Sequence[str]) -> None:
    missing = [c for c in (*HEAD_COLUMNS, *STATUS_COLUMNS) if c not in columns]
    if missing:
        raise not_results(path, f"no column {', '.join(missing)}")


def as_float(v: Any) -> float | None:
    """A result cell as a float; None for empty, text or non-numeric cells.

    Examples
    --------
    >>> as_float(2), as_float("x"), as_float(None)
    (2.0, None, None)
    """
    if v is None or isinstance(v, str):
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None
