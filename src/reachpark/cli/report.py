"""Report commands: ``reproduce`` (everything the paper shows) and ``report`` (a report
of any set of ``reachpark simulate --out`` run directories)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as FsPath

from reachpark._validate import check_seed
from reachpark.cli._common import CliError, default_cache_dir
from reachpark.errors import ReachparkError
from reachpark.io import fresh_directory, output_lock, read_run_dir
from reachpark.reports.html import add_sections, build_report
from reachpark.reports.reproduce import reproduce
from reachpark.reports.study_sections import sweep_robustness_section, tuned_holdout_section
from reachpark.studies.holdout import read_holdout

__all__ = ["cmd_report", "cmd_reproduce"]


def _progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def cmd_reproduce(args: argparse.Namespace) -> int:
    if args.jobs < 1:
        raise CliError(f"--jobs = {args.jobs}: expected an integer >= 1")
    check_seed("", "--seed", args.seed)  # before a directory is made
    cache = None if args.no_cache else default_cache_dir()
    if args.sweep is not None:
        _check_sweep(args.sweep)
    if args.holdout is not None:
        _check_holdout(args.holdout)

    with fresh_directory(args.out, marker="report.json", what="report", force=args.force) as tmp:
        res = _reproduce_into(tmp, args, cache)
    print(res.table_text())
    print(
        f"report: {FsPath(args.out) / res.index_html.name} ({len(res.entries)} runs, "
        f"{res.wall_s:.1f} s)"
    )
    return 0 if res.success else 1


def _reproduce_into(out: FsPath, args: argparse.Namespace, cache: FsPath | None):
    """Everything of ``reproduce`` written into ``out`` (the fresh directory)."""

    return reproduce(
        out,
        seed=args.seed,
        jobs=args.jobs,
        progress=None if args.quiet else _progress,
        cache_dir=cache,
        studies=not args.no_studies,
        events=not args.no_events,
        effects=not args.no_effects,
        sweep=args.sweep,
        holdout=args.holdout,
    )


def _check_sweep(path: str) -> None:
    p = FsPath(path)
    if not p.is_file():
        raise CliError(
            f"--sweep {path}: no such file (expected the results file of "
            "'reachpark sweep examples/robustness.toml --out FILE')"
        )


def _check_holdout(path: str) -> None:

    if not FsPath(path).is_file():
        raise CliError(
            f"--holdout {path}: no such file (expected the comparison file of "
            "'reachpark holdout STUDY ... --out FILE')"
        )
    try:
        read_holdout(path)
    except ReachparkError as exc:
        raise CliError(f"--holdout {exc}") from None


def _holdout_section(path: str, out: FsPath):

    return tuned_holdout_section(path, out)


def _extra_sections(args: argparse.Namespace, out: FsPath) -> list:
    extra = [_sweep_section(args.sweep, out)] if args.sweep is not None else []
    if args.holdout is not None:
        extra.append(_holdout_section(args.holdout, out))
    return extra


def _sweep_section(path: str, out: FsPath):

    try:
        return sweep_robustness_section(path, out)
    except ReachparkError as exc:
        raise CliError(f"--sweep {path}: {exc}") from None


def cmd_report(args: argparse.Namespace) -> int:

    if args.sweep is not None:
        _check_sweep(args.sweep)
    if args.holdout is not None:
        _check_holdout(args.holdout)
    out = FsPath(args.out)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {args.out}: is a file; expected a report directory")
    if not args.run_dirs:
        if args.sweep is None and args.holdout is None:
            raise CliError(
                "expected RUN_DIR arguments, or --sweep FILE or --holdout FILE with an "
                "existing --out"
            )
        if not (out / "report.json").is_file():
            raise CliError(
                f"--out {args.out}: no report there to add the sections to (give RUN_DIR "
                "arguments, or --out a directory written by 'reachpark reproduce' or "
                "'reachpark report')"
            )
        with output_lock(out):  # one writer: two commands never mix their outputs
            built = add_sections(out, _extra_sections(args, out))
        added = [f for f in (args.sweep, args.holdout) if f is not None]
        print(f"report: {built.html} (sections of {' and '.join(added)} added)")
        return 0
    records = []
    for d in args.run_dirs:
        p = FsPath(d)
        if not p.is_dir():
            raise CliError(f"{d}: not a directory (expected a 'reachpark simulate --out' run)")
        missing = [f for f in ("plan.json", "metrics.json") if not (p / f).is_file()]
        if missing:
            raise CliError(
                f"{d}: not a run directory (no {' or '.join(missing)}; expected the output "
                "of 'reachpark simulate --out DIR')"
            )
        records.append(read_run_dir(p))
    # written into a fresh directory, swapped in whole: nothing left of a failed report,
    # and a directory that holds no report is not written into without --force
    with fresh_directory(out, marker="report.json", what="report", force=args.force) as tmp:
        extra = _extra_sections(args, tmp) or None
        built = build_report(
            records, tmp, title=args.title, cache_dir=default_cache_dir(), extra=extra
        )
    print(built.table_text())
    n = len(records)
    print(f"report: {out / built.html.name} ({n} run{'' if n == 1 else 's'})")
    return 0
