"""The QP of the lateral MPC (:mod:`reachpark.control.mpc`): its sparsity patterns,
the OSQP problem set up once, the per-step data and the per-step calls into OSQP.

The QP (states and inputs as variables) is built ONCE with a fixed sparsity pattern
that keeps every time-varying entry even when it is zero; each step fills the
preallocated data arrays in place (:func:`step_data`, one compiled pass over the
horizon) and hands them to OSQP (:class:`QPCalls`): no array of the step is allocated
anew except those of numpy's trigonometric functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp
from numba import njit
from numpy.typing import NDArray

from reachpark.control.config import MPCConfig

__all__ = [
    "ConstraintPattern",
    "CostPattern",
    "QPCalls",
    "constraint_pattern",
    "cost_pattern",
    "csc_index",
    "osqp_problem",
    "step_data",
]


def csc_index(M: sp.csc_matrix, r: int, c: int) -> int:
    """Position of the entry ``(r, c)`` in the data of the CSC matrix ``M``."""
    start, stop = M.indptr[c], M.indptr[c + 1]
    hit = np.flatnonzero(M.indices[start:stop] == r)
    if len(hit) != 1:
        raise RuntimeError(f"entry ({r}, {c}) missing from the sparsity pattern")
    return int(start + hit[0])


@dataclass(frozen=True, eq=False)
class CostPattern:
    """The QP's cost matrix ``P = 2 H`` (upper triangle) and its time-varying entries."""

    P: sp.csc_matrix
    #: Stage weights of the scaled states ``(e_lat, e_psi, delta)``.
    weights: NDArray[np.float64]
    #: Data positions of the terminal block's 6 upper entries, and their (row, col)
    #: within the block.
    term_idx: NDArray[np.int64]
    term_rc: list[tuple[int, int]]
    #: Data positions of the lateral weights of stages 1 .. N - 1.
    lat_idx: NDArray[np.int64]


def cost_pattern(cfg: MPCConfig, n_h: int, sc: NDArray[np.float64]) -> CostPattern:
    """Stage costs on the states 1 .. N - 1 and the inputs, a placeholder terminal
    block (all its upper entries kept in the pattern)."""
    nxv = 3 * (n_h + 1)
    nv = nxv + n_h
    H = np.zeros((nv, nv))
    w = np.array([cfg.q_lat, cfg.q_psi, cfg.q_steer]) * sc**2
    for k in range(1, n_h):
        for j in range(3):
            H[3 * k + j, 3 * k + j] += w[j]
    for k in range(n_h):
        u, d = nxv + k, 3 * k + 2
        H[u, u] += cfg.r_steer + cfg.r_rate
        H[d, d] += cfg.r_rate
        H[d, u] += -cfg.r_rate
        H[u, d] += -cfg.r_rate
    t0, t1 = 3 * n_h, 3 * n_h + 2  # first and last row of the terminal block
    rows, cols, vals = [], [], []
    for r in range(nv):
        for c in range(r, nv):
            in_term = r >= t0 and c <= t1
            if H[r, c] != 0.0 or in_term:
                rows.append(r)
                cols.append(c)
                vals.append(2.0 * H[r, c] if not in_term else 1.0)
    Pm = sp.csc_matrix((vals, (rows, cols)), shape=(nv, nv))
    Pm.sort_indices()
    upper = [(r, c) for r in range(t0, t1 + 1) for c in range(r, t1 + 1)]
    return CostPattern(
        P=Pm,
        weights=w,
        term_idx=np.array([csc_index(Pm, r, c) for r, c in upper], dtype=np.int64),
        term_rc=[(r - t0, c - t0) for r, c in upper],
        lat_idx=np.array([csc_index(Pm, 3 * k, 3 * k) for k in range(1, n_h)], dtype=np.int64),
    )


@dataclass(frozen=True, eq=False)
class ConstraintPattern:
    """The QP's constraint matrix: initial state, dynamics, steering, command and
    rate bounds (in this order of rows)."""

    A: sp.csc_matrix
    #: Data positions of the time-varying dynamics entries, 3 per step:
    #: ``v dt`` (e_lat row), ``-v dt kappa^2`` and ``v dt b`` (e_psi row).
    var_idx: NDArray[np.int64]
    dyn_row0: int
    n_eq: int
    bound_row0: int
    rate_row0: int


def constraint_pattern(n_h: int, a: float) -> ConstraintPattern:
    """Rows of the constraints with 1.0 placeholders for the entries that vary per
    step (they may be 0 but stay in the pattern)."""
    nxv = 3 * (n_h + 1)
    ar, ac, av = [0, 1, 2], [0, 1, 2], [1.0, 1.0, 1.0]  # initial state
    row = dyn_row0 = 3
    var_pos: list[tuple[int, int]] = []  # (row, col) of the time-varying entries
    for k in range(n_h):
        x0, x1, u = 3 * k, 3 * (k + 1), nxv + k
        ar += [row, row, row]  # e_lat
        ac += [x1, x0, x0 + 1]
        av += [-1.0, 1.0, 1.0]
        ar += [row + 1] * 4  # e_psi
        ac += [x1 + 1, x0, x0 + 1, x0 + 2]
        av += [-1.0, 1.0, 1.0, 1.0]
        ar += [row + 2, row + 2]  # delta
        ac += [x1 + 2, u]
        av += [-1.0, 1.0 - a]
        if a != 0.0:
            ar.append(row + 2)
            ac.append(x0 + 2)
            av.append(a)
        var_pos += [(row, x0 + 1), (row + 1, x0), (row + 1, x0 + 2)]
        row += 3
    n_eq = bound_row0 = row
    for k in range(1, n_h + 1):  # steering bounds
        ar.append(row)
        ac.append(3 * k + 2)
        av.append(1.0)
        row += 1
    for k in range(n_h):  # command bounds
        ar.append(row)
        ac.append(nxv + k)
        av.append(1.0)
        row += 1
    rate_row0 = row
    for k in range(n_h):  # rate: u_k - delta_k
        ar += [row, row]
        ac += [nxv + k, 3 * k + 2]
        av += [1.0, -1.0]
        row += 1
    Am = sp.csc_matrix((av, (ar, ac)), shape=(row, nxv + n_h))
    Am.sort_indices()
    return ConstraintPattern(
        A=Am,
        var_idx=np.array([csc_index(Am, r, c) for r, c in var_pos], dtype=np.int64),
        dyn_row0=dyn_row0,
        n_eq=n_eq,
        bound_row0=bound_row0,
        rate_row0=rate_row0,
    )


def osqp_problem(
    P: sp.csc_matrix,
    q: NDArray[np.float64],
    A: sp.csc_matrix,
    lo: NDArray[np.float64],
    up: NDArray[np.float64],
    cfg: MPCConfig,
) -> osqp.OSQP:
    """The OSQP problem, set up once (every step only updates its data)."""
    prob = osqp.OSQP()
    prob.setup(
        P,
        q,
        A,
        lo,
        up,
        eps_abs=cfg.eps_abs,
        eps_rel=cfg.eps_rel,
        max_iter=cfg.max_iter,
        polishing=cfg.polishing,
        check_termination=cfg.check_termination,
        warm_starting=True,
        # a fixed rho-adaptation interval: OSQP's default (0) adapts on measured
        # setup time, which makes results depend on machine load
        adaptive_rho_interval=25,
        verbose=False,
    )
    return prob


@njit(cache=True, error_model="numpy")
def step_data(
    va: NDArray[np.float64],
    kap: NDArray[np.float64],
    dff: NDArray[np.float64],
    tan_dfo: NDArray[np.float64],
    cos_dfo: NDArray[np.float64],
    e_lat_ff: NDArray[np.float64],
    e_psi_ff: NDArray[np.float64],
    z0: NDArray[np.float64],
    par: NDArray[np.float64],
    Ax: NDArray[np.float64],
    lo: NDArray[np.float64],
    up: NDArray[np.float64],
    ref: NDArray[np.float64],
    q: NDArray[np.float64],
    wl: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled (tests/control/test_mpc_qp.py: bit for bit)
    """One step's QP data in place: the dynamics entries ``Ax``, the bounds of the
    initial state and of the dynamics rows, the reference ``ref``, the linear cost
    ``q`` of the stages 0 .. N - 1 and the inputs, the lateral weights ``wl``.

    ``par = (dt (1 + scale), 1 + gain, l, sl, sp, w_lat, w_psi, w_steer, r_steer,
    lat_speed_ref, dyn_row0)``. Every entry is the double the elementwise numpy
    expressions of the model give (the same operations in the same order; the
    trigonometric functions come from numpy)."""
    n_h = va.shape[0]
    nxv = 3 * (n_h + 1)
    dtsc, gk, l, sl, sp_ = par[0], par[1], par[2], par[3], par[4]
    w0, w1, w2, r_steer, lat_ref = par[5], par[6], par[7], par[8], par[9]
    r0 = int(par[10])
    for k in range(n_h):
        vdt = va[k] * dtsc
        c = cos_dfo[k]
        b = gk / (l * c * c)
        kk = kap[k]
        Ax[3 * k] = vdt * (sp_ / sl)
        Ax[3 * k + 1] = -vdt * (kk * kk) * (sl / sp_)
        Ax[3 * k + 2] = vdt * b / sp_
        c1 = vdt * (gk * tan_dfo[k] / l - b * dff[k] - kk) / sp_
        lo[r0 + 3 * k + 1] = -c1
        up[r0 + 3 * k + 1] = -c1
    for i in range(3):
        lo[i] = z0[i]
        up[i] = z0[i]
    for k in range(n_h + 1):
        ref[3 * k] = e_lat_ff[k] / sl
        ref[3 * k + 1] = e_psi_ff[k] / sp_
        ref[3 * k + 2] = dff[k]
    for k in range(n_h):
        ref[nxv + k] = dff[k]
    q[:] = 0.0
    s1 = -2.0 * w1
    s2 = -2.0 * w2
    for k in range(1, n_h):
        if lat_ref <= 0:
            f = 1.0
        else:
            f = abs(va[k]) / lat_ref
            f = min(max(f * f, 1e-3), 1.0)
        wl[k - 1] = w0 * f
        q[3 * k] = -2.0 * wl[k - 1] * ref[3 * k]
        q[3 * k + 1] = s1 * ref[3 * k + 1]
        q[3 * k + 2] = s2 * ref[3 * k + 2]
    rs = -2.0 * r_steer
    for k in range(n_h):
        q[nxv + k] = rs * dff[k]


class QPCalls:
    """The per-step calls into OSQP: data updates, warm start, solve.

    OSQP's Python class re-checks its arguments, keeps a copy of the data for its
    derivatives and builds a namespace of the whole info record on every call; per
    MPC step that cost more than the solve itself. Where the compiled solver object
    is reachable (``OSQP._solver`` of osqp 1.x) its methods are called directly, with
    the same arguments and results; otherwise (``fast=False`` or another osqp) the
    public methods are.
    """

    __slots__ = ("_direct", "prob")

    def __init__(self, prob: osqp.OSQP, fast: bool = True) -> None:
        self.prob = prob
        solver = getattr(prob, "_solver", None)
        needed = ("update_data_vec", "update_data_mat", "warm_start", "solve")
        ok = fast and solver is not None and all(hasattr(solver, n) for n in needed)
        self._direct = solver if ok else None

    def update(
        self,
        q: NDArray[np.float64],
        lo: NDArray[np.float64],
        up: NDArray[np.float64],
        Ax: NDArray[np.float64],
        Ax_idx: NDArray[np.int64],
        Px: NDArray[np.float64] | None,
        Px_idx: NDArray[np.int64] | None,
    ) -> None:
        """New linear cost, bounds, constraint entries and (optionally) cost entries."""
        s = self._direct
        if s is None:
            kw = dict(q=q, l=lo, u=up, Ax=Ax, Ax_idx=Ax_idx)
            if Px is not None:
                kw.update(Px=Px, Px_idx=Px_idx)
            self.prob.update(**kw)
            return
        s.update_data_vec(q=q, l=lo, u=up)
        s.update_data_mat(P_x=Px, P_i=Px_idx, A_x=Ax, A_i=Ax_idx)

    def warm_start(self, x: NDArray[np.float64], y: NDArray[np.float64] | None) -> None:
        """Primal (and dual, if given) starting point of the next solve."""
        (self._direct or self.prob).warm_start(x, y)

    def solve(self) -> tuple[str, int, NDArray[np.float64]]:
        """Solve: ``(status, iterations, x)`` (``x`` a copy)."""
        s = self._direct
        if s is None:
            res = self.prob.solve(raise_error=False)
            info, x = res.info, res.x
        else:
            s.solve()
            info, x = s.info, s.solution.x
        return str(info.status), int(info.iter), np.array(x, dtype=float)
