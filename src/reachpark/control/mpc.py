"""Linear time-varying MPC of the lateral motion, solved with OSQP.

Error model (signed speed ``v``, negative in reverse; ``kappa`` the plan's geometric
curvature, ``e_lat`` positive left of the plan's heading, ``e_psi = psi - psi_plan``),
discretised with the MPC step ``dt`` and linearised about the feedforward steering
``delta_ff`` (plus the estimated steering offset ``o``)::

    e_lat[k+1] = e_lat[k] + v dt e_psi[k]
    e_psi[k+1] = e_psi[k] + v dt ((1 + g) tan(delta_ff + o)/l + b (delta[k] - delta_ff)
                                 - kappa - kappa^2 e_lat[k]),
    b = (1 + g)/(l cos^2(delta_ff + o))
    delta[k+1] = a delta[k] + (1 - a) u[k],                     a = exp(-dt / T)

``g`` is the estimated curvature gain error (the true car turns by ``(1 + g)`` times
the model's curvature: a steering gain or wheelbase error; the pose EKF estimates it).
It is the disturbance model of offset-free MPC (Pannocchia and Rawlings 2003; Maeder,
Borrelli and Morari 2009): with ``g != 0`` the prediction uses it and the steering
reference becomes the offset-free target ``atan(tan(delta_ff + o) / (1 + g)) - o``,
the steering at which the true car turns as the feedforward does on the model, so a
constant gain error leaves no steady tracking error (with ``g = 0`` the numbers are
those of the model without it, bit for bit).

The sign of ``v`` enters every coupling term, so the same model is right forward and
in reverse (a model that used ``|v|`` would be unstable in reverse).

The QP (states and inputs as variables) is built ONCE with a fixed sparsity pattern
that keeps every time-varying entry (``v dt``, ``v dt b``, ``-v dt kappa^2``) even when
it is zero (at standstill, on straights), so that each step only calls
``update(q=, l=, u=, Ax=, Ax_idx=)`` (and ``Px``/``Px_idx`` for the terminal block).
HARD constraints: ``|delta[k]| <= steer_margin max_steer``, ``|u[k]|`` likewise, and the
steering rate ``|u[k] - delta[k]| / T <= rate_margin max_steer_rate`` (for a first-
order lag the rate is largest at the start of each interval, so this bounds it over
the whole interval). Terminal cost: ``P`` from ``control.dlqr`` of the model at the
speed predicted at the horizon's end (a table over speed and direction is computed at
construction; :mod:`reachpark.control.lqr` holds the model and imports python-control
only then).

If OSQP does not report ``"solved"``, the controller applies the last solved input
sequence shifted by the steps since it was computed (clipped to the constraints), or
the feedforward when none is left, counts a failure and goes on.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import NDArray

from reachpark.control.config import ControllerConfig, MPCConfig
from reachpark.control.delay import DeadTimeIdentifier, DeadTimePredictor
from reachpark.control.lateral import LateralCommand, LateralRequest, Preview
from reachpark.control.limits import SteeringLimits
from reachpark.control.lqr import error_model, lqr_gain, lqr_weights
from reachpark.vehicle import VehicleParams

__all__ = ["LateralMPC", "MPCController", "MPCStep", "OffsetEstimator", "offset_free_target"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MPCStep:
    """Outcome of one MPC step.

    Attributes
    ----------
    u : float
        Steering command to apply [rad].
    status : str
        OSQP's status string.
    solved : bool
        True if OSQP reported ``"solved"``.
    source : str
        ``"mpc"``, ``"shifted"`` (last solved sequence) or ``"feedforward"``.
    solve_ms : float
        Wall time of the update and solve [ms].
    iterations : int
    """

    u: float
    status: str
    solved: bool
    source: str
    solve_ms: float
    iterations: int


def offset_free_target(
    delta_ff: NDArray[np.float64], offset: float, gain: float
) -> NDArray[np.float64]:
    """The steering at which a car of curvature gain error ``gain`` turns as the
    feedforward ``delta_ff`` does on the model: ``atan(tan(delta_ff + o) / (1 + g)) -
    o`` (``delta_ff`` itself when ``g = 0``).

    Examples
    --------
    >>> t = offset_free_target(np.array([0.0, 0.3]), 0.01, -0.08)
    >>> np.round(np.tan(t + 0.01) * 0.92 - np.tan(np.array([0.0, 0.3]) + 0.01), 12).tolist()
    [0.0, 0.0]
    """
    if gain == 0.0:
        return delta_ff
    return np.arctan(np.tan(delta_ff + offset) / (1.0 + gain)) - offset


# ------------------------------------------------------------- QP structure
def _csc_index(M: sp.csc_matrix, r: int, c: int) -> int:
    """Position of the entry ``(r, c)`` in the data of the CSC matrix ``M``."""
    start, stop = M.indptr[c], M.indptr[c + 1]
    hit = np.flatnonzero(M.indices[start:stop] == r)
    if len(hit) != 1:
        raise RuntimeError(f"entry ({r}, {c}) missing from the sparsity pattern")
    return int(start + hit[0])


@dataclass(frozen=True, eq=False)
class _CostPattern:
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


def _cost_pattern(cfg: MPCConfig, n_h: int, sc: NDArray[np.float64]) -> _CostPattern:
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
    return _CostPattern(
        P=Pm,
        weights=w,
        term_idx=np.array([_csc_index(Pm, r, c) for r, c in upper], dtype=np.int64),
        term_rc=[(r - t0, c - t0) for r, c in upper],
        lat_idx=np.array([_csc_index(Pm, 3 * k, 3 * k) for k in range(1, n_h)], dtype=np.int64),
    )


@dataclass(frozen=True, eq=False)
class _ConstraintPattern:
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


def _constraint_pattern(n_h: int, a: float) -> _ConstraintPattern:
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
    return _ConstraintPattern(
        A=Am,
        var_idx=np.array([_csc_index(Am, r, c) for r, c in var_pos], dtype=np.int64),
        dyn_row0=dyn_row0,
        n_eq=n_eq,
        bound_row0=bound_row0,
        rate_row0=rate_row0,
    )


def _osqp_problem(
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


class _QP:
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


class LateralMPC:
    """LTV-MPC of ``(e_lat, e_psi, delta)`` with the steering command as input.

    Parameters
    ----------
    vehicle : VehicleParams
    config : MPCConfig

    Attributes
    ----------
    failures : int
        Steps where OSQP did not report ``"solved"``.
    solve_ms : list of float
        Wall time of every step (update and solve) [ms].
    solve_cpu_ms : list of float
        CPU time of the calling thread per step [ms] (unaffected by preemption on a
        loaded machine).
    """

    def __init__(self, vehicle: VehicleParams, config: MPCConfig | None = None) -> None:
        self.cfg = cfg = config or MPCConfig()
        self.vehicle = vehicle
        n_h = self.N = cfg.horizon
        dt = cfg.dt
        self.l = vehicle.wheelbase
        T = vehicle.steer_time_constant
        self.a = math.exp(-dt / T) if T > 1e-9 else 0.0
        self.limits = SteeringLimits.from_vehicle(vehicle, dt, cfg.steer_margin, cfg.rate_margin)
        self.dmax = self.limits.max_steer
        # the step of the command that keeps the actuator's rate within its limit
        self.du_max = self.limits.max_step
        self.nxv = nxv = 3 * (n_h + 1)
        nv = nxv + n_h
        # the QP's state variables are scaled: z = (e_lat / sl, e_psi / sp, delta), so
        # that all variables and weights are of order one (better ADMM convergence)
        self._sc = sc = np.array([0.01, 0.01, 1.0])
        cost = _cost_pattern(cfg, n_h, sc)
        Pm = cost.P
        self._w = cost.weights
        self._term_idx, self._lat_idx, self._term_rc = cost.term_idx, cost.lat_idx, cost.term_rc
        cons = _constraint_pattern(n_h, self.a)
        Am = cons.A
        self._A_idx = cons.var_idx
        self._dyn_row0, self._n_eq = cons.dyn_row0, cons.n_eq
        self._bound_row0, self._rate_row0 = cons.bound_row0, cons.rate_row0
        m = Am.shape[0]
        self._l = np.zeros(m)
        self._u = np.zeros(m)
        self._l[self._bound_row0 : self._rate_row0] = -self.dmax
        self._u[self._bound_row0 : self._rate_row0] = self.dmax
        self._l[self._rate_row0 :] = -self.du_max
        self._u[self._rate_row0 :] = self.du_max
        self._q = np.zeros(nv)
        self._ref = np.empty(nv)
        self._Ax = np.empty(3 * n_h)
        self._m, self._nv = m, nv
        self._build_terminal_table(Pm)
        self.prob = _osqp_problem(Pm, self._q, Am, self._l, self._u, cfg)
        self.qp = _QP(self.prob)
        self._Px = np.empty(len(self._px_idx))
        self.failures = 0
        self.solve_ms: list[float] = []
        self.solve_cpu_ms: list[float] = []
        self._last_u: NDArray[np.float64] | None = None
        self._last_age = 0
        self._last_x: NDArray[np.float64] | None = None

    def _build_terminal_table(self, Pm: sp.csc_matrix) -> None:
        """Terminal cost (dlqr) per direction and speed; the cost matrix ``Pm`` starts
        with the forward one at the top speed."""
        cfg = self.cfg
        self._v_grid = np.linspace(
            cfg.terminal_min_speed, max(self.vehicle.max_speed, cfg.terminal_min_speed), 10
        )
        self._P_table = {d: [self._terminal(d * v) for v in self._v_grid] for d in (-1, 1)}
        # the terminal block's upper entries of 2 P, per direction and speed
        self._term_table = {
            d: [np.array([2.0 * P[r, c] for r, c in self._term_rc]) for P in Ps]
            for d, Ps in self._P_table.items()
        }
        self._term_key: tuple[int, int] | None = None
        P0 = self._P_table[1][-1]
        Pm.data[self._term_idx] = [2.0 * P0[r, c] for r, c in self._term_rc]
        self._term_key = (1, len(self._v_grid) - 1)
        self._term_vals = np.array([2.0 * P0[r, c] for r, c in self._term_rc])
        self._px_idx = np.concatenate([self._term_idx, self._lat_idx])

    # ------------------------------------------------------------------ helpers
    def _lat_factor(self, v: float) -> float:
        ref = self.cfg.lat_speed_ref
        if ref <= 0:
            return 1.0
        return max(min(1.0, (v / ref) ** 2), 1e-3)

    def _lat_factors(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        ref = self.cfg.lat_speed_ref
        if ref <= 0:
            return np.ones_like(v)
        return np.minimum(np.maximum((v / ref) ** 2, 1e-3), 1.0)

    def _terminal(self, v: float) -> NDArray[np.float64]:
        cfg = self.cfg
        A, B = error_model(v, cfg.dt, self.l, self.vehicle.steer_time_constant)
        q_lat = cfg.q_lat * self._lat_factor(abs(v))
        Q, R, Nc = lqr_weights(q_lat, cfg.q_psi, cfg.q_steer, cfg.r_steer, cfg.r_rate)
        try:
            _, S = lqr_gain(A, B, Q, R, Nc)
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - degenerate weights
            log.warning("dlqr failed at v = %.3f; terminal cost = stage cost", v)
            S = Q
        sc = np.array([0.01, 0.01, 1.0])
        return cfg.terminal_weight * (sc[:, None] * S * sc[None, :])

    def reset(self) -> None:
        """Forget the stored input sequence (at a new segment)."""
        self._last_u = None
        self._last_age = 0
        self._last_x = None

    def _shifted(
        self, x: NDArray[np.float64], state: tuple[float, float, float]
    ) -> NDArray[np.float64]:
        """Primal warm start: the last solution shifted by one MPC step."""
        n_h, nxv = self.N, self.nxv
        xs = np.empty_like(x)
        xs[0 : nxv - 3] = x[3:nxv]
        xs[nxv - 3 : nxv] = x[nxv - 3 : nxv]
        xs[0:3] = state
        xs[nxv : nxv + n_h - 1] = x[nxv + 1 :]
        xs[nxv + n_h - 1] = x[-1]
        return xs

    # --------------------------------------------------------------------- step
    def step(
        self,
        state: tuple[float, float, float],
        v: NDArray[np.float64],
        kappa: NDArray[np.float64],
        delta_ff: NDArray[np.float64],
        e_lat_ff: NDArray[np.float64],
        e_psi_ff: NDArray[np.float64],
        offset: float = 0.0,
        scale: float = 0.0,
        gain: float = 0.0,
    ) -> MPCStep:
        """Solve one MPC step.

        Parameters
        ----------
        state : (e_lat, e_psi, delta)
            Measured errors and the actuator's wheel angle.
        v : ndarray, shape (N,)
            Predicted signed speed per interval [m/s].
        kappa, delta_ff, e_lat_ff, e_psi_ff : ndarray, shape (N + 1,)
            Plan curvature and feedforward along the horizon.
        offset, scale : float
            Estimated steering offset [rad] and speed scale error.
        gain : float
            Estimated curvature gain error ``g`` (see the module docs).
        """
        t0 = time.perf_counter()
        c0 = time.thread_time()
        cfg, n_h, l = self.cfg, self.N, self.l
        va = np.asarray(v, dtype=float)
        vdt = va * (cfg.dt * (1.0 + scale))
        kap = np.asarray(kappa, dtype=float)
        dff = offset_free_target(np.asarray(delta_ff, dtype=float), offset, gain)
        gk = 1.0 + gain
        dfo = dff + offset
        c = np.cos(dfo[:n_h])
        b = gk / (l * c * c)
        Ax = self._Ax
        sl_, sp_ = self._sc[0], self._sc[1]
        Ax[0::3] = vdt * (sp_ / sl_)
        Ax[1::3] = -vdt * kap[:n_h] ** 2 * (sl_ / sp_)
        Ax[2::3] = vdt * b / sp_
        c1 = vdt * (gk * np.tan(dfo[:n_h]) / l - b * dff[:n_h] - kap[:n_h]) / sp_
        z0 = (float(state[0]) / sl_, float(state[1]) / sp_, float(state[2]))
        lo, up = self._l, self._u
        lo[0:3] = z0
        up[0:3] = z0
        r = self._dyn_row0
        lo[r + 1 : self._n_eq : 3] = -c1
        up[r + 1 : self._n_eq : 3] = -c1
        # linear cost: -2 H ref  (ref = feedforward states and steering)
        ref = self._ref
        ref[0 : self.nxv : 3] = np.asarray(e_lat_ff) / sl_
        ref[1 : self.nxv : 3] = np.asarray(e_psi_ff) / sp_
        ref[2 : self.nxv : 3] = dff
        ref[self.nxv :] = dff[:n_h]
        q = self._q
        w = self._w
        q[:] = 0.0
        # lateral weight per stage, lowered at low speed (see MPCConfig.lat_speed_ref)
        wl = w[0] * self._lat_factors(np.abs(va[1:n_h]))
        q[3 : 3 * n_h : 3] = -2.0 * wl * ref[3 : 3 * n_h : 3]
        for j in (1, 2):
            q[3 + j : 3 * n_h : 3] = -2.0 * w[j] * ref[3 + j : 3 * n_h : 3]
        # input terms: r_steer (u - dff)^2 ; r_rate (u - delta)^2 has no reference
        q[self.nxv :] = -2.0 * cfg.r_steer * dff[:n_h]
        # terminal block
        v_end = abs(float(v[-1]))
        d_end = 1 if (v[-1] if v[-1] != 0 else (v[0] if v[0] != 0 else 1)) > 0 else -1
        gi = int(np.argmin(np.abs(self._v_grid - max(v_end, cfg.terminal_min_speed))))
        P = self._P_table[d_end][gi]
        xN = ref[3 * n_h : 3 * n_h + 3]
        q[3 * n_h : 3 * n_h + 3] = -2.0 * (P @ xN)
        Px: NDArray[np.float64] | None = None
        Px_idx: NDArray[np.int64] | None = None
        if self.cfg.lat_speed_ref > 0 or self._term_key != (d_end, gi):
            self._term_vals[:] = self._term_table[d_end][gi]
            self._term_key = (d_end, gi)
            if self.cfg.lat_speed_ref > 0:
                Px = self._Px
                Px[: len(self._term_vals)] = self._term_vals
                Px[len(self._term_vals) :] = 2.0 * wl
                Px_idx = self._px_idx
            else:
                Px, Px_idx = self._term_vals, self._term_idx
        self.qp.update(q, lo, up, Ax, self._A_idx, Px, Px_idx)
        if self._last_x is not None:
            # the last iterate shifted by one step (primal; OSQP keeps the duals: shifting
            # them too was measured to need more iterations, not fewer)
            self.qp.warm_start(self._shifted(self._last_x, z0), None)
        else:
            # after a reset: the present state held over the horizon, duals zero
            guess = np.concatenate([np.tile(z0, n_h + 1), np.full(n_h, float(state[2]))])
            self.qp.warm_start(guess, np.zeros(self._m))
        status, iters, x_sol = self.qp.solve()
        solved = status == "solved"
        delta0 = float(state[2])
        if np.all(np.isfinite(x_sol)):
            self._last_x = x_sol  # warm start, solved or not
        if solved:
            useq = x_sol[self.nxv :]
            self._last_u = useq
            self._last_age = 0
            u0, source = float(useq[0]), "mpc"
        else:
            self.failures += 1
            self._last_age += 1
            if self._last_u is not None and self._last_age < n_h:
                u0, source = float(self._last_u[self._last_age]), "shifted"
            else:
                u0, source = float(dff[0]), "feedforward"
            log.debug("OSQP status %s: using %s input", status, source)
        # always inside the hard limits (a solved QP already is, up to tolerance)
        u0 = self.limits.clip(u0, delta0)
        ms = (time.perf_counter() - t0) * 1e3
        self.solve_ms.append(ms)
        self.solve_cpu_ms.append((time.thread_time() - c0) * 1e3)
        return MPCStep(u0, status, solved, source, ms, iters)


class MPCController:
    """The OSQP LTV-MPC behind the :class:`~reachpark.control.lateral.LateralController`
    interface (``controller.type = "mpc"``).

    Parameters
    ----------
    vehicle : VehicleParams
    config : ControllerConfig
        Uses ``config.mpc``; with ``mpc.steer_dead_time > 0`` the MPC starts from the
        state predicted over the dead time (:class:`~reachpark.control.delay.
        DeadTimePredictor`) and the preview shifted by it.
    """

    def __init__(self, vehicle: VehicleParams, config: ControllerConfig) -> None:
        cfg = config.mpc
        self.mpc = LateralMPC(vehicle, cfg)
        self.dt = cfg.dt
        d_max = cfg.max_dead_time if cfg.identify_dead_time else 0.0
        # the preview must reach D past the horizon's end
        self.horizon = cfg.horizon + math.ceil(max(cfg.steer_dead_time, d_max) / cfg.dt - 1e-9)
        self.delay = DeadTimePredictor(
            cfg.steer_dead_time,
            cfg.dt,
            vehicle.wheelbase,
            vehicle.steer_time_constant,
            cfg.rate_margin * vehicle.max_steer_rate,
            max_dead_time=d_max,
        )
        self.identifier = (
            DeadTimeIdentifier(
                d_max,
                vehicle.steer_time_constant,
                vehicle.max_steer_rate,
                initial=cfg.steer_dead_time,
            )
            if cfg.identify_dead_time
            else None
        )

    def reset(self) -> None:
        """Drop the warm start, the last solved sequence and the commands in flight."""
        self.mpc.reset()
        self.delay.reset()
        if self.identifier is not None:
            self.identifier.restart()

    def command(self, request: LateralRequest) -> LateralCommand:
        """One MPC step on the request's errors and preview (predicted over the dead
        time, if any; with ``identify_dead_time`` over the identified one)."""
        ident = self.identifier
        if ident is not None:
            d = ident.observe(request.t, request.steer, self.delay.command_at)
            if d != self.delay.dead_time:
                self.delay.set_dead_time(d)
        x0, p = self.delay.predict(
            request.t,
            (request.e_lat, request.e_psi, request.steer),
            request.preview,
            request.offset,
            request.scale,
            request.gain,
        )
        n = self.mpc.N
        if len(p.v) > n:
            p = Preview(
                p.s[: n + 1],
                p.v[:n],
                p.kappa[: n + 1],
                p.delta_ff[: n + 1],
                p.e_lat_ff[: n + 1],
                p.e_psi_ff[: n + 1],
            )
        res = self.mpc.step(
            x0,
            p.v,
            p.kappa,
            p.delta_ff,
            p.e_lat_ff,
            p.e_psi_ff,
            offset=request.offset,
            scale=request.scale,
            gain=request.gain,
        )
        self.delay.record(request.t, res.u)
        return LateralCommand(
            steer=res.u,
            source=res.source,
            solved=res.solved,
            solve_ms=res.solve_ms,
            iterations=res.iterations,
        )


class OffsetEstimator:
    """Recursive least squares of the steering offset and the speed scale error.

    Over windows of ``MPCConfig.offset_window`` the measured heading increment is
    compared with the kinematic model driven by the wheel speed and the measured wheel
    angle; the residual is regressed on ``[sum v ts / (l cos^2 delta),
    sum v ts tan(delta) / l]``, i.e. on the first-order effect of an offset ``o`` of the
    wheel angle and of a scale error ``e`` of the speed. It does not estimate a
    curvature gain error: ``gain`` stays 0 (the pose EKF estimates it).
    """

    __slots__ = (
        "P",
        "_acc",
        "_l",
        "_lam",
        "_n",
        "_n_win",
        "_psi0",
        "_r2",
        "enabled",
        "gain",
        "max_off",
        "max_scale",
        "offset",
        "scale",
        "ts",
    )

    def __init__(self, config: MPCConfig, vehicle: VehicleParams, ts: float) -> None:
        self.enabled = config.offset_estimation
        self.ts = ts
        self._l = vehicle.wheelbase
        self._lam = config.offset_forgetting
        self._r2 = config.offset_meas_std**2
        self.max_off = config.offset_max
        self.max_scale = config.scale_max
        self.P = [[config.offset_max**2, 0.0], [0.0, config.scale_max**2]]
        self.offset = 0.0
        self.scale = 0.0
        self.gain = 0.0
        self._n_win = max(1, round(config.offset_window / ts))
        self._psi0: float | None = None
        self._acc = [0.0, 0.0, 0.0]  # phi1, phi2, distance
        self._n = 0

    def restart_window(self, psi: float) -> None:
        """Start a new window at heading ``psi`` (e.g. after standstill)."""
        self._psi0 = psi
        self._acc = [0.0, 0.0, 0.0]
        self._n = 0

    def update(self, psi: float, v: float, delta: float) -> None:
        """Call once per plant step with the measured heading, wheel speed and angle
        (the values that drive the step that follows)."""
        if not self.enabled:
            return
        if self._psi0 is None:
            self.restart_window(psi)
        if self._n >= self._n_win:
            self._fit(psi)
            self.restart_window(psi)
        c = math.cos(delta)
        k = v * self.ts / self._l
        self._acc[0] += k / (c * c)
        self._acc[1] += k * math.tan(delta)
        self._acc[2] += abs(v) * self.ts
        self._n += 1

    def _fit(self, psi: float) -> None:
        if self._acc[2] < 0.05 or self._psi0 is None:
            return
        f1, f2 = self._acc[0], self._acc[1]
        y = (psi - self._psi0) - f2 - self.offset * f1 - self.scale * f2
        P = self.P
        pf1 = P[0][0] * f1 + P[0][1] * f2
        pf2 = P[1][0] * f1 + P[1][1] * f2
        den = self._lam * self._r2 + f1 * pf1 + f2 * pf2
        k1, k2 = pf1 / den, pf2 / den
        self.offset = min(max(self.offset + k1 * y, -self.max_off), self.max_off)
        self.scale = min(max(self.scale + k2 * y, -self.max_scale), self.max_scale)
        lam = self._lam
        p00 = (P[0][0] - k1 * pf1) / lam
        p01 = (P[0][1] - k1 * pf2) / lam
        p11 = (P[1][1] - k2 * pf2) / lam
        self.P = [[p00, p01], [p01, p11]]
