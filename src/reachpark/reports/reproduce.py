"""Everything the paper shows, end to end: ``reachpark reproduce``.

For each built-in scenario (the paper's six): the reachable set, the plan, the
closed-loop simulation (:func:`reachpark.simulate`) and its run directory
(:func:`reachpark.io.save_simulation`); for the paper's two tracking cases (7m-bottom,
6m-bottom) also the same plan tracked without standstill steering (the paper's
behaviour); then the figures and the report (:func:`reachpark.reports.html.
build_report`).

With ``jobs > 1`` the scenarios run in a process pool; each worker renders its own
figures, so the parent only writes the HTML.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import logging
import multiprocessing as mp
import os
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from reachpark.errors import ConfigError
from reachpark.reports.entries import ReportEntry
from reachpark.reports.html import build_report
from reachpark.reports.results import results_text

__all__ = ["PAPER_CASES", "ReproduceResult", "reproduce", "run_scenario"]

logger = logging.getLogger(__name__)

#: Scenarios whose tracking the paper reports (its Figs. 9-10).
PAPER_CASES = ("7m-bottom", "6m-bottom")

#: Scenario whose reachable sets are the Fig. 5 (S_r) / Fig. 6 (S_cfr) figures.
_FIG5_SCENARIO = "7m-free"
_FIG6_SCENARIO = "7m-bottom"
#: Scenario of the animation (the paper's video shows the 6 m case of its Fig. 10).
_ANIMATION_SCENARIO = "6m-bottom"


@dataclass
class ReproduceResult:
    """Outcome of :func:`reproduce`.

    Attributes
    ----------
    out_dir : pathlib.Path
    index_html, summary_md, metrics_csv : pathlib.Path
    entries : list of ReportEntry
        One per run (main runs and variants).
    table : list of dict
        The results table beside the paper's (:func:`~reachpark.reports.html.
        paper_comparison`).
    wall_s : float
        Wall time of the whole run [s].
    timings : dict
        Wall time per scenario task [s].
    """

    out_dir: FsPath
    index_html: FsPath
    summary_md: FsPath
    metrics_csv: FsPath
    entries: list[ReportEntry]
    table: list[dict[str, Any]]
    wall_s: float
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Every main run completed (the comparison variants, e.g. without standstill
        steering, may fail: that is a finding, not an error)."""
        return all(e.success for e in self.entries if not e.variant)

    def table_text(self) -> str:
        """The results table as plain text."""
        return results_text(self.entries)


def _worker_init(threads: int) -> None:
    try:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    except Exception as exc:  # pragma: no cover - numba missing a threading layer
        logger.debug("numba.set_num_threads failed: %s", exc)


def run_scenario(
    name: str,
    out_dir: str | os.PathLike[str],
    *,
    seed: int = 0,
    cache_dir: str | os.PathLike[str] | None = None,
    variants: bool | None = None,
    animation: bool | None = None,
    reachable_figures: Sequence[str] | None = None,
) -> tuple[list[ReportEntry], float]:
    """Plan, simulate, save and plot one scenario (one task of :func:`reproduce`).

    Parameters
    ----------
    name : str
        Built-in scenario name or scenario file.
    out_dir : path
        Report directory; the run goes to ``out_dir/runs/<name>``, the figures to
        ``out_dir/figures``.
    seed : int
        Disturbance seed.
    cache_dir : path, optional
        Reachable-set cache.
    variants : bool, optional
        Also track without standstill steering (default: for :data:`PAPER_CASES`).
    animation : bool, optional
        Write a GIF (default: for the animation scenario, 6m-bottom).
    reachable_figures : sequence of {"reachable", "collision_free"}, optional
        Reachable-set figures (2-D and 3-D) to draw; default S_r for 7m-free and
        S_cfr for 7m-bottom.

    Returns
    -------
    (list of ReportEntry, float)
        The main entry (then the variant's) and the wall time [s].
    """
    import reachpark
    from reachpark.io import save_simulation
    from reachpark.planning.pipeline import Planner
    from reachpark.reports import plots
    from reachpark.reports.entries import make_entry

    t0 = time.perf_counter()
    out = FsPath(out_dir)
    scen = reachpark.load_scenario(name)
    scen = dataclasses.replace(scen, seed=int(seed))
    sname = scen.name
    planner = Planner(scen, cache_dir=cache_dir)
    res = reachpark.simulate(scen, planner=planner)
    run_dir = out / "runs" / sname
    save_simulation(res, run_dir, figures=False)
    paper_case = sname in PAPER_CASES
    kinds = ("plan", "tracking", "steering", "errors") if paper_case else ("plan", "tracking")
    entry = make_entry(res, out, name=sname, variant="", kinds=kinds, run_dir=run_dir)
    fig_dir = out / "figures"
    which = reachable_figures
    if which is None:
        which = {_FIG5_SCENARIO: ("reachable",), _FIG6_SCENARIO: ("collision_free",)}.get(sname, ())
    rs = planner.reachable_set
    lot = planner.lot
    for w in which:
        for kind in ("2d", "3d"):
            fig = plots.plot_reachable_set(
                rs,
                lot=lot,
                kind=kind,
                which=w,
                areas=w != "reachable",
                title=(
                    f"{sname}: "
                    + ("$S_r$" if w == "reachable" else "$S_{cfr}$ and restricted areas")
                    + (", (x, y) projection" if kind == "2d" else " in (x, y, psi)")
                ),
            )
            p = plots.save_figure(fig, fig_dir / f"{sname}-rs{kind}-{w}.png")
            entry.figures[f"rs{kind}"] = p.relative_to(out).as_posix()
    entries = [entry]
    if (variants if variants is not None else paper_case) and res.plan.success:
        res_off = reachpark.simulate(scen, plan=res.plan, standstill_steering=False)
        off_dir = out / "runs" / f"{sname}-no-standstill"
        save_simulation(res_off, off_dir, figures=False)
        e_off = make_entry(
            res_off,
            out,
            name=f"{sname}-no-standstill",
            variant="no standstill steering",
            kinds=("steering",),
            run_dir=off_dir,
        )
        fig = plots.plot_comparison(
            [res, res_off], ["standstill steering at cusps", "no standstill steering (paper)"]
        )
        p = plots.save_figure(fig, fig_dir / f"{sname}-comparison.png")
        entry.figures["comparison"] = p.relative_to(out).as_posix()
        entries.append(e_off)
    if (animation if animation is not None else sname == _ANIMATION_SCENARIO) and (
        res.tracking is not None
    ):
        from reachpark.reports.animation import animate_run

        p = animate_run(res, fig_dir / f"{sname}-maneuver.gif")
        entry.figures["animation"] = p.relative_to(out).as_posix()
    return entries, time.perf_counter() - t0


def _task(args: tuple[Any, ...]) -> tuple[list[ReportEntry], float]:
    """One scenario; an exception becomes a failed entry (the report is still written)."""
    name, out_dir, seed, cache_dir = args
    t0 = time.perf_counter()
    try:
        return run_scenario(name, out_dir, seed=seed, cache_dir=cache_dir)
    except Exception as exc:
        logger.exception("reproduce: scenario %s failed", name)
        entry = ReportEntry(
            name=FsPath(str(name)).stem,
            scenario=FsPath(str(name)).stem,
            success=False,
            status="error",
            message=f"{type(exc).__name__}: {exc}",
        )
        return [entry], time.perf_counter() - t0


def _clean(out: FsPath) -> None:
    """Remove what an earlier reproduce wrote (figures, run directories)."""
    figs = out / "figures"
    if figs.is_dir():
        for f in figs.iterdir():
            if f.is_file() and f.suffix in (".png", ".gif"):
                f.unlink()
    runs = out / "runs"
    if runs.is_dir():
        for d in runs.iterdir():
            if d.is_dir() and (d / "plan.json").is_file():
                shutil.rmtree(d)


def _fork_is_safe() -> bool:
    """Whether this process may fork workers: not once numba's (OpenMP/TBB) thread
    pool has started, which aborts a forked child."""
    try:
        from numba.np.ufunc import parallel

        return not getattr(parallel, "_is_initialized", True)
    except Exception:  # pragma: no cover - other numba layouts
        return False


def _mp_context():
    """``fork`` where safe (fast: the workers inherit the imported modules), else
    ``forkserver`` with reachpark preloaded, else ``spawn``."""
    methods = mp.get_all_start_methods()
    if "fork" in methods and sys.platform.startswith("linux") and _fork_is_safe():
        return mp.get_context("fork")
    if "forkserver" in methods:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["reachpark.reports.reproduce"])
        return ctx
    return mp.get_context("spawn")


def _cost_order(names: Sequence[str]) -> list[str]:
    """Longest tasks first (better packing of the pool)."""

    def cost(n: str) -> int:
        return (n == _ANIMATION_SCENARIO) * 2 + (n in PAPER_CASES) * 2

    return sorted(names, key=lambda n: -cost(n))


def reproduce(
    out_dir: str | os.PathLike[str] = "reports",
    *,
    seed: int = 0,
    jobs: int = 1,
    progress: Callable[[str], Any] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    scenarios: Sequence[str] | None = None,
) -> ReproduceResult:
    """Run everything the paper shows, end to end, and write the report.

    Parameters
    ----------
    out_dir : path
        Report directory: ``index.html``, ``summary.md``, ``metrics.csv``, ``figures/``
        and one run directory per run in ``runs/`` (files of an earlier run there are
        replaced).
    seed : int
        Disturbance seed of every run.
    jobs : int
        Worker processes (``concurrent.futures.ProcessPoolExecutor``) over the
        scenarios; 1 runs everything in this process.
    progress : callable, optional
        Called with one line of text per finished scenario.
    cache_dir : path, optional
        Reachable-set cache (None: every set is computed).
    scenarios : sequence of str, optional
        Default: :func:`reachpark.builtin_scenarios` (the paper's six).

    Returns
    -------
    ReproduceResult

    Examples
    --------
    >>> from reachpark.reports.reproduce import reproduce
    >>> r = reproduce("reports", jobs=2)  # doctest: +SKIP
    >>> print(r.table_text())  # doctest: +SKIP
    """
    import reachpark

    t0 = time.perf_counter()
    if int(jobs) < 1:
        raise ConfigError(f"jobs = {jobs!r}: expected an integer >= 1")
    names = list(scenarios) if scenarios is not None else reachpark.builtin_scenarios()
    if not names:
        raise ConfigError("scenarios: expected at least one scenario")
    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _clean(out)
    cache = str(cache_dir) if cache_dir is not None else None
    results: dict[str, list[ReportEntry]] = {}
    timings: dict[str, float] = {}
    total = len(names)

    def done(name: str, entries: list[ReportEntry], secs: float) -> None:
        results[name] = entries
        timings[name] = secs
        if progress is not None:
            e = entries[0]
            m = e.metrics
            rl = m.get("rmse_lat_m")
            extra = f", lateral RMSE {rl:.3g} m" if isinstance(rl, float) else ""
            if e.plan_gear_shifts is not None:
                extra = f", {e.plan_gear_shifts} gear shift(s)" + extra
            if e.status == "error":
                extra = f": {e.message}"
            progress(f"[{len(results)}/{total}] {name}: {e.status}{extra} ({secs:.1f} s)")

    jobs = min(int(jobs), total)
    if jobs == 1:
        for n in names:
            ents, secs = _task((n, out, seed, cache))
            done(n, ents, secs)
    else:
        ctx = _mp_context()
        threads = max(1, (os.cpu_count() or 1) // jobs)
        with cf.ProcessPoolExecutor(
            max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(threads,)
        ) as pool:
            futs = {pool.submit(_task, (n, str(out), seed, cache)): n for n in _cost_order(names)}
            for f in cf.as_completed(futs):
                ents, secs = f.result()
                done(futs[f], ents, secs)
    entries = [e for n in names for e in results[n]]
    wall = time.perf_counter() - t0
    meta = {
        "seed": seed,
        "scenarios": ", ".join(names),
        "worker processes": jobs,
        "reachable-set cache": "used (sets computed where missing)" if cache else "none",
        "body model (reachable sets)": ", ".join(
            sorted(
                {
                    str(e.parameters.get("planner", {}).get("reachable", {}).get("body"))
                    for e in entries
                }
            )
        ),
        "wall time of the runs [s]": f"{wall:.1f}",
    }
    built = build_report(entries, out, meta=meta)
    wall = time.perf_counter() - t0
    logger.info("reproduce: %d runs in %.1f s", len(entries), wall)
    return ReproduceResult(
        out_dir=out,
        index_html=built.html,
        summary_md=built.summary,
        metrics_csv=built.metrics,
        entries=entries,
        table=built.table,
        wall_s=wall,
        timings=timings,
    )
