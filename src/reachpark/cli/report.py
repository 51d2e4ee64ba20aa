"""Report commands: ``reproduce`` (everything the paper shows) and ``report`` (a report
of any set of ``reachpark simulate --out`` run directories)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as FsPath

from reachpark.cli._common import CliError, default_cache_dir
from reachpark.errors import ReachparkError

__all__ = ["register"]


def _progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    if args.jobs < 1:
        raise CliError(f"--jobs = {args.jobs}: expected an integer >= 1")
    cache = None if args.no_cache else default_cache_dir()
    if args.sweep is not None:
        _check_sweep(args.sweep)
    if args.holdout is not None:
        _check_holdout(args.holdout)
    from reachpark.io import fresh_directory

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
    from reachpark.reports.reproduce import reproduce

    return reproduce(
        out,
        seed=args.seed,
        jobs=args.jobs,
        progress=None if args.quiet else _progress,
        cache_dir=cache,
        studies=not args.no_studies,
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
    from reachpark.studies.holdout import read_holdout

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
    from reachpark.reports.study_sections import tuned_holdout_section

    return tuned_holdout_section(path, out)


def _extra_sections(args: argparse.Namespace, out: FsPath) -> list:
    extra = [_sweep_section(args.sweep, out)] if args.sweep is not None else []
    if args.holdout is not None:
        extra.append(_holdout_section(args.holdout, out))
    return extra


def _sweep_section(path: str, out: FsPath):
    from reachpark.reports.study_sections import sweep_robustness_section

    try:
        return sweep_robustness_section(path, out)
    except ReachparkError as exc:
        raise CliError(f"--sweep {path}: {exc}") from None


def _cmd_report(args: argparse.Namespace) -> int:
    from reachpark.io import fresh_directory, output_lock, read_run_dir
    from reachpark.reports.html import add_sections, build_report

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


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` and ``report`` subcommands."""
    p = sub.add_parser(
        "reproduce",
        help="run everything the paper shows and write the report",
        description="Reachable sets, plans and closed-loop tracking of the six built-in "
        "scenarios (and the paper's two tracking cases without standstill steering), "
        "then index.html, summary.md and metrics.csv in --out.",
    )
    p.add_argument(
        "--out", default="reports", metavar="DIR", help="report directory (default: reports)"
    )
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default 0)")
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="worker processes over the scenarios (default 1)",
    )
    p.add_argument(
        "--no-cache", action="store_true", help="compute every reachable set (do not use the cache)"
    )
    p.add_argument(
        "--no-studies",
        action="store_true",
        help="leave out the comparison sections (paper's method, estimator, controllers)",
    )
    p.add_argument(
        "--sweep",
        metavar="FILE",
        help="results of 'reachpark sweep examples/robustness.toml --out FILE': add its "
        "robustness curves (nothing is run for them; default: no robustness section)",
    )
    _holdout_arg(p)
    _force_arg(p)
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser(
        "report",
        help="build a report from run directories of 'reachpark simulate --out'",
        description="A report of run directories; with --sweep FILE also the robustness "
        "curves of a sweep results file, with --holdout FILE the tuned controllers on "
        "held-out seeds. With --sweep or --holdout and no RUN_DIR, the sections are added "
        "to the report already in --out (e.g. the one 'reachpark reproduce' wrote).",
    )
    p.add_argument("run_dirs", nargs="*", metavar="RUN_DIR")
    p.add_argument(
        "--sweep",
        metavar="FILE",
        help="sweep results file (.csv or .parquet) of examples/robustness.toml: add the "
        "robustness curves (RMSE p50/p95 against disturbance.scale per controller)",
    )
    p.add_argument(
        "--out", default="report", metavar="DIR", help="report directory (default: report)"
    )
    _holdout_arg(p)
    p.add_argument("--title", default="reachpark report", help="title of the report")
    _force_arg(p)
    p.set_defaults(func=_cmd_report)


def _holdout_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--holdout",
        metavar="FILE",
        help="comparison file of 'reachpark holdout STUDY ... --out FILE': add the "
        "section 'Tuned controllers on held-out seeds' (nothing is run for it)",
    )


def _force_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--force",
        action="store_true",
        help="write into a non-empty --out that holds no report (its files of the same "
        "names are replaced; nothing else is removed)",
    )
