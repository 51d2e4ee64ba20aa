"""The global-stage smoother: end poses and cusps kept, bounds respected, never an
unverified path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import box

import reachpark
from reachpark.errors import ConfigError
from reachpark.lot import Lot
from reachpark.path import Path
from reachpark.planning.smoother import (
    SmootherConfig,
    SmoothingStatus,
    planned_speed,
    smooth_global_stage,
)
from reachpark.vehicle import VehicleParams

V = VehicleParams()
OPEN = Lot((), box(-20.0, -20.0, 30.0, 20.0))


def arcs(pose, pieces, direction, step=0.05):
    """Exact path of constant-curvature pieces ``[(kappa, length), ...]``."""
    x, y, p = pose
    xs, ys, ps, ks = [x], [y], [p], [pieces[0][0]]
    for k, length in pieces:
        n = max(1, math.ceil(length / step))
        h = length / n
        for _ in range(n):
            dp = direction * k * h
            c = direction * h * (np.sinc(dp / 2 / np.pi) if dp else 1.0)
            x, y, p = x + c * math.cos(p + dp / 2), y + c * math.sin(p + dp / 2), p + dp
            xs.append(x), ys.append(y), ps.append(p), ks.append(k)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(ys)))])
    return Path(s, xs, ys, ps, ks, np.full(len(xs), direction, np.int8))


def bang_bang_with_cusp():
    k = 0.2
    fwd = arcs((8.0, -4.0, 1.57), [(k, 3.0), (-k, 3.0)], 1)
    rev = arcs(tuple(fwd.end), [(k, 1.5), (-k, 1.5)], -1)
    return Path.concatenate([fwd, rev])


def test_keeps_end_poses_and_cusps_and_removes_the_jumps():
    raw = bang_bang_with_cusp()
    res = smooth_global_stage(raw, OPEN, V)
    assert res.status == SmoothingStatus.SMOOTHED and res.success
    p = res.path
    assert p.n_direction_changes == raw.n_direction_changes == 1
    assert np.allclose(p.start, raw.start, atol=1e-9)
    assert np.allclose(p.end, raw.end, atol=1e-9)
    cusp_new, cusp_raw = p.poses[p.cusps[0]], raw.poses[raw.cusps[0]]
    assert np.allclose(cusp_new, cusp_raw, atol=1e-9)
    steer_raw = max(np.abs(np.diff(s.steering(V.wheelbase))).max() for s in raw.segments())
    steer_new = max(np.abs(np.diff(s.steering(V.wheelbase))).max() for s in p.segments())
    assert steer_raw > 0.5 and steer_new < 0.05


def test_respects_curvature_and_rate_bounds():
    cfg = SmootherConfig()
    res = smooth_global_stage(bang_bang_with_cusp(), OPEN, V, cfg)
    kmax = math.tan(cfg.steer_fraction * V.max_steer) / V.wheelbase
    assert np.abs(res.path.kappa).max() <= kmax + 1e-6
    rate = cfg.rate_fraction * V.max_steer_rate
    for seg, info in zip(res.path.segments(), res.stats["segments"], strict=True):
        s = seg.s - seg.s[0]
        v = planned_speed(s, seg.length, V.max_speed, cfg.accel_fraction * V.max_accel)
        dk = np.abs(np.gradient(seg.kappa, s))
        bound = rate * (1 + (V.wheelbase * seg.kappa) ** 2) / (V.wheelbase * np.maximum(v, 1e-9))
        # the problem may slow a stretch down to min_speed_scale of the planned speed
        scale = info["min_speed_scale"]
        assert np.all(dk * scale <= bound * 1.05 + 1e-3)


def test_junction_curvature_is_met():
    raw = arcs((8.0, -4.0, 1.57), [(0.2, 3.0), (-0.2, 3.0)], -1)
    res = smooth_global_stage(raw, OPEN, V, end_curvature=0.1, end_direction=-1)
    assert res.stats["segments"][0]["junction"] is True
    assert res.path.kappa[-1] == pytest.approx(0.1, abs=1e-6)


def test_never_returns_an_unverified_path():
    raw = bang_bang_with_cusp()
    # an obstacle the raw path's footprint touches nowhere but the smoothed one would
    # cross is hard to build; instead make the verification impossible: a lot whose
    # workspace excludes part of the raw path -> every smoothed segment fails to verify
    lot = Lot((), box(7.0, -5.0, 20.0, 20.0))
    res = smooth_global_stage(raw, lot, V)
    assert res.status == SmoothingStatus.RAW and not res.success
    assert res.path is raw
    assert all(s["used"] == "raw" for s in res.stats["segments"])
    assert any(
        "verification" in s.get("reason", "") or "IPOPT" in s.get("reason", "")
        for s in res.stats["segments"]
    )


def test_infeasible_problem_falls_back_to_raw():
    raw = bang_bang_with_cusp()
    res = smooth_global_stage(raw, OPEN, V, SmootherConfig(max_iter=1))
    assert res.path is raw and res.status == SmoothingStatus.RAW
    assert "raw path used" in res.message


def test_disabled_and_config_errors():
    raw = bang_bang_with_cusp()
    res = smooth_global_stage(raw, OPEN, V, SmootherConfig(enabled=False))
    assert res.status == SmoothingStatus.DISABLED and res.path is raw
    with pytest.raises(ConfigError, match=r"planner\.smoother\.ds"):
        SmootherConfig(ds=-1.0)
    with pytest.raises(ConfigError, match=r"planner\.smoother\.enabled"):
        SmootherConfig(enabled=1)


def test_short_segment_moves_the_junction_onto_the_local_stage():
    """1.2 m of reverse bending one way, then a local stage bending the other way: the
    segment alone cannot meet the local curvature (infeasible, or only by creeping),
    so it is smoothed together with the local stage's first metres."""
    raw = arcs((8.0, 2.0, 1.0), [(-0.2, 1.2)], -1)
    local = arcs(tuple(raw.end), [(0.23, 1.5), (0.1, 2.0), (0.0, 1.5)], -1)
    res = smooth_global_stage(raw, OPEN, V, local=local)
    info = res.stats["segments"][-1]
    assert info["junction"] is True and info["junction_mode"] == "extended"
    assert info["junction_extension_m"] == pytest.approx(2.0, abs=0.06)
    # the smoothed path ends on a pose of the local stage; what remains of it follows
    i = len(local) - len(res.local)
    assert i > 0 and np.allclose(res.path.end, local.poses[i], atol=1e-9)
    assert np.array_equal(res.local.x, local.x[i:])
    full = Path.concatenate([res.path, res.local])
    assert np.allclose(full.start, raw.start) and np.allclose(full.end, local.end)
    assert full.n_direction_changes == 0
    assert res.path.kappa[-1] == pytest.approx(res.local.kappa[0], abs=1e-6)
    assert np.abs(np.diff(res.path.steering(V.wheelbase))).max() < 0.06
    # without the extension the junction is given up
    off = smooth_global_stage(raw, OPEN, V, SmootherConfig(junction_extension=0.0), local=local)
    assert off.stats["segments"][-1]["junction"] is False
    assert off.local is local


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        "7m-free",
        "7m-top",
        "7m-bottom",
        "6m-free",
        "6m-top",
        "6m-bottom",
    ],
)
def test_paper_plans_are_smoothed_and_continuous(name, tmp_path):
    plan = reachpark.plan(reachpark.load_scenario(name))
    assert plan.success
    assert plan.stats["smoother"]["status"] in ("smoothed", "partial")
    assert (
        plan.gear_shifts
        <= {"7m-free": 1, "7m-top": 3, "7m-bottom": 1, "6m-free": 1, "6m-top": 5, "6m-bottom": 3}[
            name
        ]
    )
    assert "smoothing" in plan.to_dict()["timing_s"]
    # reference steering continuous within the smoothed segments of the global stage
    g = plan.path[slice(0, plan.local_start)]
    # (a segment the smoother plans to drive slowly, below junction_min_speed_scale of
    # the planned speed, may bend more sharply: a short shuffle between two cusps may
    # turn from full lock to full lock at a speed scale of 0.15; that the car can steer
    # that at the feedforward's speed is
    # tests/control/test_feedforward.py::test_plan_steering_rate_within_the_limit...)
    slow = SmootherConfig().junction_min_speed_scale
    infos = plan.stats["smoother"]["segments"]
    for seg, info in zip(g.segments(), infos, strict=True):
        if info["used"] == "smoothed":
            jump = np.abs(np.diff(seg.steering(V.wheelbase))).max()
            assert jump < (0.06 if info["min_speed_scale"] >= slow else 0.2), jump
    # ... and through the junction with the local stage where the car drives through it
    ls = plan.local_start
    if plan.path.direction[ls - 1] == plan.path.direction[ls]:
        assert plan.stats["smoother"]["segments"][-1]["junction"] is True
        st = plan.path.steering(V.wheelbase)
        assert abs(st[ls] - st[ls - 1]) < 0.06
    # the final maneuver still reaches the goal within the tolerances (verified)
    assert plan.verification.ok
