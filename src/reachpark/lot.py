"""Parking lot model: restricted areas, workspace, and collision queries.

All geometry is in the parking frame (the README's "Conventions and decisions"):
origin at the goal pose of the rear axle centre, x out of the slot into the corridor,
y along the corridor. The
restricted areas describe what is physically there (parked vehicles, the curb, walls,
obstacle zones), not painted slot lines, because the paper's two-circle body model
overhangs the real body.

Two collision queries, both vectorised over many poses:

* :meth:`Lot.circles_free` -- the paper's free-space test for circle centres (free
  space = workspace minus restricted areas inflated by the circle radius), through a
  precomputed, conservative distance field;
* :meth:`Lot.footprint_free` -- the exact rectangular footprint against the exact
  polygons (shapely).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from shapely.geometry import Polygon, box

from reachpark._validate import check_in, check_positive
from reachpark.errors import ConfigError
from reachpark.vehicle import BodyCircles, VehicleParams, footprint

__all__ = [
    "CorridorLotParams",
    "DistanceField",
    "Lot",
    "ObstacleZone",
    "blocked_geometry",
    "derive_grid_region",
    "footprint_distance",
    "mark_intersecting",
    "slot_mouth_x",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ObstacleZone:
    """A named polygonal obstacle zone (parking frame, metres).

    Parameters
    ----------
    name : str
        Label used in figures.
    polygon : tuple of (x, y)
        Vertices of a simple polygon (at least three).
    """

    name: str = "zone"
    polygon: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        pts = tuple((float(x), float(y)) for x, y in self.polygon)
        if len(pts) < 3:
            raise ConfigError(
                f"obstacle_zones[{self.name!r}].polygon = {list(self.polygon)!r}: "
                "expected at least three vertices"
            )
        poly = Polygon(pts)
        if not poly.is_valid or poly.area <= 0:
            raise ConfigError(
                f"obstacle_zones[{self.name!r}].polygon = {list(pts)!r}: "
                "expected a simple polygon with positive area"
            )
        object.__setattr__(self, "polygon", pts)

    def to_polygon(self) -> Polygon:
        """The zone as a shapely polygon."""
        return Polygon(self.polygon)


@dataclass(frozen=True)
class CorridorLotParams:
    """A parametric lot: one row of perpendicular slots along a straight corridor.

    The target slot is centred on y = 0; its back line lies ``rear_overhang`` behind
    the goal rear axle (the parked ego's rear bumper touches it, as in Table I:
    slot x in [-l_r, l_sl - l_r]).

    Parameters
    ----------
    corridor_width : float
        ``l_cw`` [m]: from the slot row's front line to the far wall.
    corridor_length : float
        ``l_cl`` [m]: the corridor spans y in [-l_cl/2, l_cl/2]; its ends bound the
        workspace.
    slot_length, slot_width : float
        ``l_sl``, ``l_sw`` [m].
    neighbours : {"occupied", "empty"}
        Whether every other slot of the row holds a parked vehicle.
    parked_length, parked_width : float or None
        Size of the parked vehicles; None = the ego's size.
    parked_setback : float
        Distance of a parked vehicle's rear bumper ahead of its slot's back line [m]
        (0 = parked at the back of its slot, as in the paper's scenarios).
    curb_gap : float
        Distance from the slot back line to the curb (wall) behind the slot row [m].
        The default 0.6 m keeps the curb behind the rear of every circle cover
        (two circles overhang the bumper by 0.355 m, four by 0.548 m).
    far_wall : bool
        A wall closes the far side of the corridor (x = l_sl - l_r + l_cw).
    obstacle_zones : tuple of ObstacleZone
        Extra restricted polygons.
    """

    corridor_width: float = 7.0
    corridor_length: float = 12.0
    slot_length: float = 5.5
    slot_width: float = 2.9
    neighbours: str = "occupied"
    parked_length: float | None = None
    parked_width: float | None = None
    parked_setback: float = 0.0
    curb_gap: float = 0.6
    far_wall: bool = True
    obstacle_zones: tuple[ObstacleZone, ...] = ()

    def __post_init__(self) -> None:
        o = "lot"
        for name in ("corridor_width", "corridor_length", "slot_length", "slot_width"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        for name in ("parked_length", "parked_width"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        object.__setattr__(
            self,
            "parked_setback",
            check_positive(o, "parked_setback", self.parked_setback, allow_zero=True),
        )
        object.__setattr__(
            self, "curb_gap", check_positive(o, "curb_gap", self.curb_gap, allow_zero=True)
        )
        check_in(o, "neighbours", self.neighbours, ("occupied", "empty"))
        object.__setattr__(self, "obstacle_zones", tuple(self.obstacle_zones))


@dataclass(frozen=True, eq=False)
class DistanceField:
    """A conservative Euclidean distance field to the restricted areas.

    ``values[i, j]`` is a lower bound of the distance from any point of cell ``(i, j)``
    (centre ``(x0 + i res, y0 + j res)``) to the nearest restricted area or the outside
    of the workspace; 0 inside obstacles and outside the grid.
    """

    x0: float
    y0: float
    resolution: float
    values: NDArray[np.float64]

    def query(self, xs: ArrayLike, ys: ArrayLike) -> NDArray[np.float64]:
        """Lower bound of the clearance at points (vectorised)."""
        x = np.asarray(xs, dtype=float)
        y = np.asarray(ys, dtype=float)
        from reachpark.distance_field import df_query

        return df_query(
            self.values, self.x0, self.y0, self.resolution, x.ravel(), y.ravel()
        ).reshape(x.shape)


@dataclass(frozen=True, eq=False)
class Lot:
    """Restricted areas and workspace of a parking lot, with collision queries.

    Build one with :meth:`corridor` (the paper's parametric lot) or directly from
    polygons.

    Parameters
    ----------
    restricted_areas : tuple of shapely Polygon
        Everything the vehicle must not touch, in the parking frame.
    workspace : shapely Polygon
        The area the vehicle may use; its outside is restricted too.
    zone_names : tuple of str
        Label of each restricted area (``"parked"``, ``"curb"``, ``"wall"``, or an
        obstacle zone's name) for figures.
    slot : shapely Polygon
        The target slot outline (for figures and grid bounds).
    corridor : shapely Polygon or None
        The corridor outline, where there is one.
    params : CorridorLotParams or None
        The parameters of a corridor lot (they fix the paper's grid bounds).
    grid_region : (x_lo, y_lo, x_hi, y_hi) or None
        Default reachable-set grid bounds of a lot without corridor parameters
        (derived from the free space in front of the slot, see
        :func:`derive_grid_region`).
    """

    restricted_areas: tuple[Polygon, ...]
    workspace: Polygon
    zone_names: tuple[str, ...] = ()
    slot: Polygon | None = None
    corridor: Polygon | None = None
    params: CorridorLotParams | None = None
    grid_region: tuple[float, float, float, float] | None = None
    _cache: dict[Any, Any] = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------ construction
    @classmethod
    def corridor_lot(cls, params: CorridorLotParams, vehicle: VehicleParams) -> Lot:
        """The paper's parametric lot (Table I geometry) for a given ego vehicle."""
        x_back = -vehicle.rear_overhang
        x_front = x_back + params.slot_length
        x_wall = x_front + params.corridor_width
        half = params.corridor_length / 2
        w_slot = params.slot_width
        if w_slot <= vehicle.width:
            raise ConfigError(
                f"lot.slot_width = {w_slot!r}: expected more than the vehicle width "
                f"{vehicle.width!r}"
            )
        if params.slot_length <= vehicle.length:
            raise ConfigError(
                f"lot.slot_length = {params.slot_length!r}: expected more than the vehicle "
                f"length {vehicle.length!r}"
            )
        x_min = x_back - params.curb_gap
        workspace = box(x_min, -half, x_wall, half)
        areas: list[Polygon] = []
        names: list[str] = []
        thick = 1.0
        # Curb behind the slot row, walls at the corridor ends and (optionally) far side.
        areas.append(box(x_min - thick, -half - thick, x_min, half + thick))
        names.append("curb")
        areas.append(box(x_min - thick, half, x_wall + thick, half + thick))
        names.append("wall")
        areas.append(box(x_min - thick, -half - thick, x_wall + thick, -half))
        names.append("wall")
        if params.far_wall:
            areas.append(box(x_wall, -half - thick, x_wall + thick, half + thick))
            names.append("wall")
        if params.neighbours == "occupied":
            pl = params.parked_length or vehicle.length
            pw = params.parked_width or vehicle.width
            if pl > params.slot_length or pw >= w_slot:
                raise ConfigError(
                    f"lot.parked_length/parked_width = {pl!r}/{pw!r}: the parked vehicles must "
                    f"fit their slots ({params.slot_length!r} x {w_slot!r})"
                )
            k_max = int(math.ceil(half / w_slot)) + 1
            for k in range(-k_max, k_max + 1):
                if k == 0:
                    continue
                yc = k * w_slot
                car = box(
                    x_back + params.parked_setback,
                    yc - pw / 2,
                    x_back + params.parked_setback + pl,
                    yc + pw / 2,
                )
                car = car.intersection(workspace)
                if car.area > 1e-9:
                    areas.append(car)
                    names.append("parked")
        for zone in params.obstacle_zones:
            areas.append(zone.to_polygon())
            names.append(zone.name)
        slot = box(x_back, -w_slot / 2, x_front, w_slot / 2)
        corridor = box(x_front, -half, x_wall, half)
        return cls(tuple(areas), workspace, tuple(names), slot, corridor, params)

    # ---------------------------------------------------------------- geometry
    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the workspace."""
        return tuple(float(v) for v in self.workspace.bounds)  # type: ignore[return-value]

    @cached_property
    def obstacles(self) -> shapely.Geometry:
        """Union of the restricted areas (prepared for fast queries)."""
        u = shapely.union_all(self.restricted_areas) if self.restricted_areas else Polygon()
        shapely.prepare(u)
        return u

    @cached_property
    def _workspace_prepared(self) -> Polygon:
        w = Polygon(self.workspace.exterior.coords, [i.coords for i in self.workspace.interiors])
        shapely.prepare(w)
        return w

    def cached(self, key: Any, build: Callable[[], Any]) -> Any:
        """``build()`` computed once per ``key`` for this lot (derived collision tables)."""
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    @cached_property
    def obstacle_triangles(self) -> NDArray[np.float64]:
        """The restricted areas and the outside of the workspace (within 50 m) as
        triangles, rows ``(x0, y0, x1, y1, x2, y2)`` (constrained Delaunay)."""
        xmin, ymin, xmax, ymax = self.bounds
        outside = box(xmin - 50, ymin - 50, xmax + 50, ymax + 50).difference(self.workspace)
        tris = [
            np.asarray(t.exterior.coords)[:3].ravel()
            for g in (*self.restricted_areas, outside)
            for t in shapely.get_parts(shapely.constrained_delaunay_triangles(g))
        ]
        return np.ascontiguousarray(np.asarray(tris, dtype=float).reshape(-1, 6))

    # -------------------------------------------------------------- queries
    def distance_field(self, resolution: float = 0.025, margin: float = 0.5) -> DistanceField:
        """A conservative distance field of the lot (cached per resolution).

        Cells whose square may touch an obstacle are marked occupied; the Euclidean
        distance transform between cell centres, minus ``resolution * sqrt(2)``, is then
        a lower bound of the true clearance of every point in the cell.
        """
        resolution = check_positive("distance_field", "resolution", resolution)
        key = ("distance_field", round(resolution, 9))
        if key in self._cache:
            return self._cache[key]
        xmin, ymin, xmax, ymax = self.bounds
        x0, y0 = xmin - margin, ymin - margin
        nx = int(math.ceil((xmax - xmin + 2 * margin) / resolution)) + 1
        ny = int(math.ceil((ymax - ymin + 2 * margin) / resolution)) + 1
        gx = x0 + resolution * np.arange(nx)
        gy = y0 + resolution * np.arange(ny)
        X, Y = np.meshgrid(gx, gy, indexing="ij")
        h = resolution / math.sqrt(2.0)
        occ = ~shapely.contains_xy(self.workspace.buffer(-h, join_style="mitre"), X, Y)
        if self.restricted_areas:
            grown = shapely.union_all(
                [a.buffer(h, join_style="mitre") for a in self.restricted_areas]
            )
            mark_intersecting(occ, grown, gx, gy)
        dist = ndimage.distance_transform_edt(~occ) * resolution
        lb = np.maximum(dist - resolution * math.sqrt(2.0), 0.0)
        lb[occ] = 0.0
        df = DistanceField(float(x0), float(y0), float(resolution), np.ascontiguousarray(lb))
        self._cache[key] = df
        return df

    def keep_distance_field(self, df: DistanceField) -> None:
        """Use ``df`` as this lot's distance field at its resolution (one derived from
        another lot's, e.g. :func:`reachpark.planning.reachable_update.
        distance_field_with_areas`), unless the lot has one there already."""
        self._cache.setdefault(("distance_field", round(df.resolution, 9)), df)

    def clearance(self, xs: ArrayLike, ys: ArrayLike) -> NDArray[np.float64]:
        """Exact Euclidean distance of points to the restricted areas or workspace edge
        (0 inside them)."""
        x = np.asarray(xs, dtype=float)
        y = np.asarray(ys, dtype=float)
        pts = shapely.points(x, y)
        d_obs = shapely.distance(pts, self.obstacles) if self.restricted_areas else np.inf
        d_ws = shapely.distance(pts, self.workspace.exterior)
        inside = shapely.contains_xy(self._workspace_prepared, x, y)
        return np.where(inside, np.minimum(d_obs, d_ws), 0.0)

    def circles_free(
        self, poses: ArrayLike, body: BodyCircles, resolution: float = 0.025
    ) -> NDArray[np.bool_]:
        """The paper's free-space test: every circle centre has clearance >= radius.

        Conservative (uses the distance field's lower bound). Returns a bool per pose.
        """
        c = body.centres(poses)
        d = self.distance_field(resolution).query(c[..., 0], c[..., 1])
        return np.all(d >= body.radius, axis=-1)

    def footprint_free(
        self, poses: ArrayLike, vehicle: VehicleParams, margin: float = 0.0
    ) -> NDArray[np.bool_]:
        """Exact test of the rectangular footprint, grown by ``margin`` [m] on every
        side, against the restricted areas and the workspace boundary (touching counts
        as collision). A bool per pose (shapely; the reference of the fast checks in
        :mod:`reachpark.planning.collision`)."""
        corners = footprint(_grown(vehicle, margin), poses)
        polys = shapely.polygons(corners)
        inside = shapely.within(polys, self._workspace_prepared)
        if not self.restricted_areas:
            return inside
        hit = shapely.intersects(polys, self.obstacles)
        return inside & ~hit

    def footprint_clearance(
        self, poses: ArrayLike, vehicle: VehicleParams, margin: float = 0.0
    ) -> NDArray[np.float64]:
        """Exact distance of each footprint (grown by ``margin``) to the nearest
        restricted area or the workspace boundary (0 if hit)."""
        polys = shapely.polygons(footprint(_grown(vehicle, margin), poses))
        d = shapely.distance(polys, self.obstacles) if self.restricted_areas else np.inf
        d_ws = shapely.distance(polys, self.workspace.exterior)
        ok = self.footprint_free(poses, vehicle, margin)
        return np.where(ok, np.minimum(d, d_ws), 0.0)

    def contains_pose(self, pose: ArrayLike) -> bool:
        """Whether the rear-axle point of ``pose`` lies inside the workspace."""
        p = np.asarray(pose, dtype=float)
        return bool(shapely.contains_xy(self._workspace_prepared, p[0], p[1]))

    def to_dict(self) -> dict[str, object]:
        """Geometry as JSON-ready lists (parking frame)."""

        def coords(p: Polygon) -> list[list[float]]:
            return [[float(x), float(y)] for x, y in p.exterior.coords[:-1]]

        return {
            "restricted_areas": [coords(a) for a in self.restricted_areas],
            "restricted_area_names": list(self.zone_names),
            "workspace": coords(self.workspace),
            "slot": coords(self.slot) if self.slot is not None else None,
            "corridor": coords(self.corridor) if self.corridor is not None else None,
        }


def mark_intersecting(
    occ: NDArray[np.bool_], area: shapely.Geometry, gx: NDArray[np.float64], gy: NDArray[np.float64]
) -> None:
    """Set ``occ[i, j]`` where the point ``(gx[i], gy[j])`` intersects ``area``
    (interior or boundary), in place.

    Only the points within the bounding box of each part of ``area`` are tested: no
    point outside a part's box touches it, so ``occ`` ends as
    ``occ | shapely.intersects_xy(area, X, Y)`` over the whole grid would make it, at
    the cost of the boxes. ``gx`` and ``gy`` are increasing.

    Examples
    --------
    >>> occ = np.zeros((5, 5), dtype=bool)
    >>> mark_intersecting(occ, box(1.0, 1.0, 2.0, 3.0), np.arange(5.0), np.arange(5.0))
    >>> [(int(i), int(j)) for i, j in np.argwhere(occ)]
    [(1, 1), (1, 2), (1, 3), (2, 1), (2, 2), (2, 3)]
    """
    for part in shapely.get_parts(area):
        x0, y0, x1, y1 = part.bounds
        i0, i1 = np.searchsorted(gx, x0, "left"), np.searchsorted(gx, x1, "right")
        j0, j1 = np.searchsorted(gy, y0, "left"), np.searchsorted(gy, y1, "right")
        if i0 < i1 and j0 < j1:
            X, Y = np.meshgrid(gx[i0:i1], gy[j0:j1], indexing="ij")
            occ[i0:i1, j0:j1] |= shapely.intersects_xy(part, X, Y)


def _grown(vehicle: VehicleParams, margin: float) -> VehicleParams:
    """The vehicle with its body rectangle grown by ``margin`` on every side."""
    margin = check_positive("footprint", "margin", margin, allow_zero=True)
    if margin == 0.0:
        return vehicle
    from dataclasses import replace

    return replace(
        vehicle,
        length=vehicle.length + 2 * margin,
        width=vehicle.width + 2 * margin,
        rear_overhang=vehicle.rear_overhang + margin,
    )


# ------------------------------------------------------------ grid region
def blocked_geometry(lot: Lot, reach: float = 20.0) -> shapely.Geometry:
    """Restricted areas plus the outside of the workspace (parking frame)."""
    xmin, ymin, xmax, ymax = lot.bounds
    outside = box(xmin - reach, ymin - reach, xmax + reach, ymax + reach).difference(lot.workspace)
    parts = [*lot.restricted_areas, outside]
    return shapely.union_all(parts)


def slot_mouth_x(blocked: shapely.Geometry, vehicle: VehicleParams) -> float:
    """Slot mouth without an outline: the front end of the side obstacles next to the
    goal footprint, at least the goal's front bumper."""
    lr, L, hw = vehicle.rear_overhang, vehicle.length, vehicle.width / 2
    xf = L - lr
    best = xf
    for y0, y1 in ((hw, hw + 1.5), (-hw - 1.5, -hw)):
        hit = box(-lr, y0, xf + 1.5, y1).intersection(blocked)
        if not hit.is_empty and hit.area > 1e-9:
            best = max(best, float(hit.bounds[2]))
    return best


def derive_grid_region(
    lot: Lot,
    vehicle: VehicleParams,
    *,
    mouth_x: float | None = None,
    depth: float = 8.0,
    half_length: float = 7.0,
) -> tuple[float, float, float, float]:
    """Reachable-set grid bounds of a lot without corridor parameters (parking frame).

    The rule generalises the paper's bounds: take the free space (workspace minus
    restricted areas) inside the window ``x in [mouth_x, mouth_x + depth]``,
    ``|y| <= half_length`` in front of the slot mouth; keep its connected part in front
    of the mouth; with its bounding box ``(bx0, by0, bx1, by1)`` the grid spans
    ``x in [mouth_x + l_vl/2, bx1 - l_vl/2]`` and ``y in [by0, by1]``. For the corridor
    lot this is exactly the paper's ``[(l_sl - l_r) + l_vl/2, (l_sl - l_r) + l_cw -
    l_vl/2] x [-l_cl/2, l_cl/2]``. When the free space is shallower than one vehicle
    length the x range collapses to its lower end (S_cfr is then empty, and the plan
    says why).

    Parameters
    ----------
    lot : Lot
    vehicle : VehicleParams
    mouth_x : float, optional
        x of the slot mouth; default the slot outline's largest x, else the front end
        of the obstacles beside the goal footprint (at least its front bumper).
    depth, half_length : float
        The window [m].

    Returns
    -------
    (x_lo, y_lo, x_hi, y_hi)
    """
    blocked = blocked_geometry(lot)
    if mouth_x is None:
        mouth_x = (
            float(lot.slot.bounds[2]) if lot.slot is not None else slot_mouth_x(blocked, vehicle)
        )
    window = box(mouth_x, -half_length, mouth_x + depth, half_length)
    free = window.difference(blocked)
    L = vehicle.length
    probe = shapely.Point(mouth_x + 1e-3, 0.0)
    parts = [p for p in shapely.get_parts(free) if p.area > 1e-9]
    if not parts:
        return (mouth_x + L / 2, 0.0, mouth_x + L / 2, 0.0)
    part = min(parts, key=lambda p: p.distance(probe))
    _, by0, bx1, by1 = part.bounds
    x_lo = mouth_x + L / 2
    x_hi = max(x_lo, bx1 - L / 2)
    if bx1 - L / 2 < x_lo:
        logger.info(
            "free space in front of the slot is %.2f m deep, less than one vehicle length "
            "(%.2f m): the reachable-set grid collapses to x = %.3f",
            bx1 - mouth_x,
            L,
            x_lo,
        )
    return (float(x_lo), float(by0), float(x_hi), float(by1))


def footprint_distance(
    vehicle: VehicleParams,
    poses: NDArray[np.float64],
    objects: Sequence[NDArray[np.float64]],
) -> NDArray[np.float64]:
    """Distance [m] of the exact footprint at each pose to the nearest object (0 where
    they touch or overlap; ``inf`` without objects).

    Examples
    --------
    >>> v = VehicleParams()
    >>> box = np.array([[6.0, -0.5], [7.0, -0.5], [7.0, 0.5], [6.0, 0.5]])
    >>> d = footprint_distance(v, np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]]), [box])
    >>> round(float(d[0]), 3), float(d[1])
    (2.52, 0.0)
    """
    p = np.atleast_2d(np.asarray(poses, dtype=float))
    if not len(objects) or not len(p):
        return np.full(len(p), np.inf)
    cars = shapely.polygons(footprint(vehicle, p))
    obs = shapely.union_all(shapely.polygons([np.asarray(o, dtype=float) for o in objects]))
    return np.asarray(shapely.distance(cars, obs), dtype=float)
