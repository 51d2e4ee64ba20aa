"""The table of the metrics of a run: name, label, unit, and which direction is better.

Every list of metrics in the package derives from :data:`METRICS`: the keys every
simulation reports (:data:`RUN_METRICS`, ``metrics.json``), the rows the command line
prints, the columns of a study row, the metrics a study plots when none are named, the
figures of the robustness study, and the names a study may select
(:func:`known_metrics`). Plain data: importing it costs nothing.

Examples
--------
>>> METRIC["rmse_lat_m"].label, METRIC["rmse_lat_m"].unit, METRIC["rmse_lat_m"].better
('lateral RMSE', 'm', <Better.LOWER: 'lower'>)
>>> METRIC["collision_free"].better
<Better.HIGHER: 'higher'>
>>> METRIC["rmse_psi_rad"].title
'heading RMSE [rad]'
>>> names("robustness")
('rmse_lat_m', 'rmse_psi_rad')
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

__all__ = [
    "METRIC",
    "METRICS",
    "RUN_METRICS",
    "STAGES",
    "Better",
    "Metric",
    "known_metrics",
    "names",
]


class Better(StrEnum):
    """Which value of a metric is better."""

    LOWER = "lower"
    HIGHER = "higher"
    #: A signed error: the smaller its magnitude, the better.
    NEARER_ZERO = "nearer_zero"
    #: A description of the run, not a figure of merit.
    NEITHER = "neither"


@dataclass(frozen=True)
class Metric:
    """One metric of a run.

    Parameters
    ----------
    name : str
        Key in ``metrics.json``, ``metrics.csv`` and study rows (the unit is its suffix).
    label : str
        Short label for tables and figure axes.
    unit : str
        SI unit ("" for counts and flags).
    better : Better
        Which direction is better.
    lists : frozenset of str
        The derived lists the metric belongs to: ``"run"`` (every simulation reports
        it), ``"plan"`` (a planning figure of every run), ``"cli"`` (printed by
        ``reachpark simulate``), ``"row"`` (a column of a study row), ``"plot"``
        (plotted by a study when none are named), ``"robustness"`` (the robustness
        figures), ``"stage"`` (also reported per stage, ``<name>_global`` /
        ``<name>_local``).
    """

    name: str
    label: str
    unit: str = ""
    better: Better = Better.LOWER
    lists: frozenset[str] = frozenset({"run"})

    @property
    def title(self) -> str:
        """``label [unit]`` (the label alone without a unit)."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label


def _m(name: str, label: str, unit: str, better: Better, lists: str) -> Metric:
    return Metric(name, label, unit, better, frozenset(lists.split()))


_L, _H, _Z, _N = Better.LOWER, Better.HIGHER, Better.NEARER_ZERO, Better.NEITHER

#: The metrics, in the order of ``metrics.json``.
METRICS: tuple[Metric, ...] = (
    _m("rmse_lat_m", "lateral RMSE", "m", _L, "run cli row plot robustness stage"),
    _m("rmse_psi_rad", "heading RMSE", "rad", _L, "run cli row plot robustness stage"),
    _m("max_lat_m", "lateral max", "m", _L, "run cli row plot stage"),
    _m("max_psi_rad", "heading max", "rad", _L, "run cli row plot stage"),
    _m("final_long_m", "final longitudinal", "m", _Z, "run cli row"),
    _m("final_lat_m", "final lateral", "m", _Z, "run cli row plot"),
    _m("final_psi_rad", "final heading", "rad", _Z, "run cli row plot"),
    _m("gear_shifts", "gear shifts", "", _L, "run cli row plot"),
    _m("collision_free", "collision free", "", _H, "run cli row"),
    _m("max_steer_rate_rad_s", "max steering rate", "rad/s", _L, "run cli"),
    _m("duration_s", "duration", "s", _L, "run cli"),
    _m("mpc_solve_ms_median", "MPC solve median", "ms", _L, "run cli row"),
    _m("mpc_solve_ms_p99", "MPC solve p99", "ms", _L, "run cli"),
    _m("mpc_failures", "MPC failures", "", _L, "run cli"),
    _m("wall_s", "wall time", "s", _L, "run cli"),
    _m("stops_not_at_cusps", "stops not at cusps", "", _L, "run row"),
    _m("max_ref_steer_jump_rad", "max reference steering jump", "rad", _L, "run"),
    _m("max_ref_steer_rate_rad_s", "max reference steering rate", "rad/s", _L, "run"),
    _m("steer_rate_rms_rad_s", "steering-rate RMS", "rad/s", _L, "run row"),
    _m("final_steer_rad", "final steering", "rad", _Z, "run"),
    _m("time_to_park_s", "time to park", "s", _L, "run row"),
    _m("plan_success", "plan found", "", _H, "plan"),
    _m("plan_method", "planning stage", "", _N, "plan row"),
    _m("plan_fallback", "planned by a fallback stage", "", _N, "plan row"),
    _m("plan_gear_shifts", "planned gear shifts", "", _L, "plan row"),
    _m("candidates_tried", "candidates tried", "", _L, "plan"),
    _m("n_reachable", "reachable poses", "", _N, "plan"),
    _m("n_collision_free", "collision-free poses", "", _N, "plan row"),
    _m("path_length_m", "path length", "m", _L, "plan row"),
    _m("tracking_wall_s", "tracking wall time", "s", _L, "plan"),
    *(
        _m(f"plan_time_{k}_s", f"planning time ({k.replace('_', ' ')})", "s", _L, "plan")
        for k in ("reachable_set", "selection", "global", "local", "verification", "total")
    ),
)

#: The metrics by name.
METRIC: MappingProxyType[str, Metric] = MappingProxyType({m.name: m for m in METRICS})

#: The two stages of a plan a per-stage metric is split into.
STAGES: tuple[str, ...] = ("global", "local")


def names(list_name: str) -> tuple[str, ...]:
    """The names of the metrics in one derived list, in table order.

    Parameters
    ----------
    list_name : {"run", "plan", "cli", "row", "plot", "robustness", "stage"}
        See :class:`Metric`.

    Returns
    -------
    tuple of str
    """
    return tuple(m.name for m in METRICS if list_name in m.lists)


#: Metric keys every simulation reports (``metrics.json``, ``metrics.csv``).
RUN_METRICS: tuple[str, ...] = names("run")


def known_metrics() -> tuple[str, ...]:
    """Every metric name a study may select: the run's, their per-stage variants, the
    planning figures."""
    staged = tuple(f"{n}_{s}" for n in names("stage") for s in STAGES)
    return tuple(dict.fromkeys((*RUN_METRICS, *staged, *names("plan"))))
