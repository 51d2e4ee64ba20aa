"""Everything the paper shows, end to end: ``reachpark reproduce``.

For each built-in scenario (the paper's six): the reachable set, the plan, the
closed-loop simulation (:func:`reachpark.simulate`) and its run directory
(:func:`reachpark.io.save_simulation`); for the paper's two tracking cases (7m-bottom,
6m-bottom) also the same plan tracked without standstill steering (the paper's
behaviour) and the paper's method the paper's way (:data:`reachpark.presets.PAPER_WAY`:
planned and tracked as the paper describes it); then the figures and the report
(:func:`reachpark.reports.html.build_report`).

The runs themselves are :func:`reachpark.studies.reproduction.scenario_runs`; this
module draws and writes them. The comparison runs (``studies=True``, the default;
:mod:`reachpark.studies.comparison`)
add, per scenario, the paper's method planned and tracked, and on the main run's plan
the four lateral controllers (the status check); for the two tracking cases also the
controllers on the "mild" and "harsh" profiles and the pose estimator off and on over
four profiles, two seeds each. A robustness sweep is not run here: given its results
file (``sweep=``), its curves are drawn.

With ``jobs > 1`` the scenarios run in a process pool; each worker renders its own
figures, so the parent only writes the HTML.
"""

from __future__ import annotations

import concurrent.futures as cf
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

import reachpark
from reachpark._validate import check_seed
from reachpark.errors import ConfigError
from reachpark.io import save_simulation
from reachpark.reports import plots, study_sections
from reachpark.reports.animation import animate_run
from reachpark.reports.effects_section import effects_section, effects_text
from reachpark.reports.entries import (
    VARIANT_EVENTS,
    VARIANT_PAPER_WAY,
    ReportEntry,
    make_entry,
)
from reachpark.reports.event_section import events_as_expected, events_text
from reachpark.reports.html import build_report
from reachpark.reports.results import results_text
from reachpark.reports.sections import Figure
from reachpark.reports.study_plots import plot_body_models, plot_controllers
from reachpark.scenario import event_scenarios
from reachpark.studies.effects import case_effect_rows
from reachpark.studies.holdout import read_holdout
from reachpark.studies.reproduction import PAPER_CASES, ScenarioRuns, scenario_runs

__all__ = [
    "PAPER_CASES",
    "ReproduceResult",
    "comparison_sections",
    "reproduce",
    "run_scenario",
]

logger = logging.getLogger(__name__)

#: Scenario whose reachable sets are the Fig. 5 (S_r) / Fig. 6 (S_cfr) figures.
_FIG5_SCENARIO = "7m-free"
_FIG6_SCENARIO = "7m-bottom"
#: Scenario of the animation (the paper's video shows the 6 m case of its Fig. 10).
_ANIMATION_SCENARIO = "6m-bottom"
#: Scenarios of the section "which real-car effect costs what" (one task each, on the
#: report's seed).
EFFECT_CASES = ("7m-bottom", "6m-bottom")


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
    study_rows : list of dict
        The comparison runs (:func:`reachpark.studies.comparison.study_row`).
    effect_rows : list of dict
        Which real-car effect costs what
        (:func:`reachpark.studies.effects.case_effect_rows`).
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
    study_rows: list[dict[str, Any]] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    effect_rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def success(self) -> bool:
        """Every main run completed, and every run with objects that appear ended as
        its scenario is built to (the comparison variants, e.g. without standstill
        steering, may fail: that is a finding, not an error)."""
        main = all(e.success for e in self.entries if not e.variant)
        return main and events_as_expected(self.entries)

    def table_text(self) -> str:
        """The results table as plain text (then the runs with objects that appear and
        the real-car effects)."""
        parts = [results_text(self.entries), events_text(self.entries)]
        parts.append(effects_text(self.effect_rows))
        return "\n\n".join(p for p in parts if p)


def comparison_sections(
    entries: Sequence[ReportEntry],
    rows: Sequence[dict[str, Any]],
    out: FsPath,
    *,
    sweep: str | os.PathLike[str] | None = None,
    holdout: str | os.PathLike[str] | None = None,
) -> list[Any]:
    """The sections of the comparison runs (and of a robustness sweep file and a
    held-out comparison file of ``reachpark holdout``)."""

    figs = [
        Figure(r["figure"], f"{r['scenario']}: S_cfr of the exact footprint and the two circles")
        for r in rows
        if r.get("study") == "paper_method" and r.get("figure")
    ]
    sections = [study_sections.paper_method_section(entries, rows, figs)]
    sections.append(study_sections.estimator_section(rows))
    ctrl_figs = []
    if any(r.get("study") == "controllers" and r["scenario"] in PAPER_CASES for r in rows):
        p = plots.save_figure(plot_controllers(rows), out / "figures" / "controllers.png")
        ctrl_figs.append(Figure(p.relative_to(out).as_posix(), "RMSE per controller and profile"))
    sections.append(study_sections.controllers_section(rows, ctrl_figs))
    if sweep is not None:
        sections.append(study_sections.sweep_robustness_section(sweep, out))
    if holdout is not None:
        sections.append(study_sections.tuned_holdout_section(holdout, out))
    return [s for s in sections if s is not None]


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
    studies: bool = True,
) -> tuple[list[ReportEntry], list[dict[str, Any]], float]:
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
        Also track without standstill steering, and plan and track the paper's method
        the paper's way (default: for :data:`PAPER_CASES`).
    animation : bool, optional
        Write a GIF (default: for the animation scenario, 6m-bottom).
    reachable_figures : sequence of {"reachable", "collision_free"}, optional
        Reachable-set figures (2-D and 3-D) to draw; default S_r for 7m-free and
        S_cfr for 7m-bottom.
    studies : bool
        Also the comparison runs (:func:`reachpark.studies.reproduction.scenario_runs`).

    Returns
    -------
    (list of ReportEntry, list of dict, float)
        The main entry (then the variant's), the study rows
        (:func:`reachpark.studies.comparison.study_row`) and the wall time [s].
    """

    t0 = time.perf_counter()
    out = FsPath(out_dir)
    runs = scenario_runs(name, seed=seed, cache_dir=cache_dir, variants=variants, studies=studies)
    res, sname = runs.main, runs.scenario.name
    run_dir = out / "runs" / sname
    save_simulation(res, run_dir, figures=False)
    kinds = ("plan", "tracking", "steering", "errors") if runs.paper_case else ("plan", "tracking")
    variant = VARIANT_EVENTS if runs.scenario.events else ""
    entry = make_entry(res, out, name=sname, variant=variant, kinds=kinds, run_dir=run_dir)
    which = reachable_figures
    if which is None:
        which = {_FIG5_SCENARIO: ("reachable",), _FIG6_SCENARIO: ("collision_free",)}.get(sname, ())
    _reachable_figures(runs, which, entry, out)
    entries = [entry]
    if runs.no_standstill is not None:
        entries.append(_no_standstill_entry(runs, entry, out))
    if runs.paper_way is not None:
        entries.append(_paper_way_entry(runs, out))
    if (animation if animation is not None else sname == _ANIMATION_SCENARIO) and (
        res.tracking is not None
    ):
        p = animate_run(res, out / "figures" / f"{sname}-maneuver.gif")
        entry.figures["animation"] = p.relative_to(out).as_posix()
    rows = [dict(r) for r in runs.rows]
    if runs.paper_method_set is not None and rows:
        rows[0]["figure"] = _bodies_figure(runs, out)
    return entries, rows, time.perf_counter() - t0


def _reachable_figures(
    runs: ScenarioRuns, which: Sequence[str], entry: ReportEntry, out: FsPath
) -> None:
    """Draw the reachable-set figures ``which`` (2-D and 3-D) into ``out/figures``
    and add them to ``entry``."""

    sname = runs.scenario.name
    for w in which:
        for kind in ("2d", "3d"):
            fig = plots.plot_reachable_set(
                runs.reachable_set,
                lot=runs.lot,
                kind=kind,
                which=w,
                areas=w != "reachable",
                title=(
                    f"{sname}: "
                    + ("$S_r$" if w == "reachable" else "$S_{cfr}$ and restricted areas")
                    + (", (x, y) projection" if kind == "2d" else " in (x, y, psi)")
                ),
            )
            p = plots.save_figure(fig, out / "figures" / f"{sname}-rs{kind}-{w}.png")
            entry.figures[f"rs{kind}"] = p.relative_to(out).as_posix()


def _no_standstill_entry(runs: ScenarioRuns, entry: ReportEntry, out: FsPath) -> ReportEntry:
    """The main plan tracked without standstill steering (the paper's behaviour): its
    run directory, its entry, and the comparison figure added to the main ``entry``."""

    sname = runs.scenario.name
    res_off = runs.no_standstill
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
        [runs.main, res_off],
        ["standstill steering at cusps", "no standstill steering (paper)"],
    )
    p = plots.save_figure(fig, out / "figures" / f"{sname}-comparison.png")
    entry.figures["comparison"] = p.relative_to(out).as_posix()
    return e_off


def _paper_way_entry(runs: ScenarioRuns, out: FsPath) -> ReportEntry:
    """The paper's method the paper's way (:data:`reachpark.presets.PAPER_WAY`),
    planned and tracked: its run directory and its entry."""

    name = f"{runs.scenario.name}-paper-way"
    run_dir = out / "runs" / name
    save_simulation(runs.paper_way, run_dir, figures=False)
    return make_entry(
        runs.paper_way, out, name=name, variant=VARIANT_PAPER_WAY, kinds=(), run_dir=run_dir
    )


def _bodies_figure(runs: ScenarioRuns, out: FsPath) -> str:
    """S_cfr of both body models (``figures/<name>-bodies.png``), relative to ``out``."""
    sname = runs.scenario.name
    sets = [
        (runs.reachable_set, f"new defaults ({runs.scenario.planner.reachable.body} body)"),
        (runs.paper_method_set, "paper's method (two circles)"),
    ]
    fig = plot_body_models(sets, runs.lot, sname)
    p = plots.save_figure(fig, out / "figures" / f"{sname}-bodies.png")
    return p.relative_to(out).as_posix()


def _task(args: tuple[Any, ...]) -> tuple[list[ReportEntry], list[dict[str, Any]], float]:
    """One scenario; an exception becomes a failed entry (the report is still written)."""
    name, out_dir, seed, cache_dir, studies = args
    t0 = time.perf_counter()
    try:
        return run_scenario(name, out_dir, seed=seed, cache_dir=cache_dir, studies=studies)
    except Exception as exc:
        logger.exception("reproduce: scenario %s failed", name)
        entry = ReportEntry(
            name=FsPath(str(name)).stem,
            scenario=FsPath(str(name)).stem,
            success=False,
            status="error",
            message=f"{type(exc).__name__}: {exc}",
        )
        return [entry], [], time.perf_counter() - t0


def _effects_task(args: tuple[Any, ...]) -> tuple[list[dict[str, Any]], float]:
    """The real-car effect rows of one case; a failure is logged and leaves none."""
    case, seed, cache_dir = args
    t0 = time.perf_counter()
    try:
        rows = case_effect_rows(case, [seed], cache_dir=cache_dir)
    except Exception:
        logger.exception("reproduce: real-car effect runs of %s failed", case)
        rows = []
    return rows, time.perf_counter() - t0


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


def _progress_line(name: str, e: ReportEntry, secs: float, n_done: int, total: int) -> str:
    """One line about a finished scenario: status, gear shifts, lateral RMSE, time."""
    rl = e.metrics.get("rmse_lat_m")
    extra = f", lateral RMSE {rl:.3g} m" if isinstance(rl, float) else ""
    if e.plan_gear_shifts is not None:
        extra = f", {e.plan_gear_shifts} gear shift(s)" + extra
    if e.status == "error":
        extra = f": {e.message}"
    return f"[{n_done}/{total}] {name}: {e.status}{extra} ({secs:.1f} s)"


def _run_tasks(
    names: Sequence[str],
    out: FsPath,
    seed: int,
    cache: str | None,
    studies: bool,
    jobs: int,
    done: Callable[..., None],
    effects: Sequence[str] = (),
) -> dict[str, tuple[list[dict[str, Any]], float]]:
    """Run every scenario (in this process, or in a pool of ``jobs`` workers, longest
    first) and pass each result to ``done(name, entries, rows, seconds)``; in the same
    pool the real-car effects of the cases ``effects``, returned as ``{case: (rows,
    seconds)}``."""
    if jobs == 1:
        for n in names:
            done(n, *_task((n, out, seed, cache, studies)))
        return {c: _effects_task((c, seed, cache)) for c in effects}
    ctx = _mp_context()
    threads = max(1, (os.cpu_count() or 1) // jobs)
    with cf.ProcessPoolExecutor(
        max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(threads,)
    ) as pool:
        # the effect cases first: each is several closed loops (longest first)
        effs = {pool.submit(_effects_task, (c, seed, cache)): c for c in effects}
        futs = {
            pool.submit(_task, (n, str(out), seed, cache, studies)): n for n in _cost_order(names)
        }
        for f in cf.as_completed(futs):
            done(futs[f], *f.result())
        return {c: f.result() for f, c in effs.items()}


def _body_models(entries: Sequence[ReportEntry]) -> str:
    """The reachable sets' body models of the runs, sorted, comma separated."""
    return ", ".join(
        sorted(
            {str(e.parameters.get("planner", {}).get("reachable", {}).get("body")) for e in entries}
        )
    )


def _meta(
    seed: int,
    names: Sequence[str],
    jobs: int,
    cache: str | None,
    entries: Sequence[ReportEntry],
    study_rows: Sequence[dict[str, Any]],
    sweep: str | os.PathLike[str] | None,
    holdout: str | os.PathLike[str] | None,
    wall: float,
) -> dict[str, Any]:
    """The report's facts about this reproduction (its header's items)."""
    return {
        "seed": seed,
        "scenarios": ", ".join(names),
        "worker processes": jobs,
        "reachable-set cache": "used (sets computed where missing)" if cache else "none",
        "body model (reachable sets)": _body_models(entries),
        "comparison runs": len(study_rows),
        "robustness sweep": FsPath(sweep).name if sweep is not None else "none (--sweep FILE)",
        "tuned on held-out seeds": (
            FsPath(holdout).name if holdout is not None else "none (--holdout FILE)"
        ),
        "wall time of the runs [s]": f"{wall:.1f}",
    }


def reproduce(
    out_dir: str | os.PathLike[str] = "reports",
    *,
    seed: int = 0,
    jobs: int = 1,
    progress: Callable[[str], Any] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    scenarios: Sequence[str] | None = None,
    studies: bool = True,
    sweep: str | os.PathLike[str] | None = None,
    holdout: str | os.PathLike[str] | None = None,
    events: bool = True,
    effects: bool = True,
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
        Default: :func:`reachpark.builtin_scenarios` (the paper's six), then with
        ``events`` the built-in scenarios with objects that appear
        (:func:`reachpark.scenario.event_scenarios`; their own section).
    studies : bool
        Also the comparison sections: the paper's method beside the new defaults, the
        pose estimator on and off, the controllers (a few seeds each, see
        :mod:`reachpark.reports.studies`).
    sweep : path, optional
        Results file of a robustness sweep (``reachpark sweep examples/robustness.toml
        --out FILE``): adds its robustness curves (nothing is run for them).
    holdout : path, optional
        Comparison file of ``reachpark holdout`` (tuned controllers on held-out
        seeds): adds its section (nothing is run for it).
    events : bool
        With the default scenarios, also the scenarios with objects that appear.
    effects : bool
        Also the section "which real-car effect costs what" (:data:`EFFECT_CASES`
        among the scenarios, on ``seed``; :func:`reachpark.studies.effects.
        case_effect_rows`).

    Returns
    -------
    ReproduceResult

    Examples
    --------
    >>> from reachpark.reports.reproduce import reproduce
    >>> r = reproduce("reports", jobs=2)  # doctest: +SKIP
    >>> print(r.table_text())  # doctest: +SKIP
    """

    t0 = time.perf_counter()
    if int(jobs) < 1:
        raise ConfigError(f"jobs = {jobs!r}: expected an integer >= 1")
    seed = check_seed("", "seed", seed)
    names = (
        list(scenarios)
        if scenarios is not None
        else [*reachpark.builtin_scenarios(), *(event_scenarios() if events else [])]
    )
    if not names:
        raise ConfigError("scenarios: expected at least one scenario")
    if holdout is not None:
        read_holdout(holdout)  # a bad file fails before anything is written
    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _clean(out)
    cache = str(cache_dir) if cache_dir is not None else None
    if sweep is not None and not FsPath(sweep).is_file():
        raise ConfigError(f"sweep = {str(sweep)!r}: no such results file")
    results: dict[str, list[ReportEntry]] = {}
    rows_of: dict[str, list[dict[str, Any]]] = {}
    timings: dict[str, float] = {}
    total = len(names)

    def done(name: str, entries: list[ReportEntry], rows: list[Any], secs: float) -> None:
        results[name] = entries
        rows_of[name] = rows
        timings[name] = secs
        if progress is not None:
            progress(_progress_line(name, entries[0], secs, len(results), total))

    effect_cases = [c for c in EFFECT_CASES if c in names] if effects else []
    jobs = min(int(jobs), total + len(effect_cases))
    eff = _run_tasks(names, out, seed, cache, studies, jobs, done, effect_cases)
    erows = [r for c in effect_cases for r in eff[c][0]]
    timings.update({f"{c} (real-car effects)": eff[c][1] for c in effect_cases})
    entries = [e for n in names for e in results[n]]
    study_rows = [r for n in names for r in rows_of[n]]
    wall = time.perf_counter() - t0
    meta = _meta(seed, names, jobs, cache, entries, study_rows, sweep, holdout, wall)
    extra = comparison_sections(entries, study_rows, out, sweep=sweep, holdout=holdout)
    extra += [s for s in (effects_section(erows),) if s is not None]
    built = build_report(entries, out, meta=meta, extra=extra)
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
        study_rows=study_rows,
        timings=timings,
        effect_rows=erows,
    )
