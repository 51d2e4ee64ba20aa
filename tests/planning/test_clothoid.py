import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reachpark.errors import ConfigError
from reachpark.planning.clothoid import ClothoidConfig, clothoid_curvature, rollout
from reachpark.vehicle import VehicleParams

V = VehicleParams()


@pytest.mark.parametrize("mode", ["geometric", "time"])
@pytest.mark.parametrize("x0", [3.0, 8.0, 9.5])
def test_straight_reverse_reaches_the_goal_exactly(mode, x0):
    r = rollout((x0, 0.0, 0.0), V, mode=mode)
    assert r.success
    assert r.final_pose[1] == 0.0 and r.final_pose[2] == 0.0
    assert r.path.kappa.tolist() == [0.0] * len(r.path)
    assert np.all(r.path.direction == -1)
    assert r.final_pose[0] <= ClothoidConfig().x_stop + 1e-12
    assert r.path.length == pytest.approx(x0 - r.final_pose[0], abs=1e-9)
    if mode == "geometric":
        assert r.final_pose[0] == pytest.approx(ClothoidConfig().x_stop, abs=1e-9)


def test_curvature_law_matches_the_cubic():
    # kappa = (4 X psi - 6 y) / X^2 with X = x + d
    cfg = ClothoidConfig(towing_distance=0.1, law="paper")
    x, y, psi = 6.0, 1.0, 0.3
    X = x + 0.1
    assert clothoid_curvature((x, y, psi), V, cfg) == pytest.approx((4 * X * psi - 6 * y) / X**2)


def test_saturation():
    k = clothoid_curvature((1.0, 3.0, 0.0), V)
    cfg = ClothoidConfig()
    assert abs(k) == pytest.approx(math.tan(cfg.steer_fraction * V.max_steer) / V.wheelbase)
    assert abs(clothoid_curvature((1.0, 3.0, 0.0), V, ClothoidConfig(steer_fraction=1.0))) == (
        pytest.approx(V.max_curvature)
    )


@settings(max_examples=40, deadline=None)
@given(st.floats(6.8, 9.5), st.floats(-4.0, 4.0), st.floats(-1.2, 1.2))
def test_rollout_is_symmetric_and_within_limits(x, y, psi):
    a = rollout((x, y, psi), V, step=0.05)
    b = rollout((x, -y, -psi), V, step=0.05)
    assert a.status == b.status
    assert np.allclose(a.path.y, -b.path.y) and np.allclose(a.path.psi, -b.path.psi)
    assert np.max(np.abs(a.path.kappa)) <= V.max_curvature + 1e-12
    if a.success:
        assert abs(a.final_pose[1]) <= ClothoidConfig().eps_y
        assert abs(a.final_pose[2]) <= ClothoidConfig().eps_psi


def test_geometric_and_time_stepped_rollouts_agree():
    for pose in [(8.0, 2.5, 0.9), (7.5, -3.0, -0.7), (9.0, 1.0, 0.5)]:
        g = rollout(pose, V, step=0.02)
        t = rollout(pose, V, mode="time")
        assert g.success and t.success
        # same path shape: compare y at equal x
        yi = np.interp(np.linspace(1, pose[0] - 0.1, 30), t.path.x[::-1], t.path.y[::-1])
        yg = np.interp(np.linspace(1, pose[0] - 0.1, 30), g.path.x[::-1], g.path.y[::-1])
        assert np.max(np.abs(yi - yg)) < 0.02


def test_budget_failure_is_data():
    r = rollout((8.0, 5.0, -1.5), V, ClothoidConfig(max_length=1.0))
    assert not r.success and r.status == "budget"


def test_bad_input():
    with pytest.raises(ConfigError, match="pose"):
        rollout((1.0, 2.0), V)
    with pytest.raises(ConfigError, match="nu"):
        ClothoidConfig(nu=300.0)
    with pytest.raises(ConfigError, match="mode"):
        rollout((8.0, 0.0, 0.0), V, mode="magic")
    assert math.isfinite(ClothoidConfig().eps_psi)


def test_quartic_law_is_the_default_and_the_paper_law_is_selectable():
    x, y, psi = 6.0, 1.0, 0.3
    X = x + ClothoidConfig().towing_distance
    assert ClothoidConfig().law == "quartic"
    assert clothoid_curvature((x, y, psi), V) == pytest.approx((6 * X * psi - 12 * y) / X**2)
    paper = ClothoidConfig(law="paper")
    assert clothoid_curvature((x, y, psi), V, paper) == pytest.approx((4 * X * psi - 6 * y) / X**2)
    with pytest.raises(ConfigError, match=r"planner\.clothoid\.law"):
        ClothoidConfig(law="cubic")


@pytest.mark.parametrize("pose", [(8.0, 2.5, 0.9), (7.5, -3.0, -0.7), (9.0, 1.0, 0.5)])
def test_quartic_law_parks_with_straight_wheels(pose):
    # the paper's cubic ends with the curvature 2 c2 != 0; the quartic with ~0
    q = rollout(pose, V)
    p = rollout(pose, V, ClothoidConfig(law="paper"))
    assert q.success and p.success
    assert abs(math.degrees(math.atan(q.path.kappa[-1] * V.wheelbase))) <= 2.0
    assert abs(q.final_pose[2]) < abs(p.final_pose[2])


def test_quartic_rollout_follows_the_closed_form_polynomial():
    # unsaturated: y = c3 X^3 + c4 X^4 through the pose with the slope psi (small angles)
    cfg = ClothoidConfig(towing_distance=0.0, x_stop=0.01, steer_fraction=1.0)
    x0, y0, psi0 = 9.0, 0.2, 0.05
    c3 = (4 * y0 - x0 * psi0) / x0**3
    c4 = (x0 * psi0 - 3 * y0) / x0**4
    r = rollout((x0, y0, psi0), V, cfg, step=0.01)
    xs = r.path.x
    assert np.allclose(r.path.y, c3 * xs**3 + c4 * xs**4, atol=2e-3)
