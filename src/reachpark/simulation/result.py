"""The record of a closed-loop run: its log columns, phases and result object."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from reachpark.control.feedforward import Feedforward
from reachpark.path import Path
from reachpark.simulation import metrics as _metrics
from reachpark.simulation.outcome import TrackingStatus

__all__ = [
    "EXTRA_COLUMNS",
    "LOG_COLUMNS",
    "Phase",
    "TrackingResult",
    "loop_metrics",
    "piece_errors",
    "safety_log",
]

LOG_COLUMNS: tuple[str, ...] = (
    "t",
    "x",
    "y",
    "psi",
    "v",
    "steer",
    "steer_cmd",
    "direction",
    "x_ref",
    "y_ref",
    "psi_ref",
    "e_lat",
    "e_psi",
)

EXTRA_COLUMNS: tuple[str, ...] = (
    "stage",
    "segment",
    "phase",
    "v_des",
    "accel_cmd",
    "x_est",
    "y_est",
    "psi_est",
)


class Phase(IntEnum):
    """Phase of the loop (logged as ``phase``)."""

    DRIVE = 0
    STOP = 1
    ALIGN = 2
    DONE = 3
    #: stopped for an object (the safety monitor): brake, wait, replan
    HOLD = 4


@dataclass(frozen=True, eq=False)
class TrackingResult:
    """Outcome of one closed-loop run.

    Attributes
    ----------
    success : bool
        True only if the car is parked: at rest within the goal tolerance, with no
        collision (status ``"parked"``, see :mod:`reachpark.simulation.outcome`).
    status : TrackingStatus
    message : str
    log : dict of ndarray
        Per plant step: the :data:`LOG_COLUMNS` (true car state, commands, plan
        errors) plus ``stage`` (0 global / Hybrid-A* stage, 1 local / clothoid stage),
        ``segment`` (index into ``path.segment_slices()``), ``phase`` (:class:`Phase`),
        ``v_des``, ``accel_cmd`` and ``x_est, y_est, psi_est`` (the pose the controller
        acted on: the estimate, or the held raw fix without estimator).
    metrics : dict
        See :func:`reachpark.simulation.metrics.summarize`, plus
        ``steer_rate_rms_rad_s`` (RMS of the actuator's steering rate while driving)
        and ``pose_error_rms_xy_m`` / ``pose_error_rms_psi_rad`` (the acted-on pose
        against the true one).
    stats : dict
        Feedforward solve time and status, lateral-controller solve times
        (``mpc_solve_ms``: every command's wall time; median, p99; thread CPU time),
        failures and the source of each applied command, true and estimated steering
        offset and speed scale, estimator and sensor counts, wall time.
    feedforward : Feedforward or None
    """

    success: bool
    status: TrackingStatus
    message: str
    log: dict[str, NDArray[np.float64]]
    metrics: dict[str, Any]
    stats: dict[str, Any] = field(default_factory=dict)
    feedforward: Feedforward | None = None

    def __repr__(self) -> str:
        """One line: status, steps logged and the lateral RMSE."""
        n = len(next(iter(self.log.values()))) if self.log else 0
        rmse = self.metrics.get("rmse_lat_m")
        tail = f", rmse_lat_m {rmse:.4g}" if isinstance(rmse, int | float) else ""
        return f"<TrackingResult {self.status}: {n} steps{tail}>"

    @property
    def safety_log(self) -> dict[str, Any]:
        """The safety monitor's stops and replans (:func:`safety_log` of :attr:`stats`)."""
        return safety_log(self.stats)

    def log_table(self) -> dict[str, NDArray[np.float64]]:
        """The log's :data:`LOG_COLUMNS`, in exactly that order."""
        return {k: self.log[k] for k in LOG_COLUMNS}

    def to_csv_rows(self) -> list[list[Any]]:
        """Header row (:data:`LOG_COLUMNS`) then one row of floats per plant step."""
        cols = [self.log[k] for k in LOG_COLUMNS]
        rows: list[list[Any]] = [list(LOG_COLUMNS)]
        rows.extend([float(v) for v in r] for r in zip(*cols, strict=True))
        return rows


def loop_metrics(log: dict[str, NDArray[np.float64]], ts: float) -> dict[str, float]:
    """Metrics of the loop itself: ``steer_rate_rms_rad_s`` (RMS of the actuator's
    steering rate over the driving phase; standstill steering, at the rate limit on
    purpose, excluded) and ``pose_error_rms_xy_m`` / ``pose_error_rms_psi_rad`` (the
    pose the controller acted on against the true pose)."""
    rate = np.diff(log["steer"]) / ts
    drive = log["phase"][:-1] == int(Phase.DRIVE)
    ex, ey = log["x_est"] - log["x"], log["y_est"] - log["y"]
    epsi = np.remainder(log["psi_est"] - log["psi"] + math.pi, 2 * math.pi) - math.pi
    return {
        "steer_rate_rms_rad_s": _metrics.rmse(rate[drive]),
        "pose_error_rms_xy_m": float(np.sqrt(np.mean(ex * ex + ey * ey))),
        "pose_error_rms_psi_rad": _metrics.rmse(epsi),
    }


def safety_log(stats: dict[str, Any]) -> dict[str, Any]:
    """The safety monitor's log of a run's tracking statistics: ``{"stops": [...],
    "replans": [...]}`` (empty for a run without a watch), as ``metrics.json`` keeps it;
    a stop has a ``reason``, ``"object"`` or ``"lot"``.

    Examples
    --------
    >>> safety_log({"stops_for_objects": [{"t": 3.1, "x": 8.0, "y": 1.0}], "replans": []})
    {'stops': [{'t': 3.1, 'x': 8.0, 'y': 1.0}], 'replans': []}
    >>> safety_log({"wall_s": 0.5})
    {}
    """
    stops, replans = stats.get("stops_for_objects"), stats.get("replans")
    if not isinstance(stops, list) and not isinstance(replans, list):
        return {}
    return {"stops": list(stops or ()), "replans": list(replans or ())}


def piece_errors(
    log: dict[str, NDArray[np.float64]], pieces: list[tuple[int, Path]]
) -> dict[str, NDArray[np.float64]]:
    """Tracking errors of each logged sample against the plan driven then.

    Parameters
    ----------
    log : dict of ndarray
        The run's log (``x``, ``y``, ``psi``, ``segment``).
    pieces : list of (int, Path)
        ``(first sample, plan)``: the first plan from sample 0, each replan from the
        sample where the loop switched to it.

    Returns
    -------
    dict of ndarray
        :func:`reachpark.simulation.metrics.tracking_errors` of the pieces, joined.
    """
    seg = log["segment"].astype(int)
    ends = [a for a, _ in pieces[1:]] + [len(seg)]
    parts = [
        _metrics.tracking_errors(log["x"][a:b], log["y"][a:b], log["psi"][a:b], path, seg[a:b])
        for (a, path), b in zip(pieces, ends, strict=True)
    ]
    if len(parts) == 1:
        return parts[0]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
