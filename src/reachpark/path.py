"""The path type every planner returns and every controller follows.

A :class:`Path` is a sequence of rear-axle poses with arc length, curvature and the
driving direction at every sample (+1 forward, -1 reverse). Where the direction
changes there is a *cusp*: the sample at the cusp is repeated once with the new
direction, so each driving segment is a contiguous slice.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.errors import ConfigError

__all__ = ["Path"]


def _arr(a: ArrayLike, dtype: type = float) -> NDArray[Any]:
    out = np.array(a, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Path:
    """A sampled path of the rear-axle centre.

    Parameters
    ----------
    s : array_like
        Travelled arc length from the first sample (non-decreasing) [m].
    x, y, psi : array_like
        Poses in the parking frame [m, m, rad].
    kappa : array_like
        Signed curvature of the path *geometry* [1/m] (positive turns left when driving
        forward); the front-wheel angle that drives it is ``atan(kappa l)`` in either
        direction.
    direction : array_like of int
        +1 forward, -1 reverse, at every sample.
    """

    s: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    psi: NDArray[np.float64]
    kappa: NDArray[np.float64]
    direction: NDArray[np.int8]
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("s", "x", "y", "psi", "kappa"):
            object.__setattr__(self, name, _arr(getattr(self, name)))
        object.__setattr__(self, "direction", _arr(self.direction, np.int8))
        n = len(self.s)
        for name in ("x", "y", "psi", "kappa", "direction"):
            if getattr(self, name).shape != (n,):
                raise ConfigError(
                    f"Path.{name}: shape {getattr(self, name).shape}, expected ({n},)"
                )
        if n and not ((self.direction == 1) | (self.direction == -1)).all():
            raise ConfigError("Path.direction: expected only +1 and -1")

    # ------------------------------------------------------------------ basics
    def __len__(self) -> int:
        return len(self.s)

    @property
    def poses(self) -> NDArray[np.float64]:
        """Poses as an ``(N, 3)`` array."""
        return np.column_stack([self.x, self.y, self.psi])

    @property
    def length(self) -> float:
        """Total travelled length [m]."""
        return float(self.s[-1] - self.s[0]) if len(self) else 0.0

    @property
    def start(self) -> NDArray[np.float64]:
        """First pose."""
        return self.poses[0]

    @property
    def end(self) -> NDArray[np.float64]:
        """Last pose."""
        return self.poses[-1]

    def steering(self, wheelbase: float) -> NDArray[np.float64]:
        """Front-wheel angle ``atan(kappa l)`` at every sample [rad]."""
        return np.arctan(self.kappa * wheelbase)

    def steering_support(
        self, wheelbase: float, piece: float = 0.1
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The reference steering of one driving segment as a continuous function of
        arc length: support points ``(s, atan(kappa l))``, linear in between.

        A plan's curvature is piecewise linear where it was smoothed (one value per
        node) and piecewise constant where it was rolled out as exact arcs (the clothoid
        stage: equal values over each rollout step). A run of equal values no longer
        than ``piece`` [m] is one support point at the run's middle, so a staircase of
        short constant-curvature steps reads as the steering a car drives through it,
        not as steps of infinite rate; a longer run (an arc of Hybrid A*) keeps both of
        its ends, so a jump between two arcs stays a jump; distinct values are support
        points of their own. ``s`` is measured from the path's start.

        Examples
        --------
        >>> s = np.linspace(0.0, 0.4, 9)
        >>> k = np.repeat([0.0, 0.1, 0.2], 3)  # three constant steps of 0.1 m
        >>> sp, d = Path(s, s, 0 * s, 0 * s, k, np.ones(9, dtype=int)).steering_support(1.0)
        >>> sp.round(3).tolist(), d.round(4).tolist()
        ([0.05, 0.2, 0.35], [0.0, 0.0997, 0.1974])
        >>> sp, d = Path(s, s, 0 * s, 0 * s, k, np.ones(9, dtype=int)).steering_support(1.0, 0.05)
        >>> sp.round(3).tolist()  # longer than a piece: both ends kept
        [0.0, 0.1, 0.15, 0.25, 0.3, 0.4]
        """
        s = self.s - (self.s[0] if len(self) else 0.0)
        k = self.kappa
        if len(k) == 0:
            return s.copy(), k.copy()
        starts = np.flatnonzero(np.concatenate([[True], np.abs(np.diff(k)) > 1e-12]))
        ends = np.concatenate([starts[1:] - 1, [len(k) - 1]])
        short = s[ends] - s[starts] <= piece
        pts = np.where(short, 0.5 * (s[starts] + s[ends]), s[starts])
        sp = np.concatenate([pts, s[ends[~short]]])
        kp = np.concatenate([k[starts], k[ends[~short]]])
        order = np.argsort(sp, kind="stable")
        return sp[order], np.arctan(kp[order] * wheelbase)

    # ----------------------------------------------------------------- segments
    @property
    def cusps(self) -> NDArray[np.intp]:
        """Indices ``i`` where ``direction[i] != direction[i - 1]`` (the new segment's start)."""
        if len(self) < 2:
            return np.zeros(0, dtype=np.intp)
        return np.flatnonzero(np.diff(self.direction) != 0) + 1

    @property
    def n_direction_changes(self) -> int:
        """Number of direction changes (gear shifts) along the path."""
        return len(self.cusps)

    def segment_slices(self) -> list[slice]:
        """Slices of the contiguous single-direction segments."""
        bounds = [0, *self.cusps.tolist(), len(self)]
        return [slice(a, b) for a, b in pairwise(bounds) if b > a]

    def segments(self) -> list[Path]:
        """The single-direction segments as paths of their own."""
        return [self[sl] for sl in self.segment_slices()]

    def __getitem__(self, sl: slice) -> Path:
        if not isinstance(sl, slice):
            raise TypeError("Path indices must be slices")
        return Path(
            self.s[sl], self.x[sl], self.y[sl], self.psi[sl], self.kappa[sl], self.direction[sl]
        )

    # ------------------------------------------------------------- construction
    @classmethod
    def concatenate(cls, parts: list[Path]) -> Path:
        """Join paths end to start; arc length continues; a shared joint pose is kept once
        per direction (so a direction change at the joint becomes a cusp)."""
        parts = [p for p in parts if len(p)]
        if not parts:
            raise ConfigError("Path.concatenate: expected at least one non-empty path")
        arrays: dict[str, list[NDArray[Any]]] = {
            k: [] for k in ("s", "x", "y", "psi", "kappa", "direction")
        }
        s0 = 0.0
        prev: Path | None = None
        for p in parts:
            start = 0
            if prev is not None:
                same_pose = np.allclose(prev.end, p.start, atol=1e-9)
                if same_pose and prev.direction[-1] == p.direction[0]:
                    start = 1
            ds = p.s - p.s[0] + s0
            arrays["s"].append(ds[start:])
            for k in ("x", "y", "psi", "kappa", "direction"):
                arrays[k].append(getattr(p, k)[start:])
            s0 = float(ds[-1])
            prev = p
        return cls(**{k: np.concatenate(v) for k, v in arrays.items()})

    @classmethod
    def from_poses(
        cls, poses: ArrayLike, direction: ArrayLike | int, kappa: ArrayLike | None = None
    ) -> Path:
        """Build from an ``(N, 3)`` pose array; arc length from the chord lengths."""
        p = np.atleast_2d(np.asarray(poses, dtype=float))
        ds = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
        s = np.concatenate([[0.0], np.cumsum(ds)])
        d = np.broadcast_to(np.asarray(direction, dtype=np.int8), (len(p),))
        if kappa is None:
            dpsi = np.diff(np.unwrap(p[:, 2]))
            with np.errstate(divide="ignore", invalid="ignore"):
                k = np.where(ds > 1e-12, dpsi / ds * d[1:], 0.0)
            kappa = np.concatenate([k, k[-1:]]) if len(k) else np.zeros(len(p))
        return cls(s, p[:, 0], p[:, 1], p[:, 2], np.asarray(kappa, float), d)

    def resample(self, step: float) -> Path:
        """Resample each segment at (at most) ``step`` metres by linear interpolation of
        the poses (heading unwrapped); cusps are kept exactly."""
        if step <= 0:
            raise ConfigError(f"step = {step!r}: expected a number > 0")
        out = []
        for seg in self.segments():
            if len(seg) < 2 or seg.length <= 0:
                out.append(seg)
                continue
            n = max(2, int(np.ceil(seg.length / step)) + 1)
            s_new = np.linspace(seg.s[0], seg.s[-1], n)
            s_u, idx = np.unique(seg.s, return_index=True)
            psi_u = np.unwrap(seg.psi)[idx]
            out.append(
                Path(
                    s_new,
                    np.interp(s_new, s_u, seg.x[idx]),
                    np.interp(s_new, s_u, seg.y[idx]),
                    np.interp(s_new, s_u, psi_u),
                    np.interp(s_new, s_u, seg.kappa[idx]),
                    np.full(n, seg.direction[0], np.int8),
                )
            )
        return Path.concatenate(out)

    # -------------------------------------------------------------------- I/O
    def to_dict(self) -> dict[str, list[float] | list[int]]:
        """JSON-ready dict with the keys ``s, x, y, psi, kappa, direction``."""
        return {
            "s": self.s.tolist(),
            "x": self.x.tolist(),
            "y": self.y.tolist(),
            "psi": self.psi.tolist(),
            "kappa": self.kappa.tolist(),
            "direction": [int(d) for d in self.direction],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Path:
        """Inverse of :meth:`to_dict`."""
        try:
            return cls(*(data[k] for k in ("s", "x", "y", "psi", "kappa", "direction")))
        except KeyError as exc:
            raise ConfigError(f"path: missing key {exc.args[0]!r}") from None
