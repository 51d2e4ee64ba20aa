"""Simulated perception of the objects that appear during a run (a scenario's events).

The world knows every :class:`~reachpark.simulation.config.ObjectEvent` (where it is
at any time: :func:`objects_at`); the car knows only what its perception has reported
(:class:`Perception`): an object within the sensors' range and field of view, as it
was ``latency_s`` ago. A reported object stays known while it exists (a tracked
object); once it has left, the report of its absence arrives ``latency_s`` late too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from reachpark.simulation.config import ObjectEvent, PerceptionConfig

__all__ = ["Perception", "objects_at"]


def objects_at(events: Sequence[ObjectEvent], t: float) -> list[NDArray[np.float64]]:
    """The outlines ``(n, 2)`` of the objects in the lot at time ``t``.

    Examples
    --------
    >>> from reachpark.simulation.config import ObjectEvent
    >>> box = ObjectEvent(t=1.0, polygon=((0, 0), (1, 0), (1, 1)), velocity=(1.0, 0.0))
    >>> len(objects_at([box], 0.5)), objects_at([box], 2.0)[0][0].tolist()
    (0, [1.0, 0.0])
    """
    return [np.asarray(e.outline(t), dtype=float) for e in events if e.active(t)]


class Perception:
    """What the car knows of the objects at each time.

    Parameters
    ----------
    events : sequence of ObjectEvent
        The objects (parking frame).
    config : PerceptionConfig

    Examples
    --------
    >>> from reachpark.simulation.config import ObjectEvent, PerceptionConfig
    >>> box = ObjectEvent(t=1.0, polygon=((5, 0), (6, 0), (6, 1), (5, 1)))
    >>> p = Perception([box], PerceptionConfig(range_m=10.0, latency_s=0.2))
    >>> len(p.known(1.1, (0.0, 0.0, 0.0))), len(p.known(1.2, (0.0, 0.0, 0.0)))
    (0, 1)
    >>> len(Perception([box], PerceptionConfig(range_m=3.0)).known(5.0, (0.0, 0.0, 0.0)))
    0
    """

    def __init__(self, events: Sequence[ObjectEvent], config: PerceptionConfig) -> None:
        self.events = tuple(events)
        self.config = config
        self._seen = [False] * len(self.events)
        self._cos_half = math.cos(math.radians(min(config.fov_deg, 359.999) / 2.0))
        self.first_seen: list[float | None] = [None] * len(self.events)

    def __bool__(self) -> bool:
        return bool(self.events)

    def _visible(self, outline: NDArray[np.float64], pose: Sequence[float]) -> bool:
        x, y, psi = pose
        d = outline - np.array([x, y])
        r = np.hypot(d[:, 0], d[:, 1])
        # the polygon's vertices and its edges' midpoints stand for its outline
        mid = 0.5 * (outline + np.roll(outline, -1, axis=0)) - np.array([x, y])
        d = np.vstack([d, mid])
        r = np.concatenate([r, np.hypot(mid[:, 0], mid[:, 1])])
        near = r <= self.config.range_m
        if not np.any(near):
            return False
        if self.config.fov_deg >= 360.0:
            return True
        c, s = math.cos(psi), math.sin(psi)
        along = np.abs(d[:, 0] * c + d[:, 1] * s)  # forward or backward
        cos_b = along / np.maximum(r, 1e-12)
        return bool(np.any(near & ((cos_b >= self._cos_half) | (r < 1e-9))))

    def known(self, t: float, pose: Sequence[float]) -> list[NDArray[np.float64]]:
        """The outlines the car knows at time ``t`` when it is at ``pose``.

        Each is where the object was ``latency_s`` ago; an object is reported once it
        was in view then, and forgotten once it had left by then.
        """
        t_obs = t - self.config.latency_s
        out = []
        for i, e in enumerate(self.events):
            if not e.active(t_obs):
                self._seen[i] = self._seen[i] and (e.until is None or t_obs < e.until)
                continue
            outline = np.asarray(e.outline(t_obs), dtype=float)
            if not self._seen[i] and self._visible(outline, pose):
                self._seen[i] = True
                self.first_seen[i] = t
            if self._seen[i]:
                out.append(outline)
        return out
