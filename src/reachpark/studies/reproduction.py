"""The closed loops ``reachpark reproduce`` runs for one scenario, as results: the
main run, the paper's two variants of its tracking cases and the comparison runs.

This is the running half of :mod:`reachpark.reports.reproduce`, which draws and writes
what :func:`scenario_runs` returns; nothing here draws or writes a file.

Examples
--------
>>> from reachpark.studies.reproduction import scenario_runs
>>> runs = scenario_runs("7m-bottom", studies=False)  # doctest: +SKIP
>>> runs.main.success, runs.no_standstill is not None  # doctest: +SKIP
(True, True)
"""

from __future__ import annotations

import dataclasses
import logging
import os
from dataclasses import dataclass, field
from typing import Any

from reachpark._validate import check_seed
from reachpark.lot import Lot
from reachpark.planning.pipeline import Planner
from reachpark.planning.reachable import ReachableSet
from reachpark.presets import PAPER_WAY
from reachpark.scenario import Scenario, load_scenario
from reachpark.simulation.run import SimulationResult, simulate
from reachpark.studies.comparison import comparison_rows, paper_method_scenario, study_row

__all__ = ["EVENT_OUTCOMES", "PAPER_CASES", "ScenarioRuns", "scenario_runs"]

logger = logging.getLogger(__name__)

#: Scenarios whose tracking the paper reports (its Figs. 9-10).
PAPER_CASES = ("7m-bottom", "6m-bottom")

#: The built-in scenarios with objects that appear (beyond the paper) and the run's
#: status (:attr:`~reachpark.SimulationResult.status`) each is built to show: a
#: pedestrian crossing the reverse path and a box left at the cusp are waited for or
#: planned around and the car parks (``"completed"``); an object in the slot leaves no
#: plan and the run ends ``"blocked"`` at standstill (``tests/simulation/test_watch.py``
#: holds the same expectations).
EVENT_OUTCOMES: dict[str, str] = {
    "7m-bottom-pedestrian": "completed",
    "7m-bottom-box": "completed",
    "7m-bottom-blocked": "blocked",
}


@dataclass(frozen=True)
class ScenarioRuns:
    """Every closed loop of one scenario of ``reachpark reproduce``.

    Attributes
    ----------
    scenario : Scenario
        The scenario with the run's seed.
    main : SimulationResult
        Planned with the new defaults and tracked.
    reachable_set : ReachableSet or None
        The main planner's set (S_r and S_cfr), for the figures.
    lot : Lot
        The scenario's lot, built.
    no_standstill : SimulationResult or None
        The main plan tracked without standstill steering (the paper's behaviour);
        None unless variants were run and the main plan succeeded.
    paper_way : SimulationResult or None
        The paper's method the paper's way (:data:`reachpark.presets.PAPER_WAY`).
    paper_method : SimulationResult or None
        The paper's method planned and tracked (comparison runs only).
    paper_method_set : ReachableSet or None
        Its planner's set (the two-circle body).
    rows : list of dict
        Comparison rows (:func:`reachpark.studies.comparison.study_row`): the paper's
        method first, then :func:`~reachpark.studies.comparison.comparison_rows`.
    """

    scenario: Scenario
    main: SimulationResult
    reachable_set: ReachableSet | None
    lot: Lot
    no_standstill: SimulationResult | None = None
    paper_way: SimulationResult | None = None
    paper_method: SimulationResult | None = None
    paper_method_set: ReachableSet | None = None
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def paper_case(self) -> bool:
        """One of the paper's two tracking cases (:data:`PAPER_CASES`)."""
        return self.scenario.name in PAPER_CASES


def scenario_runs(
    name: str,
    *,
    seed: int = 0,
    cache_dir: str | os.PathLike[str] | None = None,
    variants: bool | None = None,
    studies: bool = True,
) -> ScenarioRuns:
    """Run every closed loop ``reachpark reproduce`` shows for scenario ``name``.

    Parameters
    ----------
    name : str
        A built-in scenario name or a scenario file.
    seed : int
        Disturbance seed of every run (``0 .. 2**63 - 1``).
    cache_dir : path, optional
        Reachable-set cache.
    variants : bool, optional
        Run the no-standstill and paper-way variants (default: for the paper's
        tracking cases, :data:`PAPER_CASES`); only after a successful main plan.
    studies : bool
        Also the comparison runs (never for a scenario with events: they compare
        tracking on the paper's lots); a failure there is logged and leaves the rows
        empty (the main run stands).

    Returns
    -------
    ScenarioRuns
    """
    seed = check_seed("", "seed", seed)
    scen = dataclasses.replace(load_scenario(name), seed=seed)
    planner = Planner(scen, cache_dir=cache_dir)
    res = simulate(scen, planner=planner)
    paper_case = scen.name in PAPER_CASES
    runs = ScenarioRuns(scen, res, planner.reachable_set, planner.lot)
    if (variants if variants is not None else paper_case) and res.plan.success:
        runs = dataclasses.replace(
            runs,
            no_standstill=simulate(scen, plan=res.plan, standstill_steering=False),
            paper_way=simulate(scen.with_overrides(dict(PAPER_WAY)), cache_dir=cache_dir),
        )
    if studies and not scen.events:
        try:
            runs = _with_comparisons(runs, cache_dir)
        except Exception:  # the main run stands; its comparisons are left out
            logger.exception("reproduce: comparison runs of %s failed", scen.name)
    return runs


def _with_comparisons(
    runs: ScenarioRuns, cache_dir: str | os.PathLike[str] | None
) -> ScenarioRuns:
    """``runs`` with the paper's method planned and tracked, and the comparison rows
    on the main run's plan."""
    paper_scen = paper_method_scenario(runs.scenario)
    paper_planner = Planner(paper_scen, cache_dir=cache_dir)
    paper = simulate(paper_scen, planner=paper_planner)
    rows = [
        study_row("paper_method", paper),
        *comparison_rows(runs.scenario, runs.main.plan, paper_case=runs.paper_case),
    ]
    return dataclasses.replace(
        runs, paper_method=paper, paper_method_set=paper_planner.reachable_set, rows=rows
    )
