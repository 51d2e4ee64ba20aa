"""The approximated clothoid single-reverse local planner (paper Sec. III-A).

A cubic ``y = f(x)`` through the goal (0, 0) with zero slope and through the current
pose with slope ``psi`` is replanned at every step while reversing; its curvature at
the current pose drives the steering ``delta = atan(kappa l)`` (saturated). The
singularity at ``x -> 0`` is removed with a *virtual towing distance* ``d``: the cubic
is fitted to a virtual goal ``d`` beyond the real one (``X = x + d``)::

    kappa = (4 X psi - 6 y) / X**2

which stays below ``(4 d |psi| + 6 |y|) / d**2`` as ``x -> 0`` (see DESIGN). The price
is a small residual at the goal, which the tolerances ``eps_y``, ``eps_psi`` absorb.

Two rollouts are provided: the geometric one with an arc-length step (exact circular
arcs per step; the path shape of a kinematic rollout does not depend on speed), used for
reachable sets and plans, and the paper's time-stepped one (eq. (2) at ``Ts`` with
``v = -nu x``), used to cross-check it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike

from reachpark._validate import check_int, check_positive
from reachpark.errors import ConfigError
from reachpark.path import Path
from reachpark.planning.config import CURVATURE_LAWS, ClothoidConfig
from reachpark.vehicle import VehicleParams

__all__ = [
    "CURVATURE_LAWS",
    "ClothoidConfig",
    "RolloutResult",
    "clothoid_curvature",
    "curvature_law",
    "max_steps",
    "rollout",
    "step_length",
]


@numba.njit(cache=True, inline="always")
def curvature_law(x, y, psi, d, kmax, ga, gb, xt):  # pragma: no cover - numba
    """The local planner's curvature at one pose (numba-callable, also from kernels):
    ``(ga X psi - gb y) / X**2`` with ``X = x + d``, scaled by ``(x / xt)**2`` over the
    last ``xt`` metres (bounding its gain there by ``gb / xt**2``), saturated at
    ``kmax``; ``(ga, gb, xt)`` are :attr:`ClothoidConfig.law_gains`."""
    X = x + d
    X = max(X, 1e-9)
    k = (ga * X * psi - gb * y) / (X * X)
    if x < xt:
        r = max(x, 0.0) / xt
        k *= r * r
    if k > kmax:
        k = kmax
    elif k < -kmax:
        k = -kmax
    return k


@numba.njit(cache=True, inline="always")
def step_length(x, cos_psi, d, step, x_stop):  # pragma: no cover - numba
    """Arc length of the next step of a geometric rollout (numba-callable, also from
    the reachable-set kernels, so that sets and plans take the same steps).

    ``step``, shortened near the goal to a quarter of ``X = x + d`` (the curvature
    law's gain grows as ``1 / X**2``, so a fixed step would be too coarse there; not
    below ``step / 10``), and so that the step ends at ``x = x_stop``.
    """
    sig = min(step, max(0.25 * (x + d), 0.1 * step))
    if cos_psi > 1e-3 and x - sig * cos_psi < x_stop:
        sig = max((x - x_stop) / cos_psi, 1e-6)
    return sig


def max_steps(max_len: float, step: float) -> int:
    """Step budget of a rollout of at most ``max_len`` [m] (the shortened steps near the
    goal included)."""
    return int(max_len / step) + 64


@numba.njit(cache=True, inline="always")
def _kappa(x, y, psi, d, kmax):  # pragma: no cover - numba
    """The paper's law (kept for callers without gains)."""
    return curvature_law(x, y, psi, d, kmax, 4.0, 6.0, 0.0)


@numba.njit(cache=True, inline="always")
def _arc_reverse(x, y, psi, k, sigma):  # pragma: no cover - numba
    """Exact reverse motion of length sigma along a circle of steering curvature k."""
    h = 0.5 * k * sigma
    if abs(h) < 1e-6:
        c = sigma * (1.0 - h * h / 6.0)
    else:
        c = math.sin(h) / h * sigma
    pm = psi - h
    return x - c * math.cos(pm), y - c * math.sin(pm), psi - 2.0 * h


@numba.njit(cache=True)
def _rollout_geometric(
    x, y, psi, d, kmax, ga, gb, xt, step, x_stop, max_len, record, rec_step
):  # pragma: no cover
    """Exact arcs of length ``step``; with ``record``, samples every ``rec_step`` or
    closer ALONG those arcs (the geometry does not depend on ``rec_step``)."""
    n_max = int(max_len / step) + 64
    m = max(1, int(math.ceil(step / rec_step - 1e-9)))
    n_rec = n_max * m + 1 if record else 1
    xs = np.empty(n_rec)
    ys = np.empty(n_rec)
    ps = np.empty(n_rec)
    ks = np.empty(n_rec)
    ss = np.empty(n_rec)
    n = 0
    s = 0.0
    ok = False
    for _ in range(n_max):
        k = curvature_law(x, y, psi, d, kmax, ga, gb, xt)
        if record:
            xs[n] = x
            ys[n] = y
            ps[n] = psi
            ks[n] = k
            ss[n] = s
            n += 1
        if x <= x_stop + 1e-12:
            ok = True
            break
        sig = step_length(x, math.cos(psi), d, step, x_stop)
        if record:
            for j in range(1, m):
                xj, yj, pj = _arc_reverse(x, y, psi, k, sig * j / m)
                xs[n] = xj
                ys[n] = yj
                ps[n] = pj
                ks[n] = k
                ss[n] = s + sig * j / m
                n += 1
        x, y, psi = _arc_reverse(x, y, psi, k, sig)
        s += sig
        if s > max_len:
            break
    if not record:
        xs[0] = x
        ys[0] = y
        ps[0] = psi
        ks[0] = 0.0
        ss[0] = s
        n = 1
    return ok, x, y, psi, xs[:n], ys[:n], ps[:n], ks[:n], ss[:n]


@numba.njit(cache=True)
def _rollout_time(  # pragma: no cover - numba
    x, y, psi, d, kmax, ga, gb, xt, wheelbase, ts, nu, vmax, x_stop, max_len
):
    n_max = 2_000_000
    xs = [x]
    ys = [y]
    ps = [psi]
    ks = [curvature_law(x, y, psi, d, kmax, ga, gb, xt)]
    ss = [0.0]
    s = 0.0
    ok = False
    for _ in range(n_max):
        if x <= x_stop:
            ok = True
            break
        v = -nu * x
        v = max(v, -vmax)
        k = curvature_law(x, y, psi, d, kmax, ga, gb, xt)
        delta = math.atan(k * wheelbase)
        x, y, psi = (
            x + ts * v * math.cos(psi),
            y + ts * v * math.sin(psi),
            psi + ts * v / wheelbase * math.tan(delta),
        )
        s += abs(v) * ts
        xs.append(x)
        ys.append(y)
        ps.append(psi)
        ks.append(curvature_law(x, y, psi, d, kmax, ga, gb, xt))
        ss.append(s)
        if s > max_len:
            break
    return ok, np.array(xs), np.array(ys), np.array(ps), np.array(ks), np.array(ss)


def clothoid_curvature(
    pose: ArrayLike, vehicle: VehicleParams, config: ClothoidConfig | None = None
) -> np.ndarray:
    """Curvature commanded by the local planner at pose(s) ``(..., 3)``, saturated."""
    cfg = config or ClothoidConfig()
    p = np.asarray(pose, dtype=float)
    X = np.maximum(p[..., 0] + cfg.towing_distance, 1e-9)
    ga, gb, xt = cfg.law_gains
    k = (ga * X * p[..., 2] - gb * p[..., 1]) / X**2
    if xt > 0:
        k = k * np.clip(p[..., 0] / xt, 0.0, 1.0) ** 2
    kmax = cfg.max_curvature(vehicle)
    return np.clip(k, -kmax, kmax)


@dataclass(frozen=True, eq=False)
class RolloutResult:
    """Outcome of one local-planner rollout.

    Attributes
    ----------
    success : bool
        The rollout reached ``x <= x_stop`` within the budget and ended within
        ``eps_y`` and ``eps_psi``.
    status : str
        ``"reached"``, ``"tolerance"`` (stopped, but outside the tolerances) or
        ``"budget"`` (step budget exhausted).
    message : str
        Human-readable explanation.
    path : Path
        The reverse path (direction -1 everywhere).
    final_pose : ndarray
        The last pose.
    """

    success: bool
    status: str
    message: str
    path: Path
    final_pose: np.ndarray


def rollout(
    pose: ArrayLike,
    vehicle: VehicleParams,
    config: ClothoidConfig | None = None,
    *,
    step: float | None = None,
    mode: str = "geometric",
) -> RolloutResult:
    """Roll the local planner out from ``pose`` in reverse to the goal.

    Parameters
    ----------
    pose : array_like, shape (3,)
        Start (intermediate) pose ``(x, y, psi)`` in the parking frame.
    vehicle : VehicleParams
        Wheelbase and steering limit.
    config : ClothoidConfig, optional
        Planner parameters; defaults if omitted.
    step : float, optional
        Arc-length step of the geometric rollout (its exact arcs); default
        ``config.step``, the step of the reachable set, so that a plan's local path is
        exactly the rollout that put its start pose into S_cfr. The path is sampled
        along those arcs every ``config.plan_step`` or closer.
    mode : {"geometric", "time"}
        ``"geometric"``: exact arcs of length ``step``; ``"time"``: the paper's eq. (2)
        at ``config.ts`` with ``v = -nu x`` limited to ``vehicle.max_speed``.

    Returns
    -------
    RolloutResult

    Examples
    --------
    >>> r = rollout((8.0, 0.0, 0.0), VehicleParams())
    >>> bool(r.success), round(float(r.final_pose[1]), 9)
    (True, 0.0)
    """
    cfg = config or ClothoidConfig()
    p = np.asarray(pose, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"pose = {pose!r}: expected three finite numbers (x, y, psi)")
    if mode == "geometric":
        st = cfg.step if step is None else check_positive("rollout", "step", step)
        ok, *_, xs, ys, ps, ks, ss = _rollout_geometric(
            p[0],
            p[1],
            p[2],
            cfg.towing_distance,
            cfg.max_curvature(vehicle),
            *cfg.law_gains,
            st,
            cfg.x_stop,
            cfg.max_length,
            True,
            min(st, cfg.plan_step),
        )
    elif mode == "time":
        ok, xs, ys, ps, ks, ss = _rollout_time(
            p[0],
            p[1],
            p[2],
            cfg.towing_distance,
            cfg.max_curvature(vehicle),
            *cfg.law_gains,
            vehicle.wheelbase,
            cfg.ts,
            cfg.nu,
            vehicle.max_speed,
            cfg.x_stop,
            cfg.max_length,
        )
    else:
        raise ConfigError(f"mode = {mode!r}: expected 'geometric' or 'time'")
    path = Path(ss, xs, ys, ps, ks, np.full(len(xs), -1, np.int8))
    final = path.end
    within = abs(final[1]) <= cfg.eps_y and abs(final[2]) <= cfg.eps_psi
    if not ok:
        status, msg = (
            "budget",
            (f"the rollout did not reach x <= {cfg.x_stop} m within {cfg.max_length} m of travel"),
        )
    elif not within:
        status, msg = (
            "tolerance",
            (
                f"the rollout ended at y = {final[1]:+.4f} m, psi = {final[2]:+.4f} rad, outside "
                f"eps_y = {cfg.eps_y} m / eps_psi = {cfg.eps_psi:.4f} rad"
            ),
        )
    else:
        status, msg = "reached", "the rollout reached the goal within the tolerances"
    return RolloutResult(ok and within, status, msg, path, final)


def _check_steps(n: int) -> int:  # used by the reachable set for step budgets
    return check_int("planner.clothoid", "steps", n, minimum=1)
