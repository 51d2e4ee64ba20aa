"""``reachpark sweep``, ``reachpark tune`` and ``reachpark holdout``: batch studies from
study files.

Optional packages (the ``study`` extra: optuna, dask/distributed, pyarrow) are imported
inside the handlers; a missing one is a one-line error.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Iterator
from concurrent.futures import Executor
from pathlib import Path as FsPath
from typing import Any

from reachpark.cli._common import CliError, default_cache_dir
from reachpark.errors import OutputError

__all__ = ["register"]

_EXTRA = "install the 'study' extra: pip install 'reachpark[study]'"


def register(subparsers: Any) -> None:
    """Add the ``sweep``, ``tune`` and ``holdout`` subcommands."""
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep of a study file",
        description="Run every parameter point x seed of a study file as an independent "
        "simulation, on local processes or a Dask cluster. With --out, rows are written as "
        "they finish and a re-run skips the runs already recorded.",
    )
    p.add_argument("study", metavar="STUDY.toml", help="study file")
    p.add_argument("--out", metavar="FILE", help="results file (.csv or .parquet); resumable")
    _executor_args(p)
    p.add_argument("--plot", metavar="DIR", help="write the sweep's PNG figures to DIR")
    p.add_argument("--force", action="store_true", help="run a study of more runs than the limit")
    p.add_argument(
        "--retry-errors",
        action="store_true",
        help="re-run recorded runs that raised instead of skipping them",
    )
    p.set_defaults(func=_cmd_sweep)

    t = subparsers.add_parser(
        "tune",
        help="tune parameters of a study file with Optuna",
        description="Optuna tuning of the study's [tune] section over its scenarios and "
        "seeds. The study is stored (default: SQLite next to the study file), so running "
        "again continues it; an RDB URL lets several processes share one study.",
    )
    t.add_argument("study", metavar="STUDY.toml", help="study file with a [tune] section")
    t.add_argument(
        "--trials",
        type=int,
        metavar="N",
        help="trials to run now (0: none, export the stored best trial; required unless "
        "--show-best)",
    )
    t.add_argument(
        "--show-best",
        action="store_true",
        help="run nothing: print (or with --out write) the stored best trial's complete "
        "configuration, same as --trials 0",
    )
    t.add_argument(
        "--storage", metavar="URL", help="Optuna storage URL (default sqlite:///<study>.optuna.db)"
    )
    t.add_argument(
        "--study-name", metavar="NAME", help="Optuna study name (default: the study file's name)"
    )
    t.add_argument(
        "--out",
        metavar="FILE.toml",
        help="write the best trial's complete configuration (the study's plugins and fixed "
        "overrides, then the best parameters) for 'reachpark simulate SCENARIO --config "
        "FILE' (default: print it)",
    )
    t.add_argument("--timeout", type=float, metavar="S", help="stop starting trials after S s")
    t.add_argument(
        "--force-new",
        action="store_true",
        help="replace a stored study of that name that was created from another study "
        "definition (default: refuse it)",
    )
    _executor_args(t)
    t.add_argument("--plot", metavar="DIR", help="write the tuning figures to DIR")
    t.set_defaults(func=_cmd_tune)
    _register_holdout(subparsers)


def _register_holdout(subparsers: Any) -> None:
    h = subparsers.add_parser(
        "holdout",
        help="compare tuned parameters with the defaults on held-out seeds",
        description="For each tuning study: run the scenarios' own values and the best "
        "trial's (from the study's Optuna storage, or --best FILE) on the study's held-out "
        "seeds ([tune] holdout_seeds, never used by the tuner), and write the comparison "
        "(one row per study and parameter set) for 'reachpark report --holdout'.",
    )
    h.add_argument("studies", nargs="+", metavar="STUDY.toml", help="tuning study files")
    h.add_argument(
        "--out", required=True, metavar="FILE.csv", help="comparison file (written atomically)"
    )
    h.add_argument(
        "--runs",
        metavar="DIR",
        help="results of the runs, one resumable file per study (default: FILE_runs/ beside --out)",
    )
    h.add_argument(
        "--best",
        action="append",
        metavar="FILE.toml",
        help="tuned values from 'reachpark tune --out' instead of the stored study; once "
        "per study, in the same order",
    )
    h.add_argument(
        "--seeds", metavar="START:STOP", help="held-out seeds (default: each study's own)"
    )
    h.add_argument(
        "--storage",
        metavar="URL",
        help="Optuna storage URL of every study (default sqlite:///<study>.optuna.db)",
    )
    _executor_args(h)
    h.set_defaults(func=_cmd_holdout)


def _executor_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: the CPU count; 0 = in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run on a Dask distributed cluster (its workers need reachpark)",
    )
    p.add_argument(
        "--cache-dir",
        metavar="DIR",
        help="reachable-set cache (default $REACHPARK_CACHE_DIR or the user cache)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _cpu_count() -> int:
    """CPUs this process may use (the affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def _executor(args: argparse.Namespace) -> Iterator[tuple[Executor | None, str]]:
    if args.scheduler:
        try:
            import distributed
        except ImportError:
            raise CliError(
                f"--scheduler needs dask.distributed, which is not installed; {_EXTRA}"
            ) from None
        try:
            client = distributed.Client(args.scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise CliError(f"--scheduler {args.scheduler}: cannot connect ({exc})") from None
        try:
            n = len(client.scheduler_info().get("workers", {}))
            yield client.get_executor(), f"Dask scheduler {args.scheduler} ({n} workers)"
        finally:
            client.close()
        return
    workers = args.workers if args.workers is not None else _cpu_count()
    if workers < 0:
        raise CliError(f"--workers {workers}: expected a number >= 0")
    if workers == 0:
        yield None, "this process"
        return
    from reachpark.studies.sweep import process_pool, stop_pool

    ex = process_pool(workers)
    try:
        yield ex, f"{workers} local process{'es' if workers > 1 else ''}"
    except BaseException:
        stop_pool(ex)
        raise
    ex.shutdown(wait=True)


def _progress(args: argparse.Namespace) -> bool:
    return not (args.no_progress or getattr(args, "quiet", False)) and sys.stderr.isatty()


def _cache(args: argparse.Namespace) -> FsPath:
    return FsPath(args.cache_dir) if args.cache_dir else default_cache_dir()


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def _table(rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from reachpark.limits import MAX_RUNS, check_runs
    from reachpark.studies import load_study, run_sweep
    from reachpark.studies.sweep import check_results_file

    study = load_study(args.study, plugins=args.plugins or ())
    if not args.force:
        check_runs(study.n_runs, f"study {study.name!r}")
    if args.out:
        check_results_file(args.out, study)  # before any work: refuse a foreign file
    if args.out and FsPath(args.out).suffix.lower() in (".parquet", ".pq"):
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise CliError(
                f"--out {args.out}: Parquet needs pyarrow, which is not installed; {_EXTRA}"
            ) from None
    with _executor(args) as (ex, where):
        print(
            f"sweep {study.name}: {study.n_runs} runs ({len(study.scenarios)} scenarios x "
            f"{study.n_points} points x {len(study.seeds)} seeds) on {where}",
            file=sys.stderr,
        )
        res = run_sweep(
            study,
            executor=ex,
            out=args.out,
            progress=_progress(args),
            cache_dir=_cache(args),
            retry_errors=args.retry_errors,
            max_runs=None if args.force else MAX_RUNS,
        )
    metrics = [
        m for m in ("rmse_lat_m", "rmse_psi_rad", "max_lat_m", "max_psi_rad") if m in res.columns
    ]
    table = [["scenario", *res.parameters, "ok", "fallback", *(f"{m} (median)" for m in metrics)]]
    for e in res.summary(metrics):
        table.append(
            [
                e["scenario"],
                *(_fmt(e[p]) for p in res.parameters),
                f"{e['completed']}/{e['runs']}",
                str(e["fallbacks"]) + (" (!)" if e["fallbacks"] else ""),
                *(_fmt(e[m]) for m in metrics),
            ]
        )
    print(_table(table))
    left_out = sum(e["runs"] - e["completed"] for e in res.summary(metrics))
    if left_out and metrics:
        print(f"medians over the completed runs only ({left_out} failed or raised runs left out)")
    print(res.message)
    if args.out:
        print(f"results: {args.out}")
    if args.plot:
        from reachpark.studies.plots import save_sweep_plots

        paths = save_sweep_plots(res, args.plot)
        print(f"figures: {len(paths)} PNG files in {args.plot}")
    return 0 if res.success else 1


def _cmd_tune(args: argparse.Namespace) -> int:
    from reachpark.studies import load_study, run_tuning

    try:
        import optuna
    except ImportError:
        raise CliError(f"tuning needs optuna, which is not installed; {_EXTRA}") from None
    if args.show_best and args.trials not in (None, 0):
        raise CliError(f"--show-best and --trials {args.trials}: expected one of them")
    if args.trials is None and not args.show_best:
        raise CliError("--trials N: required (or --show-best to export the stored best trial)")
    if args.trials is not None and args.trials < 0:
        raise CliError(f"--trials {args.trials}: expected a number >= 0")
    study = load_study(args.study, plugins=args.plugins or ())
    if study.tune is None:
        raise CliError(f"{args.study}: no [tune] section")
    if args.show_best or args.trials == 0:
        return _show_best(args, study)
    if args.verbose < 1:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
    with _executor(args) as (ex, where):
        print(
            f"tune {study.name}: {args.trials} trials x {len(study.scenarios)} scenarios x "
            f"{len(study.seeds)} seeds on {where}",
            file=sys.stderr,
        )
        res = run_tuning(
            study,
            args.trials,
            storage=args.storage,
            study_name=args.study_name,
            executor=ex,
            progress=_progress(args),
            cache_dir=_cache(args),
            timeout=args.timeout,
            force_new=args.force_new,
        )
        if res.status == "interrupted" and ex is not None and args.scheduler is None:
            from reachpark.studies.sweep import stop_pool

            stop_pool(ex)
    print(
        f"study {res.study_name!r} in {res.storage or 'memory'}: {res.n_trials} trials "
        f"({res.n_new} new)"
    )
    if not res.success:
        print(res.message)
        return 130 if res.status == "interrupted" else 1
    best = next(t for t in res.trials if t["number"] == res.best_trial)
    print(f"best trial {res.best_trial}: objective {res.best_value:.6g}")
    if math.isfinite(res.baseline_value):
        print(
            f"baseline (scenario values): {res.baseline_value:.6g}; improvement "
            f"{100 * res.improvement:.1f} %"
        )
    for k, v in res.best_params.items():
        print(f"  {k} = {v!r}")
    extra = {k: v for k, v in best.items() if k.startswith(("cost[", "mean[", "n_"))}
    if extra:
        print("  " + ", ".join(f"{k} {_fmt(v)}" for k, v in extra.items()))
    if args.out:
        res.write_toml(args.out)
        print(f"best configuration: {args.out} (reachpark simulate SCENARIO --config {args.out})")
    else:
        print(res.to_toml(), end="")
    if args.plot:
        from reachpark.studies.plots import save_tuning_plots

        paths = save_tuning_plots(res, args.plot)
        print(f"figures: {len(paths)} PNG files in {args.plot}")
    if res.status == "interrupted":
        print(f"reachpark tune: interrupted; {res.message}", file=sys.stderr)
        return 130
    return 0


def _show_best(args: argparse.Namespace, study: Any) -> int:
    """``tune --show-best`` / ``--trials 0``: the stored best trial, nothing run."""
    from reachpark.studies.tune import best_config_toml, stored_best

    best = stored_best(study, args.storage, args.study_name)
    text = best_config_toml(study, best)
    print(f"best trial {best.best_trial} of {best.n_trials}: objective {best.best_value:.6g}")
    if args.out:
        from reachpark.io import write_text

        write_text(args.out, text)
        print(f"best configuration: {args.out} (reachpark simulate SCENARIO --config {args.out})")
    else:
        print(text, end="")
    return 0


def _holdout_inputs(args: argparse.Namespace) -> list[tuple[Any, Any, tuple[int, ...]]]:
    """Per study: the study, its tuned values and its held-out seeds (all checked
    before any run)."""
    from reachpark.studies import load_study
    from reachpark.studies.holdout import best_from_toml
    from reachpark.studies.study import holdout_seed_range
    from reachpark.studies.tune import stored_best

    if args.best is not None and len(args.best) != len(args.studies):
        raise CliError(
            f"--best given {len(args.best)} time(s) for {len(args.studies)} studies: "
            "expected one per study, in the same order"
        )
    out = []
    for i, path in enumerate(args.studies):
        study = load_study(path, plugins=args.plugins or ())
        if study.tune is None:
            raise CliError(f"{path}: no [tune] section")
        if args.seeds is not None:
            seeds = holdout_seed_range(args.seeds, study.seeds, where=f"--seeds (study {path})")
        else:
            seeds = study.tune.holdout_seeds
        if args.best is not None:
            best = best_from_toml(study, args.best[i])
        else:
            best = stored_best(study, storage=args.storage)
        out.append((study, best, seeds))
    names = [s.name for s, _, _ in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CliError(f"study {dup[0]!r} given twice")
    return out


def _holdout_paths(args: argparse.Namespace) -> tuple[FsPath, FsPath]:
    from reachpark.cli._common import out_file

    out = FsPath(out_file(args.out, "--out", (".csv",)) or args.out)
    runs = FsPath(args.runs) if args.runs else out.with_name(out.stem + "_runs")
    if runs.exists() and not runs.is_dir():
        raise CliError(f"--runs {runs}: is a file; expected a directory")
    if not out.parent.is_dir():
        raise CliError(f"--out {args.out}: no directory {out.parent}")
    if out.is_file() and out.stat().st_size > 0:
        from reachpark.errors import ConfigError
        from reachpark.studies.holdout import read_holdout

        try:
            read_holdout(out)
        except ConfigError as exc:
            raise OutputError(f"{exc}; refusing to overwrite it: choose another --out") from None
    return out, runs


def _cmd_holdout(args: argparse.Namespace) -> int:
    from reachpark.studies.holdout import holdout_study, run_holdout, write_holdout
    from reachpark.studies.sweep import check_results_file

    out, runs = _holdout_paths(args)
    inputs = _holdout_inputs(args)
    for study, best, seeds in inputs:  # refuse a foreign results file before any work
        check_results_file(runs / f"{study.name}.csv", holdout_study(study, best.params, seeds))
    results = []
    with _executor(args) as (ex, where):
        for study, best, seeds in inputs:
            print(
                f"holdout {study.name}: 2 x {len(study.scenarios)} scenarios x {len(seeds)} "
                f"seeds on {where}",
                file=sys.stderr,
            )
            runs.mkdir(parents=True, exist_ok=True)
            res = run_holdout(
                study,
                best,
                seeds=seeds,
                executor=ex,
                out=runs / f"{study.name}.csv",
                progress=_progress(args),
                cache_dir=_cache(args),
            )
            print(res.message)
            results.append(res)
    write_holdout(results, out)
    table = [["study", "controller", "objective defaults", "objective tuned", "change"]]
    for r in results:
        d, t = r.defaults.objective, r.tuned.objective
        table.append([r.study, r.controller, _fmt(d), _fmt(t), f"{-100 * r.improvement:+.1f} %"])
    print(_table(table))
    print(f"comparison: {out} (runs: {runs}/)")
    return 0 if all(r.success for r in results) else 1
