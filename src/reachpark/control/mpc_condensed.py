"""The lateral MPC's QP condensed to the input moves, solved by DAQP's dual active set.

The sparse QP of :mod:`reachpark.control.mpc_qp` has the states and the inputs as
variables. Its dynamics ``z[k+1] = A_k z[k] + B u[k] + c_k`` (scaled states ``z = (e_lat
/ sl, e_psi / sp, delta)``, ``B = (0, 0, 1 - a)``) give every state as an affine map of
the inputs, so the same problem can be written in the ``N`` inputs alone (Borrelli,
Bemporad and Morari, *Predictive Control for Linear and Hybrid Systems*, 2017, ch. 11.3:
the "dense" formulation): the cost ``X' H X + q' X`` of the sparse problem becomes
``u' Hc u + g' u + const`` with a dense ``N x N`` ``Hc``, and the bounds on the
steering ``delta[1..N]`` and on the rate ``u[k] - delta[k]`` become rows of a constant
matrix (the steering lag does not depend on the path errors), with bounds that move
with the present wheel angle.

:func:`condense` computes ``Hc`` and ``g`` in one compiled pass from the sparse
problem's per-step data (the same dynamics entries, bounds and linear cost that
:func:`~reachpark.control.mpc_qp.step_data` writes for OSQP), with the backward
recursion ``P_k = Q_k + A_k' P_{k+1} A_k`` of the cost-to-go, ``O(N^2)`` per step.
:class:`DenseQPCalls` holds one DAQP workspace set up once; every step updates its cost
and bounds and solves from the active set of the last solve shifted by one step
(Arnström, Bemporad and Axehill, "A dual active-set solver for embedded quadratic
programming using recursive LDL' updates", IEEE TAC 67(8), 2022).
"""

from __future__ import annotations

import daqp
import numpy as np
from numba import njit
from numpy.typing import NDArray

from reachpark.control.mpc_qp import step_data

__all__ = [
    "DenseQPCalls",
    "condense",
    "condensed_constraints",
    "dense_step",
    "from_ldp",
    "to_ldp",
]


def condensed_constraints(n_h: int, a: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The constant rows of the condensed constraints and the free steering response.

    Rows ``0 .. N - 1``: the steering ``delta[k + 1] = sum_j a^(k - j) (1 - a) u[j]``
    (plus ``a^(k + 1) delta[0]``); rows ``N .. 2N - 1``: the rate term ``u[k] -
    delta[k]``. The second result is ``a^k``, ``k = 0 .. N``: the free response of the
    steering to ``delta[0] = 1``.

    Examples
    --------
    >>> A, ak = condensed_constraints(3, 0.5)
    >>> A.tolist()[:3]
    [[0.5, 0.0, 0.0], [0.25, 0.5, 0.0], [0.125, 0.25, 0.5]]
    >>> A.tolist()[3:]
    [[1.0, 0.0, 0.0], [-0.5, 1.0, 0.0], [-0.25, -0.5, 1.0]]
    >>> ak.tolist()
    [1.0, 0.5, 0.25, 0.125]
    """
    D = np.zeros((n_h + 1, n_h))  # delta[k] as a function of the inputs, k = 0 .. N
    for k in range(1, n_h + 1):
        D[k, : k - 1] = a * D[k - 1, : k - 1]
        D[k, k - 1] = 1.0 - a
    rate = np.eye(n_h) - D[:n_h]
    return np.ascontiguousarray(np.vstack([D[1:], rate])), a ** np.arange(n_h + 1.0)


@njit(cache=True)
def condense(
    Ax: NDArray[np.float64],
    lo: NDArray[np.float64],
    q: NDArray[np.float64],
    wl: NDArray[np.float64],
    w: NDArray[np.float64],
    P_end: NDArray[np.float64],
    z0: NDArray[np.float64],
    par: NDArray[np.float64],
    ak: NDArray[np.float64],
    H: NDArray[np.float64],
    f: NDArray[np.float64],
    bu: NDArray[np.float64],
    bl: NDArray[np.float64],
    Pk: NDArray[np.float64],
    zb: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled (tests/control/test_mpc_condensed.py)
    """The condensed QP ``min 0.5 u' H u + f' u`` s.t. ``bl <= (u, C u) <= bu`` in place.

    ``Ax``: the sparse problem's dynamics entries (``v dt sp / sl``, ``-v dt kappa^2 sl
    / sp``, ``v dt b / sp`` per step); ``lo``: its lower bounds (the affine term of the
    ``e_psi`` row of step ``k`` is ``-lo[r0 + 3 k + 1]``);
    ``q``: the sparse linear cost (states ``0 .. N``, then the inputs); ``wl``: the
    lateral weights of the stages ``1 .. N - 1``; ``w``: the stage weights; ``P_end``:
    the terminal block (of ``X' H X``); ``z0`` the scaled initial state; ``par = (a,
    r_steer, r_rate, dmax, du_max, r0)``; ``ak``: ``a^k``. ``H`` is twice the condensed
    Hessian ``Hc`` (DAQP's form); ``Pk`` (``(N + 1, 3, 3)``) and ``zb`` (``(N + 1,
    3)``) are workspace.
    """
    n_h = f.shape[0]
    nxv = 3 * (n_h + 1)
    a, r_steer, r_rate, dmax, du_max = par[0], par[1], par[2], par[3], par[4]
    r0 = int(par[5])
    b = 1.0 - a
    _free_response(Ax, lo, z0, a, r0, zb)
    # cost-to-go P_k (k = 1 .. N) and its linear part p_k (kept in f's recursion)
    for i in range(3):
        for j in range(3):
            Pk[n_h, i, j] = P_end[i, j]
    p0 = 2.0 * (P_end[0, 0] * zb[n_h, 0] + P_end[0, 1] * zb[n_h, 1] + P_end[0, 2] * zb[n_h, 2])
    p1 = 2.0 * (P_end[1, 0] * zb[n_h, 0] + P_end[1, 1] * zb[n_h, 1] + P_end[1, 2] * zb[n_h, 2])
    p2 = 2.0 * (P_end[2, 0] * zb[n_h, 0] + P_end[2, 1] * zb[n_h, 1] + P_end[2, 2] * zb[n_h, 2])
    p0 += q[3 * n_h]
    p1 += q[3 * n_h + 1]
    p2 += q[3 * n_h + 2]
    for k in range(n_h - 1, -1, -1):
        # input k: its linear cost B' p_{k+1} + 2 s' zb_k + qu_k, s = -r_rate e_2
        f[k] = b * p2 - 2.0 * r_rate * zb[k, 2] + q[nxv + k]
        if k == 0:
            break
        al, be, ga = Ax[3 * k], Ax[3 * k + 1], Ax[3 * k + 2]
        # P_k = Q_k + A_k' P_{k+1} A_k, A_k = [[1, al, 0], [be, 1, ga], [0, 0, a]]
        n = k + 1
        m00, m01, m02 = Pk[n, 0, 0], Pk[n, 0, 1], Pk[n, 0, 2]
        m11, m12, m22 = Pk[n, 1, 1], Pk[n, 1, 2], Pk[n, 2, 2]
        # T = P A (columns of A: (1, be, 0), (al, 1, 0), (0, ga, a))
        t00 = m00 + m01 * be
        t10 = m01 + m11 * be
        t01 = m00 * al + m01
        t11 = m01 * al + m11
        t02 = m01 * ga + m02 * a
        t12 = m11 * ga + m12 * a
        t22 = m12 * ga + m22 * a
        q00 = t00 + be * t10 + wl[k - 1]
        q01 = t01 + be * t11
        q02 = t02 + be * t12
        q11 = al * t01 + t11 + w[1]
        q12 = al * t02 + t12
        q22 = ga * t12 + a * t22 + w[2] + r_rate
        Pk[k, 0, 0], Pk[k, 0, 1], Pk[k, 0, 2] = q00, q01, q02
        Pk[k, 1, 0], Pk[k, 1, 1], Pk[k, 1, 2] = q01, q11, q12
        Pk[k, 2, 0], Pk[k, 2, 1], Pk[k, 2, 2] = q02, q12, q22
        # p_k = 2 Q_k zb_k + q_k + A_k' p_{k+1}
        n0 = p0 + be * p1 + 2.0 * wl[k - 1] * zb[k, 0] + q[3 * k]
        n1 = al * p0 + p1 + 2.0 * w[1] * zb[k, 1] + q[3 * k + 1]
        n2 = ga * p1 + a * p2 + 2.0 * (w[2] + r_rate) * zb[k, 2] + q[3 * k + 2]
        p0, p1, p2 = n0, n1, n2
    _hessian(Ax, Pk, a, r_steer + r_rate, r_rate, H)
    _bounds(ak, z0[2], dmax, du_max, bu, bl)


@njit(cache=True)
def _free_response(
    Ax: NDArray[np.float64],
    lo: NDArray[np.float64],
    z0: NDArray[np.float64],
    a: float,
    r0: int,
    zb: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """The states with every input zero, from ``z0``."""
    zb[0, 0], zb[0, 1], zb[0, 2] = z0[0], z0[1], z0[2]
    for k in range(Ax.shape[0] // 3):
        al, be, ga = Ax[3 * k], Ax[3 * k + 1], Ax[3 * k + 2]
        zb[k + 1, 0] = zb[k, 0] + al * zb[k, 1]
        zb[k + 1, 1] = be * zb[k, 0] + zb[k, 1] + ga * zb[k, 2] - lo[r0 + 3 * k + 1]
        zb[k + 1, 2] = a * zb[k, 2]


@njit(cache=True)
def _hessian(
    Ax: NDArray[np.float64],
    Pk: NDArray[np.float64],
    a: float,
    R: float,
    r_rate: float,
    H: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Twice the condensed Hessian from the cost-to-go ``Pk``: ``Hc_jj = R + B' P_{j+1}
    B``, ``Hc_ij = B' P_{i+1} v_{i+1} + s' v_i`` (``i > j``) with ``v_m = Phi(m, j + 1)
    B`` the response of the state ``m`` to the input ``j`` and ``s = -r_rate e_2``."""
    n_h = H.shape[0]
    b = 1.0 - a
    for j in range(n_h):
        H[j, j] = 2.0 * (R + b * b * Pk[j + 1, 2, 2])
        v0, v1, v2 = 0.0, 0.0, b
        for i in range(j + 1, n_h):
            al, be, ga = Ax[3 * i], Ax[3 * i + 1], Ax[3 * i + 2]
            w0 = v0 + al * v1
            w1 = be * v0 + v1 + ga * v2
            w2 = a * v2
            hij = b * (Pk[i + 1, 2, 0] * w0 + Pk[i + 1, 2, 1] * w1 + Pk[i + 1, 2, 2] * w2)
            hij -= r_rate * v2
            H[i, j] = 2.0 * hij
            H[j, i] = 2.0 * hij
            v0, v1, v2 = w0, w1, w2


@njit(cache=True)
def _bounds(
    ak: NDArray[np.float64],
    d0: float,
    dmax: float,
    du_max: float,
    bu: NDArray[np.float64],
    bl: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """The bounds of the inputs, the steering ``delta[1..N]`` and the rates ``u[k] -
    delta[k]``, less the free response of the steering from ``d0``."""
    n_h = ak.shape[0] - 1
    for k in range(n_h):
        bu[k] = dmax
        bl[k] = -dmax
        fr = ak[k + 1] * d0
        bu[n_h + k] = dmax - fr
        bl[n_h + k] = -dmax - fr
        fr = ak[k] * d0
        bu[2 * n_h + k] = du_max + fr
        bl[2 * n_h + k] = -du_max + fr


@njit(cache=True)
def to_ldp(
    H: NDArray[np.float64],
    f: NDArray[np.float64],
    a: float,
    L: NDArray[np.float64],
    Li: NDArray[np.float64],
    Aw: NDArray[np.float64],
    fw: NDArray[np.float64],
) -> bool:  # pragma: no cover - compiled (tests/control/test_mpc_condensed.py)
    """The condensed QP ``min 0.5 u' H u + f' u``, ``bl <= G u <= bu`` (``G`` the
    identity over the rows of :func:`condensed_constraints` for the lag ``a``) in ``w =
    L' u`` (``H = L L'``): ``min 0.5 w' w + fw' w``, ``bl <= Aw w <= bu`` with ``fw = L^-1
    f`` and ``Aw = G L^-T``, in place; ``Li = L^-1``. Its Hessian is the identity, so
    DAQP's update of the problem needs no factorisation of its own. The rows of ``Aw``
    follow the lag's recursion (steering row ``k`` is ``a`` times row ``k - 1`` plus
    ``(1 - a)`` times the input row ``k``; rate row ``k`` is the input row less the
    steering row ``k - 1``): ``O(N^2)`` besides the factorisation. False if ``H`` is
    not positive definite."""
    n = H.shape[0]
    for j in range(n):  # Cholesky, lower triangle
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = H[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    for i in range(n):  # L^-1, column by column
        Li[i, i] = 1.0 / L[i, i]
        for k in range(i):
            Li[k, i] = 0.0
        for j in range(i + 1, n):
            t = 0.0
            for k in range(i, j):
                t -= L[j, k] * Li[k, i]
            Li[j, i] = t / L[j, j]
    for j in range(n):
        t = 0.0
        for k in range(j + 1):
            t += Li[j, k] * f[k]
        fw[j] = t
    b = 1.0 - a
    for i in range(n):  # rows: the input i, the steering i + 1, the rate i
        for j in range(n):
            e = Li[j, i]
            Aw[i, j] = e
            prev = Aw[n + i - 1, j] if i > 0 else 0.0
            Aw[n + i, j] = a * prev + b * e
            Aw[2 * n + i, j] = e - prev
    return True


@njit(cache=True)
def from_ldp(
    Li: NDArray[np.float64],
    w: NDArray[np.float64],
    lam: NDArray[np.float64],
    shift: bool,
    u: NDArray[np.float64],
    sense: NDArray[np.int32],
) -> None:  # pragma: no cover - compiled (tests/control/test_mpc_condensed.py)
    """``u = L^-T w`` in place, and the next solve's starting active set in ``sense``:
    the constraints with a nonzero multiplier (DAQP's sign: positive at the upper
    bound, negative at the lower), shifted by one step in each block of ``N``
    constraints when ``shift``."""
    n = Li.shape[0]
    for k in range(n):
        t = 0.0
        for j in range(k, n):
            t += Li[j, k] * w[j]
        u[k] = t
    m = sense.shape[0]
    for r in range(m):
        if shift and r % n == n - 1:
            src = r  # the last of its block keeps its own
        else:
            src = r + 1 if shift else r
        x = lam[src]
        # DAQP's sense bits: 1 active, 2 at its lower bound
        sense[r] = 1 if x > 0.0 else (3 if x < 0.0 else 0)


@njit(cache=True)
def dense_step(
    va: NDArray[np.float64],
    kap: NDArray[np.float64],
    delta_ff: NDArray[np.float64],
    e_lat_ff: NDArray[np.float64],
    e_psi_ff: NDArray[np.float64],
    state: NDArray[np.float64],
    par: NDArray[np.float64],
    sparse: tuple[NDArray[np.float64], ...],
    P_tab: NDArray[np.float64],
    v_grid: NDArray[np.float64],
    w: NDArray[np.float64],
    dpar: NDArray[np.float64],
    ak: NDArray[np.float64],
    dense: tuple[NDArray[np.float64], ...],
) -> bool:  # pragma: no cover - compiled (tests/control/test_mpc_condensed.py)
    """One MPC step's condensed QP from its inputs, in one compiled call: the
    offset-free steering target, the sparse problem's data
    (:func:`~reachpark.control.mpc_qp.step_data`), the terminal cost of the speed and
    direction at the horizon's end, :func:`condense` and :func:`to_ldp`.

    ``state = (e_lat, e_psi, delta, offset, scale, gain)``; ``par``: ``step_data``'s
    scalars (its first two set here) followed by ``dt`` and the terminal speed floor;
    ``sparse = (Ax, lo, up, ref, q, wl, z0, dff, tan_dfo, cos_dfo)`` and ``dense = (H,
    f, bu, bl, Pk, zb, L, Li, Aw, fw)`` the workspaces; ``P_tab[d, i]`` the terminal
    block of direction ``d`` (0 reverse, 1 forward) at the speed ``v_grid[i]``. False
    if the condensed Hessian is not positive definite."""
    Ax, lo, up, ref, q, wl, z0, dff, tan_dfo, cos_dfo = sparse
    H, f, bu, bl, Pk, zb, L, Li, Aw, fw = dense
    n_h = va.shape[0]
    off, scale, gain = state[3], state[4], state[5]
    for k in range(n_h + 1):
        d = delta_ff[k]
        if gain != 0.0:
            d = np.arctan(np.tan(d + off) / (1.0 + gain)) - off
        dff[k] = d
        if k < n_h:
            tan_dfo[k] = np.tan(d + off)
            cos_dfo[k] = np.cos(d + off)
    par[0] = par[11] * (1.0 + scale)
    par[1] = 1.0 + gain
    z0[0] = state[0] / par[3]
    z0[1] = state[1] / par[4]
    z0[2] = state[2]
    step_data(va, kap, dff, tan_dfo, cos_dfo, e_lat_ff, e_psi_ff, z0, par, Ax, lo, up, ref, q, wl)
    # the terminal block: the grid speed nearest the end speed (the first on a tie)
    v_last, v_first = va[n_h - 1], va[0]
    lead = v_last if v_last != 0.0 else (v_first if v_first != 0.0 else 1.0)
    vt = max(abs(v_last), par[12])
    gi, err = 0, np.inf
    for i in range(v_grid.shape[0]):
        e = abs(v_grid[i] - vt)
        if e < err:
            gi, err = i, e
    P = P_tab[1 if lead > 0.0 else 0, gi]
    r0 = 3 * n_h
    for i in range(3):
        q[r0 + i] = -2.0 * (P[i, 0] * ref[r0] + P[i, 1] * ref[r0 + 1] + P[i, 2] * ref[r0 + 2])
    condense(Ax, lo, q, wl, w, P, z0, dpar, ak, H, f, bu, bl, Pk, zb)
    return to_ldp(H, f, dpar[0], L, Li, Aw, fw)


#: DAQP's exit flags that mean a solution (optimal; soft-constraint optimal).
_SOLVED = (1, 2)


class DenseQPCalls:
    """The per-step calls into one DAQP workspace for the condensed QP.

    The condensed problem goes to DAQP in the variables ``w = L' u`` (:func:`to_ldp`):
    its Hessian is then the identity, and DAQP's update of the constraint rows is
    cheaper than its update of a Hessian (measured: about a quarter of the time).

    Parameters
    ----------
    n_h : int
        Horizon ``N``.
    a : float
        Steering lag factor ``exp(-dt / T)``.
    r_steer, r_rate : float
        The MPC's input weights.
    dmax, du_max : float
        Steering bound [rad] and the command's largest step from the wheel angle [rad].
    dyn_row0 : int
        First dynamics row of the sparse problem (its bounds hold the affine terms).
    iter_limit : int
        DAQP's iteration limit (one iteration adds or removes one constraint).
    shift : bool
        Warm start from the last solve's active set shifted by one step (True), or as
        it was (False: DAQP's own reuse of its last active set).

    Examples
    --------
    >>> qp = DenseQPCalls(3, 0.5, 0.05, 0.3, 0.5, 0.1, 3)
    >>> qp.bounds_for(0.0)
    >>> qp.H[:] = 2.0 * np.eye(3); qp.f[:] = [-2.0, 0.0, 0.0]
    >>> status, it, u = qp.solve()
    >>> status, np.round(u, 6).tolist()
    ('solved', [0.1, 0.0, 0.0])
    """

    __slots__ = (
        "Aw",
        "G",
        "H",
        "L",
        "Li",
        "Pk",
        "ak",
        "bl",
        "bu",
        "f",
        "fw",
        "m",
        "model",
        "n",
        "par",
        "sense",
        "shift",
        "u",
        "work",
        "zb",
    )

    def __init__(
        self,
        n_h: int,
        a: float,
        r_steer: float,
        r_rate: float,
        dmax: float,
        du_max: float,
        dyn_row0: int,
        iter_limit: int = 1000,
        shift: bool = True,
    ) -> None:
        self.n = n_h
        C, self.ak = condensed_constraints(n_h, a)
        self.G = np.ascontiguousarray(np.vstack([np.eye(n_h), C]))
        self.m = self.G.shape[0]
        self.par = np.array([a, r_steer, r_rate, dmax, du_max, dyn_row0], dtype=float)
        self.H = np.eye(n_h)
        self.L = np.zeros((n_h, n_h))
        self.Li = np.zeros((n_h, n_h))
        self.f = np.zeros(n_h)
        self.fw = np.zeros(n_h)
        self.u = np.zeros(n_h)
        self.Aw = self.G.copy()
        self.bu = np.full(self.m, dmax)
        self.bl = np.full(self.m, -dmax)
        self.Pk = np.zeros((n_h + 1, 3, 3))
        self.zb = np.zeros((n_h + 1, 3))
        self.sense = np.zeros(self.m, dtype=np.int32)
        self.shift = shift
        self.work = (self.H, self.f, self.bu, self.bl, self.Pk, self.zb, self.L, self.Li)
        self.work += (self.Aw, self.fw)
        self.model = daqp.Model()
        self.model.setup(np.eye(n_h), self.fw, self.Aw, self.bu, self.bl, self.sense)
        self.model.settings = {"iter_limit": int(iter_limit)}

    def bounds_for(self, delta0: float) -> None:
        """Only the bounds, for the present wheel angle (tests and examples)."""
        n, ak, par = self.n, self.ak, self.par
        self.bu[:n], self.bl[:n] = par[3], -par[3]
        self.bu[n : 2 * n] = par[3] - ak[1:] * delta0
        self.bl[n : 2 * n] = -par[3] - ak[1:] * delta0
        self.bu[2 * n :] = par[4] + ak[:n] * delta0
        self.bl[2 * n :] = -par[4] + ak[:n] * delta0

    def update(
        self,
        Ax: NDArray[np.float64],
        lo: NDArray[np.float64],
        q: NDArray[np.float64],
        wl: NDArray[np.float64],
        w: NDArray[np.float64],
        P_end: NDArray[np.float64],
        z0: NDArray[np.float64],
    ) -> None:
        """Condense this step's sparse data (see :func:`condense`)."""
        condense(
            Ax,
            lo,
            q,
            wl,
            w,
            P_end,
            z0,
            self.par,
            self.ak,
            self.H,
            self.f,
            self.bu,
            self.bl,
            self.Pk,
            self.zb,
        )

    def reset(self) -> None:
        """Start the next solve from the empty active set."""
        self.sense[:] = 0

    def solve(self, prepared: bool | None = None) -> tuple[str, int, NDArray[np.float64]]:
        """Solve from the (shifted) last active set: ``(status, iterations, u)``; on a
        failure from the shifted set, once more from the empty one. ``prepared``: the
        result of :func:`dense_step`, which has made the change of variables already
        (None: make it here, after :meth:`update`)."""
        if prepared is None:
            prepared = to_ldp(self.H, self.f, self.par[0], self.L, self.Li, self.Aw, self.fw)
        if not prepared:
            self.reset()
            return "not positive definite", 0, np.full(self.n, np.nan)
        model = self.model
        model.update(f=self.fw, A=self.Aw, bupper=self.bu, blower=self.bl, sense=self.sense)
        w, _fval, flag, info = model.solve()
        iters = int(info["iterations"])
        if flag not in _SOLVED and self.sense.any():
            self.reset()
            model.update(sense=self.sense)
            w, _fval, flag, info = model.solve()
            iters += int(info["iterations"])
        if flag not in _SOLVED:
            self.reset()
            return f"daqp exit flag {flag}", iters, np.full(self.n, np.nan)
        u = np.empty(self.n)
        from_ldp(self.Li, w, info["lam"], self.shift, u, self.sense)
        return "solved", iters, u
