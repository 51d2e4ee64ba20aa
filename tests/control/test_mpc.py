"""The LTV-MPC on either solver: fixed sparsity pattern (OSQP), hard limits, failure
handling."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.control import ControllerConfig, LateralMPC, MPCConfig, OffsetEstimator
from reachpark.control.mpc_qp import QPCalls, osqp_problem
from reachpark.errors import ConfigError
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def _refs(n, delta=0.0, kappa=0.0):
    return (np.full(n + 1, kappa), np.full(n + 1, delta), np.zeros(n + 1), np.zeros(n + 1))


def test_pattern_survives_zero_speed_and_straights():
    # cold solves of a transient need many ADMM iterations; in the loop warm starts
    # keep them at ~30
    mpc = LateralMPC(VEH, MPCConfig(max_iter=4000, solver="osqp"))
    mpc.qp = QPCalls(mpc.prob, fast=False)  # OSQP's own class keeps the data it was given
    n = mpc.N
    nnz = mpc.prob._derivative_cache["A"].nnz
    # standstill over the whole horizon and on a straight: the v dt and kappa entries are 0
    res = mpc.step((0.01, 0.0, 0.0), np.zeros(n), *_refs(n))
    assert res.solved
    assert mpc.prob._derivative_cache["A"].nnz == nnz
    res = mpc.step((0.01, 0.0, 0.0), np.full(n, 0.8), *_refs(n, kappa=0.1))
    assert res.solved


def test_direct_solver_calls_give_the_public_api_bits():
    # the per-step calls straight into OSQP's compiled solver are the public class's
    # calls without its checks and copies: the same commands, bit for bit
    fast, public = (LateralMPC(VEH, MPCConfig(solver="osqp")) for _ in range(2))
    public.qp = QPCalls(public.prob, fast=False)
    assert fast.qp._direct is not None and public.qp._direct is None
    n = fast.N
    rng = np.random.default_rng(4)
    for k in range(40):
        if k == 20:
            fast.reset()
            public.reset()
        state = (rng.normal(0, 0.03), rng.normal(0, 0.02), rng.normal(0, 0.1))
        v = np.full(n, rng.uniform(-1.0, 1.0))
        refs = _refs(n, delta=rng.uniform(-0.3, 0.3), kappa=rng.uniform(-0.2, 0.2))
        a, b = fast.step(state, v, *refs), public.step(state, v, *refs)
        assert (a.u, a.status, a.iterations, a.source) == (b.u, b.status, b.iterations, b.source)
    assert fast.failures == public.failures


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
@pytest.mark.parametrize("direction", [1, -1])
def test_corrects_lateral_error_with_the_right_sign(direction, solver):
    mpc = LateralMPC(VEH, MPCConfig(max_iter=4000, solver=solver))
    n = mpc.N
    # car 5 cm left of the path, heading along it: it must first turn its heading
    # towards the path (e_psi < 0 forward, > 0 in reverse, since e_lat' = v e_psi),
    # i.e. psi' = v tan(delta) / l must be -direction: steer right (negative) both ways
    res = mpc.step((0.05, 0.0, 0.0), np.full(n, 0.5 * direction), *_refs(n))
    assert res.solved
    assert res.u < 0.0
    psi_rate = 0.5 * direction * np.tan(res.u) / VEH.wheelbase
    assert np.sign(psi_rate) == -direction


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_hard_steering_rate_and_angle_limits_under_step_reference(solver):
    cfg = MPCConfig(solver=solver)
    mpc = LateralMPC(VEH, cfg)
    n = mpc.N
    du = VEH.steer_time_constant * VEH.max_steer_rate
    delta = 0.0
    for _ in range(20):
        # adversarial: feedforward jumps to beyond the limit, big errors
        res = mpc.step((0.3, 0.2, delta), np.full(n, 1.0), *_refs(n, delta=1.5))
        assert abs(res.u - delta) <= du + 1e-9
        assert abs(res.u) <= VEH.max_steer + 1e-9
        delta = res.u  # worst case: actuator jumps to the command
        delta = max(-VEH.max_steer, min(VEH.max_steer, delta))


@pytest.mark.parametrize(
    "limits",
    [
        {"solver": "osqp", "max_iter": 1, "check_termination": 1},
        {"solver": "daqp", "daqp_iter_limit": 1},
    ],
)
def test_solver_failure_counts_and_falls_back(limits):
    mpc = LateralMPC(VEH, MPCConfig(**limits))
    n = mpc.N
    out = [mpc.step((0.05, 0.01, 0.0), np.full(n, 0.5), *_refs(n, delta=0.1)) for _ in range(3)]
    assert all(not r.solved for r in out)
    assert mpc.failures == 3
    assert {r.source for r in out} <= {"feedforward", "shifted"}
    assert all(np.isfinite(r.u) for r in out)
    assert len(mpc.solve_ms) == 3


def test_terminal_cost_comes_from_dlqr_table():
    mpc = LateralMPC(VEH, MPCConfig())
    for d in (-1, 1):
        for P in mpc._P_table[d]:
            assert np.allclose(P, P.T)
            assert np.all(np.linalg.eigvalsh(P) > 0)


def test_offset_estimator_recovers_offset_and_scale():
    cfg = MPCConfig()
    ts = 0.01
    est = OffsetEstimator(cfg, VEH, ts)
    off, scale, l = 0.006, -0.02, VEH.wheelbase
    psi = 0.0
    rng = np.random.default_rng(1)
    for k in range(6000):
        v = 0.8
        delta = 0.3 * np.sin(0.002 * k)  # straights and curves
        est.update(psi, v, delta)
        psi += ts * (1 + scale) * v * np.tan(delta + off) / l + ts * rng.uniform(-0.005, 0.005)
    assert abs(est.offset - off) < 1e-3
    assert abs(est.scale - scale) < 0.01


# ------------------------------------------------------------- steering dead time
def test_dead_time_prediction_closed_forms():
    import math

    from reachpark.control.delay import DeadTimePredictor, shift_preview
    from reachpark.control.lateral import Preview

    n = 4
    z = np.zeros(n + 1)
    # straight at -0.8 m/s, wheels straight, no offset: e_psi stays, e_lat moves by
    # v D sin(e_psi); the actuator holds its angle (commands in flight = the angle)
    p = DeadTimePredictor(0.06, dt=0.05, wheelbase=2.5, lag=0.1, max_rate=0.5)
    pv = Preview(z, np.full(n, -0.8), z, z, z, z)
    (el, ep, d), shifted = p.predict(1.0, (0.1, 0.02, 0.0), pv)
    assert ep == pytest.approx(0.02, abs=1e-15) and d == 0.0
    assert el == pytest.approx(0.1 - 0.8 * 0.06 * math.sin(0.02), rel=1e-12)
    assert shifted.s.shape == pv.s.shape
    # standing: only the lag acts, with the command recorded 0.05 s ago from 0.04 s on
    p = DeadTimePredictor(0.06, dt=0.05, wheelbase=2.5, lag=0.1, max_rate=10.0)
    pv0 = Preview(z, np.zeros(n), z, z, z, z)
    p.predict(0.95, (0.0, 0.0, 0.0), pv0)  # first call: the history before is 0
    p.record(0.95, 0.2)
    (_, _, d), _ = p.predict(1.0, (0.0, 0.0, 0.0), pv0)
    assert d == pytest.approx(0.2 * (1.0 - math.exp(-0.05 / 0.1)), rel=1e-12)
    # the rate limit binds: at most max_rate * D
    p = DeadTimePredictor(0.06, dt=0.05, wheelbase=2.5, lag=0.1, max_rate=0.5)
    p.predict(0.95, (0.0, 0.0, 0.0), pv0)
    p.record(0.9, 0.5)
    (_, _, d), _ = p.predict(1.0, (0.0, 0.0, 0.0), pv0)
    assert d == pytest.approx(0.5 * 0.06, rel=1e-9)
    # reset forgets the commands in flight; zero dead time returns the inputs unchanged
    p.reset()
    (_, _, d), _ = p.predict(2.0, (0.0, 0.0, 0.1), pv0)
    assert d == pytest.approx(0.1, rel=1e-12)
    q = DeadTimePredictor(0.0, dt=0.05, wheelbase=2.5, lag=0.1, max_rate=0.5)
    st, same = q.predict(0.0, (0.1, 0.2, 0.3), pv)
    assert st == (0.1, 0.2, 0.3) and same is pv
    # shifting by whole steps drops the first samples and holds the last
    ramp = np.arange(n + 1.0)
    sh = shift_preview(Preview(ramp, ramp[:n], ramp, ramp, ramp, ramp), 2.0)
    assert sh.delta_ff.tolist() == [2.0, 3.0, 4.0, 4.0, 4.0] and sh.v.tolist() == [2, 3, 3, 3]


def test_dead_time_is_validated_and_lengthens_the_preview():
    from reachpark.control.config import LQRConfig
    from reachpark.control.mpc import MPCController

    with pytest.raises(ConfigError, match="steer_dead_time"):
        MPCConfig(steer_dead_time=-0.1)
    with pytest.raises(ConfigError, match="steer_dead_time"):
        LQRConfig(steer_dead_time=-0.1)
    cfg = ControllerConfig(mpc=MPCConfig(steer_dead_time=0.06, identify_dead_time=False))
    ctl = MPCController(VehicleParams(), cfg)
    assert ctl.horizon == cfg.mpc.horizon + 2
    # identifying it: the preview reaches the longest candidate past the horizon
    cfg = ControllerConfig(mpc=MPCConfig(steer_dead_time=0.06, max_dead_time=0.15))
    assert MPCController(VehicleParams(), cfg).horizon == cfg.mpc.horizon + 3
    with pytest.raises(ConfigError, match="max_dead_time"):
        MPCConfig(max_dead_time=-0.1)
    with pytest.raises(ConfigError, match="identify_dead_time"):
        MPCConfig(identify_dead_time="yes")


def test_osqp_stops_on_iterations_not_on_time():
    """OSQP's stopping rule is counted work: its time limit is off (osqp 1.x: 1e10 s;
    0.6: 0 = none) and the rho adaptation runs every fixed number of iterations (its
    default adapts on the measured setup time), so that a step's solution does not
    depend on machine load."""
    cfg = MPCConfig()
    eye = sp.csc_matrix(np.eye(2))
    prob = osqp_problem(eye, np.zeros(2), eye, -np.ones(2), np.ones(2), cfg)
    st = prob.settings
    assert st.max_iter == cfg.max_iter
    assert st.adaptive_rho_interval > 0
    limit = getattr(st, "time_limit", 0.0)
    assert limit == 0.0 or limit >= 1e9


# ------------------------------------------------------- curvature gain (offset-free)
def _circle_with_gain(g_true: float, g_est: float, direction: int, n_steps: int = 160):
    """The MPC on a circle of curvature 0.15 at 0.5 m/s (forward or reverse) against an
    error model whose car turns by ``1 + g_true`` times the model's curvature; the
    final ``(e_lat, e_psi, delta)``."""
    import math

    cfg = MPCConfig()
    mpc = LateralMPC(VEH, cfg)
    n, l, dt = mpc.N, VEH.wheelbase, cfg.dt
    kappa = 0.15
    dff = math.atan(l * kappa)
    a = math.exp(-dt / VEH.steer_time_constant)
    e_lat, e_psi, delta = 0.0, 0.0, dff
    v = 0.5 * direction
    for _ in range(n_steps):
        res = mpc.step((e_lat, e_psi, delta), np.full(n, v), *_refs(n, dff, kappa), gain=g_est)
        assert res.solved
        e_lat += v * dt * math.sin(e_psi)
        e_psi += v * dt * ((1.0 + g_true) * math.tan(delta) / l - kappa)
        delta = a * delta + (1.0 - a) * res.u
    return e_lat, e_psi, delta


@pytest.mark.parametrize("direction", [1, -1])
def test_estimated_gain_leaves_no_steady_error_on_a_mismatched_car(direction):
    """Offset-free: told the car's curvature gain error, the MPC steers at
    ``atan(tan(delta_ff) / (1 + g))`` and holds the circle (the reference's steering
    alone leaves a steady error of centimetres)."""
    import math

    g = 0.95 / 1.03 - 1.0
    e_lat, e_psi, delta = _circle_with_gain(g, g, direction)
    target = math.atan(math.tan(math.atan(VEH.wheelbase * 0.15)) / (1.0 + g))
    assert abs(e_lat) < 5e-4 and abs(e_psi) < 5e-4
    assert delta == pytest.approx(target, abs=2e-4)
    blind = _circle_with_gain(g, 0.0, direction)
    assert abs(blind[0]) > 10 * max(abs(e_lat), 1e-4)


def test_gain_zero_gives_the_commands_of_the_model_without_gain_bit_for_bit():
    """``g = 0`` takes the branch of the model without the gain: the same doubles as a
    controller that is never told a gain, step after step (with a nonzero one the
    commands differ where they are not at a hard limit)."""
    told, plain, other = (LateralMPC(VEH, MPCConfig()) for _ in range(3))
    n = told.N
    rng = np.random.default_rng(7)
    differ = 0
    for _ in range(20):
        state = (rng.normal(0, 0.03), rng.normal(0, 0.02), rng.normal(0, 0.1))
        v = np.full(n, rng.uniform(-1.0, 1.0))
        refs = _refs(n, delta=rng.uniform(-0.3, 0.3), kappa=rng.uniform(-0.2, 0.2))
        a = told.step(state, v, *refs, offset=0.01, gain=0.0)
        b = plain.step(state, v, *refs, offset=0.01)
        c = other.step(state, v, *refs, offset=0.01, gain=-0.08)
        assert a.u == b.u and a.iterations == b.iterations
        differ += c.u != a.u
    assert differ >= 5  # (the others are at a hard limit of the rate or angle)


@settings(max_examples=300, deadline=None)
@given(vt=st.floats(0.0, 5.0, allow_nan=False))
def test_terminal_speed_lookup_is_the_nearest_grid_speed(vt):
    """The arithmetic lookup picks the speed the full scan picks (the first on a tie)."""
    mpc = _LOOKUP
    g = mpc._v_list
    want = min(range(len(g)), key=lambda i: abs(g[i] - vt))
    assert mpc._nearest_speed(vt) == want
    for i in range(len(g)):  # the grid's own speeds and the midpoints between them
        assert mpc._nearest_speed(g[i]) == i
        if i:
            mid = 0.5 * (g[i - 1] + g[i])
            assert mpc._nearest_speed(mid) == min(range(len(g)), key=lambda j: abs(g[j] - mid))


_LOOKUP = LateralMPC(VEH, MPCConfig())
