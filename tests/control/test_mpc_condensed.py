"""The condensed MPC QP solved by DAQP against the sparse QP solved by OSQP to a tight
tolerance: the same problem (cost, constraints), hence the same inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.control import LateralMPC, MPCConfig
from reachpark.control.mpc_condensed import (
    condense,
    condensed_constraints,
    from_ldp,
    to_ldp,
)
from reachpark.control.mpc_qp import QPCalls
from reachpark.errors import ConfigError
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
#: OSQP run to convergence far below the MPC's own tolerance (the reference solve)
TIGHT = {"solver": "osqp", "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 400000}


def _sparse_problem(mpc: LateralMPC):
    """The sparse QP of the last step as dense arrays: ``min 0.5 x' P x + q' x``,
    ``l <= A x <= u`` (OSQP's problem with its upper-triangular ``P`` completed)."""
    cap = mpc.qp.prob._derivative_cache  # osqp keeps the data it was given last
    P = cap["P"].toarray()
    P = P + np.triu(P, 1).T
    return P, cap["q"].copy(), cap["A"].toarray(), cap["l"].copy(), cap["u"].copy()


def _draw(rng: np.random.Generator, n: int):
    """A random step: speed, curvature along the horizon, the feedforward, a state
    near it and the estimates."""
    v = np.full(n, rng.choice([-1.0, 1.0]) * rng.uniform(0.02, 1.0))
    v *= rng.uniform(0.8, 1.2, n)
    kap = rng.uniform(-0.2, 0.2) + rng.uniform(-0.05, 0.05, n + 1)
    dff = np.arctan(kap * VEH.wheelbase)
    state = (
        rng.uniform(-0.1, 0.1),
        rng.uniform(-0.08, 0.08),
        float(np.clip(dff[0] + rng.uniform(-0.15, 0.15), -0.5, 0.5)),
    )
    e_lat_ff, e_psi_ff = rng.uniform(-0.02, 0.02, n + 1), rng.uniform(-0.02, 0.02, n + 1)
    est = {"offset": rng.uniform(-0.01, 0.01), "scale": rng.uniform(-0.05, 0.05)}
    est["gain"] = rng.uniform(-0.1, 0.1)
    return state, v, kap, dff, e_lat_ff, e_psi_ff, est


def _solve_both(seed: int, lat_speed_ref: float = 0.4):
    """The inputs of one random step by the sparse QP (tight OSQP) and the condensed
    one (DAQP), each from a cold start; None where OSQP finds the step infeasible."""
    ref = LateralMPC(VEH, MPCConfig(lat_speed_ref=lat_speed_ref, **TIGHT))
    ref.qp = QPCalls(ref.prob, fast=False)  # OSQP's own class keeps the data it was given
    dense = LateralMPC(VEH, MPCConfig(lat_speed_ref=lat_speed_ref, solver="daqp"))
    state, v, kap, dff, el, ep, est = _draw(np.random.default_rng(seed), ref.N)
    a = ref.step(state, v, kap, dff, el, ep, **est)
    b = dense.step(state, v, kap, dff, el, ep, **est)
    if not a.solved:
        return None
    return ref, dense, a, b


def test_condensed_constraints_are_the_lag_and_the_rate():
    # delta[k + 1] = a delta[k] + (1 - a) u[k] from delta[0] = 0.3, against the rows
    a, n = 0.6, 5
    C, ak = condensed_constraints(n, a)
    u = np.array([0.1, -0.2, 0.4, 0.0, 0.05])
    d = [0.3]
    for k in range(n):
        d.append(a * d[-1] + (1 - a) * u[k])
    d = np.array(d)
    np.testing.assert_allclose(C[:n] @ u + ak[1:] * 0.3, d[1:], rtol=0, atol=1e-15)
    np.testing.assert_allclose(C[n:] @ u - ak[:n] * 0.3, u - d[:n], rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", range(6))
def test_condensed_cost_is_the_sparse_cost_in_the_inputs(seed):
    """Every input sequence has the same cost in both problems (up to a constant),
    and the condensed constraints are the sparse ones on the states it implies."""
    res = _solve_both(seed)
    if res is None:
        pytest.skip("infeasible draw")
    ref, dense, _, _ = res
    P, q, A, lo, up = _sparse_problem(ref)
    qp = dense.dense
    n, nxv = ref.N, ref.nxv
    rng = np.random.default_rng(100 + seed)
    costs = []
    for _ in range(5):
        u = rng.uniform(-0.3, 0.3, n)
        # the states that the sparse problem's dynamics rows give for these inputs: each
        # row reads -z[k + 1, j] + (terms of step k) = lo, so with z[k + 1] still zero
        # the row's product is z[k + 1, j] + lo
        x = np.zeros(nxv + n)
        x[nxv:] = u
        x[0:3] = lo[0:3]
        for k in range(n):
            r = 3 + 3 * k
            x[3 * k + 3 : 3 * k + 6] = A[r : r + 3] @ x - lo[r : r + 3]
        np.testing.assert_allclose(A[: ref._n_eq] @ x, lo[: ref._n_eq], rtol=0, atol=1e-9)
        costs.append((0.5 * x @ P @ x + q @ x) - (0.5 * u @ qp.H @ u + qp.f @ u))
        # the sparse rows bound delta[1..N], u, u - delta[0..N-1]; the condensed ones
        # u, then delta[1..N] and u - delta[0..N-1] less their free responses
        ineq = A[ref._n_eq :] @ x
        d0 = x[2]
        np.testing.assert_allclose(ineq[n : 2 * n], u, rtol=0, atol=1e-15)
        np.testing.assert_allclose(qp.G[n : 2 * n] @ u + qp.ak[1:] * d0, ineq[:n], atol=1e-12)
        np.testing.assert_allclose(qp.G[2 * n :] @ u - qp.ak[:n] * d0, ineq[2 * n :], atol=1e-12)
    # the bounds: the condensed ones are the sparse ones less the free responses
    np.testing.assert_allclose(qp.bu[n : 2 * n], up[ref._n_eq : ref._n_eq + n] - qp.ak[1:] * d0)
    np.testing.assert_allclose(qp.bl[2 * n :], lo[ref._n_eq + 2 * n :] + qp.ak[:n] * d0)
    # the difference is the constant of the initial state: the same for every u
    assert np.ptp(costs) <= 1e-9 * max(1.0, np.abs(costs).max())


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), lat=st.sampled_from([0.0, 0.4]))
def test_daqp_agrees_with_a_tight_osqp_solve(seed, lat):
    """Random feasible steps: the condensed QP's first input (the command) and the
    whole sequence equal the sparse QP's tight solution within 1e-6 rad."""
    res = _solve_both(seed, lat)
    if res is None:
        return
    ref, dense, a, b = res
    assert b.solved and b.source == "mpc"
    assert abs(a.u - b.u) <= 1e-6
    np.testing.assert_allclose(dense._last_u, ref._last_u, rtol=0, atol=1e-6)


def test_warm_started_steps_agree_over_a_drive():
    """A sequence of steps along a drive (the shifted active set as warm start, a reset
    on a new segment) gives the tight solution at every step."""
    rng = np.random.default_rng(11)
    ref = LateralMPC(VEH, MPCConfig(**TIGHT))
    dense = LateralMPC(VEH, MPCConfig(solver="daqp"))
    n = ref.N
    state = (0.04, -0.02, 0.0)
    worst, compared = 0.0, 0
    for k in range(60):
        if k == 30:
            ref.reset()
            dense.reset()
        s = 0.05 * (k + np.arange(n + 1))
        kap = 0.15 * np.sin(0.7 * s)
        dff = np.arctan(kap * VEH.wheelbase)
        v = np.full(n, 0.6 if k < 30 else -0.4)
        zeros = np.zeros(n + 1)
        a = ref.step(state, v, kap, dff, zeros, zeros)
        b = dense.step(state, v, kap, dff, zeros, zeros)
        assert b.solved
        if a.solved:
            worst = max(worst, abs(a.u - b.u))
            compared += 1
        state = (
            0.8 * state[0] + rng.normal(0, 0.005),
            0.8 * state[1] + rng.normal(0, 0.005),
            0.5 * state[2] + 0.5 * b.u,
        )
    assert compared >= 50
    assert worst <= 1e-6


def test_ldp_transform_round_trips():
    rng = np.random.default_rng(3)
    n, a = 6, 0.45
    M = rng.normal(size=(n, n))
    H = M @ M.T + n * np.eye(n)
    f = rng.normal(size=n)
    C, _ = condensed_constraints(n, a)
    G = np.vstack([np.eye(n), C])
    L, Li, Aw, fw = np.zeros((n, n)), np.zeros((n, n)), np.zeros((3 * n, n)), np.zeros(n)
    assert to_ldp(H, f, a, L, Li, Aw, fw)
    np.testing.assert_allclose(L @ L.T, H, atol=1e-12)
    np.testing.assert_allclose(Li @ L, np.eye(n), atol=1e-12)
    u = rng.normal(size=n)
    w = L.T @ u
    back, sense = np.zeros(n), np.zeros(3 * n, dtype=np.int32)
    from_ldp(Li, w, np.zeros(3 * n), True, back, sense)
    np.testing.assert_allclose(back, u, atol=1e-12)
    # the same rows, and the same minimiser without constraints (u* = -H^-1 f, w* = -fw)
    np.testing.assert_allclose(Aw @ w, G @ u, atol=1e-12)
    np.testing.assert_allclose(L.T @ -np.linalg.solve(H, f), -fw, atol=1e-12)
    assert not to_ldp(-H, f, a, L, Li, Aw, fw)


def test_shifted_active_set_moves_each_block_one_step():
    n = 4
    Li, w, u = np.eye(n), np.zeros(n), np.zeros(n)
    lam = np.zeros(3 * n)
    lam[[1, 6, 11]] = [0.3, -0.2, 0.1]
    sense = np.zeros(3 * n, dtype=np.int32)
    from_ldp(Li, w, lam, True, u, sense)
    # 1 active at the upper bound, 3 at the lower; the last of a block keeps its own
    assert sense.tolist() == [1, 0, 0, 0, 0, 3, 0, 0, 0, 0, 1, 1]
    from_ldp(Li, w, lam, False, u, sense)
    assert sense.tolist() == [0, 1, 0, 0, 0, 0, 3, 0, 0, 0, 0, 1]


def test_solver_is_a_validated_config_field():
    assert MPCConfig().solver == "daqp"
    with pytest.raises(ConfigError, match="solver"):
        MPCConfig(solver="qpoases")
    with pytest.raises(ConfigError, match="daqp_iter_limit"):
        MPCConfig(daqp_iter_limit=0)
    assert LateralMPC(VEH, MPCConfig(solver="osqp")).dense is None
    assert LateralMPC(VEH, MPCConfig(solver="daqp")).prob is None


def test_condense_matches_its_closed_form_for_one_step():
    """N = 1 by hand: J(u) = R u^2 + r_rate (u - d0)^2 ... + terminal z1' P z1 + q' z1
    with z1 = A z0 + B u + c."""
    a, r_steer, r_rate = 0.6, 0.05, 0.3
    Ax = np.array([0.2, -0.01, 0.3])
    lo = np.zeros(6)
    lo[3 + 1] = -0.004  # c1 of the e_psi row (r0 = 3)
    q = np.array([0, 0, 0, 0.1, -0.2, 0.05, -0.02])
    P_end = np.array([[2.0, 0.1, 0.0], [0.1, 3.0, 0.2], [0.0, 0.2, 1.0]])
    z0 = np.array([0.5, -0.3, 0.1])
    par = np.array([a, r_steer, r_rate, 0.5, 0.1, 3.0])
    H, f = np.zeros((1, 1)), np.zeros(1)
    bu, bl = np.zeros(3), np.zeros(3)
    ak = np.array([1.0, a])
    condense(
        Ax,
        lo,
        q,
        np.zeros(0),
        np.array([1.0, 2.0, 3.0]),
        P_end,
        z0,
        par,
        ak,
        H,
        f,
        bu,
        bl,
        np.zeros((2, 3, 3)),
        np.zeros((2, 3)),
    )
    A = np.array([[1, 0.2, 0], [-0.01, 1, 0.3], [0, 0, a]])
    B = np.array([0, 0, 1 - a])
    c = np.array([0, 0.004, 0])

    def J(u):
        z1 = A @ z0 + B * u + c
        return r_steer * u**2 + r_rate * (u - z0[2]) ** 2 + z1 @ P_end @ z1 + q[3:6] @ z1 + q[6] * u

    # J is quadratic: its second difference is H, its slope at 0 is f
    h = 1e-3
    assert H[0, 0] == pytest.approx((J(h) - 2 * J(0) + J(-h)) / h**2, rel=1e-7)
    assert f[0] == pytest.approx((J(h) - J(-h)) / (2 * h), rel=1e-7)
    assert bu.tolist() + bl.tolist() == pytest.approx(
        [0.5, 0.5 - a * 0.1, 0.1 + 0.1, -0.5, -0.5 - a * 0.1, -0.1 + 0.1]
    )


def test_daqp_stops_on_iterations_not_on_time():
    """DAQP's stopping rule is counted work (its time limit 0: none), so that a step's
    solution does not depend on machine load."""
    mpc = LateralMPC(VEH, MPCConfig(daqp_iter_limit=77))
    st = mpc.dense.model.settings
    assert st["iter_limit"] == 77
    assert st["time_limit"] == 0.0
