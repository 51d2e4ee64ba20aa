"""Swept tubes of blocks of rollouts: the collision pass of a new lot by table look-ups.

S_r depends on the vehicle and the grid only, and so do its rollouts: the body of every
rollout sweeps the same region in every lot (the lot's grid is a sub-grid of the
vehicle's, :func:`reachpark.planning.reachable.reachable_slice`). So the swept regions
are summarised once per vehicle, for blocks of ``bx x by x bpsi`` neighbouring grid
poses (the block's *members*: its poses in S_r), as two chains over the arc length
that remains to the goal, in bins of :data:`BIN_LENGTH`:

* the **hull** of a bin: an oriented rectangle that contains every rectangle the
  collision pass tests for every member in that bin (the step rectangles grown by
  :func:`~reachpark.planning.collision.sweep_growth` plus the allowance, and the start
  pose grown by the allowance);
* the **core** of a bin: the body at a reference sample of the bin, shrunk by the
  largest distance ``|dxy| + rho |dpsi|`` of every member's nearest sample in that bin
  from it; it lies inside the body of each member at one of its samples, so inside a
  rectangle the pass tests for each member.

A new lot then decides whole blocks with a few exact rectangle tests against its
obstacle triangles (:func:`~reachpark.planning.collision.rect_hits_bucketed`): if no
hull meets an obstacle, every member is collision-free; if a core meets one, no member
is. Only the members of the other blocks go through the per-pose collision pass. Both
summaries are padded by :data:`PAD` (far above the rounding of the stored ``float32``
values and of the rollouts), so the result is the per-pose pass's, bit for bit
(``tests/planning/test_reachable_tubes.py``).

The planner does not use them by default: the members of a block of 4 x 4 x 4 poses
stay spread sideways until close to the goal, so in tight bays their hulls there are
wider than the gaps beside the body and few blocks are proven free; the pass gains
little for a build of minutes per vehicle (``python benchmarks/bench_reachable.py
--lots 4 --lots-only --tubes``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from reachpark.distance_field import df_lower_bound
from reachpark.planning._reach_kernel import arc_step
from reachpark.planning.clothoid import curvature_law, step_length
from reachpark.planning.collision import rect_hits_bucketed, sweep_growth
from reachpark.vehicle import VehicleParams

__all__ = [
    "BIN_LENGTH",
    "BLOCK",
    "PAD",
    "RolloutTubes",
    "body_rect",
    "build_rollout_tubes",
    "decide_blocks",
]

#: Arc length of one bin of a tube [m], beyond :data:`FINE_REACH` from the goal.
BIN_LENGTH = 0.5

#: Arc length of one bin over the last :data:`FINE_REACH` metres to the goal [m].
FINE_LENGTH = 0.125

#: Remaining arc length below which the bins are :data:`FINE_LENGTH` long [m].
FINE_REACH = 4.0

#: Bins of :data:`FINE_LENGTH`.
N_FINE = int(round(FINE_REACH / FINE_LENGTH))

#: Grid poses per block along ``(x, y, psi)``.
BLOCK = (4, 4, 4)

#: Padding of hulls (grown) and cores (shrunk) [m].
PAD = 1e-4

#: Block decisions of :func:`decide_blocks`.
UNDECIDED, FREE, HIT = 0, 1, 2


@dataclass(frozen=True, eq=False)
class RolloutTubes:
    """The swept tubes of the blocks of a vehicle's S_r grid.

    Attributes
    ----------
    block : tuple of int
        Grid poses per block along ``(x, y, psi)``.
    shape : tuple of int
        Blocks along ``(x, y, psi)``.
    start : ndarray of int64, shape (n_blocks + 1,)
        The bins of block ``b`` are rows ``start[b]:start[b + 1]`` of ``hull`` and
        ``core``, from the goal outwards (empty: a block without members).
    hull : ndarray of float32, shape (n_bins, 5)
        ``(x, y, psi, half_length, half_width)`` of each bin's hull (centre, heading).
    core : ndarray of float32, shape (n_bins, 4)
        ``(x, y, psi, shrink)``: the body at that pose shrunk by ``shrink`` [m]
        (``inf``: no core, the bin is not covered by every member).
    rect : tuple of float
        ``(x_rear, x_front, half_width)`` of the body the tubes were built for [m].
    extra : float
        The rollout allowance they include [m].
    grid : tuple of int
        Shape of the grid of poses they were built on.
    """

    block: tuple[int, int, int]
    shape: tuple[int, int, int]
    start: NDArray[np.int64]
    hull: NDArray[np.float32]
    core: NDArray[np.float32]
    rect: tuple[float, float, float]
    extra: float
    grid: tuple[int, int, int]

    @property
    def nbytes(self) -> int:
        """Memory of the arrays [bytes]."""
        return int(self.start.nbytes + self.hull.nbytes + self.core.nbytes)

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The arrays for a file (``tubes_*`` names)."""
        meta = np.array([*self.block, *self.shape, *self.grid], dtype=np.int64)
        return {
            "tubes_meta": meta,
            "tubes_rect": np.array([*self.rect, self.extra], dtype=float),
            "tubes_start": self.start,
            "tubes_hull": self.hull,
            "tubes_core": self.core,
        }

    @classmethod
    def from_arrays(cls, f: Any) -> RolloutTubes:
        """The tubes from the arrays of :meth:`arrays` (``f[name]``)."""
        meta = [int(v) for v in f["tubes_meta"]]
        r = [float(v) for v in f["tubes_rect"]]
        return cls(
            (meta[0], meta[1], meta[2]),
            (meta[3], meta[4], meta[5]),
            np.asarray(f["tubes_start"], dtype=np.int64),
            np.asarray(f["tubes_hull"], dtype=np.float32),
            np.asarray(f["tubes_core"], dtype=np.float32),
            (r[0], r[1], r[2]),
            r[3],
            (meta[6], meta[7], meta[8]),
        )

    def decide(
        self, offsets: tuple[int, int, int], cand: NDArray[np.bool_], col: tuple[Any, ...]
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """The poses of ``cand`` (a sub-grid starting at grid index ``offsets``) that the
        tubes prove collision-free, and those they leave open (the rest collide), on the
        lot of the collision model arrays ``col`` (exact body)."""
        i, j, k = np.nonzero(cand)
        bx, by, bp = self.block
        _, nby, nbp = self.shape
        flat = ((i + offsets[0]) // bx * nby + (j + offsets[1]) // by) * nbp
        flat += (k + offsets[2]) // bp
        blocks, inv = np.unique(flat, return_inverse=True)
        d = decide_blocks(self, blocks, col)[inv]
        free = np.zeros_like(cand)
        open_ = np.zeros_like(cand)
        free[i[d == FREE], j[d == FREE], k[d == FREE]] = True
        open_[i[d == UNDECIDED], j[d == UNDECIDED], k[d == UNDECIDED]] = True
        return free, open_


def body_rect(vehicle: VehicleParams, margin: float = 0.0) -> tuple[float, float, float]:
    """``(x_rear, x_front, half_width)`` [m] of the exact body grown by ``margin``, as
    :func:`reachpark.planning.collision.collision_model` builds it.

    Examples
    --------
    >>> v = VehicleParams()
    >>> body_rect(v) == (-v.rear_overhang, v.length - v.rear_overhang, v.width / 2)
    True
    """
    return (
        -vehicle.rear_overhang - margin,
        vehicle.length - vehicle.rear_overhang + margin,
        vehicle.width / 2 + margin,
    )


def build_rollout_tubes(
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    ps: NDArray[np.float64],
    reach: NDArray[np.bool_],
    law: tuple[float, ...],
    rect: tuple[float, float, float],
    extra: float,
    block: tuple[int, int, int] = BLOCK,
) -> RolloutTubes:
    """The tubes of the blocks of the grid ``xs x ys x ps`` with S_r ``reach``.

    ``law`` as the kernels of :mod:`reachpark.planning._reach_kernel` take it; ``rect``
    the body ``(x_rear, x_front, half_width)`` with the safety margin; ``extra`` the
    rollout allowance the pass grows every tested rectangle by.
    """
    xr, xf, hw = (float(v) for v in rect)
    rho = math.hypot(max(abs(xr), abs(xf)), hw)
    nb = tuple(-(-n // b) for n, b in zip(reach.shape, block, strict=True))
    n_bins = N_FINE + int(law[7] / BIN_LENGTH) + 2
    blocks = np.arange(nb[0] * nb[1] * nb[2])
    count = np.zeros(len(blocks), dtype=np.int64)
    hull = np.zeros((len(blocks), n_bins, 5), dtype=np.float32)
    core = np.zeros((len(blocks), n_bins, 4), dtype=np.float32)
    sizes = np.array([*block, *nb], dtype=np.int64)
    geo = np.array([xr, xf, hw, rho, float(extra)])
    _build_all(xs, ys, ps, reach, np.array(law, dtype=float), geo, sizes, hull, core, count)
    start = np.zeros(len(blocks) + 1, dtype=np.int64)
    start[1:] = np.cumsum(count)
    keep = np.arange(n_bins)[None, :] < count[:, None]
    return RolloutTubes(
        (int(block[0]), int(block[1]), int(block[2])),
        (int(nb[0]), int(nb[1]), int(nb[2])),
        start,
        np.ascontiguousarray(hull[keep]),
        np.ascontiguousarray(core[keep]),
        (xr, xf, hw),
        float(extra),
        (int(reach.shape[0]), int(reach.shape[1]), int(reach.shape[2])),
    )


# ------------------------------------------------------------------ numba kernels
@numba.njit(cache=True, inline="always")
def _step(px, py, pp, c, s, law):  # pragma: no cover - numba
    """One step of a geometric rollout, as the collision pass takes it: the new pose
    ``(px, py, pp, c, s)``, the step's midpoint ``(mx, my, mc, ms)``, ``2 h`` (heading
    change), ``chord`` and ``sig`` (arc length)."""
    d, kmax, ga, gb, xt, step, x_stop = law[0], law[1], law[2], law[3], law[4], law[5], law[6]
    kap = curvature_law(px, py, pp, d, kmax, ga, gb, xt)
    sig = step_length(px, c, d, step, x_stop)
    h, chord, cm, sm, c2, s2 = arc_step(px, py, c, s, kap, sig)
    mx = px - 0.5 * chord * cm
    my = py - 0.5 * chord * sm
    nx, ny, npp = px - chord * cm, py - chord * sm, pp - 2.0 * h
    return nx, ny, npp, c2, s2, mx, my, cm, sm, 2.0 * h, chord, sig


@numba.njit(cache=True, inline="always")
def _ended(px, nst, dist, law, n_max):  # pragma: no cover - numba
    """Whether a rollout ends (as in the collision pass): at the goal, out of steps or
    of length."""
    return nst >= n_max or px <= law[6] + 1e-12 or dist > law[7]


@numba.njit(cache=True, inline="always")
def _add_rect(acc, j, x, y, c, s, u0, u1, w):  # pragma: no cover - numba
    """Grow bin ``j`` of the hull accumulator ``acc`` (``have, c0, s0, umin, umax, vmin,
    vmax``) by the rectangle ``[u0, u1] x [-w, w]`` at ``(x, y)``, heading ``(c, s)``."""
    if acc[j, 0] == 0.0:
        acc[j, 0] = 1.0
        acc[j, 1] = c
        acc[j, 2] = s
        acc[j, 3] = 1e300
        acc[j, 4] = -1e300
        acc[j, 5] = 1e300
        acc[j, 6] = -1e300
    c0 = acc[j, 1]
    s0 = acc[j, 2]
    for q in range(4):
        lu = u1 if 0 < q < 3 else u0
        lv = -w if q < 2 else w
        wx = x + c * lu - s * lv
        wy = y + s * lu + c * lv
        u = wx * c0 + wy * s0
        v = -wx * s0 + wy * c0
        acc[j, 3] = min(acc[j, 3], u)
        acc[j, 4] = max(acc[j, 4], u)
        acc[j, 5] = min(acc[j, 5], v)
        acc[j, 6] = max(acc[j, 6], v)


@numba.njit(cache=True, inline="always")
def bin_of(s_rem):  # pragma: no cover - numba
    """Bin of the remaining arc length ``s_rem`` [m]: :data:`FINE_LENGTH` long over the
    last :data:`FINE_REACH` metres (where the body is in or near the slot), then
    :data:`BIN_LENGTH` long."""
    if s_rem < FINE_REACH:
        return int(max(s_rem, 0.0) / FINE_LENGTH)
    return N_FINE + int((s_rem - FINE_REACH) / BIN_LENGTH)


@numba.njit(cache=True)
def _member(x, y, p, law, geo, n_max, buf):  # pragma: no cover - numba
    """The rollout from ``(x, y, p)`` into ``buf``: row 0 the start pose, then one row per
    step ``(mx, my, mc, ms, grow, s_mid, px, py, c, s, pp, s_end)`` (the step's midpoint
    and growth as the collision pass tests it, and the pose after it); the number of
    steps and the arc length."""
    rho, extra = geo[3], geo[4]
    px, py, pp, c, s = x, y, p, math.cos(p), math.sin(p)
    buf[0, 6] = px
    buf[0, 7] = py
    buf[0, 8] = c
    buf[0, 9] = s
    buf[0, 10] = pp
    buf[0, 11] = 0.0
    dist = 0.0
    nst = 0
    if px <= law[6] + 1e-12:
        return 0, 0.0
    while True:
        px, py, pp, c, s, mx, my, cm, sm, dp, chord, sig = _step(px, py, pp, c, s, law)
        row = buf[nst + 1]
        row[0] = mx
        row[1] = my
        row[2] = cm
        row[3] = sm
        row[4] = sweep_growth(chord, dp, sig, rho) + extra
        row[5] = dist + 0.5 * sig
        dist += sig
        nst += 1
        row[6] = px
        row[7] = py
        row[8] = c
        row[9] = s
        row[10] = pp
        row[11] = dist
        if _ended(px, nst, dist, law, n_max):
            return nst, dist


@numba.njit(cache=True)
def _add_member(buf, n, length, geo, acc, ref, dmin):  # pragma: no cover - numba
    """A member's tested rectangles into the hull accumulator ``acc`` and the distance of
    its samples from the bins' references (set from its samples where unset) into
    ``dmin`` (by bin: the nearest)."""
    xr, xf, hw, rho, extra = geo[0], geo[1], geo[2], geo[3], geo[4]
    nb = acc.shape[0] - 1
    _add_rect(
        acc,
        min(bin_of(length), nb),
        buf[0, 6],
        buf[0, 7],
        buf[0, 8],
        buf[0, 9],
        xr - extra,
        xf + extra,
        hw + extra,
    )
    for t in range(1, n + 1):
        g = buf[t, 4]
        j = min(bin_of(length - buf[t, 5]), nb)
        _add_rect(acc, j, buf[t, 0], buf[t, 1], buf[t, 2], buf[t, 3], xr - g, xf + g, hw + g)
    dmin[:] = 1e300
    for t in range(n + 1):
        j = min(bin_of(length - buf[t, 11]), nb)
        if ref[j, 0] == 0.0:
            ref[j, 0] = 1.0
            ref[j, 1] = buf[t, 6]
            ref[j, 2] = buf[t, 7]
            ref[j, 3] = buf[t, 10]
        dxy = math.hypot(buf[t, 6] - ref[j, 1], buf[t, 7] - ref[j, 2])
        dmin[j] = min(dmin[j], dxy + rho * abs(buf[t, 10] - ref[j, 3]))


@numba.njit(cache=True, parallel=True)
def _build_all(xs, ys, ps, reach, law, geo, sizes, hull, core, count):  # pragma: no cover
    """Hull and core chains of every block (``sizes = (bx, by, bp, nbx, nby, nbp)``)."""
    bx, by, bp, nbx, nby, nbp = sizes[0], sizes[1], sizes[2], sizes[3], sizes[4], sizes[5]
    n_max = int(law[7] / law[5]) + 64
    n_bins = hull.shape[1]
    for b in numba.prange(nbx * nby * nbp):
        bi = b // (nby * nbp)
        bj = (b // nbp) % nby
        bk = b % nbp
        acc = np.zeros((n_bins, 7))
        ref = np.zeros((n_bins, 4))
        dmin = np.empty(n_bins)
        shrink = np.zeros(n_bins)
        buf = np.empty((n_max + 2, 12))
        n_mem = 0
        l_min = 1e300
        for i in range(bi * bx, min((bi + 1) * bx, xs.shape[0])):
            for j in range(bj * by, min((bj + 1) * by, ys.shape[0])):
                for k in range(bk * bp, min((bk + 1) * bp, ps.shape[0])):
                    if not reach[i, j, k]:
                        continue
                    n_mem += 1
                    n, ln = _member(xs[i], ys[j], ps[k], law, geo, n_max, buf)
                    l_min = min(l_min, ln)
                    _add_member(buf, n, ln, geo, acc, ref, dmin)
                    for q in range(n_bins):
                        shrink[q] = max(shrink[q], dmin[q])
        if n_mem > 0:
            count[b] = _store_block(acc, ref, shrink, l_min, geo, hull[b], core[b])


@numba.njit(cache=True)
def _store_block(acc, ref, shrink, l_min, geo, hull, core):  # pragma: no cover - numba
    """The block's bins into ``hull`` / ``core`` rows; the number of bins."""
    n = 0
    for q in range(acc.shape[0]):
        if acc[q, 0] != 0.0:
            n = q + 1
    covered = bin_of(l_min)  # bins below it hold samples of every member
    for q in range(n):
        if acc[q, 0] == 0.0:  # no rectangle in this bin: an empty hull
            hull[q, :] = 0.0
            hull[q, 3] = -1.0
        else:
            c0, s0 = acc[q, 1], acc[q, 2]
            uc = 0.5 * (acc[q, 3] + acc[q, 4])
            vc = 0.5 * (acc[q, 5] + acc[q, 6])
            hull[q, 0] = uc * c0 - vc * s0
            hull[q, 1] = uc * s0 + vc * c0
            hull[q, 2] = math.atan2(s0, c0)
            hull[q, 3] = 0.5 * (acc[q, 4] - acc[q, 3]) + PAD
            hull[q, 4] = 0.5 * (acc[q, 6] - acc[q, 5]) + PAD
        core[q, 3] = np.inf
        sh = shrink[q] + PAD
        if q < covered and ref[q, 0] != 0.0 and sh < geo[2] - 0.01:
            core[q, 0] = ref[q, 1]
            core[q, 1] = ref[q, 2]
            core[q, 2] = ref[q, 3]
            core[q, 3] = sh
    return n


@numba.njit(cache=True, inline="always")
def _rect_hits(x, y, psi, u0, u1, w, col):  # pragma: no cover - numba
    """Whether the rectangle ``[u0, u1] x [-w, w]`` at ``(x, y, psi)`` meets an obstacle:
    free if the clearance bounds at the centres of a cover of circles on its axis exceed
    their radius, else the exact test."""
    c = math.cos(psi)
    s = math.sin(psi)
    n = max(1, int(math.ceil((u1 - u0) / (2.0 * w))))
    half = (u1 - u0) / (2.0 * n)
    r = math.hypot(half, w)
    for i in range(n):
        u = u0 + half * (2 * i + 1)
        if df_lower_bound(col[9], col[10], col[11], col[12], x + u * c, y + u * s) <= r:
            return rect_hits_bucketed(x, y, c, s, u0, u1, w, col[8], *col[14:])
    return False


@numba.njit(cache=True, parallel=True)
def _decide(start, hull, core, rect, blocks, col, out):  # pragma: no cover - numba
    """``out[q]`` for block ``blocks[q]``: FREE, HIT or UNDECIDED."""
    xr, xf, hw = rect[0], rect[1], rect[2]
    for q in numba.prange(blocks.shape[0]):
        b = blocks[q]
        free = True
        for r in range(start[b], start[b + 1]):
            a = hull[r, 3]
            if a >= 0.0 and _rect_hits(hull[r, 0], hull[r, 1], hull[r, 2], -a, a, hull[r, 4], col):
                free = False
                break
        if free:
            out[q] = FREE
            continue
        out[q] = UNDECIDED
        for r in range(start[b], start[b + 1]):
            sh = core[r, 3]
            if sh < 1e30 and _rect_hits(
                core[r, 0], core[r, 1], core[r, 2], xr + sh, xf - sh, hw - sh, col
            ):
                out[q] = HIT
                break


def decide_blocks(
    tubes: RolloutTubes, blocks: NDArray[np.int64], col: tuple[Any, ...]
) -> NDArray[np.int8]:
    """FREE / HIT / UNDECIDED for the blocks ``blocks`` (flat indices) on the lot of the
    collision model arrays ``col`` (exact body)."""
    out = np.zeros(len(blocks), dtype=np.int8)
    rect = np.array(tubes.rect, dtype=float)
    _decide(tubes.start, tubes.hull, tubes.core, rect, blocks.astype(np.int64), col, out)
    return out
