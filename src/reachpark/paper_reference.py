"""The paper's reference numbers (plain data, for the report, tests and benchmarks).

Source: "Reachable Set-based Path Planning for Automated Vertical Parking System"
(arXiv 2308.05992). Tracking errors are between the reference path and the vehicle's
rear-axle centre (its Sec. IV); gear shifts are those of its plans (caption of its
Fig. 7). The paper reports tracking only for the two corridors with the obstacle zone
at the bottom, and no final parking error.
"""

from __future__ import annotations

from reachpark.presets import PAPER_METHOD as _PRESET

__all__ = ["PAPER_GEAR_SHIFTS", "PAPER_METHOD", "PAPER_RESULTS", "paper_values"]

#: The paper's method as dotted overrides of a scenario (:data:`reachpark.presets.
#: PAPER_METHOD`): the intermediate pose by the cost J, the two-circle body in the
#: reachable set, the paper's curvature law, no path smoother.
PAPER_METHOD: dict[str, object] = dict(_PRESET)

#: Tracking results the paper reports (Sec. IV; rear-axle centre, reference vs state).
PAPER_RESULTS: dict[str, dict[str, float]] = {
    "7m-bottom": {
        "rmse_lat_m": 0.02,
        "rmse_psi_rad": 0.006,
        "max_lat_m": 0.26,
        "max_psi_rad": 0.05,
        "gear_shifts": 1,
    },
    "6m-bottom": {
        "rmse_lat_m": 0.06,
        "rmse_psi_rad": 0.01,
        "max_lat_m": 0.3,
        "max_psi_rad": 0.17,
        "gear_shifts": 3,
    },
}

#: Gear shifts of the paper's plans (caption of its Fig. 7).
PAPER_GEAR_SHIFTS: dict[str, int] = {
    "7m-free": 1,
    "7m-top": 3,
    "7m-bottom": 1,
    "6m-free": 1,
    "6m-top": 5,
    "6m-bottom": 3,
}


def paper_values(scenario: str) -> dict[str, float]:
    """Every value the paper gives for a scenario (empty for scenarios of our own).

    Examples
    --------
    >>> paper_values("6m-top")
    {'gear_shifts': 5}
    >>> paper_values("7m-bottom")["rmse_lat_m"]
    0.02
    """
    values: dict[str, float] = dict(PAPER_RESULTS.get(scenario, {}))
    if scenario in PAPER_GEAR_SHIFTS:
        values["gear_shifts"] = PAPER_GEAR_SHIFTS[scenario]
    return values
