"""The reachable set of a lot after restricted areas were added to it.

Objects that appear in a lot (a box left in the aisle, a pedestrian) only remove poses
from S_cfr: S_r does not depend on the lot, and a rollout that was free of the lot's
areas stays free of them. :func:`set_with_areas` therefore takes the set kept from the
start and rolls out again only those rollouts of its S_cfr whose swept region meets a
new area, checked against the new areas alone. The swept regions (:class:`SweptCells`,
computed once per set with :func:`swept_cells`) are, per pose of S_cfr, the cells of a
coarse grid that the bounding box of any step's checked body touches (the body grown by
what the step can sweep, as the collision pass checks it): a rollout whose cells miss
the cells of every new area cannot meet it, and keeps its verdict. The result is the
set :func:`~reachpark.planning.reachable.compute_reachable_set_for_lot` computes on the
lot with the areas, in a fraction of its time (``benchmarks/bench_replanning.py
--sets`` compares them and checks that they are identical).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely.geometry import Polygon, box

from reachpark.config import config_hash
from reachpark.errors import CacheMismatchError, ConfigError
from reachpark.lot import DistanceField, Lot, mark_intersecting
from reachpark.planning._reach_kernel import arc_step, free_grid_lanes
from reachpark.planning.clothoid import ClothoidConfig, curvature_law, step_length
from reachpark.planning.collision import BodyModel, collision_model, sweep_growth
from reachpark.planning.config import ReachableConfig
from reachpark.planning.reachable import (
    ReachableSet,
    earlier_s_cfr,
    grid_axes,
    reachable_params,
    rollout_law,
)
from reachpark.planning.reachable_tubes import body_rect
from reachpark.vehicle import VehicleParams

__all__ = ["SweptCells", "distance_field_with_areas", "set_with_areas", "swept_cells"]

#: Cell size [m] of the distance field of the new areas alone (it only decides which
#: checks the collision pass may skip; every check it makes is exact).
AREAS_DF_RESOLUTION = 0.1

#: Cell size [m] of the grid of the swept regions (:class:`SweptCells`).
SWEPT_CELL = 0.5


@dataclass(frozen=True, eq=False)
class SweptCells:
    """Per pose of a set's S_cfr, the coarse cells its rollout's checked body touches.

    Attributes
    ----------
    key : str
        The key of the set the cells belong to.
    index : ndarray of int64, shape (n, 3)
        Grid indices ``(i, j, k)`` of the poses of S_cfr.
    bits : ndarray of uint64, shape (n, words)
        Bit ``c`` of a row: the rollout of that pose touches cell ``c`` (row-major over
        ``shape``).
    origin : (float, float)
        Lower left corner of the cell grid [m].
    cell : float
        Cell size [m].
    shape : (int, int)
        Cells along x and y.
    """

    key: str
    index: NDArray[np.int64]
    bits: NDArray[np.uint64]
    origin: tuple[float, float]
    cell: float
    shape: tuple[int, int]

    def meeting(self, areas: Sequence[Polygon]) -> NDArray[np.bool_]:
        """Whether each pose's swept cells meet the cells of the bounding box of one of
        ``areas`` (a conservative test: False means the rollout cannot meet them)."""
        want = np.zeros(self.bits.shape[1], dtype=np.uint64)
        nx, ny = self.shape
        for a in areas:
            x0, y0, x1, y1 = shapely.Polygon(a).bounds
            i0, i1 = (int(np.floor((v - self.origin[0]) / self.cell)) for v in (x0, x1))
            j0, j1 = (int(np.floor((v - self.origin[1]) / self.cell)) for v in (y0, y1))
            for i in range(max(i0, 0), min(i1, nx - 1) + 1):
                for j in range(max(j0, 0), min(j1, ny - 1) + 1):
                    c = i * ny + j
                    want[c // 64] |= np.uint64(1) << np.uint64(c % 64)
        return (self.bits & want).any(axis=1)


def set_with_areas(
    rs: ReachableSet,
    lot: Lot,
    vehicle: VehicleParams,
    areas: Sequence[Polygon],
    clothoid: ClothoidConfig | None = None,
    config: ReachableConfig | None = None,
    swept: SweptCells | None = None,
) -> ReachableSet:
    """S_r and S_cfr of ``lot`` from the set ``rs`` of the same lot without ``areas``.

    Parameters
    ----------
    rs : ReachableSet
        The set of this grid, vehicle and planner on ``lot`` without ``areas`` (the set
        kept from the start).
    lot : Lot
        The lot with the areas (its restricted areas hold those of ``rs``).
    vehicle : VehicleParams
    areas : sequence of shapely Polygon
        The restricted areas added to ``rs``'s lot (parking frame).
    clothoid : ClothoidConfig, optional
    config : ReachableConfig, optional
        The local planner and grid of ``rs``.
    swept : SweptCells, optional
        The swept regions of ``rs`` (:func:`swept_cells`): only the rollouts whose
        region meets an area are rolled out again (default: every rollout of S_cfr).

    Returns
    -------
    ReachableSet
        The set of ``lot``: S_r of ``rs``; S_cfr the poses of ``rs``'s whose rollout
        stays free of ``areas``. ``stats["reachable_from"]`` is ``"kept set"``,
        ``stats["rechecked"]`` the number of rollouts rolled out again.

    Raises
    ------
    CacheMismatchError
        ``rs`` is no set of this grid, vehicle and planner on ``lot`` with fewer areas.

    Examples
    --------
    >>> from reachpark.scenario import load_scenario
    >>> from reachpark.planning.reachable import compute_reachable_set_for_lot
    >>> from reachpark.planning.replan import with_objects
    >>> cfg = ReachableConfig(resolution_x=0.5, resolution_y=0.5, resolution_psi_deg=10)
    >>> scen = load_scenario("7m-bottom")
    >>> rs = compute_reachable_set_for_lot(scen.build_lot(), scen.vehicle, config=cfg)
    >>> obj = np.array([[8.0, -1.0], [8.5, -1.0], [8.5, -0.5], [8.0, -0.5]])
    >>> lot = with_objects(scen, [obj]).build_lot()
    >>> new = set_with_areas(rs, lot, scen.vehicle, [obj], config=cfg)
    >>> scratch = compute_reachable_set_for_lot(lot, scen.vehicle, config=cfg)
    >>> bool(np.array_equal(new.collision_free, scratch.collision_free))
    True
    >>> new.n_collision_free < rs.n_collision_free
    True
    """
    clothoid = clothoid or ClothoidConfig()
    config = config or ReachableConfig()
    t0 = time.perf_counter()
    xs, ys, ps = grid_axes(lot, vehicle, config)
    params = reachable_params(lot, vehicle, clothoid, config)
    before = earlier_s_cfr(rs, params, (xs, ys, ps), "geometric", "numba")
    cand = _candidates(before, rs, swept, areas)
    free = before & ~cand
    free |= _free_of(cand, (xs, ys, ps), lot, vehicle, areas, clothoid, config)
    seconds = time.perf_counter() - t0
    stats = {
        "seconds": seconds,
        "setup_seconds": 0.0,
        "grid_points": int(np.prod(rs.shape)),
        "rechecked": int(cand.sum()) if areas else 0,
        "backend": "numba",
        "mode": "geometric",
        "reachable_from": "kept set",
    }
    return ReachableSet(xs, ys, ps, rs.reachable, free, params, config_hash(params), stats)


def _candidates(before, rs, swept, areas):
    """The poses of ``before`` (S_cfr of ``rs``) whose swept region meets ``areas``
    (all of them without ``swept``)."""
    if swept is None or not areas:
        return before
    if swept.key != rs.key:
        raise CacheMismatchError("swept: the swept cells of another set")
    cand = np.zeros_like(before)
    hit = swept.index[swept.meeting(areas)]
    cand[hit[:, 0], hit[:, 1], hit[:, 2]] = True
    return cand


def _free_of(before, axes, lot, vehicle, areas, clothoid, config):
    """The poses of ``before`` whose rollout stays free of ``areas`` (checked against
    them alone, in a workspace wider than the lot's: every rollout of S_cfr keeps
    inside the lot's own workspace, so it never meets that edge)."""
    xs, ys, ps = axes
    polys = [shapely.Polygon(a) for a in areas]
    if not polys:
        return before.copy()
    xmin, ymin, xmax, ymax = lot.bounds
    only = Lot(tuple(polys), box(xmin - 1.0, ymin - 1.0, xmax + 1.0, ymax + 1.0))
    cm = collision_model(only, vehicle, config.body, config.safety_margin, AREAS_DF_RESOLUTION)
    mirror = bool(np.allclose(ys, -ys[::-1], atol=1e-9) and np.allclose(ps, -ps[::-1], atol=1e-12))
    free = np.zeros(before.shape, dtype=np.bool_)
    free_grid_lanes(
        xs, ys, ps, rollout_law(vehicle, clothoid), config.rollout_allowance, cm.arrays,
        np.ascontiguousarray(before), free, mirror, 4 * numba.get_num_threads(),
    )  # fmt: skip
    return free & before


def swept_cells(
    rs: ReachableSet,
    vehicle: VehicleParams,
    clothoid: ClothoidConfig | None = None,
    config: ReachableConfig | None = None,
    lot: Lot | None = None,
) -> SweptCells:
    """The swept regions of the rollouts of ``rs``'s S_cfr (exact body).

    Parameters
    ----------
    rs : ReachableSet
    vehicle : VehicleParams
    clothoid, config : optional
        The local planner and grid of ``rs``.
    lot : Lot, optional
        The lot of ``rs`` (the cell grid covers its workspace; default: the rollouts'
        own extent).

    Returns
    -------
    SweptCells

    Examples
    --------
    >>> from reachpark.scenario import load_scenario
    >>> from reachpark.planning.reachable import compute_reachable_set_for_lot
    >>> cfg = ReachableConfig(resolution_x=0.5, resolution_y=0.5, resolution_psi_deg=10)
    >>> scen = load_scenario("7m-bottom")
    >>> rs = compute_reachable_set_for_lot(scen.build_lot(), scen.vehicle, config=cfg)
    >>> sw = swept_cells(rs, scen.vehicle, config=cfg, lot=scen.build_lot())
    >>> len(sw.index) == rs.n_collision_free
    True
    >>> far = np.array([[11.3, -5.9], [11.5, -5.9], [11.5, -5.7], [11.3, -5.7]])
    >>> int(sw.meeting([far]).sum()) < int(sw.meeting([[[6, -1], [7, -1], [7, 1]]]).sum())
    True
    """
    clothoid = clothoid or ClothoidConfig()
    config = config or ReachableConfig()
    if config.body is not BodyModel.EXACT:
        raise ConfigError(
            f"planner.reachable.body = {config.body.value!r}: swept cells need 'exact'"
        )
    idx = np.argwhere(rs.collision_free).astype(np.int64)
    poses = np.column_stack([rs.x[idx[:, 0]], rs.y[idx[:, 1]], rs.psi[idx[:, 2]]])
    xr, xf, hw = body_rect(vehicle, config.safety_margin)
    rho = float(np.hypot(max(abs(xr), abs(xf)), hw))
    if lot is not None:
        x0, y0, x1, y1 = lot.bounds
    else:
        reach = rho + float(np.abs(poses[:, :2]).max(initial=0.0))
        x0, y0, x1, y1 = -reach, -reach, reach, reach
    x0, y0 = x0 - 2 * SWEPT_CELL, y0 - 2 * SWEPT_CELL
    nx = int(np.ceil((x1 - x0) / SWEPT_CELL)) + 3
    ny = int(np.ceil((y1 - y0) / SWEPT_CELL)) + 3
    words = -(-(nx * ny) // 64)
    bits = np.zeros((len(poses), words), dtype=np.uint64)
    body = np.array([xr, xf, hw, rho, config.rollout_allowance + 0.05])
    grid = np.array([x0, y0, SWEPT_CELL, nx, ny])
    _swept_kernel(poses, rollout_law(vehicle, clothoid), body, grid, bits)
    return SweptCells(rs.key, idx, bits, (float(x0), float(y0)), SWEPT_CELL, (nx, ny))


@numba.njit(cache=True, parallel=True)
def _swept_kernel(poses, law, body, grid, bits):  # pragma: no cover - numba
    """Fill ``bits`` (one row per pose) with the cells of the boxes of the start body
    and of every step's midpoint body grown as the collision pass grows it."""
    d, kmax, ga, gb, xt, step, x_stop, max_len = law[:8]
    n_max = int(max_len / step) + 64
    xr, xf, hw, rho, extra = body[0], body[1], body[2], body[3], body[4]
    for q in numba.prange(poses.shape[0]):
        px, py, pp = poses[q, 0], poses[q, 1], poses[q, 2]
        c, s = math.cos(pp), math.sin(pp)
        _mark_box(px, py, c, s, xr, xf, hw, extra, grid, bits[q])
        dist = 0.0
        nst = 0
        while not (nst >= n_max or px <= x_stop + 1e-12 or dist > max_len):
            kap = curvature_law(px, py, pp, d, kmax, ga, gb, xt)
            sig = step_length(px, c, d, step, x_stop)
            h, chord, cm, sm, c, s = arc_step(px, py, c, s, kap, sig)
            g = sweep_growth(chord, 2.0 * h, sig, rho) + extra
            _mark_box(px - 0.5 * chord * cm, py - 0.5 * chord * sm, cm, sm, xr, xf, hw, g,
                      grid, bits[q])  # fmt: skip
            px -= chord * cm
            py -= chord * sm
            pp -= 2.0 * h
            dist += sig
            nst += 1


@numba.njit(cache=True, inline="always")
def _mark_box(x, y, c, s, xr, xf, hw, g, grid, row):  # pragma: no cover - numba
    """Set the bits of the cells the bounding box of the body at ``(x, y)``, heading
    ``(c, s)``, grown by ``g``, touches."""
    lo_x = hi_x = lo_y = hi_y = 0.0
    first = True
    for u in (xr - g, xf + g):
        for v in (-hw - g, hw + g):
            cx = x + c * u - s * v
            cy = y + s * u + c * v
            if first:
                lo_x = hi_x = cx
                lo_y = hi_y = cy
                first = False
            else:
                lo_x, hi_x = min(lo_x, cx), max(hi_x, cx)
                lo_y, hi_y = min(lo_y, cy), max(hi_y, cy)
    x0, y0, cell, nx, ny = grid[0], grid[1], grid[2], int(grid[3]), int(grid[4])
    i0 = max(int(math.floor((lo_x - x0) / cell)), 0)
    i1 = min(int(math.floor((hi_x - x0) / cell)), nx - 1)
    j0 = max(int(math.floor((lo_y - y0) / cell)), 0)
    j1 = min(int(math.floor((hi_y - y0) / cell)), ny - 1)
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            b = i * ny + j
            row[b // 64] |= np.uint64(1) << np.uint64(b % 64)


def distance_field_with_areas(base: DistanceField, areas: Sequence[Polygon]) -> DistanceField:
    """The distance field of a lot with ``areas`` added, from the field ``base`` of the
    lot without them (:meth:`reachpark.lot.Lot.distance_field`, same grid).

    The Euclidean distance to a union is the smaller of the distances to its parts, so
    the new field is the smaller of ``base`` and the field of the areas alone, which is
    computed only in a window around them as wide as the largest distance of ``base``
    (beyond it the areas are farther than anything ``base`` holds). Every step is
    monotone, so the result is the field the lot with the areas computes itself.

    Examples
    --------
    >>> from reachpark.scenario import load_scenario
    >>> from reachpark.planning.replan import with_objects
    >>> scen = load_scenario("7m-bottom")
    >>> obj = np.array([[8.0, -1.0], [8.5, -1.0], [8.5, -0.5], [8.0, -0.5]])
    >>> new = distance_field_with_areas(scen.build_lot().distance_field(0.05), [obj])
    >>> own = with_objects(scen, [obj]).build_lot().distance_field(0.05)
    >>> bool(np.array_equal(new.values, own.values))
    True
    """
    res = base.resolution
    nx, ny = base.values.shape
    gx = base.x0 + res * np.arange(nx)
    gy = base.y0 + res * np.arange(ny)
    h = res / math.sqrt(2.0)
    occ = np.zeros((nx, ny), dtype=np.bool_)
    grown = shapely.union_all([shapely.Polygon(a).buffer(h, join_style="mitre") for a in areas])
    mark_intersecting(occ, grown, gx, gy)
    if not occ.any():
        return base
    i, j = np.nonzero(occ)
    reach = int(math.ceil((float(base.values.max()) + 2.0 * res) / res)) + 2
    wi = slice(max(int(i.min()) - reach, 0), min(int(i.max()) + reach + 1, nx))
    wj = slice(max(int(j.min()) - reach, 0), min(int(j.max()) + reach + 1, ny))
    dist = ndimage.distance_transform_edt(~occ[wi, wj]) * res
    lb = np.maximum(dist - res * math.sqrt(2.0), 0.0)
    lb[occ[wi, wj]] = 0.0
    values = base.values.copy()
    values[wi, wj] = np.minimum(values[wi, wj], lb)
    return DistanceField(base.x0, base.y0, res, np.ascontiguousarray(values))
