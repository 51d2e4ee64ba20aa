"""The journal of a sweep: a results file written row by row as runs finish, so an
interrupted sweep loses no finished run and a re-run resumes where it stopped.

A CSV output is its own journal (each row flushed as it arrives); a Parquet output has
a CSV journal beside it (``NAME.parquet.journal.csv``) that is merged into the Parquet
file at the end. Opening checks that an existing file is a sweep's results file and
never touches a foreign one.
"""

from __future__ import annotations

import contextlib
import csv
import logging
import os
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

from reachpark.errors import ConfigError, OutputError
from reachpark.io import atomic_path
from reachpark.studies.definition import Study
from reachpark.studies.results_file import (
    check_header,
    column_order,
    not_results,
    read_csv_rows,
    write_results,
)

__all__ = ["Journal", "check_results_file", "read_results", "trim_cut_row"]

logger = logging.getLogger(__name__)


def read_results(path: str | FsPath) -> list[dict[str, Any]]:
    """Rows of a results file (CSV or Parquet, plus a Parquet file's journal)."""
    p = FsPath(path)
    return Journal(p, readonly=True).rows


def check_results_file(path: str | FsPath, study: Study) -> None:
    """Raise :class:`OutputError` unless ``path`` is missing, empty or a results file
    of ``study`` (read only: nothing is written)."""
    Journal(FsPath(path), readonly=True, study=study)


class Journal:
    """Results file with per-row flushing (CSV) or a CSV journal (Parquet).

    Opening checks that an existing file is a sweep's results file (else
    :class:`OutputError`: the file is never touched) and keeps one row per run key (the
    last one written; a duplicate is dropped and the file rewritten). With
    ``readonly``, nothing is ever written.
    """

    def __init__(self, out: FsPath, *, readonly: bool = False, study: Study | None = None) -> None:
        suffix = out.suffix.lower()
        if suffix not in (".csv", ".parquet", ".pq"):
            raise ConfigError(f"out = {str(out)!r}: expected a .csv or .parquet file")
        if out.is_dir():
            raise OutputError(f"{out}: is a directory; expected a .csv or .parquet file")
        self.out = out
        self.readonly = readonly
        self.parquet = suffix != ".csv"
        self.csv_path = out.with_name(out.name + ".journal.csv") if self.parquet else out
        self._prows: list[dict[str, Any]] = []
        if self.parquet and out.is_file():
            import pyarrow.parquet as pq

            try:
                table = pq.read_table(out)
            except Exception as exc:
                raise not_results(out, f"not a readable Parquet file: {exc}") from None
            check_header(out, table.column_names)
            self._prows = table.to_pylist()
        self._jrows: list[dict[str, Any]] = []
        self._header: list[str] | None = None
        self._fh: Any = None
        self._writer: Any = None
        cut = False
        if self.csv_path.is_file() and self.csv_path.stat().st_size > 0:
            try:
                with self.csv_path.open(newline="", encoding="utf-8") as fh:
                    header = next(csv.reader(fh), [])
                check_header(self.csv_path, header)
                self._jrows, cut = read_csv_rows(self.csv_path)
            except (csv.Error, UnicodeDecodeError) as exc:
                raise not_results(self.csv_path, f"not a readable CSV file: {exc}") from None
        n_p, n_j = len(self._prows), len(self._jrows)
        self._prows = list({r["run_key"]: r for r in self._prows}.values())
        self._jrows = list({r["run_key"]: r for r in self._jrows}.values())
        jkeys = {r["run_key"] for r in self._jrows}
        self._prows = [r for r in self._prows if r["run_key"] not in jkeys]
        if study is not None:
            self._check_study(study)
        if readonly:
            return
        if cut:
            logger.warning("%s: dropped an incomplete last row", self.csv_path)
        if len(self._prows) != n_p:
            logger.warning("%s: removed %d duplicate rows", self.out, n_p - len(self._prows))
            write_results(self._prows, self.out)
        if cut or len(self._jrows) != n_j:
            if len(self._jrows) != n_j:
                logger.warning(
                    "%s: removed %d duplicate rows", self.csv_path, n_j - len(self._jrows)
                )
            self._rewrite()

    def _check_study(self, study: Study) -> None:
        """Refuse a results file with rows that are no runs of ``study``."""
        rows = self.rows
        if not rows:
            return
        keys = {s.run_key for s in study.runs()}
        foreign = [r for r in rows if r["run_key"] not in keys]
        if foreign:
            raise OutputError(
                f"{self.out}: {len(foreign)} of its {len(rows)} rows are no runs of study "
                f"{study.name!r} (another study's results, or the study was edited); "
                "refusing to mix them: choose another output"
            )

    @property
    def rows(self) -> list[dict[str, Any]]:
        return self._prows + self._jrows

    def drop(self, keys: set[str]) -> None:
        """Forget rows by run key (rewrites the files)."""
        if not keys:
            return
        np_, nj = len(self._prows), len(self._jrows)
        self._prows = [r for r in self._prows if r.get("run_key") not in keys]
        self._jrows = [r for r in self._jrows if r.get("run_key") not in keys]
        if len(self._prows) != np_:
            write_results(self._prows, self.out)
        if len(self._jrows) != nj:
            self._rewrite()

    def _rewrite(self) -> None:
        self.close()
        if self._jrows:
            write_results(self._jrows, self.csv_path)
        else:
            self.csv_path.unlink(missing_ok=True)

    def append(self, row: dict[str, Any], parameters: Sequence[str]) -> None:
        self._jrows.append(row)
        if self._fh is None:
            exists = self.csv_path.is_file() and self.csv_path.stat().st_size > 0
            if exists and len(self._jrows) > 1:
                with self.csv_path.open(newline="", encoding="utf-8") as fh:
                    self._header = next(csv.reader(fh), None)
            else:
                self._header = None
        if self._header is None or any(k not in self._header for k in row):
            # New columns (or a new file): rewrite the file with the union header.
            self.close()
            self._header = column_order(self._jrows, parameters)

            with (
                atomic_path(self.csv_path, fsync=True) as tmp,
                tmp.open("w", newline="", encoding="utf-8") as fh,
            ):
                w = csv.DictWriter(fh, fieldnames=self._header)
                w.writeheader()
                w.writerows(self._jrows)
        else:
            if self._fh is None:
                trim_cut_row(self.csv_path)
                self._fh = self.csv_path.open("a", newline="", encoding="utf-8")
                self._writer = csv.DictWriter(self._fh, fieldnames=self._header)
            end = os.fstat(self._fh.fileno()).st_size
            try:
                self._writer.writerow(row)
                self._fh.flush()
            except OSError:  # disk full: no part of the row may stay (or complete later)
                with contextlib.suppress(OSError):
                    self._fh.close()
                self._fh = self._writer = None
                with contextlib.suppress(OSError):
                    os.truncate(self.csv_path, end)
                raise

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
            self._writer = None

    def finish(self, order: Sequence[str] | None = None) -> None:
        """Close; a Parquet output is (re)written and its journal removed. With
        ``order`` (run keys, e.g. the study's point x seed order), the rows are put in
        that order (keys not in it last, as they were), a CSV file rewritten atomically
        only when its rows are in another order."""
        self.close()
        rank = {k: i for i, k in enumerate(order or ())}

        def ordered(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
            return sorted(rows, key=lambda r: rank.get(r["run_key"], len(rank)))

        if self.parquet and (self._jrows or not self.out.is_file()):
            by_key = {r["run_key"]: r for r in self._prows}
            by_key.update({r["run_key"]: r for r in self._jrows})
            rows = ordered(list(by_key.values()))
            write_results(rows, self.out)
            self._prows, self._jrows = rows, []
            self.csv_path.unlink(missing_ok=True)
        elif not self.parquet and order is not None and not self.readonly:
            rows = ordered(self._jrows)
            if [r["run_key"] for r in rows] != [r["run_key"] for r in self._jrows]:
                self._jrows = rows
                self._rewrite()


def trim_cut_row(path: FsPath) -> None:
    """Cut a row that a crash or a full disk left without its line end, before rows are
    appended after it (they would complete it into a line that reads as a run)."""
    size = path.stat().st_size
    with path.open("rb+") as fh:
        start = max(0, size - (1 << 16))
        fh.seek(start)
        tail = fh.read()
        if not tail or tail.endswith(b"\n"):
            return
        cut = tail.rfind(b"\n")
        if cut >= 0:
            fh.truncate(start + cut + 1)
