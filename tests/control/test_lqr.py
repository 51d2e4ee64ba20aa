"""The LQR's gain table: cross-checked against SciPy's Riccati solver and the
Riccati equation itself, scheduled over speed and direction."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from reachpark.control import ControllerConfig, LQRConfig
from reachpark.control.lqr import LQRController, error_model, lqr_gain, lqr_weights
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def _scipy_gain(A, B, Q, R, N):
    """K = (R + B'PB)^-1 (B'PA + N') with P from scipy.linalg.solve_discrete_are."""
    P = scipy.linalg.solve_discrete_are(A, B, Q + 1e-9 * np.eye(3), R, s=N)
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T), P


@pytest.mark.parametrize("v", [-1.0, -0.37, -0.1, 0.1, 0.5, 1.0])
@pytest.mark.parametrize("r_rate", [0.0, 0.3])
def test_gain_matches_scipy_dare(v, r_rate):
    A, B = error_model(v, 0.05, VEH.wheelbase, VEH.steer_time_constant)
    Q, R, N = lqr_weights(60.0, 350.0, 0.2, 0.05 if r_rate else 0.35, r_rate)
    K, P = lqr_gain(A, B, Q, R, N)
    K_ref, P_ref = _scipy_gain(A, B, Q, R, N)
    np.testing.assert_allclose(K, K_ref, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(P, P_ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(P_ref)))
    # and P solves the Riccati equation with the cross term (independent of any solver)
    Qr = Q + 1e-9 * np.eye(3)
    G = B.T @ P @ A + N.T
    resid = A.T @ P @ A - P - G.T @ np.linalg.solve(R + B.T @ P @ B, G) + Qr
    assert np.max(np.abs(resid)) <= 1e-9 * np.max(np.abs(P))
    # the closed loop is stable
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0


@pytest.mark.parametrize("v", [-0.8, 0.05, 1.0])
@pytest.mark.parametrize("with_n", [True, False])
def test_gain_is_python_controls_dlqr_bit_for_bit(v, with_n):
    # computed without importing python-control: the very doubles of its dlqr
    ct = pytest.importorskip("control")
    A, B = error_model(v, 0.05, VEH.wheelbase, VEH.steer_time_constant)
    Q, R, N = lqr_weights(60.0, 350.0, 0.2, 0.05, 0.3)
    Q = Q * (1.0 + 0.1 * v)  # not a memoised entry of another test
    K, P = lqr_gain(A, B, Q, R, N if with_n else None)
    Qr = Q + 1e-9 * np.eye(3)
    K_ct, P_ct, _ = ct.dlqr(A, B, Qr, R, N) if with_n else ct.dlqr(A, B, Qr, R)
    np.testing.assert_array_equal(K, K_ct)
    np.testing.assert_array_equal(P, P_ct)


def test_table_is_the_dlqr_gain_at_each_speed_and_direction():
    cfg = ControllerConfig(type="lqr")
    ctl = LQRController(VEH, cfg)
    c = cfg.lqr
    for d in (1, -1):
        for i in (0, 7, len(ctl.speeds) - 1):
            v = d * ctl.speeds[i]
            A, B = error_model(v, c.dt, VEH.wheelbase, VEH.steer_time_constant)
            fade = min(1.0, (abs(v) / c.lat_speed_ref) ** 2)
            Q, R, N = lqr_weights(c.q_lat * fade, c.q_psi, c.q_steer, c.r_steer, c.r_rate)
            K_ref, _ = _scipy_gain(A, B, Q, R, N)
            np.testing.assert_allclose(ctl.gain(v, d), K_ref.ravel(), rtol=1e-9, atol=1e-9)
    # between table speeds: linear interpolation; below the table: its first gain
    v_mid = 0.5 * (ctl.speeds[3] + ctl.speeds[4])
    np.testing.assert_allclose(ctl.gain(v_mid, 1), 0.5 * (ctl.gains[1][3] + ctl.gains[1][4]))
    np.testing.assert_array_equal(ctl.gain(0.0, -1), ctl.gains[-1][0])


def test_reverse_gain_mirrors_forward():
    # v -> -v with e_psi -> -e_psi maps the model onto itself: same lateral and steering
    # gains, heading gain of opposite sign
    ctl = LQRController(VEH, ControllerConfig(type="lqr"))
    fwd, rev = ctl.gains[1], ctl.gains[-1]
    np.testing.assert_allclose(rev[:, [0, 2]], fwd[:, [0, 2]], rtol=1e-8)
    np.testing.assert_allclose(rev[:, 1], -fwd[:, 1], rtol=1e-8)
    assert np.all(fwd[:, 0] > 0) and np.all(fwd[:, 1] > 0)


def test_zero_lateral_weight_is_still_well_posed():
    cfg = ControllerConfig(type="lqr", lqr=LQRConfig(q_lat=0.0, lat_speed_ref=0.0))
    ctl = LQRController(VEH, cfg)
    assert np.all(np.isfinite(ctl.gains[1]))


def test_table_size_and_speed_range_follow_the_config():
    cfg = ControllerConfig(type="lqr")
    cfg = dataclasses.replace(cfg, lqr=LQRConfig(n_speeds=5, min_speed=0.2))
    ctl = LQRController(dataclasses.replace(VEH, max_speed=2.0), cfg)
    np.testing.assert_allclose(ctl.speeds, [0.2, 0.65, 1.1, 1.55, 2.0])
    assert ctl.gains[1].shape == (5, 3)
