"""Report entries: what the report shows of one run, collected from live results or
run directories (figures rendered into the report's ``figures/`` directory).
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from reachpark.io import safe_name
from reachpark.planning.context import lot_context
from reachpark.planning.reachable import ReachableSet
from reachpark.presets import PAPER_WAY
from reachpark.reports import plots
from reachpark.reports._data import run_view
from reachpark.reports.labels import flatten

__all__ = [
    "FIGURE_CAPTIONS",
    "VARIANT_EVENTS",
    "VARIANT_NO_STANDSTILL",
    "VARIANT_PAPER_WAY",
    "ReportEntry",
    "cached_reachable_set",
    "default_name",
    "make_entry",
    "slug",
]

logger = logging.getLogger(__name__)

#: Figure kinds an entry may carry, with their captions.
FIGURE_CAPTIONS: dict[str, str] = {
    "rs2d": "reachable set, (x, y) projection",
    "rs3d": "reachable set in (x, y, psi)",
    "plan": "path planning result",
    "tracking": "tracking result",
    "steering": "steering-wheel angle, steering rate, speed",
    "errors": "tracking errors over time",
    "comparison": "standstill steering vs the paper's behaviour",
    "animation": "closed-loop maneuver",
}

#: ``ReportEntry.variant`` of a run tracked without standstill steering at the cusps.
VARIANT_NO_STANDSTILL = "no standstill steering"
#: ``ReportEntry.variant`` of a run of the paper's method the paper's way
#: (:data:`reachpark.presets.PAPER_WAY`).
VARIANT_PAPER_WAY = "paper's method, paper's way"
#: Runs of a scenario with objects that appear (beyond the paper: its own section).
VARIANT_EVENTS = "objects that appear"


@dataclass
class ReportEntry:
    """Everything the report shows of one run.

    Attributes
    ----------
    name : str
        Unique run name (``"7m-bottom"``, ``"7m-bottom-no-standstill"``).
    scenario : str
        Scenario name (matches the keys of
        :data:`reachpark.paper_reference.PAPER_RESULTS` for the paper's cases).
    variant : str
        ``""`` for the main run, else a short description (e.g.
        ``"no standstill steering"``).
    success, status, message
        Outcome of the run.
    metrics : dict
        Every metric of ``metrics.json`` (no parameters).
    parameters : dict
        The scenario's parameters (``Scenario.to_dict()``).
    figures : dict
        Figure kind -> path relative to the report directory (see ``FIGURE_CAPTIONS``).
    run_dir : str or None
        The run directory, relative to the report directory where possible.
    method : str
        The planning stage that planned the run (``plan.json``'s ``method``: e.g.
        ``"reachable"``, ``"extended"``, ``"direct"``; ``""`` if unknown).
    fallback : bool
        ``method`` is a fallback stage, not the one asked for.
    guarded : bool
        The optional wall-clock guard stopped a search of the plan (its result depends
        on machine load).
    """

    name: str
    scenario: str
    variant: str = ""
    success: bool = False
    status: str = ""
    message: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    parameters: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, str] = field(default_factory=dict)
    run_dir: str | None = None
    method: str = ""
    fallback: bool = False
    guarded: bool = False

    @property
    def plan_gear_shifts(self) -> Any:
        """Gear shifts of the plan (falls back to the driven ones)."""
        return self.metrics.get("plan_gear_shifts", self.metrics.get("gear_shifts"))


def _variant_of(parameters: Mapping[str, Any]) -> str:
    if (parameters or {}).get("events"):
        return VARIANT_EVENTS
    flat = flatten(parameters or {})
    if all(flat.get(k) == v for k, v in PAPER_WAY.items()):
        return VARIANT_PAPER_WAY
    if flat.get("controller.standstill_steering") is False:
        return VARIANT_NO_STANDSTILL
    return ""


#: Run-name suffix of each variant.
_NAME_SUFFIX = {VARIANT_NO_STANDSTILL: "-no-standstill", VARIANT_PAPER_WAY: "-paper-way"}


def slug(text: str) -> str:
    """A file-name and anchor-safe form of ``text``, distinct for distinct names
    (:func:`reachpark.io.safe_name`: ``"7m-bottom"`` is kept, ``"a/b"`` and ``"a b"``
    become ``a-b-`` and two different digests)."""
    return safe_name(text)


def make_entry(
    run: Any,
    out_dir: str | os.PathLike[str],
    *,
    name: str | None = None,
    variant: str | None = None,
    kinds: Sequence[str] = ("plan", "tracking", "steering", "errors"),
    run_dir: str | os.PathLike[str] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> ReportEntry:
    """A :class:`ReportEntry` of a run, with its figures rendered into
    ``out_dir/figures/``.

    Parameters
    ----------
    run : SimulationResult or RunRecord
    out_dir : path
        Report directory.
    name : str, optional
        Run name (default: scenario name, plus ``-no-standstill`` for that variant).
    variant : str, optional
        Default: detected from the parameters.
    kinds : sequence of str
        Figures to render (``"plan"`` and :data:`reachpark.reports.plots.
        SIMULATION_KINDS`).
    run_dir : path, optional
        Where the run's files are (default: the record's own directory, if any).
    cache_dir : path, optional
        A reachable-set cache: a run read from files has no reachable set; if its set
        is in the cache, the plan figure shows S_cfr (nothing is computed).
    """

    rv = run_view(run)
    var = _variant_of(rv.parameters) if variant is None else variant
    nm = name or default_name(rv, var)
    out = FsPath(out_dir)
    if cache_dir is not None and rv.plan.reachable_set is None:
        rs = cached_reachable_set(rv.plan.scenario_obj, cache_dir)
        if rs is not None:
            rv = dataclasses.replace(rv, plan=dataclasses.replace(rv.plan, reachable_set=rs))
    figs: dict[str, str] = {}
    for p in plots.save_run_figures(rv, out / "figures", kinds=kinds, prefix=f"{slug(nm)}-"):
        kind = p.stem[len(slug(nm)) + 1 :]
        figs[kind] = p.relative_to(out).as_posix()
    rd = run_dir if run_dir is not None else getattr(run, "path", None)
    return ReportEntry(
        name=nm,
        scenario=rv.plan.scenario or rv.name,
        variant=var,
        success=rv.success,
        status=rv.status,
        message=rv.message,
        metrics=_plain_metrics(rv.metrics, rv.plan.timing_s),
        parameters=rv.parameters,
        figures=figs,
        run_dir=_rel(rd, out) if rd is not None else None,
        method=str(rv.plan.method or rv.metrics.get("plan_method") or ""),
        fallback=bool(rv.plan.fallback or rv.metrics.get("plan_fallback") is True),
        guarded=rv.plan.guarded,
    )


def default_name(run: Any, variant: str | None = None) -> str:
    """Default run name: the scenario's, plus ``-no-standstill`` for that variant."""

    rv = run_view(run)
    var = _variant_of(rv.parameters) if variant is None else variant
    return rv.name + _NAME_SUFFIX.get(var, "")


def cached_reachable_set(scenario: Any, cache_dir: str | os.PathLike[str]) -> Any:
    """The scenario's reachable set if the cache holds it (else None; never computed)."""
    if scenario is None:
        return None
    try:
        key = lot_context(scenario).reachable_key(
            scenario.planner.clothoid, scenario.planner.reachable
        )
        path = FsPath(cache_dir) / f"{key}.npz"
        if path.is_file():
            return ReachableSet.load(str(path), expected_key=key)
    except Exception as exc:  # a stale or foreign cache file: the figure goes without it
        logger.info("reachable set not loaded from the cache: %s", exc)
    return None


def _plain_metrics(metrics: Mapping[str, Any], timing: Mapping[str, float]) -> dict[str, Any]:
    skip = {"format", "parameters", "message", "scenario", "success", "status"}
    m = {k: v for k, v in metrics.items() if k not in skip}
    for k, v in timing.items():
        m.setdefault(f"plan_time_{k}_s", v)
    return m


def _rel(path: str | os.PathLike[str], base: FsPath) -> str:
    """``path`` relative to ``base`` (with ``..`` where needed; never absolute)."""
    return FsPath(os.path.relpath(FsPath(path).resolve(), base.resolve())).as_posix()
