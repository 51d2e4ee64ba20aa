"""The result of a Hybrid A* query: status, statistics, path."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import StrEnum
from typing import Any

from reachpark.path import Path

__all__ = [
    "HybridAStarResult",
    "HybridAStarStats",
    "SearchStatus",
]


class SearchStatus(StrEnum):
    """Outcome of one Hybrid A* query (a ``str``: JSON and comparisons see the value)."""

    SOLVED = "solved"
    EXPANSION_LIMIT = "expansion_limit"
    TIME_LIMIT = "time_limit"
    NO_PATH = "no_path"
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"
    VERIFICATION_FAILED = "verification_failed"


@dataclass(frozen=True)
class HybridAStarStats:
    """Search statistics of one query.

    Attributes
    ----------
    expansions : int
        Nodes expanded.
    time_s : float
        Wall-clock time of the query [s].
    rs_attempts : int
        Analytic Reeds-Shepp expansions tried.
    closest_approach_m : float
        Smallest Euclidean distance of an expanded node's rear axle to the goal [m]
        (``inf`` if nothing was expanded).
    n_nodes : int
        Nodes created (start included).
    goal_records : int
        Goal-set queries: end poses found (each a candidate end of the path).
    rejected : int
        Goal-set queries: end poses refused (exact footprint or ``accept``).
    """

    expansions: int = 0
    time_s: float = 0.0
    rs_attempts: int = 0
    closest_approach_m: float = math.inf
    n_nodes: int = 0
    goal_records: int = 0
    rejected: int = 0

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True, eq=False)
class HybridAStarResult:
    """Outcome of one Hybrid A* query.

    Attributes
    ----------
    success : bool
        A collision-free path reaching the goal exactly was found.
    status : SearchStatus
        ``"solved"``, ``"expansion_limit"`` (``max_expansions`` spent), ``"no_path"``,
        ``"time_limit"`` (only with the optional ``wall_time_limit_s`` guard),
        ``"start_in_collision"``, ``"goal_in_collision"`` or ``"verification_failed"``.
    message : str
        Human-readable explanation.
    path : Path or None
        The path (never empty) on success, else None.
    stats : HybridAStarStats
        Search statistics.
    body_model : str
        Body model used by the search's collision test.
    cost : float
        Cost of the path under the configured cost model (``inf`` on failure).
    """

    success: bool
    status: SearchStatus
    message: str
    path: Path | None
    stats: HybridAStarStats
    body_model: str = ""
    cost: float = math.inf

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the path as :meth:`Path.to_dict`, or None)."""
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "body_model": self.body_model,
            "cost": self.cost if math.isfinite(self.cost) else None,
            "stats": self.stats.to_dict(),
            "path": self.path.to_dict() if self.path is not None else None,
        }
