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

from reachpark.cli._common import CliError, default_cache_dir, out_file
from reachpark.errors import ConfigError, OutputError
from reachpark.io import write_text
from reachpark.limits import MAX_RUNS, check_runs
from reachpark.studies import load_study, run_sweep, run_tuning
from reachpark.studies.holdout import (
    best_from_toml,
    holdout_study,
    read_holdout,
    run_holdout,
    write_holdout,
)
from reachpark.studies.plots import save_sweep_plots, save_tuning_plots
from reachpark.studies.study import holdout_seed_range
from reachpark.studies.sweep import check_results_file, process_pool, stop_pool
from reachpark.studies.tune import best_config_toml, stored_best

__all__ = ["cmd_holdout", "cmd_sweep", "cmd_tune"]

_EXTRA = "install the 'study' extra: pip install 'reachpark[study]'"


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


def cmd_sweep(args: argparse.Namespace) -> int:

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
        paths = save_sweep_plots(res, args.plot)
        print(f"figures: {len(paths)} PNG files in {args.plot}")
    return 0 if res.success else 1


def cmd_tune(args: argparse.Namespace) -> int:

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
        paths = save_tuning_plots(res, args.plot)
        print(f"figures: {len(paths)} PNG files in {args.plot}")
    if res.status == "interrupted":
        print(f"reachpark tune: interrupted; {res.message}", file=sys.stderr)
        return 130
    return 0


def _show_best(args: argparse.Namespace, study: Any) -> int:
    """``tune --show-best`` / ``--trials 0``: the stored best trial, nothing run."""

    best = stored_best(study, args.storage, args.study_name)
    text = best_config_toml(study, best)
    print(f"best trial {best.best_trial} of {best.n_trials}: objective {best.best_value:.6g}")
    if args.out:
        write_text(args.out, text)
        print(f"best configuration: {args.out} (reachpark simulate SCENARIO --config {args.out})")
    else:
        print(text, end="")
    return 0


def _holdout_inputs(args: argparse.Namespace) -> list[tuple[Any, Any, tuple[int, ...]]]:
    """Per study: the study, its tuned values and its held-out seeds (all checked
    before any run)."""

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

    out = FsPath(out_file(args.out, "--out", (".csv",)) or args.out)
    runs = FsPath(args.runs) if args.runs else out.with_name(out.stem + "_runs")
    if runs.exists() and not runs.is_dir():
        raise CliError(f"--runs {runs}: is a file; expected a directory")
    if not out.parent.is_dir():
        raise CliError(f"--out {args.out}: no directory {out.parent}")
    if out.is_file() and out.stat().st_size > 0:
        try:
            read_holdout(out)
        except ConfigError as exc:
            raise OutputError(f"{exc}; refusing to overwrite it: choose another --out") from None
    return out, runs


def cmd_holdout(args: argparse.Namespace) -> int:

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
