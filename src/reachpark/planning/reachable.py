"""Reachable set S_r and collision-free reachable set S_cfr (paper Sec. III-B).

For every pose of an ``(x, y, psi)`` grid in front of the slot the local planner is
rolled out in reverse to the goal (Algorithm 1, corrected: a path is collision-free
only if *every* step is, the start included). A pose belongs to S_r if the rollout ends
within ``eps_y``/``eps_psi``; to S_cfr if, in addition, the body model is free at every
step. The kernel is numba-parallel over the grid; results are cacheable as ``.npz``
files keyed by a hash of everything that determines them.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark import limits
from reachpark._validate import check_in
from reachpark.config import config_hash, to_mapping
from reachpark.errors import CacheMismatchError, ConfigError
from reachpark.lot import DistanceField, Lot
from reachpark.planning._reach_kernel import free_grid_lanes, reach_lanes, reach_slice
from reachpark.planning.clothoid import ClothoidConfig, max_steps
from reachpark.planning.collision import BodyModel, CollisionModel, collision_model
from reachpark.planning.config import ReachableConfig
from reachpark.planning.reachable_tubes import RolloutTubes, body_rect, build_rollout_tubes
from reachpark.vehicle import VehicleParams

__all__ = [
    "VEHICLE_GRID_X",
    "VEHICLE_GRID_Y",
    "BodyModel",
    "ReachableConfig",
    "ReachableSet",
    "approach_bound",
    "approach_mask",
    "approach_x_min",
    "check_reachable",
    "compute_reachable_set_for_lot",
    "compute_vehicle_reachable_set",
    "compute_vehicle_tubes",
    "earlier_s_cfr",
    "grid_axes",
    "on_vehicle_grid",
    "reachable_slice",
    "rollout_law",
    "vehicle_grid_axes",
    "vehicle_reachable_params",
]

logger = logging.getLogger(__name__)

ProgressFn = Callable[[int, int], None]


def _default_region(lot: Lot, vehicle: VehicleParams) -> tuple[float, float, float, float] | None:
    """Grid region of a lot without corridor parameters (None for corridor lots)."""
    if lot.params is not None:
        return None
    if lot.grid_region is not None:
        return lot.grid_region
    if lot.slot is not None:
        from reachpark.lot import derive_grid_region

        return derive_grid_region(lot, vehicle)
    return None


def _axis(lo: float, hi: float, res: float) -> NDArray[np.float64]:
    n = int(math.floor((hi - lo) / res + 1e-9)) + 1
    return lo + res * np.arange(n)


def _snap(r: tuple[float, float], res: float) -> tuple[float, float]:
    """``r`` widened to multiples of ``res`` (the lattice of the vehicle's S_r)."""
    lo = math.floor(r[0] / res + 1e-9) * res
    hi = max(lo, math.ceil(r[1] / res - 1e-9) * res)
    return float(lo), float(hi)


def _lattice(r: tuple[float, float], res: float) -> NDArray[np.float64]:
    """The multiples of ``res`` in ``r`` (bounds from :func:`_snap`), as ``res * k``:
    the very values of the vehicle's grid (:func:`vehicle_grid_axes`)."""
    return res * np.arange(round(r[0] / res), round(r[1] / res) + 1)


def approach_x_min(region: tuple[float, float, float, float], vehicle: VehicleParams) -> float:
    """Lower x bound [m] of the grid of a lot with a derived region: the slot mouth
    plus the smallest :func:`approach_bound` over the headings.

    The derived region (:func:`reachpark.lot.derive_grid_region`) starts at the mouth
    plus half a vehicle length, the paper's bound; a car that stops across the aisle
    before its last reverse has its rear axle only about half a width beyond the
    mouth, so the grid reaches down to where :func:`approach_bound` allows.
    """
    mouth = region[0] - vehicle.length / 2
    return mouth + min(vehicle.rear_overhang, vehicle.width / 2)


def approach_bound(psi: ArrayLike, vehicle: VehicleParams) -> NDArray[np.float64]:
    """Heading-dependent lower bound of x beyond the slot mouth [m].

    ``min(l_vl / 2, l_r cos psi + (l_vw / 2) |sin psi|)``: the rear axle at least as
    far out as the paper's half length, or as far as puts the whole body in front of
    the mouth at heading ``psi`` (rear corners at ``x - l_r cos psi -+ (l_vw / 2) sin
    psi``), whichever is closer. At ``psi = 0`` that is ``l_r``, at +-90 deg half the
    width.

    Examples
    --------
    >>> v = VehicleParams()
    >>> [round(float(b), 3) for b in approach_bound([0.0, math.pi / 2], v)]
    [0.845, 0.945]
    """
    p = np.asarray(psi, dtype=float)
    body = vehicle.rear_overhang * np.cos(p) + vehicle.width / 2 * np.abs(np.sin(p))
    return np.minimum(vehicle.length / 2, body)


def approach_mask(
    lot: Lot,
    vehicle: VehicleParams,
    config: ReachableConfig,
    xs: NDArray[np.float64],
    ps: NDArray[np.float64],
) -> NDArray[np.bool_] | None:
    """Grid poses ``(len(xs), 1, len(ps))`` at or beyond :func:`approach_bound` from
    the mouth, for a lot whose grid is derived (None otherwise: the paper's bounds for
    a corridor lot, the user's ``x_range``)."""
    region = _default_region(lot, vehicle)
    if region is None or config.x_range is not None:
        return None
    mouth = region[0] - vehicle.length / 2
    lo = mouth + approach_bound(ps, vehicle)
    return (xs[:, None] >= lo[None, :] - 1e-9)[:, None, :]


def grid_axes(
    lot: Lot, vehicle: VehicleParams, config: ReachableConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The ``x``, ``y`` [m] and ``psi`` [rad] axes of the grid.

    Bounds: ``config.x_range`` / ``y_range`` when given; else the paper's bounds for a
    corridor lot; else the lot's ``grid_region`` (world lots); else, for a lot with a
    slot outline, the region derived from its free space
    (:func:`reachpark.lot.derive_grid_region`).
    """
    region = _default_region(lot, vehicle)
    if config.x_range is not None:
        xr = config.x_range
    elif lot.params is not None:
        p = lot.params
        x_front = -vehicle.rear_overhang + p.slot_length
        xr = (x_front + vehicle.length / 2, x_front + p.corridor_width - vehicle.length / 2)
    elif region is not None:
        xr = _snap((approach_x_min(region, vehicle), region[2]), config.resolution_x)
    else:
        raise ConfigError(
            "planner.reachable.x_range: required for a lot without corridor parameters"
        )
    if config.y_range is not None:
        yr = config.y_range
    elif lot.params is not None:
        yr = (-lot.params.corridor_length / 2, lot.params.corridor_length / 2)
    elif region is not None:
        yr = _snap((region[1], region[3]), config.resolution_y)
    else:
        raise ConfigError(
            "planner.reachable.y_range: required for a lot without corridor parameters"
        )
    if xr[1] < xr[0]:
        raise ConfigError(
            f"planner.reachable.x_range = {list(xr)!r}: empty; the corridor is too narrow "
            "for the paper's grid bounds with this vehicle"
        )
    d = config.resolution_psi_deg
    lo, hi = config.psi_range_deg
    psi = np.deg2rad(_axis(lo, hi, d))
    derived = region is not None and lot.params is None
    rx, ry = config.resolution_x, config.resolution_y
    xs = _lattice(xr, rx) if derived and config.x_range is None else _axis(*xr, rx)
    ys = _lattice(yr, ry) if derived and config.y_range is None else _axis(*yr, ry)
    return xs, ys, psi


@dataclass(frozen=True, eq=False)
class ReachableSet:
    """S_r and S_cfr on an ``(x, y, psi)`` grid.

    Attributes
    ----------
    x, y, psi : ndarray
        Grid axes [m, m, rad].
    reachable : ndarray of bool, shape (len(x), len(y), len(psi))
        S_r: a single reverse maneuver of the local planner reaches the goal.
    collision_free : ndarray of bool, same shape
        S_cfr: and the body model is free at every step.
    params : dict
        Everything that determines the result (lot geometry, vehicle, planner, grid,
        body model), as plain data.
    key : str
        Hash of ``params``; a cache file is valid only for the same key.
    stats : dict
        ``seconds``, ``grid_points``, ``rollouts_per_s``, ``backend``.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    psi: NDArray[np.float64]
    reachable: NDArray[np.bool_]
    collision_free: NDArray[np.bool_]
    params: dict[str, Any]
    key: str
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Grid shape."""
        return (len(self.x), len(self.y), len(self.psi))

    @property
    def grid_points(self) -> int:
        """Number of grid poses."""
        return int(np.prod(self.shape))

    @property
    def n_reachable(self) -> int:
        """|S_r|."""
        return int(self.reachable.sum())

    @property
    def n_collision_free(self) -> int:
        """|S_cfr|."""
        return int(self.collision_free.sum())

    @property
    def body(self) -> str:
        """Body model of the collision test."""
        return str(self.params["reachable"]["body"])

    def poses(self, which: str = "collision_free") -> NDArray[np.float64]:
        """Poses ``(N, 3)`` of S_cfr (default) or S_r."""
        mask = {"collision_free": self.collision_free, "reachable": self.reachable}.get(which)
        if mask is None:
            raise ConfigError(f"which = {which!r}: expected 'collision_free' or 'reachable'")
        i, j, k = np.nonzero(mask)
        return np.column_stack([self.x[i], self.y[j], self.psi[k]])

    def summary(self) -> dict[str, Any]:
        """One-screen summary (the CLI's ``--json`` output)."""
        return {
            "grid_points": self.grid_points,
            "shape": list(self.shape),
            "reachable": self.n_reachable,
            "collision_free": self.n_collision_free,
            "seconds": float(self.stats.get("seconds", float("nan"))),
            "body_model": self.body,
            "key": self.key,
        }

    # --------------------------------------------------------------- caching
    def save(self, path: str) -> None:
        """Write an ``.npz`` with ``x, y, psi, reachable, collision_free``, the params
        (JSON) and the key."""
        np.savez_compressed(
            path,
            x=self.x,
            y=self.y,
            psi=self.psi,
            reachable=self.reachable,
            collision_free=self.collision_free,
            params=json.dumps(self.params),
            key=self.key,
            stats=json.dumps(self.stats),
        )

    @classmethod
    def load(cls, path: str, *, expected_key: str | None = None) -> ReachableSet:
        """Read a file written by :meth:`save`.

        Raises
        ------
        CacheMismatchError
            If ``expected_key`` is given and the file was computed for other parameters.
        """
        try:
            with np.load(path, allow_pickle=False) as f:
                key = str(f["key"])
                if expected_key is not None and key != expected_key:
                    raise CacheMismatchError(
                        f"{path}: reachable set computed for other parameters (key {key}, "
                        f"expected {expected_key}); recompute it or remove the file"
                    )
                return cls(
                    f["x"],
                    f["y"],
                    f["psi"],
                    f["reachable"].astype(bool),
                    f["collision_free"].astype(bool),
                    json.loads(str(f["params"])),
                    key,
                    json.loads(str(f["stats"])),
                )
        except (OSError, KeyError, ValueError) as exc:
            if isinstance(exc, CacheMismatchError):
                raise
            raise ConfigError(f"{path}: not a reachable-set file ({exc})") from None

    def plot(self, lot: Lot | None = None, kind: str = "2d", ax: Any = None, **kwargs: Any):
        """Plot (delegates to :mod:`reachpark.reports.plots`)."""
        from reachpark.reports import plots

        return plots.plot_reachable_set(self, lot=lot, kind=kind, ax=ax, **kwargs)


def check_reachable(
    lot: Lot, vehicle: VehicleParams, config: ReachableConfig, *, force: bool = False
) -> None:
    """Refuse a reachable-set job on ``lot`` with ``config`` whose grid does not fit in
    memory (size preflight, :mod:`reachpark.limits`); the axes are only built once their
    lengths are known to be sane."""
    limits.check_reachable_steps(lot.bounds, config, force=force)
    steps = (config.resolution_x, config.resolution_y, config.resolution_psi_deg)
    what = f"planner.reachable.resolution = {steps}"
    xs, ys, ps = grid_axes(lot, vehicle, config)
    limits.check_reachable_grid((len(xs), len(ys), len(ps)), what, force=force)


def reachable_params(
    lot: Lot, vehicle: VehicleParams, clothoid: ClothoidConfig, config: ReachableConfig
) -> dict[str, Any]:
    """Everything that determines a reachable set, as plain data."""
    geo = lot.to_dict()
    out = {
        "format": "reachpark.reachable/1",
        "restricted_areas": geo["restricted_areas"],
        "workspace": geo["workspace"],
        "vehicle": vehicle.to_dict(),
        "clothoid": to_mapping(clothoid),
        "reachable": to_mapping(config),
    }
    region = _default_region(lot, vehicle)
    if region is not None:
        # Lots without corridor parameters: the derived grid bounds belong to the key.
        out["grid_region"] = [float(v) for v in region]
        if config.x_range is None:
            out["grid_rule"] = "approach/1"  # approach_bound, bounds on the lattice
    return out


#: Extent of the vehicle's own S_r grid (parking frame) [m]: ``0 <= x <=
#: VEHICLE_GRID_X``, ``|y| <= VEHICLE_GRID_Y``, on the lattice of the resolution. The
#: grid of every lot with a derived region inside it is a sub-grid.
VEHICLE_GRID_X = 12.0
VEHICLE_GRID_Y = 7.5


def vehicle_grid_axes(
    config: ReachableConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Axes of the vehicle's S_r grid (:data:`VEHICLE_GRID_X`, :data:`VEHICLE_GRID_Y`;
    the headings of ``config``)."""
    rx, ry = config.resolution_x, config.resolution_y
    ny = int(math.floor(VEHICLE_GRID_Y / ry + 1e-9))
    xs = rx * np.arange(int(math.floor(VEHICLE_GRID_X / rx + 1e-9)) + 1)
    lo, hi = config.psi_range_deg
    return xs, ry * np.arange(-ny, ny + 1), np.deg2rad(_axis(lo, hi, config.resolution_psi_deg))


def vehicle_reachable_params(
    vehicle: VehicleParams, clothoid: ClothoidConfig, config: ReachableConfig
) -> dict[str, Any]:
    """Everything that determines the vehicle's S_r (no lot, no body model)."""
    grid = {
        "body": "none",
        "resolution_x": config.resolution_x,
        "resolution_y": config.resolution_y,
        "resolution_psi_deg": config.resolution_psi_deg,
        "psi_range_deg": list(config.psi_range_deg),
        "extent": [VEHICLE_GRID_X, VEHICLE_GRID_Y],
    }
    return {
        "format": "reachpark.vehicle-reachable/1",
        "vehicle": vehicle.to_dict(),
        "clothoid": to_mapping(clothoid),
        "reachable": grid,
    }


def compute_vehicle_reachable_set(
    vehicle: VehicleParams,
    clothoid: ClothoidConfig | None = None,
    config: ReachableConfig | None = None,
) -> ReachableSet:
    """S_r of the vehicle on :func:`vehicle_grid_axes` (``collision_free`` = S_r: no
    lot). Computed once per vehicle, local planner and resolution, it serves every lot
    whose grid is a sub-grid (:func:`reachable_slice`): a new lot runs only the
    collision pass.

    Examples
    --------
    >>> cfg = ReachableConfig(resolution_x=0.5, resolution_y=0.5, resolution_psi_deg=10)
    >>> vrs = compute_vehicle_reachable_set(VehicleParams(), config=cfg)
    >>> vrs.shape, vrs.n_reachable > 0
    ((25, 31, 19), True)
    """
    clothoid = clothoid or ClothoidConfig()
    config = config or ReachableConfig()
    xs, ys, ps = vehicle_grid_axes(config)
    params = vehicle_reachable_params(vehicle, clothoid, config)
    t0 = time.perf_counter()
    reach = np.zeros((len(xs), len(ys), len(ps)), dtype=np.bool_)
    law = rollout_law(vehicle, clothoid)
    reach_lanes(xs, ys, ps, law, reach, True, 4 * numba.get_num_threads())
    seconds = time.perf_counter() - t0
    stats = {"seconds": seconds, "grid_points": int(reach.size), "backend": "numba"}
    logger.info("vehicle S_r %s: %d poses in %.3f s", reach.shape, int(reach.sum()), seconds)
    return ReachableSet(xs, ys, ps, reach, reach.copy(), params, config_hash(params), stats)


def _indices(sub: NDArray[np.float64], axis: NDArray[np.float64]) -> NDArray[np.intp] | None:
    """Indices of the values ``sub`` in the uniform ``axis`` (None if not all on it)."""
    if len(axis) < 2:
        return None
    idx = np.rint((sub - axis[0]) / (axis[1] - axis[0])).astype(np.intp)
    if idx.min() < 0 or idx.max() >= len(axis) or not np.allclose(axis[idx], sub, atol=1e-9):
        return None
    return idx


def reachable_slice(
    vehicle_set: ReachableSet,
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    ps: NDArray[np.float64],
) -> NDArray[np.bool_] | None:
    """S_r on the grid ``xs x ys x ps`` cut from the vehicle's S_r, or None when the
    grid is no sub-grid of it (then the lot computes its own S_r)."""
    ix = _indices(xs, vehicle_set.x)
    iy = _indices(ys, vehicle_set.y)
    ip = _indices(ps, vehicle_set.psi)
    if ix is None or iy is None or ip is None:
        return None
    return np.ascontiguousarray(vehicle_set.reachable[np.ix_(ix, iy, ip)])


def on_vehicle_grid(lot: Lot, vehicle: VehicleParams, config: ReachableConfig) -> bool:
    """Whether the lot's grid is a sub-grid of :func:`vehicle_grid_axes`."""
    xs, ys, ps = grid_axes(lot, vehicle, config)
    vx, vy, vp = vehicle_grid_axes(config)
    return all(_indices(a, b) is not None for a, b in ((xs, vx), (ys, vy), (ps, vp)))


def _collision_model(lot: Lot, vehicle: VehicleParams, config: ReachableConfig) -> CollisionModel:
    return collision_model(lot, vehicle, config.body, config.safety_margin, config.df_resolution)


def compute_reachable_set_for_lot(
    lot: Lot,
    vehicle: VehicleParams,
    clothoid: ClothoidConfig | None = None,
    config: ReachableConfig | None = None,
    *,
    mode: str = "geometric",
    backend: str = "numba",
    progress: ProgressFn | None = None,
    vehicle_set: ReachableSet | None = None,
    within: ReachableSet | None = None,
    tubes: RolloutTubes | None = None,
) -> ReachableSet:
    """Compute S_r and S_cfr of a lot.

    Parameters
    ----------
    lot : Lot
        Restricted areas and workspace.
    vehicle : VehicleParams
        Vehicle geometry and steering limit.
    clothoid : ClothoidConfig, optional
        Local planner parameters (curvature law, tolerances, rollout step).
    config : ReachableConfig, optional
        Grid and body model.
    mode : {"geometric", "time"}
        Arc-length rollouts with step ``clothoid.step`` (default), or the paper's
        time-stepped eq. (2) at ``clothoid.ts`` (slow; for cross-checks).
    backend : {"numba", "numpy"}
        The parallel kernel, or the plain numpy-vectorised reference implementation.
    progress : callable, optional
        Called as ``progress(done, total)`` after each block of x slices.
    vehicle_set : ReachableSet, optional
        The vehicle's S_r (:func:`compute_vehicle_reachable_set`, same vehicle, planner
        and resolution): on a sub-grid of it only the collision pass runs (geometric).
    within : ReachableSet, optional
        The set of this grid on this lot with fewer restricted areas: the collision
        pass runs on its S_cfr only (the set from scratch, bit for bit). Geometric.
    tubes : RolloutTubes, optional
        The tubes of ``vehicle_set`` (:func:`compute_vehicle_tubes`): the poses of the
        blocks they decide skip the per-pose pass (the same set). Exact body.

    Returns
    -------
    ReachableSet
        ``stats["reachable_from"]`` says whether S_r was ``"computed"`` or cut from
        the ``"vehicle"`` set.
    """
    clothoid = clothoid or ClothoidConfig()
    config = config or ReachableConfig()
    check_in("reachable", "mode", mode, ("geometric", "time"))
    check_in("reachable", "backend", backend, ("numba", "numpy"))
    xs, ys, ps = grid_axes(lot, vehicle, config)
    params = reachable_params(lot, vehicle, clothoid, config)
    key = config_hash(params)
    t0 = time.perf_counter()
    cm = _collision_model(lot, vehicle, config)
    t_setup = time.perf_counter() - t0
    shape = (len(xs), len(ys), len(ps))
    reach = np.zeros(shape, dtype=np.bool_)
    free = np.zeros(shape, dtype=np.bool_)
    t1 = time.perf_counter()
    given = _vehicle_slice(vehicle_set, vehicle, clothoid, config, (xs, ys, ps), mode, backend)
    mask = approach_mask(lot, vehicle, config, xs, ps)
    before = None if within is None else earlier_s_cfr(within, params, (xs, ys, ps), mode, backend)
    proven, before = _tube_pass(
        tubes, vehicle_set, vehicle, (xs, ys, ps), given, mask, before, cm, config
    )
    if backend == "numba":
        _numba_reachable(
            *(xs, ys, ps, vehicle, clothoid, cm, config.rollout_allowance, mode),
            *((reach, free, given, mask, before), progress),
        )
        free |= proven
    else:
        reach, free = _numpy_masked(xs, ys, ps, vehicle, clothoid, cm, mode, mask)
    seconds = time.perf_counter() - t1
    stats = _stats(shape, seconds, t_setup, backend, mode, given is None)
    _log_set(reach, free, seconds)
    return ReachableSet(xs, ys, ps, reach, free, params, key, stats)


def _log_set(reach, free, seconds) -> None:
    logger.info(
        "reachable set %s: |S_r| = %d, |S_cfr| = %d of %d in %.3f s",
        *(reach.shape, int(reach.sum()), int(free.sum()), reach.size, seconds),
    )


def _stats(shape, seconds, t_setup, backend, mode, computed) -> dict[str, Any]:
    n = int(np.prod(shape))
    return {
        "seconds": seconds,
        "setup_seconds": t_setup,
        "grid_points": n,
        "rollouts_per_s": n / seconds if seconds > 0 else float("inf"),
        "backend": backend,
        "mode": mode,
        "reachable_from": "computed" if computed else "vehicle",
    }


def earlier_s_cfr(within, params, axes, mode, backend):
    """S_cfr of ``within`` as the candidates of an incremental collision pass, after
    checking that it is a set of the same grid on the same lot with fewer areas."""
    if mode != "geometric" or backend != "numba":
        raise ConfigError("within: needs mode 'geometric' and backend 'numba'")
    same = all(
        np.array_equal(a, b) for a, b in zip(axes, (within.x, within.y, within.psi), strict=True)
    )
    mine = {k: v for k, v in params.items() if k != "restricted_areas"}
    theirs = {k: v for k, v in within.params.items() if k != "restricted_areas"}
    fewer = all(a in params["restricted_areas"] for a in within.params["restricted_areas"])
    if not (same and mine == theirs and fewer):
        raise CacheMismatchError(
            "within: not a set of this grid, vehicle and planner on this lot with fewer "
            "restricted areas"
        )
    return within.collision_free


def compute_vehicle_tubes(
    vehicle_set: ReachableSet,
    vehicle: VehicleParams,
    clothoid: ClothoidConfig | None = None,
    config: ReachableConfig | None = None,
) -> RolloutTubes:
    """The swept tubes (:mod:`reachpark.planning.reachable_tubes`) of the vehicle's S_r
    ``vehicle_set`` for the exact body of ``config`` (margin and rollout allowance
    included): pass them with the set to :func:`compute_reachable_set_for_lot`.

    Examples
    --------
    >>> cfg = ReachableConfig(resolution_x=0.5, resolution_y=0.5, resolution_psi_deg=10)
    >>> v = VehicleParams()
    >>> vs = compute_vehicle_reachable_set(v, config=cfg)
    >>> tubes = compute_vehicle_tubes(vs, v, config=cfg)
    >>> tubes.grid == vs.shape, tubes.nbytes > 0
    (True, True)
    """
    clothoid = clothoid or ClothoidConfig()
    config = config or ReachableConfig()
    if vehicle_set.params != vehicle_reachable_params(vehicle, clothoid, config):
        raise CacheMismatchError(
            "vehicle_set: computed for another vehicle, local planner or resolution"
        )
    return build_rollout_tubes(
        *(vehicle_set.x, vehicle_set.y, vehicle_set.psi, vehicle_set.reachable),
        *(
            rollout_law(vehicle, clothoid),
            body_rect(vehicle, config.safety_margin),
            config.rollout_allowance,
        ),
    )


def _candidates(given, mask, before, vehicle_set):
    """The poses of the collision pass (S_r cut from the vehicle's set, in the approach
    region, among the earlier S_cfr); None when S_r is not cut from it."""
    if vehicle_set is None:
        raise ConfigError("tubes: need vehicle_set (the tubes are built on its grid)")
    if given is None:
        return None
    cand = given if mask is None else given & mask
    return cand if before is None else cand & before


def _tube_pass(tubes, vehicle_set, vehicle, axes, given, mask, before, cm, config):
    """The poses the tubes prove free (none without tubes), and the candidates of the
    collision pass (``before`` without tubes)."""
    if tubes is None:
        return False, before
    cand = _candidates(given, mask, before, vehicle_set)
    if cand is None or cm.body is not BodyModel.EXACT:
        raise ConfigError(
            "tubes: need vehicle_set with a grid on it, mode 'geometric', backend 'numba' "
            f"and the exact body (planner.reachable.body = {config.body.value!r})"
        )
    rect = body_rect(vehicle, config.safety_margin)
    same = tubes.grid == vehicle_set.shape and tubes.extra == config.rollout_allowance
    if not (same and np.allclose(tubes.rect, rect, rtol=0.0, atol=1e-12)):
        raise CacheMismatchError(
            "tubes: built for another vehicle grid, body, safety margin or rollout allowance"
        )
    vaxes = (vehicle_set.x, vehicle_set.y, vehicle_set.psi)
    offsets = tuple(int(_indices(a[:1], b)[0]) for a, b in zip(axes, vaxes, strict=True))
    return tubes.decide(offsets, cand, cm.arrays)


def _vehicle_slice(vehicle_set, vehicle, clothoid, config, axes, mode, backend):
    """S_r of the grid ``axes`` cut from ``vehicle_set`` (None: no sub-grid, no set, or
    not geometric rollouts with the numba kernels)."""
    if vehicle_set is None or mode != "geometric" or backend != "numba":
        return None
    if vehicle_set.params != vehicle_reachable_params(vehicle, clothoid, config):
        raise CacheMismatchError(
            "vehicle_set: computed for another vehicle, local planner or resolution"
        )
    return reachable_slice(vehicle_set, *axes)


def rollout_law(vehicle: VehicleParams, clothoid: ClothoidConfig) -> tuple[float, ...]:
    """The curvature law and rollout settings as the kernels take them."""
    return (
        clothoid.towing_distance,
        clothoid.max_curvature(vehicle),
        *clothoid.law_gains,
        clothoid.step,
        clothoid.x_stop,
        clothoid.max_length,
        clothoid.eps_y,
        clothoid.eps_psi,
    )


def _numba_reachable(xs, ys, ps, vehicle, clothoid, cm, extra, mode, out, progress):
    """Fill ``reach`` / ``free`` (``out = (reach, free, given, mask, before)``; ``before``:
    the candidates of an incremental pass, or None) with the numba
    kernels. Geometric rollouts: S_r with the lane kernel (or ``given``, cut from the
    vehicle's S_r), limited to ``mask``, then the collision pass over S_r only; the whole
    grid in one call, or in eight blocks of x slices to report progress. Time-stepped
    rollouts: the plain per-pose kernel."""
    reach, free, given, mask, before = out
    mirror = bool(np.allclose(ys, -ys[::-1], atol=1e-9) and np.allclose(ps, -ps[::-1], atol=1e-12))
    law = rollout_law(vehicle, clothoid)
    n = len(xs)
    if mode == "geometric":
        # a few interleaved shares per thread: each gets a similar mix of poses
        n_share = 4 * numba.get_num_threads()
        step = -(-n // 8) if progress is not None else n
        for i in range(0, n, step):
            sl = slice(i, i + step)
            if given is None:
                reach_lanes(xs[sl], ys, ps, law, reach[sl], mirror, n_share)
            else:
                reach[sl] = given[sl]
            if mask is not None:
                reach[sl] &= mask[sl]
            cand = reach[sl] if before is None else reach[sl] & before[sl]
            free_grid_lanes(xs[sl], ys, ps, law, extra, cm.arrays, cand, free[sl], mirror, n_share)
            if progress is not None:
                progress(min(i + step, n), n)
        return
    timed = (clothoid.ts, clothoid.nu, vehicle.max_speed)
    for i, x in enumerate(xs):
        reach_slice(
            float(x),
            ys,
            ps,
            law,
            1,
            vehicle.wheelbase,
            *timed,
            extra,
            cm.arrays,
            reach[i],
            free[i],
            mirror,
        )
        if mask is not None:
            reach[i] &= mask[i]
            free[i] &= mask[i]
        if progress is not None:
            progress(i + 1, n)


def _numpy_masked(xs, ys, ps, vehicle, clothoid, cm, mode, mask):
    """:func:`_numpy_reachable` limited to ``mask`` (None: the whole grid)."""
    if mode != "geometric" or cm.body is BodyModel.EXACT:
        raise ConfigError(
            "backend = 'numpy': supports only mode 'geometric' with a circle body model"
        )
    reach, free = _numpy_reachable(xs, ys, ps, vehicle, clothoid, cm)
    if mask is not None:
        reach &= mask
        free &= mask
    return reach, free


def _numpy_reachable(xs, ys, ps, vehicle, clothoid, cm):
    """Algorithm 1 with all poses stepped together (numpy reference implementation of
    the circle-cover kernel: the circles at every sample)."""
    offsets, radius = cm.arrays[1], cm.arrays[4]
    values, x0, y0, res = cm.arrays[9:13]
    df = DistanceField(x0, y0, res, values)
    X, Y, P = np.meshgrid(xs, ys, ps, indexing="ij")
    x, y, p = X.ravel().copy(), Y.ravel().copy(), P.ravel().copy()
    n = x.size
    ok = np.zeros(n, dtype=bool)
    active = np.ones(n, dtype=bool)
    s = np.zeros(n)

    def hit(xa, ya, pa, grow):
        c, sn = np.cos(pa), np.sin(pa)
        out = np.zeros(xa.shape, dtype=bool)
        for o in offsets:
            out |= df.query(xa + o * c, ya + o * sn) < radius + grow
        return out

    free = ~hit(x, y, p, 0.0)
    kmax = clothoid.max_curvature(vehicle)
    d = clothoid.towing_distance
    ga, gb, xt = clothoid.law_gains
    n_max = max_steps(clothoid.max_length, clothoid.step)
    for _ in range(n_max):
        done = active & (x <= clothoid.x_stop + 1e-12)
        ok |= done
        active &= ~done
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        xa, ya, pa = x[idx], y[idx], p[idx]
        Xv = np.maximum(xa + d, 1e-9)
        k = (ga * Xv * pa - gb * ya) / (Xv * Xv)
        if xt > 0:
            k = k * np.clip(xa / xt, 0.0, 1.0) ** 2
        k = np.clip(k, -kmax, kmax)
        cp = np.cos(pa)
        sig = np.minimum(clothoid.step, np.maximum(0.25 * (xa + d), 0.1 * clothoid.step))
        short = (cp > 1e-3) & (xa - sig * cp < clothoid.x_stop)
        sig[short] = np.maximum((xa[short] - clothoid.x_stop) / cp[short], 1e-6)
        h = 0.5 * k * sig
        with np.errstate(invalid="ignore", divide="ignore"):
            chord = np.where(np.abs(h) < 1e-6, sig * (1 - h * h / 6), np.sin(h) / h * sig)
        pm = pa - h
        x[idx], y[idx], p[idx] = xa - chord * np.cos(pm), ya - chord * np.sin(pm), pa - 2 * h
        s[idx] += sig
        free[idx] &= ~hit(x[idx], y[idx], p[idx], 0.0)
        active[idx[s[idx] > clothoid.max_length]] = False
    r = ok & (np.abs(y) <= clothoid.eps_y) & (np.abs(p) <= clothoid.eps_psi)
    shape = (len(xs), len(ys), len(ps))
    return r.reshape(shape), (r & free).reshape(shape)
