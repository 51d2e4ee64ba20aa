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

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark._validate import check_finite, check_in, check_int, check_positive
from reachpark.errors import ConfigError
from reachpark.geometry import wrap_angle

__all__ = ["FALLBACKS", "SELECTION_MODES", "Candidates", "SelectionConfig", "rank_candidates"]

#: Ways of choosing the end of the global stage (see :class:`SelectionConfig`).
SELECTION_MODES = ("goal_set", "cost_j")

#: Stages that may follow a failed reachable-set stage, by name.
FALLBACKS = ("extended", "direct")


@dataclass(frozen=True)
class SelectionConfig:
    """Where the global stage ends: the mode, the weights of the cost J, the preferred
    heading, and the fallbacks.

    Parameters
    ----------
    mode : {"goal_set", "cost_j"}
        ``"goal_set"`` (default): the global search ends at any pose of S_cfr, at the
        least path cost plus the clothoid stage's cost from there, with ``tie_break``
        times J added; ``"cost_j"``: the paper's rule, the argmin of J is the goal of the
        global search (then the next best, up to ``max_candidates``).
    psi_pref_deg : float
        Preferred heading of the intermediate pose ``psi_pref`` [deg].
    a1, a2, a3, a4 : float
        Weights of J1 (heading change, per rad), J2 and J3 (distances, per m) and J4
        (distance from psi_pref, per rad). The paper weighs J4 most and "tunes the
        weights to match the units"; the defaults do the same.
    max_candidates : int
        How many ranked candidates the pipeline may try before it gives up.
    min_separation : float
        Candidates closer than this to a better-ranked one that failed are skipped
        [m, position distance] (they would fail for the same reason).
    tie_break : float
        ``goal_set`` mode: weight of J in the terminal cost [m per unit of J].
        Default 0.1 (J of 1 counts like 0.1 m of driving).
    fallbacks : tuple of str
        Stages tried in order when the reachable-set stage cannot plan: ``"extended"``
        (S_cfr on a grid reaching ``extended_depth`` further into the slot, a
        two-maneuver final approach) and ``"direct"`` (Hybrid A* straight to the
        goal). Default both; ``[]`` for none.
    extended_depth : float
        How much further into the slot than the paper's grid bounds the ``extended``
        stage's grid reaches [m]. Default 4.0 m.
    """

    mode: str = "goal_set"

    psi_pref_deg: float = 45.0
    a1: float = 0.5
    a2: float = 0.2
    a3: float = 0.2
    a4: float = 2.0
    max_candidates: int = 8
    min_separation: float = 0.3
    tie_break: float = 0.1
    fallbacks: tuple[str, ...] = FALLBACKS
    extended_depth: float = 4.0

    def __post_init__(self) -> None:
        o = "planner.selection"
        check_in(o, "mode", self.mode, SELECTION_MODES)
        fb = tuple(self.fallbacks)
        for f in fb:
            if f not in FALLBACKS:
                raise ConfigError(
                    f"{o}.fallbacks = {list(fb)!r}: {f!r} is not a fallback; expected "
                    f"names among {', '.join(FALLBACKS)}"
                )
        object.__setattr__(self, "fallbacks", fb)
        object.__setattr__(
            self, "tie_break", check_positive(o, "tie_break", self.tie_break, allow_zero=True)
        )
        object.__setattr__(
            self, "extended_depth", check_positive(o, "extended_depth", self.extended_depth)
        )
        object.__setattr__(self, "psi_pref_deg", check_finite(o, "psi_pref_deg", self.psi_pref_deg))
        for name in ("a1", "a2", "a3", "a4", "min_separation"):
            object.__setattr__(
                self, name, check_positive(o, name, getattr(self, name), allow_zero=True)
            )
        object.__setattr__(
            self, "max_candidates", check_int(o, "max_candidates", self.max_candidates, minimum=1)
        )

    @property
    def psi_pref(self) -> float:
        """``psi_pref`` [rad]."""
        return math.radians(self.psi_pref_deg)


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
