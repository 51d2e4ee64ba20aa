"""What the planners of one lot share: :class:`LotContext` (the Hybrid A* planners,
reachable sets and goal sets of a lot and vehicle), kept in a bounded LRU
(:func:`lot_context`).
"""

from __future__ import annotations

import logging
import threading
from collections import OrderedDict
from typing import Any

from reachpark.config import config_hash
from reachpark.planning.goal_set import GoalSet
from reachpark.planning.hybrid_astar import HybridAStar, HybridAStarConfig
from reachpark.planning.reachable import (
    ReachableConfig,
    ReachableSet,
    reachable_params,
)
from reachpark.scenario import Scenario

__all__ = [
    "LOT_CACHE_SIZE",
    "VEHICLE_CACHE_SIZE",
    "LotContext",
    "clear_lot_cache",
    "lot_context",
    "remember_vehicle_set",
    "remembered_vehicle_set",
]

logger = logging.getLogger(__name__)


#: How many lots' precomputed structures :func:`lot_context` keeps.
LOT_CACHE_SIZE = 8


class LotContext:
    """What every plan on one lot and vehicle reuses, computed on first use.

    The lot's geometry, the Hybrid A* planners (per configuration), reachable sets and
    goal sets (by key). Shared by every :class:`Planner` on the same lot (see
    :func:`lot_context`).
    """

    def __init__(self, scenario: Scenario) -> None:
        self.lot = scenario.build_lot()
        self.vehicle = scenario.vehicle
        self._hastar: dict[HybridAStarConfig, HybridAStar] = {}
        self.reachable_sets: dict[str, ReachableSet] = {}
        self.goal_sets: dict[str, GoalSet] = {}
        self.keys: dict[tuple[Any, ReachableConfig], str] = {}

    def hybrid_astar(self, config: HybridAStarConfig) -> HybridAStar:
        """The Hybrid A* planner of this lot with ``config`` (built once)."""
        ha = self._hastar.get(config)
        if ha is None:
            ha = self._hastar[config] = HybridAStar(self.lot, self.vehicle, config)
        return ha

    def reachable_key(self, clothoid: Any, config: ReachableConfig) -> str:
        """The key of the reachable set of this lot for these parameters."""
        k = (clothoid, config)
        if k not in self.keys:
            self.keys[k] = config_hash(reachable_params(self.lot, self.vehicle, clothoid, config))
        return self.keys[k]

    def goal_set(self, rs: ReachableSet, reverse_cost: float, name: str) -> GoalSet:
        """The goal set of ``rs`` (built once per set and cost)."""
        k = f"{rs.key}:{reverse_cost:g}"
        if k not in self.goal_sets:
            self.goal_sets[k] = GoalSet.from_reachable_set(rs, reverse_cost=reverse_cost, name=name)
        return self.goal_sets[k]


_CONTEXTS: OrderedDict[str, LotContext] = OrderedDict()


_CONTEXTS_LOCK = threading.Lock()


def lot_context(scenario: Scenario) -> LotContext:
    """The :class:`LotContext` of a scenario's lot and vehicle, from a bounded LRU
    (:data:`LOT_CACHE_SIZE` lots) keyed by the hash of the lot's and the vehicle's
    parameters."""
    key = config_hash({"lot": scenario.lot, "vehicle": scenario.vehicle})
    with _CONTEXTS_LOCK:
        ctx = _CONTEXTS.get(key)
        if ctx is not None:
            _CONTEXTS.move_to_end(key)
            return ctx
    ctx = LotContext(scenario)
    with _CONTEXTS_LOCK:
        _CONTEXTS[key] = ctx
        while len(_CONTEXTS) > LOT_CACHE_SIZE:
            _CONTEXTS.popitem(last=False)
    return ctx


#: Vehicles whose S_r (:func:`reachpark.planning.pipeline.vehicle_reachable_set`) is
#: kept in memory.
VEHICLE_CACHE_SIZE = 4
_VEHICLE_SETS: OrderedDict[str, ReachableSet] = OrderedDict()
_VEHICLE_LOCK = threading.Lock()


def remembered_vehicle_set(key: str) -> ReachableSet | None:
    """The vehicle's S_r with ``key`` if it is held in memory (else None)."""
    with _VEHICLE_LOCK:
        vs = _VEHICLE_SETS.get(key)
        if vs is not None:
            _VEHICLE_SETS.move_to_end(key)
        return vs


def remember_vehicle_set(key: str, vs: ReachableSet) -> None:
    """Hold the vehicle's S_r ``vs`` in memory (the :data:`VEHICLE_CACHE_SIZE` most
    recently used are kept)."""
    with _VEHICLE_LOCK:
        _VEHICLE_SETS[key] = vs
        _VEHICLE_SETS.move_to_end(key)
        while len(_VEHICLE_SETS) > VEHICLE_CACHE_SIZE:
            _VEHICLE_SETS.popitem(last=False)


def clear_lot_cache() -> None:
    """Forget every cached :class:`LotContext` and every vehicle's S_r held in memory
    (so all reachable sets in memory); later plans read the on-disk cache or compute
    again."""
    with _CONTEXTS_LOCK:
        _CONTEXTS.clear()
    with _VEHICLE_LOCK:
        _VEHICLE_SETS.clear()
