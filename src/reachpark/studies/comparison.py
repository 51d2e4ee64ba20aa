"""The comparison runs of ``reachpark reproduce``: the paper's method beside the new
defaults, the pose estimator on and off, the lateral controllers (run here; the
report's sections, :mod:`reachpark.reports.study_sections`, render them).

Every run tracks the plan of its scenario's main run (planned once per scenario), so
the comparisons differ only in what they compare. Each run becomes one *study row*: a
plain dict with ``study``, ``scenario``, ``controller``, ``profile``, ``estimator``,
``seed``, ``success``, ``status`` and the metrics of :data:`ROW_METRICS`; the
sections of :mod:`reachpark.reports.study_sections` aggregate them. Rows are plain data
so they travel from worker processes and into ``report.json``.

The number of seeds is deliberately small (:data:`STUDY_SEEDS`): these sections keep
``reproduce`` fast; the campaigns over many seeds are sweeps
(``examples/campaign.toml``, ``examples/robustness.toml``).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import Any

import reachpark
from reachpark.metric_table import names
from reachpark.paper_reference import PAPER_METHOD

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_EKF_PROFILES",
    "CONTROLLER_PROFILES",
    "ESTIMATOR_PROFILES",
    "ROW_METRICS",
    "STUDY_SEEDS",
    "comparison_rows",
    "paper_method_scenario",
    "rows_where",
    "study_row",
]

logger = logging.getLogger(__name__)

#: Lateral controllers compared (``controller.type``).
CONTROLLERS = ("mpc", "lqr", "stanley", "pure_pursuit")
#: Disturbance profiles of the controller comparison.
CONTROLLER_PROFILES = ("mild", "harsh")
#: Profiles of the controller comparison run with the pose estimator (their pose fixes
#: are noisy, late and at 20 Hz: no one would drive a controller on them raw).
CONTROLLER_EKF_PROFILES = ("harsh",)
#: Disturbance profiles of the estimator comparison.
ESTIMATOR_PROFILES = ("mild", "noisy", "harsh", "mismatch")
#: Disturbance seeds (0 .. STUDY_SEEDS - 1) of the estimator and controller comparisons.
STUDY_SEEDS = 2
#: Metrics kept in a study row.
ROW_METRICS: tuple[str, ...] = names("row")


def paper_method_scenario(scen: Any) -> Any:
    """``scen`` with the paper's method (:data:`~reachpark.paper_reference.
    PAPER_METHOD`: cost-J selection, two circles, the paper's curvature law, no
    smoother)."""
    return scen.with_overrides(dict(PAPER_METHOD))


def study_row(study: str, res: Any, **labels: Any) -> dict[str, Any]:
    """One study row of a :class:`~reachpark.SimulationResult`.

    Parameters
    ----------
    study : str
        ``"paper_method"``, ``"estimator"``, ``"controllers"``.
    res : SimulationResult
    **labels
        ``controller``, ``profile``, ``estimator``, ``seed``, ``method`` ... (what the
        row's run differs in).
    """
    scen = res.scenario
    row: dict[str, Any] = {
        "study": study,
        "scenario": scen.name,
        "controller": scen.controller.type,
        "profile": scen.disturbance.name,
        "estimator": scen.controller.estimator,
        "seed": scen.seed,
        "success": bool(res.success),
        "status": str(res.status),
    }
    row.update(labels)
    for k in ROW_METRICS:
        v = res.metrics.get(k)
        row[k] = v.item() if hasattr(v, "item") else v
    return row


def _track(scen: Any, plan: Any, overrides: Mapping[str, Any], seed: int) -> Any:

    return reachpark.simulate(scen.with_overrides(dict(overrides)), plan=plan, seed=seed)


def comparison_rows(
    scen: Any, plan: Any, *, paper_case: bool, seeds: int = STUDY_SEEDS
) -> list[dict[str, Any]]:
    """The estimator and controller comparison runs of one scenario, tracking ``plan``.

    Every scenario: each controller of :data:`CONTROLLERS` on the "mild" profile,
    seed 0 (the status check). The paper's tracking cases (``paper_case``) also: each
    controller on each of :data:`CONTROLLER_PROFILES` (with the EKF on
    :data:`CONTROLLER_EKF_PROFILES`), and the estimator off and on
    for each of :data:`ESTIMATOR_PROFILES` (MPC), over ``seeds`` seeds.

    Returns
    -------
    list of dict
        Study rows (:func:`study_row`); ``study`` is ``"controllers"`` or
        ``"estimator"``.
    """
    if not plan.success:
        return []
    rows = []
    ctrl_profiles = CONTROLLER_PROFILES if paper_case else ("mild",)
    ctrl_seeds = range(seeds) if paper_case else range(1)
    for prof in ctrl_profiles:
        for ctrl in CONTROLLERS:
            for seed in ctrl_seeds:
                ov = {"disturbance.profile": prof, "controller.type": ctrl}
                if prof in CONTROLLER_EKF_PROFILES:
                    ov["controller.estimator"] = "ekf"
                rows.append(study_row("controllers", _track(scen, plan, ov, seed)))
    if paper_case:
        for prof in ESTIMATOR_PROFILES:
            for est in ("none", "ekf"):
                for seed in range(seeds):
                    ov = {"disturbance.profile": prof, "controller.estimator": est}
                    rows.append(study_row("estimator", _track(scen, plan, ov, seed)))
    return rows


def rows_where(rows: Sequence[Mapping[str, Any]], **match: Any) -> list[Mapping[str, Any]]:
    """The rows whose keys equal ``match``."""
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]
