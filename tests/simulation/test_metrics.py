"""Metrics on hand-made trajectories with known values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reachpark.path import Path
from reachpark.simulation import metrics as M


def test_constant_offset_from_straight_line_gives_rmse_offset():
    ref_x = np.linspace(0.0, 10.0, 11)
    ref = (ref_x, np.zeros(11), np.zeros(11))
    x = np.linspace(0.5, 9.5, 50)
    e_lat, e_psi, *_ = M.cross_track(x, np.full(50, 0.1), np.zeros(50), *ref)
    assert np.allclose(e_lat, 0.1)  # left of the heading is positive
    assert M.rmse(e_lat) == pytest.approx(0.1)
    assert M.max_abs(e_psi) == 0.0
    e_lat, *_ = M.cross_track(x, np.full(50, -0.1), np.zeros(50), *ref)
    assert np.allclose(e_lat, -0.1)


def test_known_rmse_of_alternating_errors_and_wrapped_heading():
    ref = (np.array([0.0, 10.0]), np.zeros(2), np.zeros(2))
    y = np.array([0.1, -0.1, 0.2, -0.2])
    psi = np.array([2 * math.pi + 0.01, -0.01, 0.02, -2 * math.pi - 0.02])
    e_lat, e_psi, *_ = M.cross_track(np.full(4, 5.0), y, psi, *ref)
    assert M.rmse(e_lat) == pytest.approx(math.sqrt((0.01 + 0.01 + 0.04 + 0.04) / 4))
    assert np.allclose(e_psi, [0.01, -0.01, 0.02, -0.02])


def test_end_pieces_are_extended_across_the_track():
    ref = (np.array([0.0, 1.0]), np.zeros(2), np.zeros(2))
    e_lat, *_ = M.cross_track(np.array([-0.3, 1.4]), np.array([0.05, -0.05]), np.zeros(2), *ref)
    assert np.allclose(e_lat, [0.05, -0.05])


def test_samples_are_associated_with_their_segment_at_a_cusp():
    # forward along +x to (2, 0), then reverse along a line at 90 deg back over it
    fwd = Path.from_poses(np.column_stack([np.linspace(0, 2, 21), np.zeros(21), np.zeros(21)]), 1)
    back = np.column_stack([np.full(21, 2.0), np.linspace(0, -2, 21), np.full(21, math.pi / 2)])
    path = Path.concatenate([fwd, Path.from_poses(back, -1)])
    # a sample near the cusp, still driving segment 0, 3 cm left of it
    out = M.tracking_errors([1.98], [0.03], [0.0], path, [0])
    assert out["e_lat"][0] == pytest.approx(0.03)
    out = M.tracking_errors([2.02], [-1.0], [math.pi / 2], path, [1])
    assert out["e_lat"][0] == pytest.approx(-0.02)


def test_gear_shifts_final_error_and_steer_rate():
    v = np.array([0.0, 0.5, 0.5, 0.0, 0.0, -0.3, -0.3, 0.0, 0.2, 0.0])
    assert M.gear_shifts(v) == 2
    fl, fa, fp = M.final_error((0.03, -0.01, 0.005))
    assert (fl, fa, fp) == pytest.approx((0.03, -0.01, 0.005))
    t = np.arange(5) * 0.1
    assert M.max_steer_rate(t, [0, 0.01, 0.03, 0.03, 0.0]) == pytest.approx(0.3)


def test_summarize_has_all_keys():
    n = 10
    out = M.summarize(
        t=np.arange(n) * 0.01,
        x=np.zeros(n),
        y=np.zeros(n),
        psi=np.zeros(n),
        v=np.ones(n),
        steer=np.zeros(n),
        e_lat=np.full(n, 0.1),
        e_psi=np.zeros(n),
        stage=np.r_[np.zeros(5), np.ones(5)],
        collision_free=True,
        solve_ms=[0.1, 0.2],
        mpc_failures=1,
        wall_s=0.5,
    )
    keys = [
        "rmse_lat_m",
        "rmse_psi_rad",
        "max_lat_m",
        "max_psi_rad",
        "final_long_m",
        "final_lat_m",
        "final_psi_rad",
        "gear_shifts",
        "collision_free",
        "max_steer_rate_rad_s",
        "duration_s",
        "mpc_solve_ms_median",
        "mpc_solve_ms_p99",
        "mpc_failures",
        "wall_s",
    ]
    assert set(keys) <= set(out)
    assert out["rmse_lat_m"] == pytest.approx(0.1)
    assert out["rmse_lat_m_local"] == pytest.approx(0.1)
    assert out["mpc_failures"] == 1 and out["collision_free"] is True


def test_stops_not_at_cusps_counts_only_stops_within_a_direction():
    v = [0.0, 0.5, 0.5, 0.0, 0.0, 0.4, 0.0, -0.3, -0.3, 0.0, -0.2, 0.0]
    assert M.stops_not_at_cusps(v) == 2  # one forward stop, one reverse stop
    assert M.stops_not_at_cusps([0.0, 1.0, 0.0, -1.0, 0.0]) == 0
    assert M.stops_not_at_cusps([]) == 0


def test_steer_rate_rms_and_time_to_park_closed_form():
    t = np.linspace(0.0, 2.0, 201)
    steer = 0.3 * t  # constant rate
    assert M.steer_rate_rms(t, steer) == pytest.approx(0.3)
    v = np.where(t < 1.5, 1.0, 0.0)
    assert M.time_to_park(t, v) == pytest.approx(1.5)


def test_max_ref_steer_jump_of_a_curvature_step():
    s = np.linspace(0.0, 2.0, 41)
    k = np.where(s < 1.0, 0.2, -0.2)
    path = Path(s, s, np.zeros(41), np.zeros(41), k, np.ones(41, np.int8))
    assert M.max_ref_steer_jump(path, 2.63) == pytest.approx(2 * math.atan(0.2 * 2.63))
    # a cusp between two constant-curvature segments is not a jump
    d = np.where(s < 1.0, 1, -1).astype(np.int8)
    path2 = Path(s, s, np.zeros(41), np.zeros(41), k, d)
    assert M.max_ref_steer_jump(path2, 2.63) == pytest.approx(0.0)


def test_max_ref_steer_rate_closed_form():
    # steering linear in s (a smoothed segment: one support point per node) driven at
    # 0.5 m/s: rate = 0.5 * d(delta)/ds
    s = np.linspace(0.0, 2.0, 41)
    lin = Path(s, s, 0 * s, 0 * s, np.tan(0.1 * s) / 2.63, np.ones(41, np.int8))
    t = s / 0.5
    assert M.max_ref_steer_rate(lin, 2.63, s, t) == pytest.approx(0.05, rel=1e-9)
    # the same steering rolled out as 5 cm constant steps, sampled at 1 cm: read
    # through the steps' middles, not as steps of infinite rate
    sf = np.linspace(0.0, 2.0, 201)
    mid = (np.floor(sf / 0.05 - 1e-9).clip(0) + 0.5) * 0.05
    stair = Path(sf, sf, 0 * sf, 0 * sf, np.tan(0.1 * mid) / 2.63, np.ones(201, np.int8))
    assert M.max_ref_steer_rate(stair, 2.63, sf, sf / 0.5) == pytest.approx(0.05, rel=0.05)
    # two long arcs, lock to lock (raw Hybrid A*): the jump over one sample remains
    k = np.where(s < 1.0, 0.2, -0.2)
    arcs = Path(s, s, 0 * s, 0 * s, k, np.ones(41, np.int8))
    jump = 2 * math.atan(0.2 * 2.63)
    assert M.max_ref_steer_rate(arcs, 2.63, s, t) == pytest.approx(jump / 0.1)
    # constant curvature: no rate
    const = Path(s, s, 0 * s, 0 * s, np.full(41, 0.2), np.ones(41, np.int8))
    assert M.max_ref_steer_rate(const, 2.63, s, t) == 0.0


def test_summarize_reports_the_reference_metrics():
    t = np.linspace(0.0, 1.0, 11)
    z = np.zeros(11)
    v = np.r_[0.0, np.ones(9), 0.0]
    steer = np.linspace(0.0, 0.1, 11)
    path = Path(t, t, z, z, z, np.ones(11, np.int8))
    out = M.summarize(
        t=t,
        x=t,
        y=z,
        psi=z,
        v=v,
        steer=steer,
        e_lat=z,
        e_psi=z,
        stage=z,
        path=path,
        wheelbase=2.63,
    )
    assert out["stops_not_at_cusps"] == 0
    assert out["final_steer_rad"] == pytest.approx(0.1)
    assert out["steer_rate_rms_rad_s"] == pytest.approx(0.1)
    assert out["time_to_park_s"] == pytest.approx(1.0)
    assert out["max_ref_steer_jump_rad"] == 0.0


def test_nearest_point_rmse_of_a_constant_offset_is_the_offset():
    ref = Path.from_poses(np.column_stack([np.linspace(0, 10, 21), np.zeros(21), np.zeros(21)]), 1)
    x = np.linspace(0.5, 9.5, 40)
    lat, hdg = M.nearest_point_rmse(x, np.full(40, -0.05), np.full(40, 0.03), ref)
    assert lat == pytest.approx(0.05, abs=1e-12)
    assert hdg == pytest.approx(0.03, abs=1e-12)


def test_nearest_point_rmse_differs_from_segment_matching_at_a_cusp():
    # forward along +x to the cusp (5, 0), then reverse along a line turned by a: a car
    # that drives the reverse segment's first metre along the forward line (heading a)
    # is (5 - x) sin a from the segment it drives, but on the forward segment
    a = 0.3
    fwd = np.column_stack([np.linspace(0, 5, 51), np.zeros(51), np.zeros(51)])
    r = np.linspace(0, 5, 51)[1:]
    rev = np.column_stack([5 - r * math.cos(a), -r * math.sin(a), np.full(50, a)])
    poses = np.vstack([fwd, rev])
    ref = Path(
        np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poses[:, :2], axis=0).T))]),
        poses[:, 0],
        poses[:, 1],
        poses[:, 2],
        np.zeros(len(poses)),
        np.array([1] * 51 + [-1] * 50, dtype=np.int8),
    )
    px = np.linspace(4.0, 4.9, 10)
    py, pp = np.zeros(10), np.full(10, a)
    seg = M.tracking_errors(px, py, pp, ref, np.ones(10, dtype=int))
    assert M.rmse(seg["e_lat"]) == pytest.approx(M.rmse((5 - px) * math.sin(a)), rel=1e-9)
    assert M.rmse(seg["e_psi"]) == pytest.approx(0.0, abs=1e-12)
    lat, hdg = M.nearest_point_rmse(px, py, pp, ref)
    assert lat == pytest.approx(0.0, abs=1e-12)
    assert hdg == pytest.approx(a, rel=1e-12)
