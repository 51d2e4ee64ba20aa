"""Where the collision pass of a reachable set spends its work, rollout by rollout.

The per-lot collision pass (:func:`~reachpark.planning._reach_kernel.free_grid_lanes`)
rolls out every pose of S_r and checks each step's grown body until the first hit. How
to make it faster depends on what the rollouts do in a given lot: how many collide,
where along the rollout the first hit is (a rollout whose start pose collides costs one
check; a free one costs every step), how many checks the cover clearance lets the pass
skip, and how many reach the exact separating-axis test. :func:`profile_collision_pass`
answers that for a set of start poses, with the same rollout, the same checks and the
same skipping rule as the pass (one image, no mirror), so its verdicts are the pass's:
a pose is in S_cfr exactly when its rollout has no hit (``tests/planning/
test_reach_profile.py``). ``python benchmarks/bench_reachable.py --profile 3`` prints it
for 7m-bottom and generated real bays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from reachpark.distance_field import df_lower_bound
from reachpark.errors import ConfigError
from reachpark.planning._reach_kernel import arc_step
from reachpark.planning.clothoid import curvature_law, step_length
from reachpark.planning.collision import CollisionModel, cover_radius, pose_check, sweep_growth

__all__ = ["PassProfile", "profile_collision_pass"]


@dataclass(frozen=True, eq=False)
class PassProfile:
    """Per rollout of a collision pass: its steps, first hit and checks.

    Attributes
    ----------
    steps : ndarray of int64
        Steps of the whole rollout (to the goal or its end).
    first_hit : ndarray of int64
        Step of the first hit (0: the start pose), -1 for a collision-free rollout.
    checks : ndarray of int64
        Checks the pass runs (the start pose's included; the skipped ones not), up to
        the first hit.
    exact : ndarray of int64
        Of those, the checks that reach the exact separating-axis test.
    """

    steps: NDArray[np.int64]
    first_hit: NDArray[np.int64]
    checks: NDArray[np.int64]
    exact: NDArray[np.int64]

    @property
    def free(self) -> NDArray[np.bool_]:
        """Whether each rollout is collision-free."""
        return self.first_hit < 0

    def summary(self) -> dict[str, Any]:
        """Counts and shares of the pass (plain data).

        ``stepped``: steps the pass advances (free rollouts to their end, colliding
        ones to their first hit); ``hit_at_start``: share of the colliding rollouts
        whose start pose collides; ``first_hit_q``: quartiles of the first hit's place
        along the colliding rollouts (0 start, 1 goal).

        Examples
        --------
        >>> p = PassProfile(*(np.array(v) for v in ([10, 10], [-1, 5], [4, 2], [1, 1])))
        >>> s = p.summary()
        >>> s["rollouts"], s["colliding"], s["stepped"], s["first_hit_q"]
        (2, 1, 15, [0.5, 0.5, 0.5])
        """
        free = self.free
        hit = ~free
        rel = self.first_hit[hit] / np.maximum(self.steps[hit], 1)
        stepped = int(self.steps[free].sum() + self.first_hit[hit].sum())
        n_hit = int(hit.sum())
        return {
            "rollouts": int(free.size),
            "colliding": n_hit,
            "hit_at_start": float((self.first_hit[hit] == 0).mean()) if n_hit else 0.0,
            "first_hit_q": [float(v) for v in np.quantile(rel, [0.25, 0.5, 0.75])] if n_hit else [],
            "stepped": stepped,
            "stepped_free": int(self.steps[free].sum()),
            "checks": int(self.checks.sum()),
            "exact": int(self.exact.sum()),
        }


def profile_collision_pass(
    poses: ArrayLike, law: tuple[float, ...], extra: float, model: CollisionModel
) -> PassProfile:
    """Roll out every start pose ``(N, 3)`` and record its steps, first hit and checks.

    Parameters
    ----------
    poses : array_like, shape (N, 3)
        Start poses (poses of S_r: the rollouts reach the goal).
    law : tuple of float
        The curvature law and rollout settings
        (:func:`~reachpark.planning.reachable.rollout_law`).
    extra : float
        The rollout allowance [m] (``planner.reachable.rollout_allowance``).
    model : CollisionModel
        The exact body on the lot (:func:`~reachpark.planning.collision.collision_model`).

    Returns
    -------
    PassProfile

    Examples
    --------
    >>> from reachpark.scenario import load_scenario
    >>> from reachpark.planning.collision import collision_model
    >>> from reachpark.planning.reachable import rollout_law
    >>> scen = load_scenario("7m-bottom")
    >>> cm = collision_model(scen.build_lot(), scen.vehicle)
    >>> law = rollout_law(scen.vehicle, scen.planner.clothoid)
    >>> p = profile_collision_pass([[8.0, 0.0, 1.2], [6.0, 0.0, 0.0]], law, 0.0, cm)
    >>> int(p.first_hit[1]), bool(p.first_hit[0] > 0), bool(p.steps[1] > 100)
    (-1, True, True)
    """
    if model.arrays[0] != 1:
        raise ConfigError(
            f"planner.reachable.body = {model.body.value!r}: the profile needs 'exact'"
        )
    p = np.ascontiguousarray(np.atleast_2d(np.asarray(poses, dtype=float)))
    if p.ndim != 2 or p.shape[1] != 3:
        raise ConfigError(f"poses of shape {p.shape}: expected (N, 3)")
    out = np.zeros((p.shape[0], 4), dtype=np.int64)
    _profile_kernel(p, np.asarray(law[:8], dtype=float), float(extra), model.arrays, out)
    return PassProfile(*(np.ascontiguousarray(out[:, i]) for i in range(4)))


@numba.njit(cache=True, inline="always")
def _reaches_exact(x, y, c, s, growth, col):  # pragma: no cover - numba
    """Whether :func:`pose_check` of the exact body runs its separating-axis test: no
    cover circle's clearance decides it."""
    offsets, half, hw, inner, dfv, x0, y0, res, slack = (
        col[1], col[2], col[3], col[5], col[9], col[10], col[11], col[12], col[13],
    )  # fmt: skip
    r_in = hw + growth - slack
    clear = 1e300
    for i in range(offsets.shape[0]):
        lb = df_lower_bound(dfv, x0, y0, res, x + offsets[i] * c, y + offsets[i] * s)
        if inner[i] and lb < r_in:
            return False
        clear = min(clear, lb)
    return clear <= math.hypot(half + growth, hw + growth)


@numba.njit(cache=True, parallel=True)
def _profile_kernel(poses, law, extra, col, out):  # pragma: no cover - numba
    """One rollout per pose with the pass's checks and skipping rule (the clearance
    proven at the last full check, less how far the cover centres moved since)."""
    d, kmax, ga, gb, xt, step, x_stop, max_len = law[0], law[1], law[2], law[3], law[4], \
        law[5], law[6], law[7]  # fmt: skip
    n_max = int(max_len / step) + 64
    rho = col[7]
    for q in numba.prange(poses.shape[0]):
        px, py, pp = poses[q, 0], poses[q, 1], poses[q, 2]
        c, s = math.cos(pp), math.sin(pp)
        hit = pose_check(px, py, c, s, extra, col)[0]
        first, checks, exact = (0 if hit else -1), 1, int(_reaches_exact(px, py, c, s, extra, col))
        anc, dsp, nst, dist = 0.0, 0.0, 0, 0.0
        while not (nst >= n_max or px <= x_stop + 1e-12 or dist > max_len):
            kap = curvature_law(px, py, pp, d, kmax, ga, gb, xt)
            sig = step_length(px, c, d, step, x_stop)
            h, chord, cm, sm, c, s = arc_step(px, py, c, s, kap, sig)
            grow = sweep_growth(chord, 2.0 * h, sig, rho) + extra
            inc = sig * (1.0 + rho * abs(kap)) + abs(h) * sig * 0.5
            mx, my = px - 0.5 * chord * cm, py - 0.5 * chord * sm
            px, py, pp = px - chord * cm, py - chord * sm, pp - 2.0 * h
            dist += sig
            nst += 1
            if first >= 0:
                continue
            dsp += inc
            if dsp + cover_radius(grow, col) >= anc:
                checks += 1
                exact += int(_reaches_exact(mx, my, cm, sm, grow, col))
                hit, anc = pose_check(mx, my, cm, sm, grow, col)
                dsp = inc
                if hit:
                    first = nst
        out[q, 0], out[q, 1], out[q, 2], out[q, 3] = nst, first, checks, exact
