"""The MPC's per-step QP data (compiled) against the model's numpy expressions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.control import LateralMPC, MPCConfig
from reachpark.control.mpc_qp import step_data
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()


def _numpy_reference(mpc, state, v, kappa, dff, e_lat_ff, e_psi_ff, offset, scale, gain):
    """The QP data as the module's docs write them, one numpy expression per entry
    group (the form the step had before it was compiled)."""
    cfg, n_h, l = mpc.cfg, mpc.N, mpc.l
    sl, sp_ = mpc._sc[0], mpc._sc[1]
    vdt = v * (cfg.dt * (1.0 + scale))
    gk = 1.0 + gain
    dfo = dff + offset
    c = np.cos(dfo[:n_h])
    b = gk / (l * c * c)
    Ax = np.empty(3 * n_h)
    Ax[0::3] = vdt * (sp_ / sl)
    Ax[1::3] = -vdt * kappa[:n_h] ** 2 * (sl / sp_)
    Ax[2::3] = vdt * b / sp_
    c1 = vdt * (gk * np.tan(dfo[:n_h]) / l - b * dff[:n_h] - kappa[:n_h]) / sp_
    lo, up = mpc._l.copy(), mpc._u.copy()
    z0 = (state[0] / sl, state[1] / sp_, state[2])
    lo[0:3] = up[0:3] = z0
    r = mpc._dyn_row0
    lo[r + 1 : mpc._n_eq : 3] = -c1
    up[r + 1 : mpc._n_eq : 3] = -c1
    nxv = mpc.nxv
    ref = np.empty(mpc._nv)
    ref[0:nxv:3] = e_lat_ff / sl
    ref[1:nxv:3] = e_psi_ff / sp_
    ref[2:nxv:3] = dff
    ref[nxv:] = dff[:n_h]
    w = mpc._w
    f = np.ones(n_h - 1)
    if cfg.lat_speed_ref > 0:
        f = np.minimum(np.maximum((np.abs(v[1:n_h]) / cfg.lat_speed_ref) ** 2, 1e-3), 1.0)
    wl = w[0] * f
    q = np.zeros(mpc._nv)
    q[3 : 3 * n_h : 3] = -2.0 * wl * ref[3 : 3 * n_h : 3]
    for j in (1, 2):
        q[3 + j : 3 * n_h : 3] = -2.0 * w[j] * ref[3 + j : 3 * n_h : 3]
    q[nxv:] = -2.0 * cfg.r_steer * dff[:n_h]
    return Ax, lo, up, ref, q, wl


def _compiled(mpc, state, v, kappa, dff, e_lat_ff, e_psi_ff, offset, scale, gain):
    n_h = mpc.N
    par = mpc._par.copy()
    par[0] = mpc.cfg.dt * (1.0 + scale)
    par[1] = 1.0 + gain
    z0 = np.array([state[0] / par[3], state[1] / par[4], state[2]])
    Ax, lo, up = np.full(3 * n_h, np.nan), mpc._l.copy(), mpc._u.copy()
    ref, q, wl = np.full(mpc._nv, np.nan), np.full(mpc._nv, np.nan), np.full(n_h - 1, np.nan)
    dfo = dff[:n_h] + offset
    step_data(
        v,
        kappa,
        dff,
        np.tan(dfo),
        np.cos(dfo),
        e_lat_ff,
        e_psi_ff,
        z0,
        par,
        Ax,
        lo,
        up,
        ref,
        q,
        wl,
    )
    return Ax, lo, up, ref, q, wl


@pytest.mark.parametrize("lat_speed_ref", [0.4, 0.0])
@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    offset=st.floats(-0.05, 0.05),
    scale=st.floats(-0.1, 0.1),
    gain=st.floats(-0.2, 0.2),
)
def test_step_data_is_the_numpy_model_bit_for_bit(lat_speed_ref, seed, offset, scale, gain):
    mpc = LateralMPC(VEH, MPCConfig(lat_speed_ref=lat_speed_ref))
    n = mpc.N
    rng = np.random.default_rng(seed)
    state = (rng.normal(0, 0.05), rng.normal(0, 0.05), rng.uniform(-0.6, 0.6))
    v = rng.uniform(-1.0, 1.0, n)
    v[rng.random(n) < 0.2] = 0.0  # standstill entries stay in the pattern
    args = (
        state,
        v,
        rng.uniform(-0.3, 0.3, n + 1),
        rng.uniform(-0.6, 0.6, n + 1),
        rng.normal(0, 0.02, n + 1),
        rng.normal(0, 0.02, n + 1),
        offset,
        scale,
        gain,
    )
    want = _numpy_reference(mpc, *args)
    got = _compiled(mpc, *args)
    for name, a, b in zip(("Ax", "lo", "up", "ref", "q", "wl"), want, got, strict=True):
        assert np.array_equal(a, b), name


def test_step_fills_the_problem_it_solves():
    # the step's data are the compiled pass's, and the solve answers within the limits
    mpc = LateralMPC(VEH, MPCConfig())
    n = mpc.N
    res = mpc.step(
        (0.02, -0.01, 0.1),
        np.full(n, -0.5),
        np.full(n + 1, 0.1),
        np.full(n + 1, 0.2),
        np.zeros(n + 1),
        np.zeros(n + 1),
        offset=0.01,
        scale=0.02,
        gain=-0.05,
    )
    assert res.solved
    assert abs(res.u) <= mpc.dmax + 1e-12
    assert mpc._l[0] == pytest.approx(2.0) and mpc._u[1] == pytest.approx(-1.0)
    assert np.isfinite(mpc._q).all() and np.isfinite(mpc._Ax).all()
