"""The pose EKF: consistency (NEES), error reduction, latency compensation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from reachpark.simulation import (
    DisturbanceConfig,
    EKFConfig,
    HeldFix,
    Plant,
    PlantConfig,
    PoseEKF,
    Sensors,
    realise,
)
from reachpark.vehicle import VehicleParams

VEH = VehicleParams()
TS = 0.01
# truth: white process noise (held one plant step), Gaussian fixes at 20 Hz, 50 ms late
LAT_B, HEAD_B = 0.05, 0.03
TRUTH = DisturbanceConfig(
    steer_offset=math.radians(1.0),
    speed_scale=0.05,
    lateral_rate=LAT_B,
    heading_rate=HEAD_B,
    hold_time=TS,
    pose_rate=20.0,
    pose_latency=0.05,
    pose_std_xy=0.02,
    pose_std_psi=math.radians(0.5),
)
# the filter's model of that truth (uniform U(+-b) held T: PSD b^2 / 3 * T)
MATCHED = EKFConfig(
    lateral_rate_psd=LAT_B**2 / 3 * TS,
    heading_rate_psd=HEAD_B**2 / 3 * TS,
    distance_std=0.0,
    steer_std=0.0,
    offset_walk=1e-5,
    scale_walk=1e-5,
)


def _drive(seed: int, estimator, n: int = 2000, truth: DisturbanceConfig = TRUTH):
    """Open-loop drive (0.8 m/s, sinusoidal steering); true and estimated poses, raw
    held fixes."""
    d = realise(truth, seed, n + 1, TS)
    car = Plant(VEH, PlantConfig(), d, (0.0, 0.0, 0.0))
    sen = Sensors(d, TS)
    held = HeldFix()
    out = np.empty((n, 3, 3))
    covs = []
    for k in range(n):
        odo = sen.odometry(car)
        fix = sen.pose_fix(k, car)
        out[k, 0] = (car.x, car.y, car.psi)
        out[k, 1] = estimator.update(k, odo, fix)
        out[k, 2] = held.update(k, odo, fix)
        if isinstance(estimator, PoseEKF):
            covs.append(estimator.covariance[:3, :3])
        car.step(0.25 * math.sin(0.5 * k * TS), 0.0, 1)
        car.v = 0.8
    return out, np.asarray(covs)


def _nees(out, covs):
    e = out[:, 1] - out[:, 0]
    e[:, 2] = np.remainder(e[:, 2] + math.pi, 2 * math.pi) - math.pi
    return np.einsum("ki,kij,kj->k", e, np.linalg.inv(covs), e)


@pytest.mark.slow
def test_nees_within_chi2_bounds_over_seeded_runs():
    m = 16
    nees = np.array([_nees(*_drive(seed, PoseEKF(VEH, MATCHED, TS))) for seed in range(m)])
    anees = nees[:, 200:].mean(axis=0)  # after the offset / scale transients (2 s)
    lo, hi = chi2.ppf([0.025, 0.975], 3 * m) / m
    inside = np.mean((anees >= lo) & (anees <= hi))
    assert inside >= 0.85, (inside, anees.mean())
    assert 2.6 <= anees.mean() <= 3.4


def test_ekf_reduces_the_error_against_the_raw_fixes():
    out, _ = _drive(0, PoseEKF(VEH, EKFConfig(), TS), n=1500)
    err = out[:, 1:, :] - out[:, :1, :]
    rms = np.sqrt(np.mean(err[200:] ** 2, axis=0))  # (estimator, axis)
    assert rms[0, 0] < 0.5 * rms[1, 0] and rms[0, 1] < 0.5 * rms[1, 1]  # x, y
    assert rms[0, 2] < 0.6 * rms[1, 2]  # heading


def test_ekf_learns_offset_and_scale():
    f = PoseEKF(VEH, MATCHED, TS)
    d = realise(TRUTH, 3, 3000, TS)
    _drive(3, f, n=3000)
    assert f.scale == pytest.approx(d.speed_scale, abs=0.01)
    assert f.offset == pytest.approx(d.steer_offset, abs=math.radians(0.3))


def test_latency_compensation_is_exact_without_noise():
    """No noise, no process disturbance: a 50 ms old fix re-propagated over the
    odometry gives the present pose (to rounding)."""
    clean = DisturbanceConfig(pose_rate=20.0, pose_latency=0.05)
    out, _ = _drive(0, PoseEKF(VEH, EKFConfig(), TS), n=600, truth=clean)
    assert np.max(np.abs(out[:, 1] - out[:, 0])) < 1e-9
    # the held fix lags by the latency and the fix interval: 4-8 cm at 0.8 m/s
    assert np.max(np.abs(out[100:, 2, 0] - out[100:, 0, 0])) > 0.03


def test_fixes_older_than_the_buffer_are_dropped():
    f = PoseEKF(VEH, EKFConfig(buffer_time=0.05), TS)
    f.update(0, (0.0, 0.0, 0.0), (0, 0.0, 0.0, 0.0))
    for k in range(1, 20):
        f.update(k, (0.5, 0.0, 0.005), None)
    f.update(20, (0.5, 0.0, 0.005), (5, 0.0, 0.0, 0.0))
    assert f.dropped == 1 and f.fixes == 1
    with pytest.raises(RuntimeError, match="no pose fix"):
        PoseEKF(VEH, EKFConfig(), TS).update(0, (0.0, 0.0, 0.0), None)


def test_ekf_config_validation():
    from reachpark.errors import ConfigError

    with pytest.raises(ConfigError, match=r"EKFConfig\.pose_std_xy"):
        EKFConfig(pose_std_xy=0.0)
    with pytest.raises(ConfigError, match=r"EKFConfig\.heading_rate_psd"):
        EKFConfig(heading_rate_psd=-1.0)
    with pytest.raises(ConfigError, match=r"EKFConfig\.gain_max = 0\.0.*> 0"):
        EKFConfig(gain_max=0.0)
    with pytest.raises(ConfigError, match=r"EKFConfig\.gain_walk"):
        EKFConfig(gain_walk=-1e-3)
    with pytest.raises(ConfigError, match=r"EKFConfig\.estimate_gain = 'yes'"):
        EKFConfig(estimate_gain="yes")


# ------------------------------------------------------------ the default: "auto"
def test_auto_estimator_is_the_ekf_when_fixes_are_sparse_or_late():
    from reachpark.control import ControllerConfig
    from reachpark.simulation.estimator import resolve_estimator

    assert ControllerConfig().estimator == "auto"
    picks = {
        name: resolve_estimator(
            "auto",
            DisturbanceConfig.profile(name).pose_rate,
            DisturbanceConfig.profile(name).pose_latency,
            0.01,
        )
        for name in ("none", "mild", "noisy", "harsh", "mismatch", "production")
    }
    assert picks == {
        "none": "none",
        "mild": "none",
        "noisy": "none",
        "harsh": "ekf",
        "mismatch": "ekf",
        "production": "ekf",
    }
    assert resolve_estimator("auto", 100.0, 0.0, 0.01) == "none"  # one fix per step
    assert resolve_estimator("ekf", 0.0, 0.0, 0.01) == "ekf"
    assert resolve_estimator("none", 10.0, 0.1, 0.01) == "none"


def test_production_profile_stacks_every_effect():
    d = DisturbanceConfig.profile("production")
    for f in (
        "odometry_resolution",
        "steer_dead_time",
        "pose_rate",
        "pose_latency",
        "pose_bias_xy",
        "wheelbase_error",
        "steer_gain_error",
        "backlash",
        "steer_offset",
        "lateral_rate",
    ):
        assert getattr(d, f) != 0.0, f
    assert d.odometry_resolution == 0.02 and d.steer_dead_time == 0.08
    assert d.pose_rate == 10.0 and d.pose_latency == 0.08


def test_ekf_learns_the_curvature_gain_of_a_mismatched_car():
    """A true car with a steering gain of -5 % and a wheelbase of +3 % turns by
    0.95 / 1.03 of the model's curvature (to first order in the angle): the gain state
    finds g = -0.078 within 0.02, the offset and scale stay near the truth (none)."""
    truth = DisturbanceConfig(
        pose_rate=20.0,
        pose_latency=0.05,
        pose_std_xy=0.02,
        pose_std_psi=math.radians(0.5),
        steer_gain_error=-0.05,
        wheelbase_error=0.03,
    )
    f = PoseEKF(VEH, EKFConfig(), TS)
    _drive(2, f, n=3000, truth=truth)
    assert f.gain == pytest.approx(0.95 / 1.03 - 1.0, abs=0.02)
    assert abs(f.offset) < math.radians(0.3)
    assert abs(f.scale) < 0.01


def test_ekf_without_the_gain_state_keeps_it_zero():
    truth = DisturbanceConfig(pose_rate=20.0, steer_gain_error=-0.05)
    f = PoseEKF(VEH, EKFConfig(estimate_gain=False), TS)
    _drive(2, f, n=600, truth=truth)
    assert f.gain == 0.0
    assert f.covariance[5, 5] == 0.0
    assert f.covariance[:5, 5].tolist() == [0.0] * 5


def test_the_gain_state_shrinks_the_heading_error_of_a_mismatched_car():
    """Prediction between fixes: with the gain state the filter's heading follows the
    mismatched car closer than without it."""
    truth = DisturbanceConfig(pose_rate=5.0, steer_gain_error=-0.05, wheelbase_error=0.03)
    errs = []
    for on in (True, False):
        out, _ = _drive(1, PoseEKF(VEH, EKFConfig(estimate_gain=on), TS), n=3000, truth=truth)
        errs.append(np.sqrt(np.mean((out[1000:, 1, 2] - out[1000:, 0, 2]) ** 2)))
    assert errs[0] < 0.5 * errs[1], errs
