"""The horizon preview (compiled) against its numpy form, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic_paths import parking_path

from reachpark.control import ControllerConfig, compute_feedforward
from reachpark.interpolation import interp_scalar
from reachpark.simulation.progress import SegmentTrack, horizon_preview
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
CFG = ControllerConfig()


@pytest.fixture(scope="module")
def segments():
    path, ls = parking_path(1)
    ff = compute_feedforward(path, VEH, CFG, local_start=ls)
    assert ff.success
    return [SegmentTrack(r, CFG.longitudinal.start_speed) for r in ff.segments]


def _numpy_preview(seg, s_p, v_meas, mx, stop_cap, lon, kk, dt_m, a_pred):
    """The preview as numpy expressions (the form before the compiled pass)."""
    n_h = len(kk)
    v0 = abs(v_meas)
    vk = np.full(n_h, max(v0, lon.start_speed))
    for _ in range(2):
        sk = s_p + np.concatenate([[0.0], np.cumsum(vk * dt_m)])
        cap = np.minimum(
            np.interp(sk[:-1], seg.s, seg.v_cap), np.interp(sk[:-1], seg.s, seg.v_prof)
        )
        if seg.local_from is not None:
            xk = np.interp(sk[:-1], seg.s, seg.x_path) + (mx - interp_scalar(s_p, seg.sl, seg.xs))
            cap = np.where(
                sk[:-1] >= seg.local_from, np.minimum(cap, lon.nu * np.maximum(xk, 0.0)), cap
            )
        if stop_cap:
            cap = np.minimum(cap, lon.k_stop * np.maximum(seg.length - sk[:-1], 0.0))
        vk = np.minimum(cap, v0 + a_pred * (kk + 0.5) * dt_m)
    sk = s_p + np.concatenate([[0.0], np.cumsum(vk * dt_m)])
    r = seg.ref
    return sk, seg.d * vk, [np.interp(sk, r.s, a) for a in (r.kappa, r.delta, r.e_lat, r.e_psi)]


@settings(max_examples=60, deadline=None)
@given(
    which=st.integers(0, 10),
    frac=st.floats(-0.1, 1.1),
    v_meas=st.floats(-1.2, 1.2),
    dx=st.floats(-0.3, 0.3),
    stop_cap=st.booleans(),
    n_h=st.sampled_from([1, 10, 25, 27]),
)
def test_preview_is_the_numpy_form_bit_for_bit(segments, which, frac, v_meas, dx, stop_cap, n_h):
    seg = segments[which % len(segments)]
    s_p = frac * seg.length
    mx = interp_scalar(s_p, seg.sl, seg.xs) + dx
    lon, kk, dt_m, a_pred = CFG.longitudinal, np.arange(n_h), 0.05, 0.9
    got = horizon_preview(seg, s_p, v_meas, mx, stop_cap, lon, kk, dt_m, a_pred)
    sk, v, rest = _numpy_preview(seg, s_p, v_meas, mx, stop_cap, lon, kk, dt_m, a_pred)
    assert np.array_equal(got.s, sk) and np.array_equal(got.v, v)
    for a, b in zip((got.kappa, got.delta_ff, got.e_lat_ff, got.e_psi_ff), rest, strict=True):
        assert np.array_equal(a, b)


def test_preview_follows_the_profile_and_stops_at_the_end(segments):
    # from standstill the predicted speed grows by at most a_pred per step; with the
    # stop cap it is zero at the part's end
    seg = segments[0]
    lon = CFG.longitudinal
    p = horizon_preview(seg, 0.0, 0.0, seg.xs[0], True, lon, np.arange(25), 0.05, 0.9)
    v = np.abs(p.v)
    assert 0.0 < v[0] <= 0.9 * 0.5 * 0.05 + 1e-15
    assert np.all(v[1:] <= 0.9 * (np.arange(1, 25) + 0.5) * 0.05 + 1e-15)
    assert np.all(np.diff(p.s) >= 0.0)
    end = horizon_preview(seg, seg.length, 0.3, seg.xs[-1], True, lon, np.arange(5), 0.05, 0.9)
    assert np.all(end.v == 0.0) and np.all(end.s == seg.length)
