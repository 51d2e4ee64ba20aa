"""Linear time-varying MPC of the lateral motion, solved with DAQP (default) or OSQP.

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

``MPCConfig.solver`` picks the solver of this same QP: ``"daqp"`` (default) condenses it
to the ``N`` input moves and solves it with DAQP's dual active set, warm-started from
the last step's active set shifted by one step (:mod:`reachpark.control.mpc_condensed`);
``"osqp"`` solves the sparse problem above by ADMM.

If the solver does not report ``"solved"``, the controller applies the last solved input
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
from reachpark.control.mpc_condensed import DenseQPCalls, dense_step
from reachpark.control.mpc_qp import (
    QPCalls,
    constraint_pattern,
    cost_pattern,
    osqp_problem,
    step_data,
)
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
        The solver's status (``"solved"``, else OSQP's status string or DAQP's exit
        flag).
    solved : bool
        True if the solver reported ``"solved"``.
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


class LateralMPC:
    """LTV-MPC of ``(e_lat, e_psi, delta)`` with the steering command as input.

    Parameters
    ----------
    vehicle : VehicleParams
    config : MPCConfig

    Attributes
    ----------
    failures : int
        Steps where the solver did not report ``"solved"``.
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
        cost = cost_pattern(cfg, n_h, sc)
        Pm = cost.P
        self._w = cost.weights
        self._term_idx, self._lat_idx, self._term_rc = cost.term_idx, cost.lat_idx, cost.term_rc
        cons = constraint_pattern(n_h, self.a)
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
        self._term_gi = self._term_key
        self._make_solver(Pm, Am)
        self._Px = np.empty(len(self._px_idx))
        self._xs = np.empty(nv)
        self._z0 = np.empty(3)
        self._wl = np.empty(max(n_h - 1, 0))
        # the scalars of step_data: dt (1 + scale) and 1 + gain are set per step
        self._par = np.array(
            [
                cfg.dt,
                1.0,
                self.l,
                sc[0],
                sc[1],
                *self._w,
                cfg.r_steer,
                cfg.lat_speed_ref,
                self._dyn_row0,
                cfg.dt,  # the dense step's own scalars
                cfg.terminal_min_speed,
            ],
            dtype=float,
        )
        # the dense step's workspace: (e_lat, e_psi, delta, offset, scale, gain), the
        # sparse data (step_data's arrays, the offset-free target, its tan and cos)
        self._state_w = np.zeros(6)
        self._sparse_w = (
            *(self._Ax, self._l, self._u, self._ref, self._q, self._wl, self._z0),
            *(np.zeros(n_h + 1), np.zeros(n_h), np.zeros(n_h)),
        )
        self._P_arr = np.array([self._P_table[-1], self._P_table[1]])
        self.failures = 0
        self.solve_ms: list[float] = []
        self.solve_cpu_ms: list[float] = []
        self._last_u: NDArray[np.float64] | None = None
        self._last_age = 0
        self._last_x: NDArray[np.float64] | None = None

    def _make_solver(self, Pm: sp.csc_matrix, Am: sp.csc_matrix) -> None:
        """The solver of ``MPCConfig.solver``: ``dense`` (the condensed problem's DAQP
        workspace) or ``prob`` (OSQP's sparse problem), the other None; ``qp`` its
        per-step calls."""
        cfg = self.cfg
        self.dense: DenseQPCalls | None = None
        self.prob: osqp.OSQP | None = None
        self.qp: QPCalls | DenseQPCalls
        if cfg.solver == "daqp":
            self.dense = self.qp = DenseQPCalls(
                self.N,
                self.a,
                cfg.r_steer,
                cfg.r_rate,
                self.dmax,
                self.du_max,
                self._dyn_row0,
                iter_limit=cfg.daqp_iter_limit,
            )
        else:
            self.prob = osqp_problem(Pm, self._q, Am, self._l, self._u, cfg)
            self.qp = QPCalls(self.prob)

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
        self._v_list = self._v_grid.tolist()
        self._dv = (self._v_list[-1] - self._v_list[0]) / (len(self._v_list) - 1)

    # ------------------------------------------------------------------ helpers
    def _lat_factor(self, v: float) -> float:
        ref = self.cfg.lat_speed_ref
        if ref <= 0:
            return 1.0
        return max(min(1.0, (v / ref) ** 2), 1e-3)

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
        """Forget the stored input sequence and the warm start (at a new segment)."""
        if self.dense is not None:
            self.dense.reset()
        self._last_u = None
        self._last_age = 0
        self._last_x = None

    def _shifted(
        self, x: NDArray[np.float64], state: tuple[float, float, float]
    ) -> NDArray[np.float64]:
        """Primal warm start: the last solution shifted by one MPC step."""
        n_h, nxv = self.N, self.nxv
        xs = self._xs
        xs[0 : nxv - 3] = x[3:nxv]
        xs[nxv - 3 : nxv] = x[nxv - 3 : nxv]
        xs[0:3] = state
        xs[nxv : nxv + n_h - 1] = x[nxv + 1 :]
        xs[nxv + n_h - 1] = x[-1]
        return xs

    def _step_data(
        self,
        state: tuple[float, float, float],
        va: NDArray[np.float64],
        kappa: NDArray[np.float64],
        dff: NDArray[np.float64],
        e_lat_ff: NDArray[np.float64],
        e_psi_ff: NDArray[np.float64],
        offset: float,
        scale: float,
        gain: float,
    ) -> NDArray[np.float64]:
        """This step's sparse QP data into the preallocated arrays; the scaled initial
        state."""
        cfg, n_h = self.cfg, self.N
        dfo = dff[:n_h] + offset
        par = self._par
        par[0] = cfg.dt * (1.0 + scale)
        par[1] = 1.0 + gain
        z0 = self._z0
        z0[0] = float(state[0]) / par[3]
        z0[1] = float(state[1]) / par[4]
        z0[2] = float(state[2])
        # dynamics entries, bounds, reference and linear cost -2 H ref of the stages
        # (the lateral weight per stage lowered at low speed: MPCConfig.lat_speed_ref)
        step_data(
            va,
            np.asarray(kappa, dtype=float),
            dff,
            np.tan(dfo),
            np.cos(dfo),
            np.asarray(e_lat_ff, dtype=float),
            np.asarray(e_psi_ff, dtype=float),
            z0,
            par,
            self._Ax,
            self._l,
            self._u,
            self._ref,
            self._q,
            self._wl,
        )
        return z0

    def _terminal_cost(self, va: NDArray[np.float64]) -> NDArray[np.float64]:
        """The terminal block ``P`` (of ``X' H X``) for the speed and direction at the
        horizon's end, with its linear cost written into ``q``."""
        cfg, n_h = self.cfg, self.N
        v_last, v_first = float(va[-1]), float(va[0])
        v_end = abs(v_last)
        d_end = 1 if (v_last if v_last != 0 else (v_first if v_first != 0 else 1)) > 0 else -1
        vt = max(v_end, cfg.terminal_min_speed)
        gi = self._nearest_speed(vt)
        P = self._P_table[d_end][gi]
        self._q[3 * n_h : 3 * n_h + 3] = -2.0 * (P @ self._ref[3 * n_h : 3 * n_h + 3])
        self._term_gi = (d_end, gi)
        return P

    def _nearest_speed(self, vt: float) -> int:
        """Index of the terminal table's speed nearest to ``vt`` (the first on a tie):
        the grid is uniform, so only the cells around ``(vt - v0) / dv`` are compared."""
        g = self._v_list
        k = len(g) - 1
        c = int((vt - g[0]) / self._dv) if self._dv > 0 else 0
        best, err = -1, math.inf
        for i in range(max(c - 1, 0), min(c + 2, k) + 1):
            e = abs(g[i] - vt)
            if e < err:
                best, err = i, e
        return best if best >= 0 else (0 if vt <= g[0] else k)

    def _solve_dense(
        self,
        state: tuple[float, float, float],
        v: NDArray[np.float64],
        kappa: NDArray[np.float64],
        delta_ff: NDArray[np.float64],
        e_lat_ff: NDArray[np.float64],
        e_psi_ff: NDArray[np.float64],
        offset: float,
        scale: float,
        gain: float,
    ) -> tuple[str, int, NDArray[np.float64]]:
        """The condensed QP of the step, built in one compiled call (the sparse data,
        the terminal cost, the condensing and the change of variables), solved by DAQP;
        the offset-free target is left in ``_sparse_w[7]``."""
        st = self._state_w
        st[0], st[1], st[2] = state
        st[3], st[4], st[5] = offset, scale, gain
        ok = dense_step(
            np.asarray(v, dtype=float),
            np.asarray(kappa, dtype=float),
            np.asarray(delta_ff, dtype=float),
            np.asarray(e_lat_ff, dtype=float),
            np.asarray(e_psi_ff, dtype=float),
            st,
            self._par,
            self._sparse_w,
            self._P_arr,
            self._v_grid,
            self._w,
            self.dense.par,
            self.dense.ak,
            self.dense.work,
        )
        return self.qp.solve(ok)

    def _solve_osqp(
        self, va: NDArray[np.float64], state: tuple[float, float, float], z0: NDArray[np.float64]
    ) -> tuple[str, int, NDArray[np.float64]]:
        """The sparse QP's update, warm start and solve by OSQP."""
        cfg, n_h = self.cfg, self.N
        self._terminal_cost(va)
        d_end, gi = self._term_gi
        Px: NDArray[np.float64] | None = None
        Px_idx: NDArray[np.int64] | None = None
        if cfg.lat_speed_ref > 0 or self._term_key != (d_end, gi):
            self._term_vals[:] = self._term_table[d_end][gi]
            self._term_key = (d_end, gi)
            if cfg.lat_speed_ref > 0:
                Px = self._Px
                nt = len(self._term_vals)
                Px[:nt] = self._term_vals
                np.multiply(self._wl, 2.0, out=Px[nt:])
                Px_idx = self._px_idx
            else:
                Px, Px_idx = self._term_vals, self._term_idx
        self.qp.update(self._q, self._l, self._u, self._Ax, self._A_idx, Px, Px_idx)
        if self._last_x is not None:
            # the last iterate shifted by one step (primal; OSQP keeps the duals: shifting
            # them too was measured to need more iterations, not fewer)
            self.qp.warm_start(self._shifted(self._last_x, z0), None)
        else:
            # after a reset: the present state held over the horizon, duals zero
            guess = np.concatenate([np.tile(z0, n_h + 1), np.full(n_h, float(state[2]))])
            self.qp.warm_start(guess, np.zeros(self._m))
        return self.qp.solve()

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
        if self.dense is not None:
            status, iters, x_sol = self._solve_dense(
                state, v, kappa, delta_ff, e_lat_ff, e_psi_ff, offset, scale, gain
            )
            dff = self._sparse_w[7]
        else:
            dff = offset_free_target(np.asarray(delta_ff, dtype=float), offset, gain)
            va = np.asarray(v, dtype=float)
            z0 = self._step_data(state, va, kappa, dff, e_lat_ff, e_psi_ff, offset, scale, gain)
            status, iters, x_sol = self._solve_osqp(va, state, z0)
        solved = status == "solved"
        delta0 = float(state[2])
        if self.dense is None and np.isfinite(x_sol).all():
            self._last_x = x_sol  # OSQP's warm start, solved or not
        if solved:
            useq = x_sol if self.dense is not None else x_sol[self.nxv :]
            self._last_u = useq
            self._last_age = 0
            u0, source = float(useq[0]), "mpc"
        else:
            self.failures += 1
            self._last_age += 1
            if self._last_u is not None and self._last_age < self.N:
                u0, source = float(self._last_u[self._last_age]), "shifted"
            else:
                u0, source = float(dff[0]), "feedforward"
            log.debug("QP status %s: using %s input", status, source)
        # always inside the hard limits (a solved QP already is, up to tolerance)
        u0 = self.limits.clip(u0, delta0)
        ms = (time.perf_counter() - t0) * 1e3
        self.solve_ms.append(ms)
        self.solve_cpu_ms.append((time.thread_time() - c0) * 1e3)
        return MPCStep(u0, status, solved, source, ms, iters)


class MPCController:
    """The LTV-MPC behind the :class:`~reachpark.control.lateral.LateralController`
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
