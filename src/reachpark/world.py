"""World-frame lots: a target slot anywhere, obstacles as polygons, exact transforms.

A *world lot* (``[lot] type = "world"`` in a scenario file) describes a parking lot
in any planar frame the user works in (a map, a benchmark case):

* the target slot by its **goal pose** (rear-axle centre and heading of the parked
  vehicle, ``goal = {x, y, psi_deg}``) or by its **four corners**
  (``slot_corners = [[x, y], ...]``, see :func:`goal_from_slot_corners` for the rule);
* the obstacles as any number of polygons (``[[lot.obstacles]] polygon = [...]``);
* an optional workspace boundary polygon (``boundary = [[x, y], ...]``).

Internally every computation runs in the slot's *parking frame* (see DESIGN: origin
at the goal rear axle, x out of the slot, the goal is ``(0, 0, 0)``); the
:class:`FrameTransform` of a scenario maps every pose, path and polygon between the two
frames exactly (a rigid transform; round trips agree to rounding, ~1e-15 relative).

Slot classification (:func:`classify_slot`) tells a reverse perpendicular slot (what
the reachable-set method plans) from a forward-in perpendicular or a parallel one,
with probes of the free space around the goal footprint.

Example scenario file (every length in metres, the start in the lot's frame)::

    [lot]
    type = "world"
    # back edge first (the end the car backs towards), then the mouth
    slot_corners = [[10.0, 20.0], [12.9, 20.0], [12.9, 25.5], [10.0, 25.5]]
    boundary = [[-2.0, 14.0], [25.0, 14.0], [25.0, 33.5], [-2.0, 33.5]]

    [[lot.obstacles]]
    name = "parked"
    polygon = [[13.3, 20.0], [15.2, 20.0], [15.2, 24.3], [13.3, 24.3]]

    [[lot.obstacles]]
    name = "pillar"
    polygon = [[17.0, 30.0], [17.6, 30.0], [17.6, 30.6], [17.0, 30.6]]

    [start]
    x = 4.0
    y = 28.5
    psi_deg = 0.0

Reachable-set grid of a world lot: ``planner.reachable.x_range`` / ``y_range`` (parking
frame) when given, else derived from the free space in front of the slot mouth
(:func:`reachpark.lot.derive_grid_region`). Every planner parameter keeps its parking-frame meaning:
``planner.selection.psi_pref_deg`` = +45 suits a start driving towards +y of the
parking frame (to the left when looking out of the slot), -45 one driving towards -y.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon, box

from reachpark import limits
from reachpark._validate import check_finite, check_positive, fail
from reachpark.errors import ConfigError
from reachpark.geometry import SE2, wrap_angle
from reachpark.lot import Lot, blocked_geometry, derive_grid_region, slot_mouth_x
from reachpark.path import Path
from reachpark.vehicle import VehicleParams, footprint

__all__ = [
    "FrameTransform",
    "SlotClass",
    "WorldGoal",
    "WorldLotParams",
    "WorldObstacle",
    "build_world_lot",
    "classify_slot",
    "goal_from_slot_corners",
]


# ------------------------------------------------------------------ transforms
class FrameTransform:
    """The rigid transform from the parking frame to the world frame.

    ``to_world`` maps parking-frame coordinates into the world frame; ``to_parking``
    is its exact inverse. Headings of single poses are wrapped to ``[-pi, pi)``; the
    headings of a path are shifted without wrapping (a path stays continuous).

    Parameters
    ----------
    x, y, psi : float
        The goal pose (rear-axle centre, heading [rad]) in the world frame, i.e. the
        parking frame's origin and x axis.
    """

    __slots__ = ("_inv", "_se2")

    def __init__(self, x: float, y: float, psi: float) -> None:
        for name, v in (("x", x), ("y", y), ("psi", psi)):
            check_finite("FrameTransform", name, v)
        self._se2 = SE2(float(x), float(y), float(psi))
        self._inv = self._se2.inverse()

    @classmethod
    def identity(cls) -> FrameTransform:
        """The identity (a lot given in the parking frame)."""
        return cls(0.0, 0.0, 0.0)

    @property
    def se2(self) -> SE2:
        """Parking -> world as :class:`reachpark.geometry.SE2`."""
        return self._se2

    @property
    def goal(self) -> NDArray[np.float64]:
        """The goal pose in the world frame ``(x, y, psi)``."""
        return np.array([self._se2.tx, self._se2.ty, float(wrap_angle(self._se2.theta))])

    @property
    def is_identity(self) -> bool:
        """Whether both frames coincide."""
        return self._se2.tx == 0.0 and self._se2.ty == 0.0 and self._se2.theta == 0.0

    # points -------------------------------------------------------------
    def points_to_world(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Points ``(..., 2)`` from the parking frame to the world frame."""
        return self._se2.apply(xy)

    def points_to_parking(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Points ``(..., 2)`` from the world frame to the parking frame."""
        # Subtract first, then rotate: exact for large world coordinates.
        p = np.asarray(xy, dtype=float)
        dx, dy = p[..., 0] - self._se2.tx, p[..., 1] - self._se2.ty
        c, s = self._se2.c, self._se2.s
        return np.stack([c * dx + s * dy, -s * dx + c * dy], -1)

    # poses --------------------------------------------------------------
    def poses_to_world(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Poses ``(..., 3)`` to the world frame (heading wrapped)."""
        p = np.asarray(poses, dtype=float)
        psi = np.asarray(wrap_angle(p[..., 2] + self._se2.theta))
        return np.concatenate([self.points_to_world(p[..., :2]), psi[..., None]], -1)

    def poses_to_parking(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Poses ``(..., 3)`` to the parking frame (heading wrapped)."""
        p = np.asarray(poses, dtype=float)
        psi = np.asarray(wrap_angle(p[..., 2] - self._se2.theta))
        return np.concatenate([self.points_to_parking(p[..., :2]), psi[..., None]], -1)

    # paths and polygons -------------------------------------------------
    def path_to_world(self, path: Path) -> Path:
        """A :class:`~reachpark.path.Path` in the world frame (arc length, curvature
        and direction unchanged; headings shifted, not wrapped)."""
        xy = self.points_to_world(np.column_stack([path.x, path.y]))
        return Path(
            path.s, xy[:, 0], xy[:, 1], path.psi + self._se2.theta, path.kappa, path.direction
        )

    def path_to_parking(self, path: Path) -> Path:
        """Inverse of :meth:`path_to_world`."""
        xy = self.points_to_parking(np.column_stack([path.x, path.y]))
        return Path(
            path.s, xy[:, 0], xy[:, 1], path.psi - self._se2.theta, path.kappa, path.direction
        )

    def polygon_to_world(self, poly: Polygon) -> Polygon:
        """A shapely polygon (with holes) in the world frame."""
        return _map_polygon(poly, self.points_to_world)

    def polygon_to_parking(self, poly: Polygon) -> Polygon:
        """A shapely polygon (with holes) in the parking frame."""
        return _map_polygon(poly, self.points_to_parking)

    def lot_to_world(self, lot: Lot) -> Lot:
        """The lot's polygons in the world frame (for outputs and figures only: the
        planners work in the parking frame)."""
        return _map_lot(lot, self.polygon_to_world)

    def lot_to_parking(self, lot: Lot) -> Lot:
        """Inverse of :meth:`lot_to_world`."""
        return _map_lot(lot, self.polygon_to_parking)

    def __repr__(self) -> str:
        g = [float(v) for v in self.goal]
        return f"FrameTransform(x={g[0]!r}, y={g[1]!r}, psi={g[2]!r})"


def _map_polygon(poly: Polygon, fn: Callable[[ArrayLike], NDArray[np.float64]]) -> Polygon:
    shell = fn(np.asarray(poly.exterior.coords)[:, :2])
    holes = [fn(np.asarray(r.coords)[:, :2]) for r in poly.interiors]
    return Polygon(shell, holes)


def _map_lot(lot: Lot, fn: Callable[[Polygon], Polygon]) -> Lot:
    return Lot(
        tuple(fn(a) for a in lot.restricted_areas),
        fn(lot.workspace),
        lot.zone_names,
        fn(lot.slot) if lot.slot is not None else None,
        fn(lot.corridor) if lot.corridor is not None else None,
        lot.params,
        None,
    )


# ------------------------------------------------------------------ schema
def _points(owner: str, name: str, pts: Any, minimum: int) -> tuple[tuple[float, float], ...]:
    try:
        out = tuple((float(p[0]), float(p[1])) for p in pts)
        bad = any(len(p) != 2 for p in pts)
    except (TypeError, ValueError, IndexError):
        out, bad = (), True
    if bad or len(out) < minimum or not all(math.isfinite(v) for p in out for v in p):
        raise fail(owner, name, repr(pts), f"at least {minimum} finite [x, y] vertices")
    return out


def _valid_polygon(owner: str, name: str, pts: tuple[tuple[float, float], ...]) -> Polygon:
    poly = Polygon(pts)
    if not poly.is_valid or poly.area <= 0:
        raise fail(
            owner,
            name,
            repr([list(p) for p in pts]),
            "a simple polygon with positive area (vertices in order, no self-intersection)",
        )
    return poly


@dataclass(frozen=True)
class WorldGoal:
    """The goal pose of the rear-axle centre in the world frame; ``psi_deg`` [deg]."""

    x: float = 0.0
    y: float = 0.0
    psi_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "psi_deg"):
            object.__setattr__(self, name, check_finite("lot.goal", name, getattr(self, name)))

    @property
    def pose(self) -> NDArray[np.float64]:
        """``(x, y, psi)`` with psi in radians (wrapped)."""
        return np.array([self.x, self.y, wrap_angle(math.radians(self.psi_deg))])


@dataclass(frozen=True)
class WorldObstacle:
    """A restricted polygon in the world frame.

    Parameters
    ----------
    name : str
        Label for figures (``"parked"`` and ``"wall"`` get the styles of parked
        vehicles and walls; any other name is drawn as an obstacle zone).
    polygon : tuple of (x, y)
        A simple polygon, at least three vertices.
    """

    name: str = "obstacle"
    polygon: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        owner = f"obstacle {self.name!r}"
        pts = _points(owner, "polygon", self.polygon, 3)
        _valid_polygon(owner, "polygon", pts)
        object.__setattr__(self, "polygon", pts)


@dataclass(frozen=True)
class WorldLotParams:
    """A lot given in a world frame (``[lot] type = "world"``).

    Parameters
    ----------
    type : str
        Always ``"world"`` (the scenario schema's discriminator).
    goal : WorldGoal or None
        Goal pose of the rear-axle centre. Either ``goal`` or ``slot_corners`` is
        required; with both, ``goal`` is the goal and the corners the slot outline.
    slot_corners : tuple of four (x, y) or None
        The slot's corners in order around it, **the first two on the back edge**
        (the end the vehicle backs towards), the last two on the mouth (aisle side).
        The goal follows the rule of :func:`goal_from_slot_corners`.
    goal_margin : float
        Distance of the rear bumper ahead of the slot's back edge at the goal [m]
        (slot corners only). Default 0.3 m; a slot shorter than the vehicle length plus
        twice the margin centres the vehicle instead.
    obstacles : tuple of WorldObstacle
        Restricted polygons (parked vehicles, pillars, walls, curbs).
    boundary : tuple of (x, y) or None
        The workspace (a simple polygon); None = the bounding box of the obstacles,
        the goal footprint and the grid window, grown by ``workspace_margin``.
    workspace_margin : float
        Growth of the default workspace [m]. Default 3.0.
    grid_depth, grid_half_length : float
        The window in front of the slot mouth from which the reachable-set grid is
        derived (see :func:`reachpark.lot.derive_grid_region`) [m]: its depth along
        the slot axis and its half-length along the aisle. Defaults 8.0 and 7.0.
    origin : (float, float)
        All coordinates of this table are relative to ``origin`` (world = origin +
        table coordinates). Used to re-centre cases with very large coordinates;
        world-frame outputs add it back. Default (0, 0).
    """

    type: str = "world"
    goal: WorldGoal | None = None
    slot_corners: tuple[tuple[float, float], ...] | None = None
    goal_margin: float = 0.3
    obstacles: tuple[WorldObstacle, ...] = ()
    boundary: tuple[tuple[float, float], ...] | None = None
    workspace_margin: float = 3.0
    grid_depth: float = 8.0
    grid_half_length: float = 7.0
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        o = "lot"
        if self.type != "world":
            raise fail(o, "type", repr(self.type), "'world'")
        if self.goal is None and self.slot_corners is None:
            raise ConfigError(
                param="goal",
                owner=o,
                detail=": missing; a world lot needs its goal pose (goal = {x, y, psi_deg}) "
                "or its slot_corners",
            )
        if self.slot_corners is not None:
            pts = _points(o, "slot_corners", self.slot_corners, 4)
            if len(pts) != 4:
                raise fail(o, "slot_corners", repr([list(p) for p in pts]), "exactly four corners")
            poly = _valid_polygon(o, "slot_corners", pts)
            if not poly.equals(poly.convex_hull):
                raise fail(
                    o, "slot_corners", repr([list(p) for p in pts]), "a convex quadrilateral"
                )
            object.__setattr__(self, "slot_corners", pts)
        if self.boundary is not None:
            pts = _points(o, "boundary", self.boundary, 3)
            _valid_polygon(o, "boundary", pts)
            object.__setattr__(self, "boundary", pts)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(
            self, "goal_margin", check_positive(o, "goal_margin", self.goal_margin, allow_zero=True)
        )
        for name in ("workspace_margin", "grid_depth", "grid_half_length"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        org = tuple(self.origin)
        if len(org) != 2:
            raise fail(o, "origin", repr(self.origin), "[x, y]")
        ox, oy = check_finite(o, "origin[0]", org[0]), check_finite(o, "origin[1]", org[1])
        object.__setattr__(self, "origin", (ox, oy))
        self._check_far()

    def _check_far(self) -> None:
        """Every world coordinate (origin + table coordinates) keeps centimetres."""
        table = [p for ob in self.obstacles for p in ob.polygon]
        table += list(self.slot_corners or ()) + list(self.boundary or ())
        if self.goal is not None:
            table.append((self.goal.x, self.goal.y))
        reach = max((abs(v) for p in table for v in p), default=0.0)
        limits.check_world_coordinates(
            [abs(self.origin[0]) + reach, abs(self.origin[1]) + reach],
            f"lot.origin = {list(self.origin)!r} and the lot's coordinates",
        )

    def goal_pose(self, vehicle: VehicleParams) -> NDArray[np.float64]:
        """The goal pose in this table's coordinates (without ``origin``)."""
        if self.goal is not None:
            return self.goal.pose
        assert self.slot_corners is not None
        return goal_from_slot_corners(self.slot_corners, vehicle, self.goal_margin)

    def table_transform(self, vehicle: VehicleParams) -> FrameTransform:
        """Parking frame -> this table's coordinates (without ``origin``)."""
        g = self.goal_pose(vehicle)
        return FrameTransform(g[0], g[1], g[2])

    def transform(self, vehicle: VehicleParams) -> FrameTransform:
        """Parking frame -> world frame (``origin`` included)."""
        g = self.goal_pose(vehicle)
        return FrameTransform(g[0] + self.origin[0], g[1] + self.origin[1], g[2])


def goal_from_slot_corners(
    corners: ArrayLike, vehicle: VehicleParams, margin: float = 0.3
) -> NDArray[np.float64]:
    """The goal pose of a slot given by its four corners.

    Rule: corners in order around the slot, the first two on the **back edge**. The
    slot axis runs from the midpoint of the back edge to the midpoint of the mouth
    edge (corners 3 and 4); the goal heading points along it, out of the slot (the
    vehicle backs in). The rear-axle centre lies on the axis, ``rear_overhang +
    margin`` ahead of the back edge's midpoint, so the rear bumper stands ``margin``
    ahead of the back edge; if the slot is shorter than ``length + 2 margin`` the
    vehicle is centred along the axis instead. Laterally the vehicle is centred.

    Raises
    ------
    ConfigError
        If the slot is narrower than the vehicle or shorter than it.

    Examples
    --------
    >>> from reachpark.vehicle import VehicleParams
    >>> g = goal_from_slot_corners([[0, 0], [2.9, 0], [2.9, 5.5], [0, 5.5]], VehicleParams())
    >>> [round(float(v), 4) for v in g]
    [1.45, 1.145, 1.5708]
    """
    c = np.asarray(corners, dtype=float)
    if c.shape != (4, 2):
        raise ConfigError(f"lot.slot_corners = {c.tolist()!r}: expected four [x, y] corners")
    back = 0.5 * (c[0] + c[1])
    mouth = 0.5 * (c[2] + c[3])
    axis = mouth - back
    length = float(np.hypot(*axis))
    width = float(min(np.hypot(*(c[1] - c[0])), np.hypot(*(c[3] - c[2]))))
    if width <= vehicle.width:
        raise ConfigError(
            f"lot.slot_corners: slot width {width:.3f} m: expected more than the vehicle "
            f"width {vehicle.width!r} m"
        )
    if length <= vehicle.length:
        raise ConfigError(
            f"lot.slot_corners: slot length {length:.3f} m: expected more than the vehicle "
            f"length {vehicle.length!r} m"
        )
    u = axis / length
    m = min(float(margin), 0.5 * (length - vehicle.length))
    p = back + (vehicle.rear_overhang + m) * u
    return np.array([p[0], p[1], float(np.arctan2(u[1], u[0]))])


# ------------------------------------------------------------------ the lot
def _side_probes(
    blocked: shapely.Geometry, vehicle: VehicleParams, side_depth: float, end_depth: float
) -> dict[str, float]:
    """Free distances around the goal footprint (parking frame) to ``blocked``."""
    lr, L, hw = vehicle.rear_overhang, vehicle.length, vehicle.width / 2
    xr, xf = -lr, L - lr
    out: dict[str, float] = {}
    for key, strip, coord in (
        ("left", box(xr, hw, xf, hw + side_depth), 1),
        ("right", box(xr, -hw - side_depth, xf, -hw), 3),
        ("front", box(xf, -hw, xf + end_depth, hw), 0),
        ("rear", box(xr - end_depth, -hw, xr, hw), 2),
    ):
        hit = strip.intersection(blocked)
        if hit.is_empty or hit.area <= 1e-9:
            out[key] = math.inf
            out[key + "_overlap"] = 0.0
            continue
        b = hit.bounds
        near = {1: b[1] - hw, 3: -hw - b[3], 0: b[0] - xf, 2: xr - b[2]}[coord]
        out[key] = max(0.0, float(near))
        # Length of the body side the obstacle runs along (sides only).
        out[key + "_overlap"] = float(b[2] - b[0]) if coord in (1, 3) else float(b[3] - b[1])
    return out


def build_world_lot(params: WorldLotParams, vehicle: VehicleParams) -> Lot:
    """The :class:`~reachpark.lot.Lot` of a world lot, in its parking frame.

    Obstacles, boundary and slot outline are mapped into the parking frame; the
    reachable-set grid region is derived with :func:`reachpark.lot.derive_grid_region`.
    """
    tf = params.table_transform(vehicle)
    areas: list[Polygon] = []
    names: list[str] = []
    for ob in params.obstacles:
        areas.append(Polygon(tf.points_to_parking(np.asarray(ob.polygon))))
        names.append(ob.name)
    slot = (
        Polygon(tf.points_to_parking(np.asarray(params.slot_corners)))
        if params.slot_corners is not None
        else None
    )
    goal_fp = Polygon(footprint(vehicle, np.zeros((1, 3)))[0])
    if params.boundary is not None:
        workspace = Polygon(tf.points_to_parking(np.asarray(params.boundary)))
    else:
        # Bounding box of obstacles, goal footprint and grid window (parking frame).
        blocked0 = shapely.union_all(areas) if areas else Polygon()
        xm = float(slot.bounds[2]) if slot is not None else slot_mouth_x(blocked0, vehicle)
        win = box(xm, -params.grid_half_length, xm + params.grid_depth, params.grid_half_length)
        geoms = [*areas, goal_fp, win]
        b = shapely.union_all(geoms).bounds
        m = params.workspace_margin
        workspace = box(b[0] - m, b[1] - m, b[2] + m, b[3] + m)
    if not workspace.is_valid or workspace.area <= 0:
        raise ConfigError("lot.boundary: expected a simple polygon with positive area")
    lot = Lot(tuple(areas), workspace, tuple(names), slot, None, None, None)
    if slot is None:
        blocked = blocked_geometry(lot)
        xm = slot_mouth_x(blocked, vehicle)
        pr = _side_probes(blocked, vehicle, 1.5, 3.0)
        hw = vehicle.width / 2
        left = hw + min(pr["left"], 0.75)
        right = hw + min(pr["right"], 0.75)
        slot = box(-vehicle.rear_overhang - min(pr["rear"], params.goal_margin), -right, xm, left)
    region = derive_grid_region(
        dataclasses.replace(lot, slot=slot),
        vehicle,
        mouth_x=float(slot.bounds[2]),
        depth=params.grid_depth,
        half_length=params.grid_half_length,
    )
    return Lot(tuple(areas), workspace, tuple(names), slot, None, None, region)


# ------------------------------------------------------------ classification
@dataclass(frozen=True)
class SlotClass:
    """What kind of slot a goal pose sits in.

    Attributes
    ----------
    kind : str
        ``"perpendicular_reverse"`` (obstacles on both sides, the nose towards the open
        aisle: the reachable-set method applies), ``"perpendicular_forward"`` (both
        sides, the tail towards the aisle: a forward-in slot), ``"parallel"``
        (obstacles ahead and behind, one side open) or ``"unknown"``.
    message : str
        One line saying which it looks like and why.
    clearances : dict
        Free distances from the goal footprint to the nearest obstacle or workspace
        edge: ``left``, ``right`` (within 1.5 m), ``front``, ``rear`` (within 3 m)
        [m, inf = none], and the overlap lengths of the side obstacles.
    """

    kind: str
    message: str
    clearances: dict[str, float]

    @property
    def perpendicular_reverse(self) -> bool:
        """Whether the reachable-set method applies."""
        return self.kind == "perpendicular_reverse"


#: Probe depths and thresholds of :func:`classify_slot` [m].
SIDE_PROBE = 1.5
END_PROBE = 3.0
OPEN_END = 2.5
MIN_SIDE_OVERLAP = 0.3  # share of the vehicle length


def classify_slot(lot: Lot, vehicle: VehicleParams) -> SlotClass:
    """Classify the goal ``(0, 0, 0)`` of a lot (parking frame).

    Probes of the restricted areas (and the workspace edge) around the goal footprint:
    beside it (strips 1.5 m wide along the body), ahead of the front bumper and behind
    the rear bumper (strips 3 m long, body width). "Blocked beside" needs an obstacle
    within 1.5 m along at least 30 % of the body length, "open" ahead or behind means
    no obstacle within 2.5 m.

    * both sides blocked, open ahead -> ``perpendicular_reverse``; also one side and
      the rear blocked, open ahead (a slot beside an empty one or at a row's end);
    * both sides blocked, blocked ahead, open behind -> ``perpendicular_forward``;
    * blocked ahead and behind with a side open -> ``parallel``;
    * anything else -> ``unknown``.
    """
    blocked = blocked_geometry(lot)
    c = _side_probes(blocked, vehicle, SIDE_PROBE, END_PROBE)
    L = vehicle.length

    def side(key: str) -> bool:
        return math.isfinite(c[key]) and c[key + "_overlap"] >= MIN_SIDE_OVERLAP * L

    left, right = side("left"), side("right")
    front_open, rear_open = c["front"] >= OPEN_END, c["rear"] >= OPEN_END

    def fmt(v: float) -> str:
        return "none" if not math.isfinite(v) else f"{v:.2f} m"

    info = (
        f"clearance left {fmt(c['left'])}, right {fmt(c['right'])}, ahead {fmt(c['front'])}, "
        f"behind {fmt(c['rear'])}"
    )
    if left and right and front_open:
        kind = "perpendicular_reverse"
        msg = f"a reverse perpendicular slot (obstacles on both sides, nose to the aisle; {info})"
    elif (left or right) and front_open and not rear_open:
        kind = "perpendicular_reverse"
        msg = (
            "a reverse perpendicular slot at the end of a row or beside an empty one "
            f"(obstacles on one side and behind, nose to the aisle; {info})"
        )
    elif left and right and rear_open:
        kind = "perpendicular_forward"
        msg = (
            "a forward-in perpendicular slot (obstacles on both sides, the tail towards the "
            f"aisle: the goal is reached driving forwards; {info})"
        )
    elif not front_open and not rear_open and not (left and right):
        kind = "parallel"
        msg = f"a parallel slot (obstacles ahead of and behind the goal, a side open; {info})"
    else:
        kind = "unknown"
        msg = f"no perpendicular slot around the goal ({info})"
    return SlotClass(kind, msg, c)
