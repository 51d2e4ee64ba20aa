"""Fast collision checking of the vehicle body against a lot (numba).

One model serves every planner (Hybrid A*, the direct planner, the reachable-set
kernel). A :class:`BodyModel` names the body: the exact oriented rectangle of the
vehicle (``"exact"``, the default) or a cover of ``n`` equal circles on its centre line
(``"circles2"`` is the paper's model). A ``safety_margin`` grows the body by that much on
every side (rectangle) or in radius (circles).

The exact test runs in three tiers, against the lot's conservative distance field
(:meth:`reachpark.lot.Lot.distance_field`, a lower bound ``lb`` of the clearance; the
true clearance is at most ``lb + 5.66 res``, :func:`df_upper_slack`):

1. *free*: the body is covered by ``n`` circles on its centre line; if ``lb`` at every
   centre exceeds the cover radius, the body is free;
2. *colliding*: a disk of the inscribed half-width around a centre-line point between
   ``rear + hw`` and ``front - hw`` lies inside the body; if the clearance's upper
   bound there is below that half-width, an obstacle point lies inside the body;
3. otherwise, the exact separating-axis test of the rectangle against the lot's
   obstacle triangles (restricted areas and the outside of the workspace, triangulated
   once), each first tested by its bounding box. Only the triangles registered in the
   cells of a uniform bucket grid (:data:`BUCKET_SIZE`) that the rectangle's bounding
   box overlaps are visited, each once: every triangle whose bounding box meets the
   rectangle's is among them (cell ranges clamped to the grid stay overlapping), so
   the answer is the one of the test against all triangles.

Tiers 1 and 2 only short-cut what tier 3 would answer, so the exact test is exactly the
rectangle against the polygons (touching counts as collision, as in
:meth:`reachpark.lot.Lot.footprint_free`).

**Motion between samples** is covered by inflation, not by finer sampling. A step from
pose ``p0`` to ``p1`` (a circular arc of length ``sigma`` and heading change ``dpsi``,
or the linear interpolation of the two poses) is checked once, at the *step midpoint*
(chord midpoint, mean heading) with the body grown by::

    sweep_growth = (|p1 - p0|_xy + rho |dpsi|) / 2 + |dpsi| sigma / 8

where ``rho`` is the largest distance of a body corner from the rear axle. Proof: a
body point ``b`` of a pose at arc offset ``a`` from the arc midpoint lies within
``|a| (1 + rho |kappa|)`` of its place at the midpoint (its velocity per unit arc length
is the rear axle's, of norm 1, plus ``kappa e_z x b``); ``|a| <= sigma / 2``, and the arc
midpoint is at most the sagitta ``|kappa| sigma^2 / 8`` from the chord midpoint, at the
same heading. Under linear interpolation the same bound holds with the chord for
``sigma``. The grown rectangle contains the body swept over the whole step, so a free
check means the whole step is free, not only its samples
(``tests/planning/test_collision.py`` checks this against shapely at 1 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark._validate import check_positive
from reachpark.distance_field import df_lower_bound
from reachpark.planning.config import BodyModel, parse_body
from reachpark.vehicle import VehicleParams, body_circles

if TYPE_CHECKING:
    from reachpark.lot import Lot

__all__ = [
    "BodyModel",
    "CollisionModel",
    "arc_hits",
    "collision_model",
    "cover_radius",
    "df_upper_slack",
    "parse_body",
    "pose_check",
    "pose_hits",
    "rect_hits_bucketed",
    "step_hits",
    "sweep_growth",
    "triangle_buckets",
]


#: Cell size of the bucket grid of the obstacle triangles [m] (about half a car
#: width: a body's bounding box overlaps a few cells, a cell holds a few triangles).
BUCKET_SIZE = 1.0

#: Circles of the free-tier cover of the exact test (more circles: a tighter cover,
#: fewer separating-axis tests, one more field look-up per check).
EXACT_COVER_CIRCLES = 4


@dataclass(frozen=True, eq=False)
class CollisionModel:
    """A body model bound to one lot, ready for the numba checks.

    Build with :func:`collision_model`. ``arrays`` is the tuple the numba functions of
    this module take (:func:`pose_hits`, :func:`step_hits`, :func:`arc_hits`).

    Attributes
    ----------
    body : BodyModel
        The body model.
    margin : float
        Safety margin the body is grown by [m].
    rho : float
        Largest distance of a (grown) body corner from the rear axle [m].
    arrays : tuple
        ``(kind, offsets, half, hw, radius, inner, rect, rho, tris, df_values, x0, y0,
        res, slack, *buckets)``; ``buckets`` as :func:`triangle_buckets` returns it.
    """

    body: BodyModel
    margin: float
    rho: float
    arrays: tuple[Any, ...]

    def poses_free(self, poses: ArrayLike, growth: float = 0.0) -> NDArray[np.bool_]:
        """Whether the body (grown by ``growth`` [m] more) is free at each pose ``(N, 3)``.

        Examples
        --------
        >>> from reachpark.lot import CorridorLotParams, Lot
        >>> veh = VehicleParams()
        >>> lot = Lot.corridor_lot(CorridorLotParams(), veh)
        >>> cm = collision_model(lot, veh)
        >>> cm.poses_free([[0.0, 0.0, 0.0], [0.0, 2.9, 0.0]]).tolist()
        [True, False]
        """
        p = np.ascontiguousarray(np.atleast_2d(np.asarray(poses, dtype=float)))
        return ~_poses_hit(p, float(growth), self.arrays)

    def path_free(self, poses: ArrayLike) -> bool:
        """Whether the body swept along a polyline of poses ``(N, 3)`` (linear
        interpolation between them) is free, checked step by step with
        :func:`step_hits`."""
        p = np.ascontiguousarray(np.atleast_2d(np.asarray(poses, dtype=float)))
        if len(p) == 1:
            return bool(self.poses_free(p)[0])
        return not _path_hits(p, self.arrays)


def collision_model(
    lot: Lot,
    vehicle: VehicleParams,
    body: BodyModel | str = BodyModel.EXACT,
    margin: float = 0.0,
    df_resolution: float = 0.025,
) -> CollisionModel:
    """The collision model of ``body`` on ``lot`` (cached on the lot).

    Parameters
    ----------
    lot : Lot
        Restricted areas and workspace.
    vehicle : VehicleParams
        Length, width and rear overhang of the body.
    body : BodyModel or str
        ``"exact"`` (default) or a circle cover ``"circlesN"``.
    margin : float
        Safety margin [m] >= 0 the body is grown by.
    df_resolution : float
        Cell size of the distance field [m].
    """
    body = parse_body("collision", body)
    margin = check_positive("collision", "safety_margin", margin, allow_zero=True)
    key = ("collision", body.value, round(margin, 9), round(df_resolution, 9), vehicle)
    return lot.cached(key, lambda: _build(lot, vehicle, body, margin, df_resolution))


def _build(
    lot: Lot, vehicle: VehicleParams, body: BodyModel, margin: float, df_res: float
) -> CollisionModel:
    df = lot.distance_field(df_res)
    xr = -vehicle.rear_overhang - margin
    xf = vehicle.length - vehicle.rear_overhang + margin
    hw = vehicle.width / 2 + margin
    rho = math.hypot(max(abs(xr), abs(xf)), hw)
    n = body.n_circles or EXACT_COVER_CIRCLES
    half = (xf - xr) / (2 * n)
    offsets = xr + half * (2 * np.arange(n) + 1)
    if body is BodyModel.EXACT:
        kind = 1
        radius = 0.0
        tris = lot.obstacle_triangles
    else:
        kind = 0
        radius = body_circles(vehicle, n).radius + margin
        offsets = np.asarray(body_circles(vehicle, n).offsets, dtype=float)
        tris = np.zeros((0, 6))
    inner = (offsets >= xr + hw - 1e-12) & (offsets <= xf - hw + 1e-12)
    arrays = (
        kind,
        np.ascontiguousarray(offsets, dtype=float),
        float(half),
        float(hw),
        float(radius),
        inner,
        np.array([xr, xf, hw]),
        float(rho),
        np.ascontiguousarray(tris, dtype=float),
        df.values,
        float(df.x0),
        float(df.y0),
        float(df.resolution),
        df_upper_slack(float(df.resolution)),
        *triangle_buckets(tris, lot.bounds),  # flat: parallel kernels take no nesting
    )
    return CollisionModel(body=body, margin=margin, rho=float(rho), arrays=arrays)


def triangle_buckets(
    tris: NDArray[np.float64], bounds: tuple[float, float, float, float], size: float = BUCKET_SIZE
) -> tuple[Any, ...]:
    """A uniform bucket grid of triangles ``(T, 6)`` over ``bounds`` (grown by a cell).

    Returns ``(gx0, gy0, size, nx, ny, start, index, cells)``: the triangles of cell
    ``(i, j)`` are ``index[start[i * ny + j] : start[i * ny + j + 1]]``; ``cells[t]`` is
    the cell range ``(i0, j0, i1, j1)`` of triangle ``t``'s bounding box, clamped to the
    grid (a triangle beyond the grid sits in its border cells).

    Examples
    --------
    >>> t = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 1.0], [5.0, 5.0, 6.0, 5.0, 5.0, 6.0]])
    >>> b = triangle_buckets(t, (0.0, 0.0, 6.0, 6.0))
    >>> b[3], b[4], [int(v) for v in b[7][1]]
    (8, 8, [6, 6, 7, 7])
    """
    size = float(size)
    gx0, gy0 = float(bounds[0]) - size, float(bounds[1]) - size
    nx = max(1, math.ceil((float(bounds[2]) + size - gx0) / size))
    ny = max(1, math.ceil((float(bounds[3]) + size - gy0) / size))
    t = np.asarray(tris, dtype=float).reshape(-1, 6)
    xs, ys = t[:, 0::2], t[:, 1::2]
    cells = np.column_stack(
        [
            np.clip(np.floor((xs.min(axis=1) - gx0) / size), 0, nx - 1),
            np.clip(np.floor((ys.min(axis=1) - gy0) / size), 0, ny - 1),
            np.clip(np.floor((xs.max(axis=1) - gx0) / size), 0, nx - 1),
            np.clip(np.floor((ys.max(axis=1) - gy0) / size), 0, ny - 1),
        ]
    ).astype(np.int64)
    members: list[list[int]] = [[] for _ in range(nx * ny)]
    for k, (i0, j0, i1, j1) in enumerate(cells):
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                members[i * ny + j].append(k)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(m) for m in members])
    index = np.array([k for m in members for k in m], dtype=np.int64)
    return (gx0, gy0, size, int(nx), int(ny), start, index, np.ascontiguousarray(cells))


def df_upper_slack(res: float) -> float:
    """How far the true clearance may exceed the distance field's lower bound [m].

    A query point is within ``res / sqrt 2`` of its cell centre, whose lower bound is
    ``edt - res sqrt 2`` (``edt``: distance to the nearest occupied cell centre, or 0),
    and an occupied centre lies inside an obstacle grown by ``h = res / sqrt 2`` with
    mitred joins, which reach at most ``5 h`` (shapely's mitre limit) from it.
    """
    h = res / math.sqrt(2.0)
    return h + res * math.sqrt(2.0) + 5.0 * h


# ------------------------------------------------------------------- numba kernels
@numba.njit(cache=True, inline="always")
def _separated(ax, ay, px, py, tx0, ty0, tx1, ty1, tx2, ty2):  # pragma: no cover - numba
    """Whether the axis ``(ax, ay)`` separates the rectangle ``px, py`` and a triangle."""
    r0 = 1e300
    r1 = -1e300
    for i in range(4):
        p = px[i] * ax + py[i] * ay
        r0 = min(r0, p)
        r1 = max(r1, p)
    a = tx0 * ax + ty0 * ay
    b = tx1 * ax + ty1 * ay
    e = tx2 * ax + ty2 * ay
    return max(a, b, e) < r0 or min(a, b, e) > r1


@numba.njit(cache=True, inline="always")
def _rect_corners(x, y, c, s, xr, xf, hw):  # pragma: no cover - numba
    """Corners ``px, py`` of the rectangle ``[xr, xf] x [-hw, hw]`` (body frame) at pose
    ``(x, y)``, heading ``(c, s)``, and their bounding box ``(minx, maxx, miny, maxy)``."""
    px = np.empty(4)
    py = np.empty(4)
    lx = (xr, xf, xf, xr)
    ly = (-hw, -hw, hw, hw)
    for i in range(4):
        px[i] = x + c * lx[i] - s * ly[i]
        py[i] = y + s * lx[i] + c * ly[i]
    return px, py, px.min(), px.max(), py.min(), py.max()


@numba.njit(cache=True, inline="always")
def _box_apart(tris, t, rminx, rmaxx, rminy, rmaxy):  # pragma: no cover - numba
    """Whether triangle ``t``'s bounding box misses the box ``rminx ... rmaxy``."""
    return (
        max(tris[t, 0], tris[t, 2], tris[t, 4]) < rminx
        or min(tris[t, 0], tris[t, 2], tris[t, 4]) > rmaxx
        or max(tris[t, 1], tris[t, 3], tris[t, 5]) < rminy
        or min(tris[t, 1], tris[t, 3], tris[t, 5]) > rmaxy
    )


@numba.njit(cache=True, inline="always")
def _triangle_hit(c, s, px, py, tris, t):  # pragma: no cover - numba
    """Separating-axis test of the rectangle corners ``px, py`` (axes ``(c, s)``)
    against triangle ``t`` (its bounding box already overlaps the rectangle's)."""
    tx0, ty0, tx1, ty1, tx2, ty2 = (
        tris[t, 0],
        tris[t, 1],
        tris[t, 2],
        tris[t, 3],
        tris[t, 4],
        tris[t, 5],
    )
    if _separated(c, s, px, py, tx0, ty0, tx1, ty1, tx2, ty2) or _separated(
        -s, c, px, py, tx0, ty0, tx1, ty1, tx2, ty2
    ):
        return False
    ex = (tx1 - tx0, tx2 - tx1, tx0 - tx2)
    ey = (ty1 - ty0, ty2 - ty1, ty0 - ty2)
    for k in range(3):
        if _separated(-ey[k], ex[k], px, py, tx0, ty0, tx1, ty1, tx2, ty2):
            return False
    return True


@numba.njit(cache=True)
def rect_hits_triangles(x, y, c, s, xr, xf, hw, tris):  # pragma: no cover - numba
    """Exact test of the rectangle ``[xr, xf] x [-hw, hw]`` (body frame) at pose
    ``(x, y)``, heading ``(c, s) = (cos, sin)``, against triangles ``(T, 6)``
    (separating axes; touching counts as a hit)."""
    px, py, rminx, rmaxx, rminy, rmaxy = _rect_corners(x, y, c, s, xr, xf, hw)
    for t in range(tris.shape[0]):
        if not _box_apart(tris, t, rminx, rmaxx, rminy, rmaxy) and _triangle_hit(
            c, s, px, py, tris, t
        ):
            return True
    return False


@numba.njit(cache=True)
def rect_hits_bucketed(
    x, y, c, s, xr, xf, hw, tris, gx0, gy0, size, nx, ny, start, index, cells
):  # pragma: no cover - numba
    """:func:`rect_hits_triangles` visiting only the triangles of the bucket cells the
    rectangle's bounding box overlaps (``gx0 ... cells`` from :func:`triangle_buckets`),
    each once: a triangle is tested in the first cell of the overlap of its cell range
    and the rectangle's."""
    px, py, rminx, rmaxx, rminy, rmaxy = _rect_corners(x, y, c, s, xr, xf, hw)
    i0 = min(max(int(math.floor((rminx - gx0) / size)), 0), nx - 1)
    i1 = min(max(int(math.floor((rmaxx - gx0) / size)), 0), nx - 1)
    j0 = min(max(int(math.floor((rminy - gy0) / size)), 0), ny - 1)
    j1 = min(max(int(math.floor((rmaxy - gy0) / size)), 0), ny - 1)
    for ci in range(i0, i1 + 1):
        for cj in range(j0, j1 + 1):
            cell = ci * ny + cj
            for q in range(start[cell], start[cell + 1]):
                t = index[q]
                if max(cells[t, 0], i0) != ci or max(cells[t, 1], j0) != cj:
                    continue  # tested in another cell
                if not _box_apart(tris, t, rminx, rmaxx, rminy, rmaxy) and _triangle_hit(
                    c, s, px, py, tris, t
                ):
                    return True
    return False


@numba.njit(cache=True, inline="always")
def pose_check(x, y, c, s, growth, col):  # pragma: no cover - numba
    """:func:`pose_hits`, and the smallest clearance lower bound at the cover circles'
    centres when the cover alone proves the pose free (else 0): a later pose whose
    centres moved by ``D`` with cover radius ``r`` is free too if ``D + r`` is below it.
    """
    kind, offsets, half, hw, radius, inner, rect, _rho, tris, dfv, x0, y0, res, slack = col[:14]
    if kind == 0:
        r = radius + growth
        for o in offsets:
            if df_lower_bound(dfv, x0, y0, res, x + o * c, y + o * s) < r:
                return True, 0.0
        return False, 0.0
    r_cover = math.hypot(half + growth, hw + growth)
    r_in = hw + growth - slack
    clear = 1e300
    for i in range(offsets.shape[0]):
        o = offsets[i]
        lb = df_lower_bound(dfv, x0, y0, res, x + o * c, y + o * s)
        if inner[i] and lb < r_in:
            return True, 0.0
        clear = min(clear, lb)
    if clear > r_cover:
        return False, clear
    hit = rect_hits_bucketed(
        x, y, c, s, rect[0] - growth, rect[1] + growth, rect[2] + growth, tris, *col[14:]
    )
    return hit, 0.0


@numba.njit(cache=True, inline="always")
def pose_hits(x, y, c, s, growth, col):  # pragma: no cover - numba
    """Whether the body, grown by ``growth`` [m], collides at pose ``(x, y)`` with
    heading ``(c, s) = (cos psi, sin psi)``; ``col = CollisionModel.arrays``."""
    return pose_check(x, y, c, s, growth, col)[0]


@numba.njit(cache=True, inline="always")
def cover_radius(growth, col):  # pragma: no cover - numba
    """Radius of the free-tier cover circles of the exact body grown by ``growth``."""
    return math.hypot(col[2] + growth, col[3] + growth)


@numba.njit(cache=True, inline="always")
def sweep_growth(dxy, dpsi, sigma, rho):  # pragma: no cover - numba
    """Growth of the body that covers a step of chord ``dxy``, heading change ``dpsi``
    and arc length ``sigma`` when checked at the step midpoint (module docstring)."""
    return 0.5 * (dxy + rho * abs(dpsi)) + abs(dpsi) * sigma * 0.125


@numba.njit(cache=True)
def step_hits(x0_, y0_, p0, x1, y1, p1, sigma, extra, col):  # pragma: no cover - numba
    """Whether the body swept from pose 0 to pose 1 (an arc of length ``sigma``, or
    the linear interpolation of the poses) may collide: the midpoint check grown by
    :func:`sweep_growth` plus ``extra`` [m]."""
    dpsi = p1 - p0
    g = sweep_growth(math.hypot(x1 - x0_, y1 - y0_), dpsi, sigma, col[7]) + extra
    pm = p0 + 0.5 * dpsi
    return pose_hits(0.5 * (x0_ + x1), 0.5 * (y0_ + y1), math.cos(pm), math.sin(pm), g, col)


@numba.njit(cache=True)
def arc_hits(x, y, psi, kappa, length, step, col):  # pragma: no cover - numba
    """Whether the body swept along the arc of signed ``length`` and curvature
    ``kappa`` from ``(x, y, psi)`` may collide, in sub-steps of at most ``step``."""
    n = max(1, math.ceil(abs(length) / step))
    a = length / n
    sig = abs(a)
    dpsi = kappa * a
    g = sweep_growth(sig, dpsi, 0.0, col[7])  # checked at the arc midpoints: no sagitta
    for j in range(n):
        t = (j + 0.5) * a
        th = psi + kappa * t
        if abs(kappa * t) < 1e-9:
            mx = x + t * math.cos(psi + 0.5 * kappa * t)
            my = y + t * math.sin(psi + 0.5 * kappa * t)
        else:
            mx = x + (math.sin(th) - math.sin(psi)) / kappa
            my = y + (math.cos(psi) - math.cos(th)) / kappa
        if pose_hits(mx, my, math.cos(th), math.sin(th), g, col):
            return True
    return False


@numba.njit(cache=True, parallel=True)
def _poses_hit(poses, growth, col):  # pragma: no cover - numba
    n = poses.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in numba.prange(n):
        out[i] = pose_hits(
            poses[i, 0], poses[i, 1], math.cos(poses[i, 2]), math.sin(poses[i, 2]), growth, col
        )
    return out


@numba.njit(cache=True)
def _path_hits(poses, col):  # pragma: no cover - numba
    for i in range(poses.shape[0] - 1):
        a = poses[i]
        b = poses[i + 1]
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        if step_hits(a[0], a[1], a[2], b[0], b[1], b[2], d, 0.0, col):
            return True
    return False
