"""Reeds-Shepp curves: shortest paths of a car that drives forward and backward.

The shortest path between two poses for a vehicle with a minimum turning radius ``r``
that may reverse is one of 48 *words* of circular arcs (``L``, ``R``) and straight
lines (``S``) (Reeds & Shepp, 1990, Pacific J. Math. 145(2)). The words come in the
families CSC, CCC, CCCC, CCSC and CCSCC; each base formula is evaluated four times,
plain, *time-flipped* (driving direction reversed) and *reflected* (left and right
swapped), and the three- and four-segment families also *backwards* (the path read in
reverse), as in OMPL's ``ReedsSheppStateSpace``.

The formula evaluation runs in numba (about a microsecond per query), because Hybrid A*
calls it as a heuristic and for analytic expansions thousands of times per plan.

Conventions: poses are ``(x, y, psi)`` of the rear-axle centre; segment lengths are
signed arc lengths in metres (negative = reverse); curvature of a sampled path is the
curvature of the *steering* (``+1/r`` for ``L``, ``-1/r`` for ``R``, ``0`` for ``S``) in
either driving direction, as :class:`reachpark.path.Path` expects.

Examples
--------
>>> p = reeds_shepp_path((0.0, 0.0, 0.0), (-3.0, 0.0, 0.0), 4.0)
>>> p.segment_types, p.lengths
(('S',), (-3.0,))
>>> round(reeds_shepp_distance((0, 0, 0), (4.0, 4.0, np.pi / 2), 4.0), 6)
6.283185
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from reachpark._validate import check_finite, check_positive
from reachpark.errors import ConfigError
from reachpark.path import Path

__all__ = [
    "LEFT",
    "RIGHT",
    "STRAIGHT",
    "WORD_TYPES",
    "ReedsSheppPath",
    "reeds_shepp_distance",
    "reeds_shepp_distances",
    "reeds_shepp_path",
    "reeds_shepp_paths",
    "shortest_length",
    "word_candidates",
]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
# Tolerance on the sign of a segment parameter (OMPL uses 10 machine epsilons).
_ZERO = 10.0 * np.finfo(float).eps
# Number of candidate words the formula search produces at most.
_N_CAND = 44
# Segments shorter than this (normalised by r) are numerical zeros and are dropped.
_SEG_EPS = 1e-10

#: Segment codes of :data:`WORD_TYPES` (0: no segment).
_NOP, LEFT, STRAIGHT, RIGHT = 0, 1, 2, 3
_CODE_TO_CHAR = {LEFT: "L", STRAIGHT: "S", RIGHT: "R"}
_CHAR_TO_CODE = {v: k for k, v in _CODE_TO_CHAR.items()}

#: The 18 segment-type patterns (OMPL's reedsSheppPathType), one row of five segment
#: codes per word id; the sign of each length gives the driving direction, so these
#: cover all 48 words.
WORD_TYPES = np.array(
    [
        [LEFT, RIGHT, LEFT, _NOP, _NOP],  # 0
        [RIGHT, LEFT, RIGHT, _NOP, _NOP],  # 1
        [LEFT, RIGHT, LEFT, RIGHT, _NOP],  # 2
        [RIGHT, LEFT, RIGHT, LEFT, _NOP],  # 3
        [LEFT, RIGHT, STRAIGHT, LEFT, _NOP],  # 4
        [RIGHT, LEFT, STRAIGHT, RIGHT, _NOP],  # 5
        [LEFT, STRAIGHT, RIGHT, LEFT, _NOP],  # 6
        [RIGHT, STRAIGHT, LEFT, RIGHT, _NOP],  # 7
        [LEFT, RIGHT, STRAIGHT, RIGHT, _NOP],  # 8
        [RIGHT, LEFT, STRAIGHT, LEFT, _NOP],  # 9
        [RIGHT, STRAIGHT, RIGHT, LEFT, _NOP],  # 10
        [LEFT, STRAIGHT, LEFT, RIGHT, _NOP],  # 11
        [LEFT, STRAIGHT, RIGHT, _NOP, _NOP],  # 12
        [RIGHT, STRAIGHT, LEFT, _NOP, _NOP],  # 13
        [LEFT, STRAIGHT, LEFT, _NOP, _NOP],  # 14
        [RIGHT, STRAIGHT, RIGHT, _NOP, _NOP],  # 15
        [LEFT, RIGHT, STRAIGHT, LEFT, RIGHT],  # 16
        [RIGHT, LEFT, STRAIGHT, RIGHT, LEFT],  # 17
    ],
    dtype=np.int64,
)


# --------------------------------------------------------------------------- numba core
@njit(cache=True)
def _mod2pi(x: float) -> float:
    if -_PI <= x <= _PI:
        return x
    v = np.fmod(x, _TWO_PI)
    if v < -_PI:
        v += _TWO_PI
    elif v > _PI:
        v -= _TWO_PI
    return v


@njit(cache=True)
def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _mod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _mod2pi(t1 + _PI) if t2 < 0 else _mod2pi(t1)
    omega = _mod2pi(tau - u + v - phi)
    return tau, omega


@njit(cache=True)
def _formula(
    fid: int, q: tuple[float, float, float, float, float]
) -> tuple[bool, float, float, float]:
    """Base formulas of Reeds & Shepp (8.1-8.11, with OMPL's corrections), unit radius;
    ``q = (x, y, phi, sin(phi), cos(phi))``."""
    x, y, phi, sphi, cphi = q
    if fid == 0:  # 8.1 L+S+L+
        xi = x - sphi
        eta = y - 1.0 + cphi
        u = math.sqrt(xi * xi + eta * eta)
        t = math.atan2(eta, xi)
        if t >= -_ZERO:
            v = _mod2pi(phi - t)
            if v >= -_ZERO:
                return True, t, u, v
        return False, 0.0, 0.0, 0.0
    if fid == 1:  # 8.2 L+S+R+
        xi = x + sphi
        eta = y - 1.0 - cphi
        u1 = xi * xi + eta * eta
        if u1 >= 4.0:
            t1 = math.atan2(eta, xi)
            u = math.sqrt(u1 - 4.0)
            theta = math.atan2(2.0, u)
            t = _mod2pi(t1 + theta)
            v = _mod2pi(t - phi)
            if t >= -_ZERO and v >= -_ZERO:
                return True, t, u, v
        return False, 0.0, 0.0, 0.0
    if fid == 2:  # 8.3/8.4 L+R-L
        xi = x - sphi
        eta = y - 1.0 + cphi
        u1 = math.sqrt(xi * xi + eta * eta)
        if u1 <= 4.0:
            theta = math.atan2(eta, xi)
            u = -2.0 * math.asin(0.25 * u1)
            t = _mod2pi(theta + 0.5 * u + _PI)
            v = _mod2pi(phi - t + u)
            if t >= -_ZERO and u <= _ZERO:
                return True, t, u, v
        return False, 0.0, 0.0, 0.0
    if fid == 3:  # 8.7 L+R+u L-u R-
        xi = x + sphi
        eta = y - 1.0 - cphi
        rho = 0.25 * (2.0 + math.sqrt(xi * xi + eta * eta))
        if rho <= 1.0:
            u = math.acos(rho)
            t, v = _tau_omega(u, -u, xi, eta, phi)
            if t >= -_ZERO and v <= _ZERO:
                return True, t, u, v
        return False, 0.0, 0.0, 0.0
    if fid == 4:  # 8.8 L+R-u L-u R+
        xi = x + sphi
        eta = y - 1.0 - cphi
        rho = (20.0 - xi * xi - eta * eta) / 16.0
        if 0.0 <= rho <= 1.0:
            u = -math.acos(rho)
            if u >= -_HALF_PI:
                t, v = _tau_omega(u, u, xi, eta, phi)
                if t >= -_ZERO and v >= -_ZERO:
                    return True, t, u, v
        return False, 0.0, 0.0, 0.0
    if fid == 5:  # 8.9 L+R-(pi/2) S- L-
        xi = x - sphi
        eta = y - 1.0 + cphi
        rho = math.sqrt(xi * xi + eta * eta)
        if rho >= 2.0:
            theta = math.atan2(eta, xi)
            r = math.sqrt(rho * rho - 4.0)
            u = 2.0 - r
            t = _mod2pi(theta + math.atan2(r, -2.0))
            v = _mod2pi(phi - _HALF_PI - t)
            if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
                return True, t, u, v
        return False, 0.0, 0.0, 0.0
    if fid == 6:  # 8.10 L+R-(pi/2) S- R-
        xi = x + sphi
        eta = y - 1.0 - cphi
        rho = math.sqrt(xi * xi + eta * eta)
        if rho >= 2.0:
            t = math.atan2(xi, -eta)
            u = 2.0 - rho
            v = _mod2pi(t + _HALF_PI - phi)
            if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
                return True, t, u, v
        return False, 0.0, 0.0, 0.0
    # fid == 7: 8.11 L+R-(pi/2) S- L-(pi/2) R+
    xi = x + sphi
    eta = y - 1.0 - cphi
    rho = math.sqrt(xi * xi + eta * eta)
    if rho >= 2.0:
        u = 4.0 - math.sqrt(rho * rho - 4.0)
        if u <= _ZERO:
            t = _mod2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
            v = _mod2pi(t - phi)
            if t >= -_ZERO and v >= -_ZERO:
                return True, t, u, v
    return False, 0.0, 0.0, 0.0


# Families: (formula id, word if plain, word if reflected, pattern id, backwards).
# Pattern ids map (t, u, v) to the five segment parameters:
#   0: (t, u, v)   1: (v, u, t)   2: (t, u, -u, v)   3: (t, u, u, v)
#   4: (t, -pi/2, u, v)   5: (v, u, -pi/2, t)   6: (t, -pi/2, u, -pi/2, v)
_FAMILIES = np.array(
    [
        [0, 14, 15, 0, 0],  # CSC, same turns
        [1, 12, 13, 0, 0],  # CSC, opposite turns
        [2, 0, 1, 0, 0],  # C|C|C and C|CC
        [2, 0, 1, 1, 1],  # CC|C
        [3, 2, 3, 2, 0],  # CCu|CuC
        [4, 2, 3, 3, 0],  # C|CuCu|C
        [5, 4, 5, 4, 0],  # C|C(pi/2)SC
        [6, 8, 9, 4, 0],  # C|C(pi/2)SC
        [5, 6, 7, 5, 1],  # CSC(pi/2)|C
        [6, 10, 11, 5, 1],  # CSC(pi/2)|C
        [7, 16, 17, 6, 0],  # C|C(pi/2)SC(pi/2)|C
    ],
    dtype=np.int64,
)


@njit(cache=True, inline="always")
def _variant_signs(variant: int) -> tuple[float, float, float]:  # pragma: no cover
    """Signs (x, y, phi) of a word variant: 0 plain, 1 time flip, 2 reflect, 3 both."""
    sx = -1.0 if variant in (1, 3) else 1.0
    sy = -1.0 if variant in (2, 3) else 1.0
    sphi = -1.0 if variant in (1, 2) else 1.0
    return sx, sy, sphi


@njit(cache=True)
def _candidates_unit(
    x: float, y: float, phi: float, words: NDArray[np.int64], params: NDArray[np.float64]
) -> int:
    """Fill ``words[k]`` / ``params[k, :5]`` with all valid words for the unit-radius
    query ``(x, y, phi)`` (goal relative to the start); return their number."""
    cp = math.cos(phi)
    sp = math.sin(phi)
    xb = x * cp + y * sp
    yb = x * sp - y * cp
    n = 0
    for f in range(_FAMILIES.shape[0]):
        fid = _FAMILIES[f, 0]
        pat = _FAMILIES[f, 3]
        bx, by = (xb, yb) if _FAMILIES[f, 4] == 1 else (x, y)
        for variant in range(4):
            sx, sy, sphi = _variant_signs(variant)
            ok, t, u, v = _formula(fid, (sx * bx, sy * by, sphi * phi, sphi * sp, cp))
            if not ok:
                continue
            word = _FAMILIES[f, 2] if variant >= 2 else _FAMILIES[f, 1]
            sg = sx
            for j in range(5):
                params[n, j] = 0.0
            if pat == 0:
                params[n, 0] = t
                params[n, 1] = u
                params[n, 2] = v
            elif pat == 1:
                params[n, 0] = v
                params[n, 1] = u
                params[n, 2] = t
            elif pat == 2:
                params[n, 0] = t
                params[n, 1] = u
                params[n, 2] = -u
                params[n, 3] = v
            elif pat == 3:
                params[n, 0] = t
                params[n, 1] = u
                params[n, 2] = u
                params[n, 3] = v
            elif pat == 4:
                params[n, 0] = t
                params[n, 1] = -_HALF_PI
                params[n, 2] = u
                params[n, 3] = v
            elif pat == 5:
                params[n, 0] = v
                params[n, 1] = u
                params[n, 2] = -_HALF_PI
                params[n, 3] = t
            else:
                params[n, 0] = t
                params[n, 1] = -_HALF_PI
                params[n, 2] = u
                params[n, 3] = -_HALF_PI
                params[n, 4] = v
            for j in range(5):
                params[n, j] *= sg
            words[n] = word
            n += 1
    return n


@njit(cache=True)
def _relative(
    p0: tuple[float, float, float], p1: tuple[float, float, float], r: float
) -> tuple[float, float, float]:
    x0, y0, th0 = p0
    x1, y1, th1 = p1
    dx = x1 - x0
    dy = y1 - y0
    c = math.cos(th0)
    s = math.sin(th0)
    return (c * dx + s * dy) / r, (-s * dx + c * dy) / r, th1 - th0


@njit(cache=True)
def _min_length_unit(x: float, y: float, phi: float) -> float:
    """Length of the shortest word for the unit-radius query (no word stored); the
    families with a fixed quarter turn are skipped once they cannot be shorter."""
    cp = math.cos(phi)
    sp = math.sin(phi)
    xb = x * cp + y * sp
    yb = x * sp - y * cp
    best = np.inf
    for f in range(_FAMILIES.shape[0]):
        fid = _FAMILIES[f, 0]
        pat = _FAMILIES[f, 3]
        extra = _PI if pat == 6 else (_HALF_PI if pat >= 4 else 0.0)
        if extra >= best:
            continue
        bx, by = (xb, yb) if _FAMILIES[f, 4] == 1 else (x, y)
        for variant in range(4):
            sx, sy, sphi = _variant_signs(variant)
            ok, t, u, v = _formula(fid, (sx * bx, sy * by, sphi * phi, sphi * sp, cp))
            if not ok:
                continue
            total = abs(t) + abs(u) + abs(v) + extra
            if pat in (2, 3):
                total += abs(u)
            best = min(best, total)
    return best


@njit(cache=True)
def shortest_length(
    p0: tuple[float, float, float], p1: tuple[float, float, float], r: float
) -> float:
    """Length [m] of the shortest Reeds-Shepp path from pose ``p0`` to ``p1`` with
    turning radius ``r`` (numba-callable; :func:`reeds_shepp_distance` from Python)."""
    x, y, phi = _relative(p0, p1, r)
    return _min_length_unit(x, y, phi) * r


@njit(cache=True)
def _rs_lengths_many(
    starts: NDArray[np.float64], p1: tuple[float, float, float], r: float
) -> NDArray[np.float64]:
    out = np.empty(starts.shape[0])
    for i in range(starts.shape[0]):
        out[i] = shortest_length((starts[i, 0], starts[i, 1], starts[i, 2]), p1, r)
    return out


@njit(cache=True)
def word_candidates(
    p0: tuple[float, float, float], p1: tuple[float, float, float], r: float
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """All candidate words from pose ``p0`` to ``p1`` with turning radius ``r``, sorted
    by length (numba-callable): word ids (rows of :data:`WORD_TYPES`) and their five
    signed segment lengths [m] (negative: reverse)."""
    x, y, phi = _relative(p0, p1, r)
    words = np.empty(_N_CAND, np.int64)
    params = np.empty((_N_CAND, 5))
    n = _candidates_unit(x, y, phi, words, params)
    totals = np.empty(n)
    for k in range(n):
        total = 0.0
        for j in range(5):
            total += abs(params[k, j])
        totals[k] = total
    order = np.argsort(totals, kind="mergesort")
    return words[order], params[order] * r


@njit(cache=True)
def _seg_end(
    code: int, pose: tuple[float, float, float], a: float, r: float
) -> tuple[float, float, float]:
    """Pose after a signed arc length ``a`` [m] of segment type ``code`` from ``pose``."""
    x, y, th = pose
    if code == LEFT:
        phi = a / r
        return (
            x + r * (math.sin(th + phi) - math.sin(th)),
            y + r * (math.cos(th) - math.cos(th + phi)),
            th + phi,
        )
    if code == RIGHT:
        phi = a / r
        return (
            x + r * (math.sin(th) - math.sin(th - phi)),
            y + r * (math.cos(th - phi) - math.cos(th)),
            th - phi,
        )
    return x + a * math.cos(th), y + a * math.sin(th), th


@njit(cache=True)
def _rs_sample(
    p0: tuple[float, float, float],
    codes: NDArray[np.int64],
    lengths: NDArray[np.float64],
    r: float,
    step: float,
) -> NDArray[np.float64]:
    """Sample a word at most ``step`` apart; rows ``(s, x, y, psi, kappa, direction)``.

    Segments of the same direction share their joint sample; at a change of direction
    the joint pose is repeated with the new direction (a cusp).
    """
    x0, y0, th0 = p0
    nseg = codes.shape[0]
    total = 1
    for i in range(nseg):
        total += math.ceil(abs(lengths[i]) / step) + 1
    out = np.empty((total, 6))
    out[0, 0] = 0.0
    out[0, 1] = x0
    out[0, 2] = y0
    out[0, 3] = th0
    d0 = 1.0
    k0 = 0.0
    if nseg > 0:
        d0 = 1.0 if lengths[0] >= 0 else -1.0
        k0 = 1.0 / r if codes[0] == LEFT else (-1.0 / r if codes[0] == RIGHT else 0.0)
    out[0, 4] = k0
    out[0, 5] = d0
    m = 1
    x, y, th, s = x0, y0, th0, 0.0
    prev_dir = d0
    for i in range(nseg):
        seg_len = lengths[i]
        code = codes[i]
        d = 1.0 if seg_len >= 0 else -1.0
        kap = 1.0 / r if code == LEFT else (-1.0 / r if code == RIGHT else 0.0)
        if d != prev_dir:
            out[m, 0] = s
            out[m, 1] = x
            out[m, 2] = y
            out[m, 3] = th
            out[m, 4] = kap
            out[m, 5] = d
            m += 1
        n = max(1, math.ceil(abs(seg_len) / step))
        for j in range(1, n + 1):
            a = seg_len if j == n else seg_len * j / n
            xx, yy, tt = _seg_end(code, (x, y, th), a, r)
            out[m, 0] = s + abs(a)
            out[m, 1] = xx
            out[m, 2] = yy
            out[m, 3] = tt
            out[m, 4] = kap
            out[m, 5] = d
            m += 1
        x, y, th = _seg_end(code, (x, y, th), seg_len, r)
        s += abs(seg_len)
        prev_dir = d
    return out[:m]


# ----------------------------------------------------------------------- Python API
def _pose(name: str, pose: ArrayLike) -> tuple[float, float, float]:
    try:
        arr = np.asarray(pose, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} = {pose!r}: expected a pose (x, y, psi)") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} = {pose!r}: expected a finite pose (x, y, psi)")
    return float(arr[0]), float(arr[1]), float(arr[2])


@dataclass(frozen=True)
class ReedsSheppPath:
    """One Reeds-Shepp word between two poses.

    Attributes
    ----------
    start, goal : tuple of float
        Start and goal poses ``(x, y, psi)`` [m, m, rad].
    turning_radius : float
        Turning radius ``r`` of the arcs [m].
    segment_types : tuple of str
        ``'L'`` (left arc), ``'S'`` (straight), ``'R'`` (right arc) per segment.
    lengths : tuple of float
        Signed arc length of each segment [m]; negative means reverse.
    length : float
        Total travelled length ``sum(abs(lengths))`` [m].
    """

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    turning_radius: float
    segment_types: tuple[str, ...]
    lengths: tuple[float, ...]
    length: float

    @property
    def n_cusps(self) -> int:
        """Number of direction changes along the word."""
        signs = [1 if v >= 0 else -1 for v in self.lengths]
        return sum(1 for a, b in itertools.pairwise(signs) if a != b)

    @property
    def word(self) -> str:
        """The word with directions, e.g. ``'L+S+R-'``."""
        return "".join(
            f"{t}{'+' if v >= 0 else '-'}"
            for t, v in zip(self.segment_types, self.lengths, strict=True)
        )

    def sample_array(self, step: float) -> NDArray[np.float64]:
        """Samples as an ``(N, 6)`` array ``(s, x, y, psi, kappa, direction)``.

        The last sample is set exactly to the goal (its heading is the goal heading
        plus the multiple of ``2 pi`` that keeps the heading continuous).
        """
        step = check_positive("step", "step", step)
        codes = np.array([_CHAR_TO_CODE[c] for c in self.segment_types], dtype=np.int64)
        lens = np.array(self.lengths, dtype=float)
        out = _rs_sample(self.start, codes, lens, self.turning_radius, step)
        gx, gy, gpsi = self.goal
        out[-1, 1] = gx
        out[-1, 2] = gy
        out[-1, 3] = gpsi + _TWO_PI * round((out[-1, 3] - gpsi) / _TWO_PI)
        # A cusp just before the end shares the end pose.
        if len(out) > 1 and out[-2, 0] == out[-1, 0]:
            out[-2, 1:4] = out[-1, 1:4]
        return out

    def sample(self, step: float) -> Path:
        """Sample the word at most ``step`` metres apart, as a :class:`Path`.

        Arc geometry is exact; curvature is ``+1/r`` on ``L``, ``-1/r`` on ``R`` and
        ``0`` on ``S``; at each change of direction the cusp pose is repeated with the
        new direction. The last sample is exactly the goal.
        """
        a = self.sample_array(step)
        return Path(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5].astype(np.int8))


def _make_path(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    r: float,
    word: int,
    seg: NDArray[np.float64],
) -> ReedsSheppPath:
    types: list[str] = []
    lens: list[float] = []
    for j in range(5):
        code = int(WORD_TYPES[word, j])
        if code == _NOP or abs(seg[j]) <= _SEG_EPS * r:
            continue
        types.append(_CODE_TO_CHAR[code])
        lens.append(float(seg[j]))
    return ReedsSheppPath(
        start=start,
        goal=goal,
        turning_radius=r,
        segment_types=tuple(types),
        lengths=tuple(lens),
        length=float(sum(abs(v) for v in lens)),
    )


def reeds_shepp_paths(
    start: ArrayLike, goal: ArrayLike, turning_radius: float
) -> list[ReedsSheppPath]:
    """All Reeds-Shepp candidate words from ``start`` to ``goal``, shortest first.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        Poses ``(x, y, psi)`` [m, m, rad].
    turning_radius : float
        Minimum turning radius [m], > 0.

    Returns
    -------
    list of ReedsSheppPath
        Every distinct valid word the formulas produce (at most 44), sorted by total
        length. The first one is the shortest path.
    """
    s = _pose("start", start)
    g = _pose("goal", goal)
    r = check_positive("", "turning_radius", turning_radius)
    words, segs = word_candidates(s, g, r)
    out: list[ReedsSheppPath] = []
    seen: set[tuple] = set()
    for k, w in enumerate(words):
        p = _make_path(s, g, r, int(w), segs[k])
        key = (p.segment_types, tuple(round(v, 9) for v in p.lengths))
        if key not in seen:
            seen.add(key)
            out.append(p)
    out.sort(key=lambda p: p.length)
    return out


def reeds_shepp_path(
    start: ArrayLike, goal: ArrayLike, turning_radius: float
) -> ReedsSheppPath | None:
    """The shortest Reeds-Shepp path from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        Poses ``(x, y, psi)`` [m, m, rad].
    turning_radius : float
        Minimum turning radius [m], > 0.

    Returns
    -------
    ReedsSheppPath or None
        The shortest word; ``None`` only if no formula succeeds (which does not happen
        for finite input, but is reported rather than raised).
    """
    paths = reeds_shepp_paths(start, goal, turning_radius)
    return paths[0] if paths else None


def reeds_shepp_distance(start: ArrayLike, goal: ArrayLike, turning_radius: float) -> float:
    """Length [m] of the shortest Reeds-Shepp path from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        Poses ``(x, y, psi)`` [m, m, rad].
    turning_radius : float
        Minimum turning radius [m], > 0.
    """
    s = _pose("start", start)
    g = _pose("goal", goal)
    r = check_positive("", "turning_radius", turning_radius)
    return float(shortest_length(s, g, r))


def reeds_shepp_distances(
    starts: ArrayLike, goal: ArrayLike, turning_radius: float
) -> NDArray[np.float64]:
    """Vectorised :func:`reeds_shepp_distance` from many starts to one goal.

    Parameters
    ----------
    starts : array_like, shape (N, 3)
        Start poses.
    goal : array_like, shape (3,)
        Goal pose.
    turning_radius : float
        Minimum turning radius [m], > 0.

    Returns
    -------
    ndarray, shape (N,)
        Shortest path lengths [m].
    """
    st = np.ascontiguousarray(np.atleast_2d(np.asarray(starts, dtype=float)))
    if st.ndim != 2 or st.shape[1] != 3:
        raise ConfigError(f"starts: shape {st.shape}, expected (N, 3)")
    if not np.all(np.isfinite(st)):
        raise ConfigError("starts: expected finite poses")
    g = _pose("goal", goal)
    r = check_finite("", "turning_radius", turning_radius)
    r = check_positive("", "turning_radius", r)
    return _rs_lengths_many(st, g, r)
