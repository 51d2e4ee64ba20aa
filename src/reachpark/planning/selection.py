"""Selection of the intermediate pose by the paper's cost J (Sec. III-C), and how the
pipeline chooses where its global stage ends (:class:`SelectionConfig`).

``J = a1 J1 + a2 J2 + a3 J3 + a4 J4`` over S_cfr, with

* ``J1 = |psi_start - psi_inter|`` (heading change from the start, wrapped),
* ``J2 = ||p_start - p_inter||`` (distance from the start),
* ``J3 = ||p_goal - p_inter||`` (distance to the goal),
* ``J4 = |psi_pref - psi_inter|`` (distance from the preferred heading, wrapped).

The candidates are returned ranked, so a planner that cannot reach the best one can
fall back to the next.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.geometry import wrap_angle
from reachpark.planning.config import FALLBACKS, SELECTION_MODES, SelectionConfig

__all__ = ["FALLBACKS", "SELECTION_MODES", "Candidates", "SelectionConfig", "rank_candidates"]


@dataclass(frozen=True, eq=False)
class Candidates:
    """Ranked intermediate-pose candidates.

    Attributes
    ----------
    poses : ndarray, shape (N, 3)
        Candidates, best first.
    cost : ndarray, shape (N,)
        Total cost J of each.
    terms : ndarray, shape (N, 4)
        J1..J4 of each (unweighted).
    """

    poses: NDArray[np.float64]
    cost: NDArray[np.float64]
    terms: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.cost)

    @property
    def best(self) -> NDArray[np.float64] | None:
        """The argmin of J, or None when there is no candidate."""
        return self.poses[0] if len(self) else None


def rank_candidates(
    poses: ArrayLike, start: ArrayLike, config: SelectionConfig, goal: ArrayLike = (0.0, 0.0, 0.0)
) -> Candidates:
    """Rank poses of S_cfr by the cost J (ascending; ties broken by grid order).

    Examples
    --------
    >>> c = rank_candidates([[8, 2, 0.8], [8, 2, 0.2]], [8, -4, 1.57], SelectionConfig())
    >>> c.poses[0].tolist()
    [8.0, 2.0, 0.8]
    """
    p = np.atleast_2d(np.asarray(poses, dtype=float)).reshape(-1, 3)
    s = np.asarray(start, dtype=float)
    g = np.asarray(goal, dtype=float)
    j1 = np.abs(wrap_angle(s[2] - p[:, 2]))
    j2 = np.hypot(p[:, 0] - s[0], p[:, 1] - s[1])
    j3 = np.hypot(p[:, 0] - g[0], p[:, 1] - g[1])
    j4 = np.abs(wrap_angle(config.psi_pref - p[:, 2]))
    terms = np.column_stack([j1, j2, j3, j4])
    cost = terms @ np.array([config.a1, config.a2, config.a3, config.a4])
    order = np.argsort(cost, kind="stable")
    return Candidates(p[order], cost[order], terms[order])
