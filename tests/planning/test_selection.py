import math

import numpy as np
import pytest

from reachpark.errors import ConfigError
from reachpark.planning.selection import SelectionConfig, rank_candidates


def test_cost_terms_closed_form():
    cfg = SelectionConfig(psi_pref_deg=30.0, a1=1, a2=1, a3=1, a4=1)
    start = np.array([8.0, -4.0, math.pi / 2])
    c = rank_candidates([[8.0, 2.0, math.radians(30)]], start, cfg)
    j1, j2, j3, j4 = c.terms[0]
    assert j1 == pytest.approx(math.pi / 2 - math.radians(30))
    assert j2 == pytest.approx(6.0)
    assert j3 == pytest.approx(math.hypot(8, 2))
    assert j4 == pytest.approx(0.0, abs=1e-12)
    assert c.cost[0] == pytest.approx(j1 + j2 + j3)


def test_angles_are_wrapped():
    cfg = SelectionConfig(psi_pref_deg=179.0, a1=0, a2=0, a3=0, a4=1)
    c = rank_candidates([[0, 0, math.radians(-179)], [0, 0, 0.0]], [0, 0, 0], cfg)
    assert c.terms[0, 3] == pytest.approx(math.radians(2))


def test_ranking_is_sorted_and_psi_pref_dominates():
    rng = np.random.default_rng(0)
    poses = np.column_stack(
        [rng.uniform(7, 9, 200), rng.uniform(-5, 5, 200), rng.uniform(-1.5, 1.5, 200)]
    )
    c = rank_candidates(poses, [8, -4, 1.57], SelectionConfig(psi_pref_deg=45))
    assert np.all(np.diff(c.cost) >= 0)
    assert len(c) == 200
    assert abs(c.best[2] - math.radians(45)) < 0.5


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"mode": "argmin"}, "planner.selection.mode = 'argmin': expected one of"),
        ({"fallbacks": ("direct", "rrt")}, "'rrt' is not a fallback"),
        ({"tie_break": -1.0}, "planner.selection.tie_break"),
        ({"extended_depth": 0.0}, "planner.selection.extended_depth"),
    ],
)
def test_mode_and_fallback_validation(overrides, match):
    with pytest.raises(ConfigError, match=match):
        SelectionConfig(**overrides)


def test_defaults_are_the_goal_set_with_both_fallbacks():
    c = SelectionConfig()
    assert c.mode == "goal_set" and c.fallbacks == ("extended", "direct")
    assert SelectionConfig(fallbacks=[]).fallbacks == ()
